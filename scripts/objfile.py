"""What the figure scripts share (look.py, plan.py, funnel_wire.py, weld_zone.py): the OBJ
reader and triangles drawn as wires."""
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


def wires(ax, x, y, faces):
    """Draws `faces` (m x 3 vertex indices) as closed black wires, at per-vertex chart
    coordinates `x` and `y`."""
    for t in faces:
        loop = list(t) + [t[0]]
        ax.plot(x[loop], y[loop], "k-", lw=0.3)
