"""Plan meshes (OBJ, e.g. the 1-plan.obj of `spaceframe run --stages DIR`) side by side in a
square window, each face coloured by the mean deviation of its corners from 60 degrees.
usage: python3 scripts/plan_angles.py OUT.png CX CY HALF LABEL=A.obj [LABEL=B.obj ...]"""
import sys, numpy as np, matplotlib
matplotlib.use('Agg')
import matplotlib.pyplot as plt
def load(fn):
    V=[];F=[]
    for l in open(fn):
        if l.startswith('v '): V.append([float(x) for x in l.split()[1:4]])
        elif l.startswith('f '): F.append([int(x.split('/')[0])-1 for x in l.split()[1:4]])
    return np.array(V), np.array(F)
out, cx, cy, r = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
files = sys.argv[5:]
fig, axes = plt.subplots(1, len(files), figsize=(6*len(files), 6))
for ax, spec in zip(np.atleast_1d(axes), files):
    label, fn = spec.split('=')
    V, F = load(fn)
    c = V[F].mean(1)
    m = (np.abs(c[:,0]-cx) < r) & (np.abs(c[:,1]-cy) < r)
    F = F[m]
    a,b,cc = V[F[:,0]],V[F[:,1]],V[F[:,2]]
    def ang(p,q,s):
        u=q-p; w=s-p
        return np.degrees(np.arccos(np.clip((u*w).sum(1)/np.linalg.norm(u,axis=1)/np.linalg.norm(w,axis=1),-1,1)))
    dev = np.abs(np.stack([ang(a,b,cc),ang(b,cc,a),ang(cc,a,b)],1)-60).mean(1)
    tpc = ax.tripcolor(V[:,0], V[:,1], F, facecolors=dev, vmin=0, vmax=20, cmap='viridis', edgecolors='k', linewidth=0.2)
    ax.set_xlim(cx-r, cx+r); ax.set_ylim(cy-r, cy+r); ax.set_aspect('equal')
    ax.set_title(f'{label}: mean dev {dev.mean():.2f} deg')
fig.colorbar(tpc, ax=axes, shrink=0.8, label='deviation from 60 deg')
plt.savefig(out, dpi=80)
