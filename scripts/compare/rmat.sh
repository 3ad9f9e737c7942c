#!/usr/bin/env bash
# tss2rmat against the 3D Delaunay that feeds it, and the tunnel level's vis before and
# after maphints, in one run (figures in docs/benchmarks.md, "Skeleton, thresholds and hints").
#
#   scripts/compare/rmat.sh                 POINTS=200000 THREADS=1 scripts/compare/rmat.sh
#
# 1. `examples/rmat.rs` on the demo tunnel network of about POINTS points (reconstructed
#    closed first, untimed): delaunay3 of the surface's vertices, then the whole of rmat
#    (tetrahedra, poles, reduction), wall and CPU seconds and their ratio.
# 2. The 20,000-point network as a level (`convert --method closed`), its hints
#    (`maphints`), both compiled with q3map2 -meta and -vis -fast: clusters and portals.
set -euo pipefail
cd "$(dirname "$0")/../.."
POINTS=${POINTS:-200000}
THREADS=${THREADS:-1}
OUT=target/compare/rmat
mkdir -p "$OUT"
echo "# $(date -u +%FT%TZ)  $(nproc) cores  load: $(cut -d' ' -f1-3 /proc/loadavg)"
cargo build -q --release -p quarry -p quarry-core --example rmat
target/release/examples/rmat "tunnels:$POINTS" --threads "$THREADS"
Q=target/release/quarry
$Q demo --shape tunnels --points 20000 -o "$OUT/t.xyz" 2>/dev/null
$Q points2tss --method closed -o "$OUT/t.tss" "$OUT/t.xyz" 2>/dev/null
$Q tss2rmat -v --output "$OUT/t.rmat" --network "$OUT/t.csv" "$OUT/t.tss"
$Q convert --method closed -o "$OUT/t.map" "$OUT/t.xyz" 2>/dev/null
$Q maphints -o "$OUT/h.map" --rmat "$OUT/t.rmat" "$OUT/t.map" "$OUT/t.tss" 2>&1 | grep -E "Added|thresholds"
COMPILE=../shared/tools/q3map2/compile.sh
for m in t h; do
  bash "$COMPILE" "$OUT/$m.map" --vis || true
  grep -hE "^\s*[0-9]+ (visclusters|portals|numportals|portalclusters)" "$OUT/$m.q3map2-bsp.log" "$OUT/$m.q3map2-vis.log" 2>/dev/null | sed "s/^/$m.map: /" || true
done
