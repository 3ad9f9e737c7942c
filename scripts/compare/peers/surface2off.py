#!/usr/bin/env python3
"""A closed surface (OBJ faces, ASCII DXF 3DFACE) as an OFF file TetGen reads, with
repeated vertices (exactly equal coordinates) welded, as Quarry's tss2tets welds them.

    surface2off.py IN.obj|IN.dxf OUT.off
"""
import sys


def obj(path):
    v, f = [], []
    for line in open(path, encoding="utf-8", errors="replace"):
        t = line.split()
        if not t:
            continue
        if t[0] == "v":
            v.append(tuple(float(x) for x in t[1:4]))
        elif t[0] == "f":
            idx = [int(x.split("/")[0]) for x in t[1:]]
            idx = [i - 1 if i > 0 else len(v) + i for i in idx]
            for k in range(1, len(idx) - 1):
                f.append((idx[0], idx[k], idx[k + 1]))
    return v, f


def dxf(path):
    lines = [l.strip() for l in open(path, encoding="utf-8", errors="replace")]
    pairs = list(zip(lines[0::2], lines[1::2]))
    v, f = [], []
    i = 0
    while i < len(pairs):
        code, value = pairs[i]
        if code == "0" and value == "3DFACE":
            c = {}
            i += 1
            while i < len(pairs) and pairs[i][0] != "0":
                c[pairs[i][0]] = pairs[i][1]
                i += 1
            pts = [tuple(float(c[f"{a}{k}"]) for a in "123") for k in "0123"]
            corners = []
            for p in pts:
                if not corners or corners[-1] != p:
                    corners.append(p)
            if len(corners) > 1 and corners[0] == corners[-1]:
                corners.pop()
            base = len(v)
            v.extend(corners)
            for k in range(1, len(corners) - 1):
                f.append((base, base + k, base + k + 1))
            continue
        i += 1
    return v, f


def main():
    src, dst = sys.argv[1], sys.argv[2]
    v, f = dxf(src) if src.lower().endswith(".dxf") else obj(src)
    weld, keep = {}, []
    remap = []
    for p in v:
        key = tuple(x + 0.0 for x in p)
        if key not in weld:
            weld[key] = len(keep)
            keep.append(p)
        remap.append(weld[key])
    faces = [tuple(remap[i] for i in t) for t in f]
    faces = [t for t in faces if len(set(t)) == 3]
    with open(dst, "w") as out:
        out.write(f"OFF\n{len(keep)} {len(faces)} 0\n")
        for p in keep:
            out.write(f"{p[0]!r} {p[1]!r} {p[2]!r}\n")
        for t in faces:
            out.write(f"3 {t[0]} {t[1]} {t[2]}\n")


main()
