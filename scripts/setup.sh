#!/usr/bin/env bash
# Installs what Quarry's build and tests need on a Debian machine, and nothing that
# is already there. Safe to run again: each step checks first.
#   bash scripts/setup.sh            toolchains + wasm-bindgen-cli (enough to build and serve)
#   bash scripts/setup.sh --browser  also Debian's chromium + chromium-driver and the e2e npm packages
set -euo pipefail
cd "$(dirname "$0")/.."

STABLE=1.100.0                 # keep in step with rust-toolchain.toml
NIGHTLY=nightly-2026-05-20     # threaded wasm build (build-std needs rust-src)
WASM_BINDGEN=0.2.130           # keep in step with wasm-bindgen = "=0.2.130" in Cargo.toml
CLI_TOOLCHAIN=1.95.0           # wasm-bindgen-cli resolves its dependencies with this cargo

say() { printf 'setup: %s\n' "$*" >&2; }

if ! command -v rustup >/dev/null 2>&1; then
  say "rustup is missing: install Rust from your distribution or rustup first"; exit 1
fi
have_toolchain() { rustup toolchain list | grep -q "^$1"; }

if ! have_toolchain "$STABLE"; then
  say "installing Rust $STABLE"
  rustup toolchain install "$STABLE" --profile minimal -c clippy,rustfmt -t wasm32-unknown-unknown
else
  rustup component add --toolchain "$STABLE" clippy rustfmt >/dev/null 2>&1 || true
  rustup target add --toolchain "$STABLE" wasm32-unknown-unknown >/dev/null 2>&1 || true
fi
if ! have_toolchain "$NIGHTLY"; then
  say "installing $NIGHTLY with rust-src (threaded web build)"
  rustup toolchain install "$NIGHTLY" --profile minimal -c rust-src -t wasm32-unknown-unknown
fi

if [ "$(wasm-bindgen --version 2>/dev/null | awk '{print $2}')" != "$WASM_BINDGEN" ]; then
  have_toolchain "$CLI_TOOLCHAIN" || rustup toolchain install "$CLI_TOOLCHAIN" --profile minimal
  say "installing wasm-bindgen-cli $WASM_BINDGEN (takes a few minutes, once)"
  cargo "+$CLI_TOOLCHAIN" install wasm-bindgen-cli --version "$WASM_BINDGEN" --force
fi

# Debian packages: only what is named and what it depends on. Recommends (printer
# dialogs, avahi, udev and the systemd upgrades udev pulls in, 90 packages for
# chromium alone) are not installed: headless Chromium does not use them.
apt_install() {
  apt-get update -q
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "$@"
}

if ! command -v python3 >/dev/null 2>&1; then
  say "installing python3 (the local server)"
  apt_install python3
fi

if [ "${1:-}" = "--browser" ]; then
  # fonts-liberation (a Recommends of chromium, named here): the layout tests measure
  # text in the metrics of Arial and Times, as most users see it.
  if ! command -v chromium >/dev/null 2>&1 || ! command -v chromedriver >/dev/null 2>&1 ||
    [ ! -d /usr/share/fonts/truetype/liberation ]; then
    say "installing Debian's chromium, chromium-driver and fonts-liberation (about 27 packages)"
    apt_install chromium chromium-driver fonts-liberation
  fi
  if ! command -v node >/dev/null 2>&1; then
    say "installing Debian's nodejs and npm (npm brings about 350 node-* packages)"
    apt_install nodejs npm
  fi
  if [ -f tests/e2e/package.json ] && [ ! -d tests/e2e/node_modules ]; then
    say "installing the e2e test's npm packages"
    (cd tests/e2e && npm ci --no-audit --no-fund)
  fi
fi
say "ready"
