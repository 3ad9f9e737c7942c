#!/usr/bin/env bash
# Side by side: ELF32bit's obj2map.py (repository ELF32bit/quake-mapping-tools) and
# `quarry tss2map`, on the same triangulated mesh of the benchmark scan.
#
#   scripts/compare/obj2map.sh PATH/TO/obj2map.py [POINTS_FILE]
#
# The peer's source is not part of Quarry: pass the path of your own copy.
# POINTS_FILE defaults to the corpus scan ../shared/data/points/kirra_pit_cloud_semicolon.xyz
# (78,690 points), or the demo pit at grid 280 when the corpus is absent.
#
# Steps: `quarry points2tss` makes the mesh once, as .tss (binary PLY) and as OBJ. The
# peer gets the OBJ shifted to the origin and in its Y-up convention (it prints 6
# significant digits, so UTM coordinates would be snapped to tens of map units, and it
# swaps Y and Z on reading); this preparation is not timed. Then both tools are timed
# on the whole run (start-up, parse, extrude, write): hyperfine when installed, else
# Python's clock. Both scale 32 map units per metre (the peer's --unit_size default).
#
# Env: QUARRY=path/to/quarry (default: build target/release/quarry), RUNS (default 5),
# NO_HYPERFINE=1 (use the Python timer even when hyperfine is installed),
# WORK (scratch folder, default a fresh mktemp -d).
set -euo pipefail

if [[ $# -lt 1 || ! -f "$1" ]]; then
  echo "usage: $0 PATH/TO/obj2map.py [POINTS_FILE]" >&2
  exit 2
fi
PEER=$(realpath "$1")
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
RUNS=${RUNS:-5}
WORK=${WORK:-$(mktemp -d)}
mkdir -p "$WORK"
PYTHON=${PYTHON:-python3}

if [[ -z "${QUARRY:-}" ]]; then
  (cd "$ROOT" && cargo build --release -p quarry --quiet)
  QUARRY="$ROOT/target/release/quarry"
fi

SCAN="$ROOT/../shared/data/points/kirra_pit_cloud_semicolon.xyz"
if [[ $# -ge 2 ]]; then
  POINTS=$2
elif [[ -f "$SCAN" ]]; then
  POINTS=$SCAN
else
  echo "compare - corpus absent: using the demo pit at grid 280 (78,400 points)" >&2
  POINTS="$WORK/demo-280.xyz"
  "$QUARRY" demo --grid 280 -o "$POINTS" 2>/dev/null
fi
echo "compare - input: $POINTS" >&2

"$QUARRY" points2tss -o "$WORK/mesh.tss" "$POINTS"
"$QUARRY" points2tss -o "$WORK/mesh.obj" "$POINTS" 2>/dev/null

# The peer's copy: shifted by the origin in the comment, Y up (x, z, -y).
"$PYTHON" - "$WORK/mesh.obj" "$WORK/peer.obj" <<'PY'
import sys
src, dst = sys.argv[1], sys.argv[2]
ox = oy = oz = 0.0
with open(src) as f, open(dst, "w") as out:
    for line in f:
        if line.startswith("# quarry origin "):
            ox, oy, oz = map(float, line.split()[3:6])
            out.write(line)
        elif line.startswith("v "):
            _, x, y, z = line.split()
            x, y, z = float(x) - ox, float(y) - oy, float(z) - oz
            out.write(f"v {x!r} {z!r} {-y!r}\n")
        else:
            out.write(line)
PY
FACES=$(grep -c '^f ' "$WORK/peer.obj")
echo "compare - mesh: $FACES faces ($WORK)" >&2

PEER_CMD="$PYTHON $PEER $WORK/peer.obj --output $WORK/peer.map"
TSS_CMD="$QUARRY tss2map --overlap deform -o $WORK/quarry-tss.map $WORK/mesh.tss"
OBJ_CMD="$QUARRY tss2map --overlap deform -o $WORK/quarry-obj.map $WORK/mesh.obj"

if [[ -z "${NO_HYPERFINE:-}" ]] && command -v hyperfine >/dev/null; then
  hyperfine --warmup 1 --runs "$RUNS" --style basic --export-markdown "$WORK/timings.md" \
    -n "obj2map.py (peer.obj)" "$PEER_CMD" \
    -n "quarry tss2map (mesh.tss)" "$TSS_CMD 2>/dev/null" \
    -n "quarry tss2map (mesh.obj)" "$OBJ_CMD 2>/dev/null"
  cat "$WORK/timings.md"
else
  "$PYTHON" - "$RUNS" "$PEER_CMD" "$TSS_CMD" "$OBJ_CMD" <<'PY'
import subprocess, sys, time, statistics
runs = int(sys.argv[1])
for name, cmd in zip(["obj2map.py (peer.obj)", "quarry tss2map (mesh.tss)", "quarry tss2map (mesh.obj)"], sys.argv[2:]):
    subprocess.run(cmd, shell=True, check=True, stderr=subprocess.DEVNULL)  # warm-up
    t = []
    for _ in range(runs):
        s = time.perf_counter()
        subprocess.run(cmd, shell=True, check=True, stderr=subprocess.DEVNULL)
        t.append(time.perf_counter() - s)
    print(f"{name:28} mean {statistics.mean(t):.3f} s  min {min(t):.3f} s  ({runs} runs)")
PY
fi

echo "compare - outputs:" >&2
for m in peer quarry-tss quarry-obj; do
  printf 'compare -   %-12s %10d bytes, %7d brush opening braces\n' "$m.map" \
    "$(stat -c %s "$WORK/$m.map")" "$(grep -c '^{$' "$WORK/$m.map")" >&2
done
