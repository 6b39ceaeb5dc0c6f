"""A funnel's mesh as wires for one or more cladding OBJs (`spaceframe run --stages DIR`,
9-cladding.obj): the roof around it in plan (above 18 m, within 45 m of the axis) and the
funnel below 14 m from the side. usage: python3 scripts/funnel_wire.py OUT.png CX,CY
LABEL=A.obj ..."""
import sys
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from objfile import read, wires

out, (cx, cy) = sys.argv[1], [float(x) for x in sys.argv[2].split(",")]
runs = [a.split("=", 1) for a in sys.argv[3:]]
fig, axs = plt.subplots(2, len(runs), figsize=(7 * len(runs), 12), dpi=60, squeeze=False)
for k, (label, path) in enumerate(runs):
    v, f = read(path)
    c = v[f].mean(axis=1)
    d = np.hypot(c[:, 0] - cx, c[:, 1] - cy)
    views = [((d < 45) & (c[:, 2] > 18), (0, 1), "roof around the funnel, plan"),
             ((d < 12) & (c[:, 2] < 14), (0, 2), "funnel below 14 m, side")]
    for row, (sel, (i, j), title) in enumerate(views):
        ax = axs[row][k]
        wires(ax, v[:, i], v[:, j], f[sel])
        ax.set_aspect("equal")
        ax.set_title(f"{label}: {title}")
plt.tight_layout()
plt.savefig(out)
