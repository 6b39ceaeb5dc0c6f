"""A bridge's weld zone in the facade chart (w along the facade, z up), odd-valence nodes red
and valence 4 or 8 blue, for one or more cladding OBJs (`spaceframe run --stages DIR`,
9-cladding.obj). usage: python3 scripts/weld_zone.py OUT.png GX,GY FACADE_DEG LABEL=A.obj ..."""
import sys
import collections
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from objfile import read, wires

out, gate, angle = sys.argv[1], np.array([float(x) for x in sys.argv[2].split(",")]), sys.argv[3]
runs = [a.split("=", 1) for a in sys.argv[4:]]
d = np.array([np.cos(np.radians(float(angle))), np.sin(np.radians(float(angle)))])
fig, axs = plt.subplots(1, len(runs), figsize=(8 * len(runs), 6), dpi=100, squeeze=False)
for ax, (label, path) in zip(axs[0], runs):
    v, f = read(path)
    nb = collections.defaultdict(set)
    for t in f:
        for k in range(3):
            nb[t[k]].add(t[(k + 1) % 3])
            nb[t[(k + 1) % 3]].add(t[k])
    c = v[f].mean(axis=1)
    rel = c[:, :2] - gate
    keep = (np.abs(rel @ d) < 16) & (np.abs(rel @ np.array([-d[1], d[0]])) < 16) & (c[:, 2] < 16)
    w = (v[:, :2] - gate) @ d
    wires(ax, w, v[:, 2], f[keep])
    shown = set(f[keep].ravel().tolist())
    odd = [i for i in shown if len(nb[i]) % 2]
    even = [i for i in shown if len(nb[i]) in (4, 8)]
    ax.scatter(w[odd], v[odd, 2], c="r", s=12, zorder=3, label=f"odd ({len(odd)})")
    ax.scatter(w[even], v[even, 2], c="b", s=12, zorder=3, label=f"valence 4 or 8 ({len(even)})")
    ax.set_title(f"gate at ({gate[0]:.0f}, {gate[1]:.0f}), facade chart: {label}")
    ax.set_aspect("equal")
    ax.legend(loc="upper right")
plt.tight_layout()
plt.savefig(out)
