#!/usr/bin/env bash
# The full Quake III compile of a level Quarry writes, timed: the release CLI converts the
# input (default: the 78,690-point pit scan), then the real q3map2 (../shared/tools/q3map2/
# compile.sh) runs bsp -meta, vis -fast and light -fast, and the engine (../shared/tools/
# engine/load.sh) loads the level with a bot. Prints the brush counts, q3map2's figures
# (world brushes, clusters, seconds a stage), the CPU time of the whole compile and the
# engine's line. The scan with the default `--tolerance auto` is issue 6's compile budget
# (under 5 minutes on 2 cores, aim for one; docs/benchmarks.md); give `-- --tolerance X`
# to try others.
#
#   scripts/compare/q3compile.sh [INPUT] [-- extra quarry convert flags]
#
# Env: QUARRY (a built quarry binary; default: build target/release/quarry), WORK (scratch folder, default a fresh mktemp -d), Q3_TIMEOUT (seconds a q3map2
# stage, default 1800), NO_LOAD=1 (skip the engine), STAGES ("--vis --light" by default;
# "" for the bsp alone). Exit: compile.sh's status (3: q3map2 cannot run here).
set -uo pipefail

ROOT=$(cd "$(dirname "$0")/../.." && pwd)
TOOLS=$ROOT/../shared/tools
INPUT=${1:-$ROOT/../shared/data/points/kirra_pit_cloud_semicolon.xyz}
[ $# -ge 1 ] && shift
[ "${1:-}" = "--" ] && shift
WORK=${WORK:-$(mktemp -d)}
STAGES=${STAGES:---vis --light}
export Q3_TIMEOUT=${Q3_TIMEOUT:-1800}
mkdir -p "$WORK"

[ -x "$TOOLS/q3map2/compile.sh" ] || { echo "no q3map2 at $TOOLS/q3map2 (skipped)"; exit 3; }
[ -f "$INPUT" ] || { echo "no input $INPUT (skipped)"; exit 3; }
echo "# machine: $(nproc) cores, $(uname -sr); load before: $(cut -d' ' -f1-3 /proc/loadavg)"
if [ -z "${QUARRY:-}" ]; then
  (cd "$ROOT" && cargo build --release -p quarry --quiet) || exit 1
fi
Q=${QUARRY:-$ROOT/target/release/quarry}
name=$(basename "${INPUT%.*}" | tr 'A-Z' 'a-z' | tr -c 'a-z0-9_\n-' '_')
map=$WORK/$name.map

start=$(date +%s.%N)
"$Q" convert -o "$map" "$@" "$INPUT" 2>"$WORK/convert.log"; rc=$?
end=$(date +%s.%N)
[ $rc = 0 ] || { tail -5 "$WORK/convert.log"; echo "quarry convert failed ($rc)"; exit 1; }
echo "quarry convert: $(printf '%.2f' "$(echo "$end - $start" | bc)") s, $(stat -c %s "$map") bytes, $(head -1 "$map")"
grep -E '_blocksize|_lightmapscale|gridsize' "$map" | head -3 | sed 's/^/  worldspawn /'
# The reduction and the deviation it kept (issue 6's budget: the visible surface within
# the tolerance of the survey).
grep -E 'tolerance auto|Simplified|Merged|surface brushes|prisms \(' "$WORK/convert.log" | sed 's/^convert - /  /'

# shellcheck disable=SC2086
line=$(/usr/bin/time -f "cpu_s=%U+%S max_rss_kb=%M" "$TOOLS/q3map2/compile.sh" "$map" $STAGES 2>"$WORK/time.log" | tail -1)
crc=${PIPESTATUS[0]}
echo "$line $(tail -1 "$WORK/time.log")"
[ "$crc" = 3 ] && exit 3
if [ "${NO_LOAD:-0}" != 1 ] && [ -f "${map%.map}.bsp" ] && [ -x "$TOOLS/engine/load.sh" ]; then
  "$TOOLS/engine/load.sh" "${map%.map}.bsp" 8 | tail -1
fi
echo "# logs in $WORK; load after: $(cut -d' ' -f1-3 /proc/loadavg)"
exit "$crc"
