#!/usr/bin/env bash
# The compile budget of levels Quarry wrote: q3map2's bsp -meta, vis -fast and light -fast
# run one after the other on each .map, each stage timed as wall seconds and as CPU seconds
# (user + system of q3map2, every thread: the figure that means something on a shared
# machine). One table row a level, markdown, for docs/benchmarks.md.
#
#   scripts/compare/q3budget.sh LEVEL.map...
#
# The maps: those the q3map2_engine test leaves in target/tmp/q3map2_engine/levels (run it
# first, e.g. scripts/q3map2-engine.sh), or any `quarry convert` output.
# Env: Q3DIR (a folder with q3map2 and baseq3/; default the test's copy with OpenArena's sky
# if present, else ../shared/tools/q3map2), Q3_TIMEOUT (seconds a stage, default 600).
# Exit 3 when q3map2 is absent.
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
Q3DIR=${Q3DIR:-$ROOT/target/tmp/q3map2_engine/q3map2}
[ -x "$Q3DIR/q3map2" ] || Q3DIR=$ROOT/../shared/tools/q3map2
[ -x "$Q3DIR/q3map2" ] || { echo "no q3map2 (skipped)"; exit 3; }
T=${Q3_TIMEOUT:-600}
echo "# $(nproc) cores; load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "| level | world brushes | clusters | bsp s (CPU) | vis s (CPU) | light s (CPU) | total CPU s |"
echo "|---|---|---|---|---|---|---|"
for map in "$@"; do
  work=$(mktemp -d); cp "$map" "$work/level.map"
  C=(-game quake3 -fs_basepath "$Q3DIR" -fs_game baseq3 -fs_homepath "$work/home")
  row="| $(basename "${map%.map}")"; cells=(); total=0; ok=1
  for stage in "bsp -v -meta" "vis -vis -fast" "light -light -fast"; do
    set -- $stage; name=$1; shift
    if [ $ok = 0 ]; then cells+=("-"); continue; fi
    s=$(date +%s.%N)
    # `times` in the subshell: its children's CPU, i.e. this stage's q3map2 (both threads).
    cpu=$( (timeout "$T" "$Q3DIR/q3map2" "${C[@]}" "$@" "$work/level.map" >"$work/$name.log" 2>&1 || echo fail >"$work/$name.fail"; times) |
      tail -1 | awk '{ split($1,u,"m"); split($2,y,"m"); printf "%.2f", u[1]*60+u[2]+y[1]*60+y[2] }')
    e=$(date +%s.%N)
    [ -f "$work/$name.fail" ] && ok=0
    wall=$(printf '%.2f' "$(echo "$e - $s" | bc)")
    cells+=("$wall ($cpu)$([ $ok = 0 ] && echo ' failed')")
    total=$(echo "$total + $cpu" | bc)
  done
  log=$work/bsp.log
  world=$(grep -m1 -E '^\s*[0-9]+ total world brushes' "$log" | awk '{print $1}')
  clusters=$(grep -m1 -E '^\s*[0-9]+ visclusters' "$log" | awk '{print $1}')
  echo "$row | ${world:-?} | ${clusters:-?} | ${cells[0]} | ${cells[1]} | ${cells[2]} | $(printf "%.2f" "$total") |"
  rm -rf "$work"
done
echo "# load average at end: $(cut -d' ' -f1-3 /proc/loadavg)"
