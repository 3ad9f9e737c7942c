#!/usr/bin/env bash
# tss2tets against TetGen (Debian's `tetgen`, `-pq2.0`), side by side in one run on the
# same closed surfaces: the demo tunnel network (6,813 points, meshed by points2tss
# --method closed), the same mine as the page keeps it (simplified to the default
# tolerance: 970 triangles, long thin ones on flat walls; written by examples/tets.rs),
# the watertight bunny and the closed sphere of ../shared/data.
#
#   scripts/compare/tets.sh                 RUNS=5 Q=2.0 scripts/compare/tets.sh
#
# Each tool reads its surface file and writes a .node/.ele pair; the times are of the
# whole command (wall and user CPU), median of RUNS. The figures of both meshes come
# from one script (peers/tetquality.py) so they are measured the same way.
# Needs: tetgen (apt-get install -y tetgen), python3.
set -euo pipefail
cd "$(dirname "$0")/../.."
RUNS=${RUNS:-3}
Q=${Q:-2.0}
DATA=../shared/data
OUT=target/compare/tets
mkdir -p "$OUT"
command -v tetgen >/dev/null || { echo "tetgen is not installed: apt-get install -y tetgen" >&2; exit 1; }
echo "# $(date -u +%FT%TZ)  $(nproc) cores  load: $(cut -d' ' -f1-3 /proc/loadavg)  -q $Q"
cargo build -q --release -p quarry -p quarry-core --example tets
QUARRY=target/release/quarry
[ -s "$OUT/mine.obj" ] || target/release/examples/tets mine --write "$OUT/mine.obj" >/dev/null
[ -s "$OUT/tunnels.obj" ] || {
  $QUARRY demo --shape tunnels --points 6813 -o "$OUT/tunnels.xyz" 2>/dev/null
  $QUARRY points2tss --method closed -o "$OUT/tunnels.obj" "$OUT/tunnels.xyz" 2>/dev/null
}
declare -A SRC=([tunnels]="$OUT/tunnels.obj" [mine]="$OUT/mine.obj" [bunny]="$DATA/mesh/pymeshlab_bunny_watertight.obj"
  [sphere]="$DATA/dxf/jscad_sphere_r12_3dface.dxf")
timed() { # label, command...: prints "wall cpu"
  local t; t=$( { TIMEFORMAT='%R %U'; time "$@" >/dev/null 2>&1; } 2>&1 ) || { echo "$1 failed" >&2; return 1; }
  echo "$t"
}
median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
printf '%-8s %-7s %9s %9s %8s %9s %9s %9s %7s %s\n' surface tool wall_s cpu_s tets min_dih max_dih max_re under5 volume
for s in tunnels mine bunny sphere; do
  src=${SRC[$s]}
  [ -s "$src" ] || { echo "$s: $src is absent, skipped"; continue; }
  python3 scripts/compare/peers/surface2off.py "$src" "$OUT/$s.off"
  : >"$OUT/$s.tg.times"; : >"$OUT/$s.q.times"
  for _ in $(seq "$RUNS"); do
    timed tetgen -pq"$Q" -Q "$OUT/$s.off" >>"$OUT/$s.tg.times"
    timed $QUARRY tss2tets -q "$Q" -o "$OUT/$s.q.node" "$src" >>"$OUT/$s.q.times"
  done
  for tool in tg q; do
    if [ $tool = tg ]; then node=$OUT/$s.1.node; ele=$OUT/$s.1.ele; name=tetgen; else node=$OUT/$s.q.node; ele=$OUT/$s.q.ele; name=quarry; fi
    w=$(cut -d' ' -f1 "$OUT/$s.$tool.times" | median); c=$(cut -d' ' -f2 "$OUT/$s.$tool.times" | median)
    read -r _ tets _ vol _ lo _ hi _ re _ u5 < <(python3 scripts/compare/peers/tetquality.py "$node" "$ele")
    printf '%-8s %-7s %9.3f %9.3f %8d %9.3f %9.3f %9.3f %7d %s\n' "$s" "$name" "$w" "$c" "$tets" "$lo" "$hi" "$re" "$u5" "$vol"
    eval "${tool}_w=$w"
  done
  python3 -c "print(f'{\"\":8} quarry/tetgen wall time: {$q_w / $tg_w:.2f}x')"
done
echo "load now: $(cut -d' ' -f1-3 /proc/loadavg)"
