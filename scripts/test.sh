#!/usr/bin/env bash
# Every test Quarry has, exactly as CI runs it (.ci/run calls this).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --browser
step() { printf '\n== %s\n' "$*" >&2; }

step "format"
cargo fmt --all -- --check

step "clippy (native: core, cli, web)"
cargo clippy -p quarry-core -p quarry -p quarry-web --all-targets --locked -- -D warnings

step "clippy (wasm32: core, web)"
cargo clippy -p quarry-core -p quarry-web --target wasm32-unknown-unknown --locked -- -D warnings

step "unit, corpus, case and CLI tests, doctests"
cargo test -p quarry-core -p quarry --locked
step "the web crate's own logic, natively (settings, picking, view buffers, the page's analysis)"
cargo test -p quarry-web --lib --locked

step "web build (threaded + single-threaded)"
bash scripts/build-web.sh

step "wasm tests in headless Chromium"
CHROMEDRIVER=/usr/bin/chromedriver cargo test -p quarry-web --target wasm32-unknown-unknown --locked

step "end-to-end browser test"
bash tests/e2e/run.sh
