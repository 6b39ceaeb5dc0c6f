"""Quick look at pipeline stages: renders OBJ files (from `spaceframe run --stages DIR`) to PNG
(view from LOOK_ELEV / LOOK_AZIM degrees, default 28 / -60)
with matplotlib, shaded by height. usage: python3 scripts/look.py OUT.png A.obj [B.obj ...]"""
import sys
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from objfile import read


out, paths = sys.argv[1], sys.argv[2:]
# Optional window: LOOK_BOX="xmin,xmax,ymin,ymax", vertical exaggeration LOOK_Z (default 1).
import os
box = [float(x) for x in os.environ["LOOK_BOX"].split(",")] if "LOOK_BOX" in os.environ else None
zx = float(os.environ.get("LOOK_Z", "1"))
fig = plt.figure(figsize=(6 * len(paths), 6), dpi=110)
for k, p in enumerate(paths):
    v, f = read(p)
    if box:
        c = v[f].mean(axis=1)
        keep = (c[:, 0] > box[0]) & (c[:, 0] < box[1]) & (c[:, 1] > box[2]) & (c[:, 1] < box[3])
        f = f[keep]
    v = v * np.array([1, 1, zx])
    ax = fig.add_subplot(1, len(paths), k + 1, projection="3d")
    tri = v[f]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True) + 1e-30
    light = np.clip(n @ np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8]), 0, 1)
    z = tri[:, :, 2].mean(axis=1)
    c = plt.cm.viridis((z - z.min()) / (np.ptp(z) + 1e-9))
    c[:, :3] *= (0.35 + 0.65 * light)[:, None]
    ax.add_collection3d(Poly3DCollection(tri, facecolors=c, edgecolors=(0, 0, 0, 0.15), linewidths=0.1))
    used = v[np.unique(f)]
    lo, hi = used.min(axis=0), used.max(axis=0)
    span = (hi - lo).max()
    mid = (hi + lo) / 2
    ax.set_xlim(mid[0] - span / 2, mid[0] + span / 2)
    ax.set_ylim(mid[1] - span / 2, mid[1] + span / 2)
    ax.set_zlim(0, span / 2)
    ax.set_box_aspect((1, 1, 1 / 2))
    ax.view_init(elev=float(os.environ.get("LOOK_ELEV", "28")), azim=float(os.environ.get("LOOK_AZIM", "-60")))
    ax.set_title(p.split("/")[-1])
plt.tight_layout()
plt.savefig(out)
