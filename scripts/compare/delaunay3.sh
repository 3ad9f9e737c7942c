#!/usr/bin/env bash
# 3D Delaunay side by side, in one run on the same points: Quarry's delaunay3 example,
# CGAL's Delaunay_triangulation_3 (Debian libcgal-dev; built here) and
# scipy.spatial.Delaunay (Qhull). Also the closed reconstruction against CGAL's
# advancing front on the tunnel network (CLOSED=1).
#
#   scripts/compare/delaunay3.sh [SIZES...]      (default: 78000 1000000)
#   RUNS=5 THREADS="1 2" CLOSED=1 scripts/compare/delaunay3.sh 78000
#
# Uniform random points in a cube, written once to a text file all three read; each
# tool times only its triangulation. Prints every run, then medians and ratios.
# Needs: g++, libcgal-dev (header-only with libgmp/libmpfr), python3-scipy.
set -euo pipefail
cd "$(dirname "$0")/../.."
RUNS=${RUNS:-3}
THREADS=${THREADS:-"1 2"}
SIZES=${*:-"78000 1000000"}
OUT=target/compare
mkdir -p "$OUT"
echo "# $(date -u +%FT%TZ)  $(nproc) cores  load: $(cut -d' ' -f1-3 /proc/loadavg)"
[ "$OUT/cgal_peer" -nt scripts/compare/peers/cgal_peer.cpp ] ||
  g++ -O3 -DNDEBUG -std=c++17 -o "$OUT/cgal_peer" scripts/compare/peers/cgal_peer.cpp -lgmp -lmpfr
cargo build -q --release -p quarry-core --example delaunay3 --example closed
EX=target/release/examples
log=$(mktemp)
for n in $SIZES; do
  f="$OUT/random_$n.xyz"
  [ -s "$f" ] || python3 -c "
import numpy as np, sys
p = np.random.default_rng(7).random(($n, 3)) * 100.0
np.savetxt('$f', p, fmt='%.6f')"
  for r in $(seq "$RUNS"); do
    for t in $THREADS; do
      "$EX/delaunay3" "$f" --threads "$t" | sed "s/^/$n q$t /" | tee -a "$log"
    done
    "$OUT/cgal_peer" delaunay3 "$f" | sed "s/^/$n cgal /" | tee -a "$log"
    python3 scripts/compare/peers/scipy_delaunay3.py "$f" | sed "s/^/$n scipy /" | tee -a "$log"
  done
done
if [ "${CLOSED:-0}" = 1 ]; then
  echo
  for n in 6813 200000; do
    f="$OUT/tunnels_$n.xyz"
    [ -s "$f" ] || cargo run -q --release -p quarry -- demo --shape tunnels --points "$n" -o "$f" 2>/dev/null
    for r in $(seq "$RUNS"); do
      "$EX/closed" "$f" | sed -n 1p | sed "s/^/$n q /" | tee -a "$log"
      "$OUT/cgal_peer" afsr "$f" | sed "s/^/$n afsr /" | tee -a "$log"
    done
  done
fi
echo
echo "load now: $(cut -d' ' -f1-3 /proc/loadavg)"
python3 - "$log" <<'PY'
import statistics, sys
runs = {}
for line in open(sys.argv[1]):
    f = line.split()
    runs.setdefault((int(f[0]), f[1]), []).append((float(f[4]), float(f[7])))
def med(key, i):
    return statistics.median(r[i] for r in runs[key])
for (n, tool) in sorted(runs):
    w, c = med((n, tool), 0), med((n, tool), 1)
    peer = (n, "afsr") if tool == "q" else (n, "cgal")
    ratio = ""
    if tool != peer[1] and peer in runs:
        ratio = f"  peer/this: wall {med(peer, 0) / w:.2f}, cpu {med(peer, 1) / c:.2f}"
    print(f"{n:>8} {tool:<6} median wall {w:.4f} s  cpu {c:.4f} s  {n / w:,.0f} points/s (wall){ratio}")
PY
rm -f "$log"
