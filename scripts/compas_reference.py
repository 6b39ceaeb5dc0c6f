"""Writes tests/golden/compas_fd_square.json: a triangulated square net solved by
COMPAS's force-density solver (compas_fd.solvers.fd_numpy, compas_fd 0.5.4), the outside
reference for the dynamic-relaxation test `force_density_equivalence_with_compas_fd`.

    python3 -m venv /tmp/cvenv && /tmp/cvenv/bin/pip install compas_fd==0.5.4
    /tmp/cvenv/bin/python scripts/compas_reference.py
"""
import json
import pathlib

from compas_fd.solvers import fd_numpy

N = 10          # cells per side
A = 20.0        # side (m)
h = A / N
idx = lambda i, j: i * (N + 1) + j
nodes = [[i * h, j * h, 0.0] for i in range(N + 1) for j in range(N + 1)]
bars = []
for i in range(N + 1):
    for j in range(N + 1):
        if i < N:
            bars.append([idx(i, j), idx(i + 1, j)])
        if j < N:
            bars.append([idx(i, j), idx(i, j + 1)])
        if i < N and j < N:  # triangulate each square along alternating diagonals
            bars.append([idx(i, j), idx(i + 1, j + 1)] if (i + j) % 2 == 0 else [idx(i + 1, j), idx(i, j + 1)])
# Varying force densities so that x and y move too, not only z.
q = [1.0 + 0.5 * ((k * 7) % 5) for k in range(len(bars))]
fixed = [idx(i, j) for i in range(N + 1) for j in range(N + 1) if i in (0, N) or j in (0, N)]
loads = [[0.0, 0.0, 0.0] if k in fixed else [0.0, 0.0, -1.0] for k in range(len(nodes))]

result = fd_numpy(vertices=nodes, fixed=fixed, edges=bars, forcedensities=q, loads=loads)
out = {
    "source": "compas_fd 0.5.4 fd_numpy",
    "span": A,
    "network": {"nodes": nodes, "bars": bars, "force_density": q, "fixed": fixed, "loads": loads},
    "xyz": [[float(c) for c in p] for p in result.vertices],
}
path = pathlib.Path(__file__).resolve().parent.parent / "tests" / "golden" / "compas_fd_square.json"
path.write_text(json.dumps(out, indent=None) + "\n")
print(f"wrote {path}: {len(nodes)} nodes, {len(bars)} bars, min z {min(p[2] for p in out['xyz']):.6f}")
