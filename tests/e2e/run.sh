#!/usr/bin/env bash
# The end-to-end browser test: serves the built app (scripts/build-web.sh first) with and
# without COOP/COEP on free ports, runs tests/e2e/*.test.mjs with node --test, stops
# the servers. Screenshots go to tests/e2e/output/.
set -euo pipefail
cd "$(dirname "$0")"
ROOT=$(cd ../.. && pwd)

if [ ! -f "$ROOT/www/pkg/quarry_web.js" ]; then
  echo "e2e: www/pkg is missing: run scripts/build-web.sh first" >&2
  exit 1
fi
if [ ! -d node_modules/playwright-core ]; then
  npm ci --no-audit --no-fund --silent
fi

TMP=$(mktemp -d)
PIDS=()
cleanup() {
  for pid in "${PIDS[@]}"; do kill "$pid" 2>/dev/null || true; done
  rm -rf "$TMP"
}
trap cleanup EXIT

serve() { # name [--plain]: start, wait until it prints its URL into $TMP/name.out
  local out="$TMP/$1.out"
  shift
  QUARRY_SERVE_QUIET=1 python3 "$ROOT/scripts/serve.py" "$@" 0 >"$out" 2>"$out.err" &
  PIDS+=($!)
  for _ in $(seq 100); do
    if grep -q 'http://127.0.0.1:[0-9]*' "$out" 2>/dev/null; then return; fi
    sleep 0.1
  done
  echo "e2e: the server did not start: $(cat "$out.err")" >&2
  exit 1
}

# Not $(serve ...): a subshell would lose the PIDs to stop.
serve isolated
QUARRY_URL=$(grep -o 'http://127.0.0.1:[0-9]*' "$TMP/isolated.out" | head -1)
serve plain --plain
QUARRY_PLAIN_URL=$(grep -o 'http://127.0.0.1:[0-9]*' "$TMP/plain.out" | head -1)
export QUARRY_URL QUARRY_PLAIN_URL
echo "e2e: serving $QUARRY_URL (COOP/COEP) and $QUARRY_PLAIN_URL (plain)" >&2

# Arguments: the test files to run (default: all).
if [ $# -gt 0 ]; then
  node --test "$@"
else
  node --test ./*.test.mjs
fi
