#!/usr/bin/env bash
# Sets up and runs the main job on a fresh machine (README's first command): builds the CLI and the
# page's first wasm build side by side, then `adversar serve` writes its JS glue (or rebuilds it if
# it is stale) and serves the page, with the policies in pretrained/, on http://127.0.0.1:8000/
# (pass --port N for another port), while the page's faster builds follow in the background.
#
# The CLI is the dev profile's build (candle's kernels optimised, our crates at opt-level 1, as
# test.sh builds it): serving needs no more, and it compiles in half the time of a release build.
# For training and evaluation from the command line, README's `cargo run --release` builds the
# release CLI.
#
# It is the very build test.sh makes, so that whichever of the two runs second compiles only what it
# adds: the CLI with the wasm facade beside it (natively), whose dependencies resolve to the
# features of test.sh's whole-workspace build (cli/Cargo.toml's unified block, kept by
# tests/tests/tidy.rs), compiled through the same clippy wrapper, which fingerprints our crates.
set -euo pipefail
cd "$(dirname "$0")"
rustup target list --installed | grep -qx wasm32-unknown-unknown || rustup target add wasm32-unknown-unknown
# Every build here goes through test.sh's lint wrapper, which fingerprints our crates: without it,
# the builds of one command would be stale for the other.
rustup component add clippy >/dev/null 2>&1 || true
if clippy_driver="$(rustup which clippy-driver 2>/dev/null || command -v clippy-driver)"; then
  export RUSTC_WORKSPACE_WRAPPER="$clippy_driver"
  export CLIPPY_ARGS="-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__"
fi
# The page's first wasm build (128-bit SIMD) ends in a long single-threaded link (whole-program
# LTO), so it runs beside the CLI's build instead of after it, with the command `adversar serve`
# runs (cli/src/serve/build.rs), so serve finds it built. serve then serves the page at once and
# builds the relaxed-SIMD and threaded ones in the background (the threaded one needs rustup's
# nightly with rust-src); a page loaded before they are done runs the first one and says so.
bundle_log="$(mktemp /tmp/adversar-bundle.XXXXXX)"
cargo build --target wasm32-unknown-unknown --profile wasm-bundle -p adversar-wasm --locked >"$bundle_log" 2>&1 &
bundle_pid=$!
trap 'kill "$bundle_pid" 2>/dev/null || true; rm -f "$bundle_log"' EXIT
cargo build --locked -p adversar-cli -p adversar-wasm
if ! wait "$bundle_pid"; then
  cat "$bundle_log"
  echo "the wasm build failed (above); adversar serve tries it again" >&2
fi
# The page's npm packages (web/package-lock.json): uPlot, the plotting library, and gifenc, the GIF
# encoder. Without npm the page still works: it draws its training curves on a plain canvas and
# says it cannot export a GIF.
if [ ! -d web/node_modules/uplot ] || [ ! -d web/node_modules/gifenc ]; then
  if ! command -v npm >/dev/null && command -v apt-get >/dev/null; then
    apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y nodejs npm || true
  fi
  if command -v npm >/dev/null; then
    (cd web && npm ci --no-audit --no-fund)
  else
    echo "npm not found: the page's training curves fall back to a plain canvas and it cannot export a GIF (install Node.js and npm, then rerun)"
  fi
fi
trap - EXIT
rm -f "$bundle_log"
exec ./target/debug/adversar serve --serve-while-building "$@"
