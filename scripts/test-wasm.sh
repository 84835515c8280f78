#!/usr/bin/env bash
# Runs the wasm facade's tests (wasm/tests/*.rs) with wasm-bindgen-test in headless Node.
# Idempotent: adds the wasm32 target, installs Node if missing, and builds the pinned test runner
# (tools/wasm-test-runner, the wasm-bindgen-cli library at the workspace's version) when stale;
# `scripts/test-wasm.sh --install` installs what is missing and stops.
set -euo pipefail
cd "$(dirname "$0")/.."

rustup target list --installed | grep -qx wasm32-unknown-unknown || rustup target add wasm32-unknown-unknown
if ! command -v node >/dev/null; then
  apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y nodejs
fi
[ "${1:-}" = "--install" ] && exit 0

target_dir="$(realpath -m "${CARGO_TARGET_DIR:-target}")"
# The runner comes from the workspace's one native build (as test.sh builds it): built alone, with
# `-p wasm-test-runner`, its dependencies resolve other features and compile a second time.
echo "==> the test runner (wasm-bindgen-cli =0.2.130 as a library, from the workspace build)"
cargo build --workspace --all-targets --locked
runner="$target_dir/debug/wasm-bindgen-test-runner"

# The page's bundle profile (optimised, whole-program LTO): the tests then share every compiled
# dependency with the bundle `adversar serve` builds, and test the code as the page runs it.
echo "==> wasm tests in Node (the bundle's profile, wasm-bundle)"
export CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUNNER="$runner"
export WASM_BINDGEN_TEST_TIMEOUT="${WASM_BINDGEN_TEST_TIMEOUT:-300}"
# No `-q`: the runner rejects it.
cargo test --locked --target wasm32-unknown-unknown --profile wasm-bundle -p adversar-wasm
