#!/usr/bin/env bash
# Runs the wasm facade's tests (wasm/tests/*.rs) with wasm-bindgen-test in headless Node.
# Idempotent: adds the wasm32 target, installs Node if missing, and builds the pinned test runner
# (tools/wasm-test-runner, the wasm-bindgen-cli library at the workspace's version) when stale.
set -euo pipefail
cd "$(dirname "$0")/.."

rustup target list --installed | grep -qx wasm32-unknown-unknown || rustup target add wasm32-unknown-unknown
if ! command -v node >/dev/null; then
  apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y nodejs
fi

target_dir="$(realpath -m "${CARGO_TARGET_DIR:-target}")"
echo "==> the test runner (wasm-bindgen-cli =0.2.130 as a library)"
cargo build --locked -p wasm-test-runner
runner="$target_dir/debug/wasm-bindgen-test-runner"

echo "==> wasm tests in Node (release build: the debug one is several times larger and slower)"
export CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUNNER="$runner"
export WASM_BINDGEN_TEST_TIMEOUT="${WASM_BINDGEN_TEST_TIMEOUT:-300}"
# No `-q`: the runner rejects it.
cargo test --locked --target wasm32-unknown-unknown --release -p adversar-wasm
