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
# The authors' reference maps have no licence, so they are not in this repository: the tests that
# read them live in `reference_maps` modules and are skipped, with one line, when the folder is absent.
# A set ADVERSAR_REFERENCE_MAPS that points nowhere is an error, not a skip (CI sets it).
maps_dir="${ADVERSAR_REFERENCE_MAPS:-../shared/reference/maps}"
skip=()
if [ ! -d "$maps_dir" ]; then
  if [ -n "${ADVERSAR_REFERENCE_MAPS:-}" ]; then
    echo "ADVERSAR_REFERENCE_MAPS=$ADVERSAR_REFERENCE_MAPS is not a folder" >&2
    exit 1
  fi
  count="$(cargo test --workspace --locked -q -- --list 2>/dev/null | grep -c '^reference_maps::.*: test$' || true)"
  echo "skipping $count tests that need the authors' reference maps: none at $maps_dir" \
    "(get envs/magw/maps from the authors' AdverSAR repository and set ADVERSAR_REFERENCE_MAPS to it)"
  skip=(-- --skip reference_maps::)
fi
cargo test --workspace --locked "${skip[@]}"

step "wasm tests in headless Node (the facade; trajectory hash equals native)"
scripts/test-wasm.sh

step "Python binding: PettingZoo's API and seed tests, the trajectory hash, a learner loop"
scripts/test-python.sh

step "browser tests in headless Chromium (the page, clicked)"
scripts/test-browser.sh

step "reproduce --slurm on a one-node Slurm cluster (local results, a cancelled task, a time-limit warning)"
scripts/test-slurm.sh

echo
echo "all checks passed"
