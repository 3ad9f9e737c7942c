#!/usr/bin/env bash
# Build the web app (threaded and single-threaded wasm) and serve it on
# http://127.0.0.1:${PORT:-8000}/?demo=pit with the COOP/COEP headers threads need.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build-web.sh
exec python3 scripts/serve.py "${PORT:-8000}"
