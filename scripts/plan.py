"""Plan figure: a plan OBJ (`spaceframe run --stages DIR`, 1-plan.obj) drawn as lines, odd-valence
nodes (boundary ones included) as red dots, an optional mirror axis x = 0 in blue.
usage: python3 scripts/plan.py OUT.png PLAN.obj "title" [xmin,xmax,ymin,ymax]"""
import sys
from collections import defaultdict
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.collections import LineCollection
from objfile import read

out, path, title = sys.argv[1], sys.argv[2], sys.argv[3]
box = [float(x) for x in sys.argv[4].split(",")] if len(sys.argv) > 4 else None
v, f = read(path)
v = v[:, :2]
edges = {tuple(sorted((t[i], t[(i + 1) % 3]))) for t in f for i in range(3)}
valence = defaultdict(int)
for a, b in edges:
    valence[a] += 1
    valence[b] += 1
odd = np.array([k for k, n in valence.items() if n % 2 == 1], dtype=int)
fig, ax = plt.subplots(figsize=(10, 5.6), dpi=80)
ax.add_collection(LineCollection([v[list(e)] for e in edges], colors="0.35", linewidths=0.5))
ax.plot(v[odd, 0], v[odd, 1], "r.", ms=5)
ax.axvline(0.0, color="b", lw=0.6)
if box:
    ax.set_xlim(box[0], box[1])
    ax.set_ylim(box[2], box[3])
ax.set_aspect("equal")
ax.set_title(title)
fig.tight_layout()
fig.savefig(out)
