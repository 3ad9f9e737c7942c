#!/usr/bin/env bash
# Every corpus level and case folder compiled by the real q3map2 (bsp, vis, light) and
# loaded in the real engine with a bot: the ignored test of crates/core/tests/q3map2_engine.rs
# in a release build, niced, then the per-stage CPU budget of the levels it wrote
# (scripts/compare/q3budget.sh). Minutes on 2 cores.
#   scripts/q3map2-engine.sh            env: QUARRY_Q3_FULL=1 (vis and light on every level),
#                                       Q3_BSPC_TIMEOUT (seconds bspc may take, default 900), Q3_TIMEOUT (a q3map2 stage, 600)
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT" || exit 1
export Q3_BSPC_TIMEOUT=${Q3_BSPC_TIMEOUT:-900} Q3_TIMEOUT=${Q3_TIMEOUT:-600}
nice cargo test --release -p quarry-core --test q3map2_engine -- --ignored --nocapture; rc=$?
nice scripts/compare/q3budget.sh target/tmp/q3map2_engine/levels/*.map
exit $rc
