#!/usr/bin/env bash
# Sets up and runs the main job on a fresh machine (README's first command): builds the CLI, then
# `adversar serve` builds the wasm bundle if it is missing or stale and serves the page, with the
# policies in pretrained/, on http://127.0.0.1:8000/ (pass --port N for another port).
set -euo pipefail
cd "$(dirname "$0")"
rustup target list --installed | grep -qx wasm32-unknown-unknown || rustup target add wasm32-unknown-unknown
cargo build --release --locked -p adversar-cli
exec ./target/release/adversar serve "$@"
