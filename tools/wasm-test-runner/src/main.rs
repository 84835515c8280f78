//! `wasm-bindgen-test-runner` built from the `wasm-bindgen-cli` library at the pinned version.
//!
//! `cargo install wasm-bindgen-cli` takes minutes and fails with `--locked` here; this
//! binary is the same runner, resolved by the workspace lock file. `scripts/test-wasm.sh` builds it
//! and hands it to cargo as the wasm32 test runner.

fn main() -> anyhow::Result<()> {
    wasm_bindgen_cli::wasm_bindgen_test_runner::run_cli_with_args(std::env::args_os())
}
