#!/usr/bin/env bash
# Build the web app: two wasm variants of crates/web and their wasm-bindgen glue.
#   www/pkg     single-threaded (stable), page + worker, with the wgpu viewer
#   www/pkg-mt  threaded (nightly, atomics, wasm-bindgen-rayon), worker only
# (./sw.js, committed, is the page's service worker: offline use and COOP/COEP on plain
# static hosts.)
# Idempotent and quick on repeat: cargo caches, wasm-bindgen runs only on a newer .wasm.
# Env: QUARRY_SKIP_SETUP=1 skips scripts/setup.sh; QUARRY_WEB_ST_ONLY=1 skips the threaded build;
# QUARRY_WASM_OPT=0 skips wasm-opt.
set -euo pipefail
cd "$(dirname "$0")/.."

if [ "${QUARRY_SKIP_SETUP:-0}" != 1 ] && [ -f scripts/setup.sh ]; then
  bash scripts/setup.sh
fi

NIGHTLY=nightly-2026-05-20
TARGET=wasm32-unknown-unknown
MAX_MEMORY=4294967296 # 4 GiB, the wasm32 limit
say() { printf 'build-web: %s\n' "$*" >&2; }

bindgen() { # wasm out-dir
  local wasm=$1 out=$2
  if [ -f "$out/quarry_web_bg.wasm" ] && [ "$out/quarry_web_bg.wasm" -nt "$wasm" ] && [ -f "$out/quarry_web.js" ]; then
    say "$out is up to date"
    return
  fi
  rm -rf "$out"
  wasm-bindgen --target web --no-typescript --out-dir "$out" "$wasm"
  say "$out: $(du -k "$out/quarry_web_bg.wasm" | cut -f1) KiB"
  optimize "$out/quarry_web_bg.wasm" "${3:-}"
}

# Each build is shrunk with binaryen's wasm-opt -O2 (version 116 or later: Debian's 108
# cannot parse today's Rust output; the e2e folder's npm packages bring binaryen 132).
# QUARRY_WASM_OPT=0 skips it (it takes a minute or two of CPU a build). Figures in
# docs/benchmarks.md ("The page's download").
optimize() { # wasm [extra flags]
  [ "${QUARRY_WASM_OPT:-1}" = 1 ] || return 0
  local opt
  opt=$(command -v wasm-opt || true)
  [ -n "$opt" ] || opt=tests/e2e/node_modules/.bin/wasm-opt
  if [ ! -x "$opt" ]; then
    say "no wasm-opt on PATH or in tests/e2e/node_modules (scripts/setup.sh --browser installs it): $1 left unshrunk"
    return 0
  fi
  local before
  before=$(stat -c %s "$1")
  # shellcheck disable=SC2086 # $2: extra flags, word-split on purpose
  "$opt" -O2 --enable-bulk-memory --enable-sign-ext --enable-mutable-globals \
    --enable-nontrapping-float-to-int --enable-reference-types --enable-multivalue $2 "$1" -o "$1.opt"
  mv "$1.opt" "$1"
  say "wasm-opt $1: $before -> $(stat -c %s "$1") bytes"
}

say "single-threaded build (stable)"
env -u RUSTFLAGS CARGO_TARGET_DIR=target/wasm-st \
  cargo build -p quarry-web --target "$TARGET" --release --locked
bindgen target/wasm-st/$TARGET/release/quarry_web.wasm www/pkg

if [ "${QUARRY_WEB_ST_ONLY:-0}" != 1 ]; then
  say "threaded build ($NIGHTLY, build-std, atomics)"
  # The threads flags live here only, never in a workspace-wide config.
  RUSTFLAGS="-C target-feature=+atomics,+bulk-memory \
-C link-arg=--shared-memory -C link-arg=--max-memory=$MAX_MEMORY -C link-arg=--import-memory \
-C link-arg=--export=__wasm_init_tls -C link-arg=--export=__tls_size \
-C link-arg=--export=__tls_align -C link-arg=--export=__tls_base" \
  CARGO_TARGET_DIR=target/wasm-mt \
    cargo "+$NIGHTLY" build -p quarry-web --target "$TARGET" --release --locked \
      --no-default-features --features threads -Z build-std=panic_abort,std
  bindgen target/wasm-mt/$TARGET/release/quarry_web.wasm www/pkg-mt --enable-threads
fi

say "done: python3 scripts/serve.py 8000  ->  http://127.0.0.1:8000/?demo=pit"
