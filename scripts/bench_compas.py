"""COMPAS figures for scripts/bench.sh relax, on the same net as `spaceframe bench relax`:
compas_dr's dr_numpy time per iteration and compas_fd's fd_numpy direct-solve time.
Prints JSON. Usage: python scripts/bench_compas.py CELLS"""
import json
import sys
import time

from compas_fd.solvers import fd_numpy
from compas_dr.numdata import InputData
from compas_dr.solvers import dr_numpy

cells = int(sys.argv[1]) if len(sys.argv) > 1 else 288
n = cells + 1
idx = lambda i, j: i * n + j
nodes = [[float(i), float(j), 0.0] for i in range(n) for j in range(n)]
bars = []
for i in range(n):
    for j in range(n):
        if i < cells:
            bars.append((idx(i, j), idx(i + 1, j)))
        if j < cells:
            bars.append((idx(i, j), idx(i, j + 1)))
        if i < cells and j < cells:
            bars.append((idx(i, j), idx(i + 1, j + 1)))
fixed = [idx(i, j) for i in range(n) for j in range(n) if i in (0, cells) or j in (0, cells)]
fixed_set = set(fixed)
loads = [[0.0, 0.0, 0.0] if k in fixed_set else [0.0, 0.0, -1.0] for k in range(n * n)]
q = [1.0] * len(bars)

t0 = time.perf_counter()
fd_numpy(vertices=nodes, fixed=fixed, edges=bars, forcedensities=q, loads=loads)
fd_ms = (time.perf_counter() - t0) * 1e3

kmax = 50
t0 = time.perf_counter()
dr_numpy(InputData(nodes, bars, fixed, loads, q), kmax=kmax, tol1=0.0, tol2=0.0)
dr_ms = (time.perf_counter() - t0) * 1e3 / kmax
print(json.dumps({"nodes": n * n, "bars": len(bars), "fd_numpy_ms": fd_ms, "dr_numpy_ms_per_iteration": dr_ms, "dr_numpy_iterations_timed": kmax}))
