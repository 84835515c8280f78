#!/usr/bin/env bash
# Sets up and runs every test of the workspace on a fresh machine (README's second command).
set -euo pipefail
cd "$(dirname "$0")"

step() { printf '\n==> %s\n' "$*"; }

step "toolchain: wasm32 target"
rustup target add wasm32-unknown-unknown >/dev/null 2>&1 || rustup target add wasm32-unknown-unknown
rustup component add rustfmt clippy >/dev/null 2>&1 || true

step "format"
cargo fmt --all -- --check

step "lint (native)"
cargo clippy --workspace --all-targets --locked -- -D warnings

step "lint (wasm32: core and the facade build for the browser)"
cargo clippy -p adversar -p adversar-wasm --target wasm32-unknown-unknown --locked -- -D warnings

step "native tests"
cargo test --workspace --locked

step "wasm tests in headless Node (the facade; trajectory hash equals native)"
scripts/test-wasm.sh

step "browser tests in headless Chromium (the page, clicked)"
scripts/test-browser.sh

echo
echo "all checks passed"
