#!/usr/bin/env python3
"""Figures of a TetGen .node/.ele pair (TetGen's own output or Quarry's), computed the
same way for both: tetrahedra, volume, smallest and largest dihedral angle, worst
radius-edge ratio, tetrahedra under 5 degrees.

    tetquality.py MESH.node MESH.ele
prints: tets N volume V min_dihedral A max_dihedral B max_radius_edge R under5 K
"""
import math
import sys


def numbers(path):
    for line in open(path):
        line = line.split("#")[0].split()
        if line:
            yield line


def main():
    nodes = numbers(sys.argv[1])
    n = int(next(nodes)[0])
    pts, base = {}, None
    for _ in range(n):
        t = next(nodes)
        i = int(t[0])
        base = i if base is None else min(base, i)
        pts[i] = tuple(float(x) for x in t[1:4])
    eles = numbers(sys.argv[2])
    m = int(next(eles)[0])
    lo, hi, worst, under5, vol = 180.0, 0.0, 0.0, 0, 0.0
    sub = lambda a, b: (a[0] - b[0], a[1] - b[1], a[2] - b[2])
    dot = lambda a, b: a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    cross = lambda a, b: (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
    faces = ((1, 2, 3), (0, 2, 3), (0, 1, 3), (0, 1, 2))
    for _ in range(m):
        t = next(eles)
        p = [pts[int(x)] for x in t[1:5]]
        ba, ca, da = sub(p[1], p[0]), sub(p[2], p[0]), sub(p[3], p[0])
        det = dot(ba, cross(ca, da))
        vol += det / 6.0
        normals = []
        for i, (a, b, c) in enumerate(faces):
            nrm = cross(sub(p[b], p[a]), sub(p[c], p[a]))
            if dot(nrm, sub(p[i], p[a])) > 0:
                nrm = (-nrm[0], -nrm[1], -nrm[2])
            ln = math.sqrt(dot(nrm, nrm)) or 1.0
            normals.append((nrm[0] / ln, nrm[1] / ln, nrm[2] / ln))
        tlo = 180.0
        for i in range(4):
            for j in range(i + 1, 4):
                a = 180.0 - math.degrees(math.acos(max(-1.0, min(1.0, dot(normals[i], normals[j])))))
                tlo = min(tlo, a)
                hi = max(hi, a)
        lo = min(lo, tlo)
        under5 += tlo < 5.0
        lb, lc, ld = dot(ba, ba), dot(ca, ca), dot(da, da)
        if det != 0.0:
            num = tuple(
                x * lb + y * lc + z * ld for x, y, z in zip(cross(ca, da), cross(da, ba), cross(ba, ca))
            )
            r = math.sqrt(dot(num, num)) / abs(2.0 * det)
            e = min(
                math.dist(p[i], p[j]) for i in range(4) for j in range(i + 1, 4)
            )
            worst = max(worst, r / e)
        else:
            worst = math.inf
    print(
        f"tets {m} volume {abs(vol):.9g} min_dihedral {lo:.3f} max_dihedral {hi:.3f} "
        f"max_radius_edge {worst:.3f} under5 {under5}"
    )


main()
