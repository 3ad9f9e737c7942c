#!/usr/bin/env bash
# Every fuzz target for SECONDS (default 660) of wall time, JOBS (default 2) at a time,
# at nice 19; one summary line per target (wall minutes, total execs, crashes) on stdout,
# libFuzzer's log in LOGS (default /tmp/quarry-fuzz-logs/NAME.log), crashes in artifacts/NAME/.
#   crates/core/fuzz/run_all.sh [TARGET...]
# PREBUILT=1 runs the binaries already built (`cargo fuzz build -O`) directly: `cargo fuzz
# run` rebuilds quarry-core with the sanitizer (10-25 minutes on a loaded 2-core machine)
# whenever a source file changed, and that time counts against the wall time.
set -uo pipefail
cd "$(dirname "$0")"
SECONDS_EACH=${SECONDS_EACH:-660}
JOBS=${JOBS:-2}
LOGS=${LOGS:-/tmp/quarry-fuzz-logs}
TOOLCHAIN=${TOOLCHAIN:-nightly-2026-05-20}
mkdir -p "$LOGS"
targets=("$@")
[[ ${#targets[@]} -gt 0 ]] || mapfile -t targets < <(cargo "+$TOOLCHAIN" fuzz list)
[[ -n "${PREBUILT:-}" ]] || nice -n 19 cargo "+$TOOLCHAIN" fuzz build -O >&2 || exit 1
BIN=target/x86_64-unknown-linux-gnu/release

one() {
  local t=$1 start end
  mkdir -p "corpus/$t" "artifacts/$t"
  start=$(date +%s)
  local flags=(-max_total_time="$SECONDS_EACH" -timeout=20 -rss_limit_mb=3072 -print_final_stats=1)
  if [[ -n "${PREBUILT:-}" ]]; then
    nice -n 19 "$BIN/$t" -artifact_prefix="artifacts/$t/" "${flags[@]}" "corpus/$t" > "$LOGS/$t.log" 2>&1
  else
    nice -n 19 cargo "+$TOOLCHAIN" fuzz run -O "$t" -- "${flags[@]}" > "$LOGS/$t.log" 2>&1
  fi
  local rc=$?
  end=$(date +%s)
  local execs crashes secs
  secs=$(grep -o "Done [0-9]* runs in [0-9]* second" "$LOGS/$t.log" | grep -o "in [0-9]*" | grep -o "[0-9]*" | tail -1)
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$LOGS/$t.log" | grep -o '[0-9]*$' | tail -1)
  crashes=$(find "artifacts/$t" -type f | wc -l)
  printf "%-16s %6.1f min %12s execs %3d crashes (exit %d, fuzzing %s s) %s\n" "$t" "$(echo "($end - $start) / 60" | bc -l)" \
    "${execs:-?}" "$crashes" "$rc" "${secs:-?}" "$(date -u +%H:%M)"
}

running=0
for t in "${targets[@]}"; do
  one "$t" &
  running=$((running + 1))
  if (( running >= JOBS )); then wait -n; running=$((running - 1)); fi
done
wait
