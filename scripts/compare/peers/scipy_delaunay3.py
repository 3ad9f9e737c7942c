"""Peer for scripts/compare/delaunay3.sh: scipy.spatial.Delaunay (Qhull) on the same
points. Usage: scipy_delaunay3.py INPUT|random:N [RUNS]; one line per run."""
import sys
import time

import numpy as np
from scipy.spatial import Delaunay


def points(spec):
    if spec.startswith("random:"):
        n = int(spec[7:])
        return np.random.default_rng(1).random((n, 3))
    rows = []
    with open(spec) as f:
        for line in f:
            if not line.strip() or line[0] in "#/":
                continue
            v = line.replace(";", " ").replace(",", " ").split()
            rows.append([float(v[0]), float(v[1]), float(v[2])])
    p = np.array(rows)
    return p - np.round((p.min(axis=0) + p.max(axis=0)) / 2)


def main():
    spec = sys.argv[1]
    runs = int(sys.argv[2]) if len(sys.argv) > 2 else 1
    p = points(spec)
    for _ in range(runs):
        t, c = time.perf_counter(), time.process_time()
        d = Delaunay(p)
        wall, cpu = time.perf_counter() - t, time.process_time() - c
        print(f"scipy delaunay3 {wall:.4f} s  cpu {cpu:.4f} s  points {len(p)}  tets {len(d.simplices)}")


main()
