#!/usr/bin/env bash
# Sets up and runs the main job on a fresh machine (README's first command): builds the CLI, then
# `adversar serve` builds the wasm bundle if it is missing or stale and serves the page, with the
# policies in pretrained/, on http://127.0.0.1:8000/ (pass --port N for another port).
set -euo pipefail
cd "$(dirname "$0")"
rustup target list --installed | grep -qx wasm32-unknown-unknown || rustup target add wasm32-unknown-unknown
cargo build --release --locked -p adversar-cli
# The page's plotting library (uPlot, from npm; web/package-lock.json). Without npm the page still
# works and draws its training curves on a plain canvas.
if [ ! -d web/node_modules/uplot ]; then
  if ! command -v npm >/dev/null && command -v apt-get >/dev/null; then
    apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y nodejs npm || true
  fi
  if command -v npm >/dev/null; then
    (cd web && npm ci --no-audit --no-fund)
  else
    echo "npm not found: the page's training curves fall back to a plain canvas (install Node.js and npm, then rerun)"
  fi
fi
exec ./target/release/adversar serve "$@"
