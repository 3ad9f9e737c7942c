#!/usr/bin/env bash
# Every corpus level and case folder compiled by the real q3map2 (bsp, vis, light) and
# loaded in the real engine with a bot: the ignored test of crates/core/tests/q3map2_engine.rs
# in a release build, niced, one level at a time. Each q3map2 stage and bspc runs under a
# CPU-time limit (ulimit -t), so a loaded machine gives the verdict of a quiet one; the CPU
# seconds of every stage go to stderr and to target/tmp/q3map2_engine/levels.log, a line a
# level as it finishes. Then the per-stage budget table of the levels it wrote
# (scripts/compare/q3budget.sh, wall and CPU seconds). Long: about 15 minutes of CPU.
#   scripts/q3map2-engine.sh            env: QUARRY_Q3_JOBS (levels at a time, default 1),
#                                       QUARRY_Q3_ONLY=a,b (only these levels), QUARRY_Q3_BUDGET=0 (skip the table)
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT" || exit 1
nice cargo test --release -p quarry-core --test q3map2_engine every_level -- --ignored --nocapture; rc=$?
[ "${QUARRY_Q3_BUDGET:-1}" = 0 ] || nice scripts/compare/q3budget.sh target/tmp/q3map2_engine/levels/*.map
exit $rc
