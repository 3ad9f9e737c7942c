#!/usr/bin/env bash
# The bots' floor (solid::botclip, `--bot-clip`) in bspc: each level converted with each
# setting, compiled by the real q3map2 (bsp -meta: bspc reads the .bsp's brushes), its bot
# navigation built by the real bspc as load.sh runs it (-forcesidesvisible -threads 1
# -bsp2aas) under a CPU-time limit, then loaded in the engine with that .aas and a bot.
# One markdown row a level and setting, for docs/benchmarks.md.
#
#   scripts/compare/botfloor.sh NAME=INPUT[+INPUT2] ...
#     e.g. kirra=../shared/data/dxf/kirra_pitshell_3dface_r2000.dxf
# Env: BOTCLIP (settings, default "off on"), BSPC_CPU (CPU seconds bspc may take, default
# 400), QUARRY (the CLI, default target/release/quarry), OUT (default target/tmp/botfloor),
# EXTRA (more convert flags). Exit 3 when q3map2 or the engine is absent.
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
TOOLS=$ROOT/../shared/tools
QUARRY=${QUARRY:-$ROOT/target/release/quarry}
OUT=${OUT:-$ROOT/target/tmp/botfloor}
LIMIT=${BSPC_CPU:-400}
[ -x "$TOOLS/q3map2/q3map2" ] && [ -x "$TOOLS/engine/bspc" ] || { echo "no q3map2 or bspc (skipped)"; exit 3; }
# compile.sh's folder with common/botclip and OpenArena's sky, as the q3map2_engine test makes it
Q=$OUT/q3map2
mkdir -p "$Q/baseq3/scripts"
cp "$TOOLS/q3map2/compile.sh" "$Q/"; ln -sf "$TOOLS/q3map2/q3map2" "$Q/q3map2"
cp "$TOOLS/q3map2/baseq3/scripts/"* "$Q/baseq3/scripts/"
printf 'textures/skies/xtoxicsky_dm9\n{\n\tsurfaceparm noimpact\n\tsurfaceparm nolightmap\n\tsurfaceparm nomarks\n\tsurfaceparm sky\n\tq3map_surfacelight 100\n\tq3map_globaltexture\n\tq3map_sun 1 1 1 32 45 45\n\tskyParms full 512 -\n}\n' >"$Q/baseq3/scripts/quarry_sky.shader"
printf 'textures/common/botclip\n{\n\tsurfaceparm nodraw\n\tsurfaceparm nolightmap\n\tsurfaceparm nonsolid\n\tsurfaceparm trans\n\tsurfaceparm nomarks\n\tsurfaceparm noimpact\n\tsurfaceparm botclip\n}\n' >"$Q/baseq3/scripts/quarry_botclip.shader"
printf 'quarry_sky\nquarry_botclip\n' >>"$Q/baseq3/scripts/shaderlist.txt"
echo "# $(nproc) cores; load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "| level | bot clip | world brushes | floor boxes | bspc CPU s | areas | reachabilities | bspc warnings | bot |"
echo "|---|---|---|---|---|---|---|---|---|"
for spec in "$@"; do
  name=${spec%%=*}; IFS=+ read -r -a inputs <<<"${spec#*=}"
  for when in ${BOTCLIP:-off on}; do
    d=$OUT/$name-$when; rm -rf "$d"; mkdir -p "$d"; map=$d/$name.map
    # shellcheck disable=SC2086
    "$QUARRY" convert "${inputs[@]}" --bot-clip "$when" ${EXTRA:-} -o "$map" >"$d/convert.log" 2>&1 ||
      { echo "| $name | $when | convert failed: $(tail -1 "$d/convert.log") |"; continue; }
    boxes=$(head -1 "$map" | grep -oE 'floor of [0-9]+' | awk '{print $3}')
    line=$("$Q/compile.sh" "$map"); world=$(echo "$line" | grep -oE 'world_brushes=[0-9]+' | cut -d= -f2)
    [ -f "$d/$name.bsp" ] || { echo "| $name | $when | q3map2 failed: $line |"; continue; }
    # bspc as load.sh runs it, CPU seconds from `times`
    cpu=$( (cd "$d" && ulimit -S -t "$LIMIT"; "$TOOLS/engine/bspc" -forcesidesvisible -threads 1 -bsp2aas "$d/$name.bsp" >"$d/bspc.log" 2>&1; times) |
      tail -1 | awk '{ split($1,u,"m"); split($2,y,"m"); printf "%.2f", u[1]*60+u[2]+y[1]*60+y[2] }')
    areas=$(grep -m1 -oE 'numareas = [0-9]+' "$d/bspc.log" | awk '{print $3}')
    reach=$(grep -m1 -oE 'reachabilitysize = [0-9]+' "$d/bspc.log" | awk '{print $3}')
    warns=$(grep -ciE 'warning' "$d/bspc.log")
    if [ -s "$d/$name.aas" ]; then
      bot=$("$TOOLS/engine/load.sh" "$d/$name.bsp" 12 | grep -oE 'bot=[a-z_()]+' | cut -d= -f2)
    else
      bot="no .aas$(grep -m1 -E 'ERROR|Error' "$d/bspc.log" | sed 's/^/: /' | cut -c1-60)"
      [ "$cpu" != "" ] && awk -v c="$cpu" -v l="$LIMIT" 'BEGIN{exit !(c >= l - 1)}' && cpu="over $LIMIT"
    fi
    echo "| $name | $when | ${world:-?} | ${boxes:-0} | $cpu | ${areas:--} | ${reach:--} | $warns | $bot |"
  done
done
echo "# load average at end: $(cut -d' ' -f1-3 /proc/loadavg)"
