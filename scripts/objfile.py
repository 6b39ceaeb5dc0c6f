"""The OBJ reader the figure scripts share (look.py, plan.py): vertices and triangles."""
import numpy as np


def read(path):
    """Vertex positions (n x 3) and triangles (m x 3, zero-based) of an OBJ file."""
    v, f = [], []
    for line in open(path):
        if line.startswith("v "):
            v.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            f.append([int(x.split("/")[0]) - 1 for x in line.split()[1:4]])
    return np.array(v), np.array(f)
