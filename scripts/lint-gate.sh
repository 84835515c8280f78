#!/usr/bin/env bash
# Checks that the lint gate test.sh relies on is live: with RUSTC_WORKSPACE_WRAPPER set to
# clippy-driver and CLIPPY_ARGS from the environment, a build of a one-line crate holding a clippy
# warning must fail, and the same crate without it must build. The workspace is linted by the same
# wrapper during its build, so if a future clippy stopped reading CLIPPY_ARGS, this fails instead of
# letting warnings through.
set -euo pipefail
: "${RUSTC_WORKSPACE_WRAPPER:?set RUSTC_WORKSPACE_WRAPPER to clippy-driver}"
: "${CLIPPY_ARGS:?set CLIPPY_ARGS to the arguments of clippy, separated by __CLIPPY_HACKERY__}"
dir="$(mktemp -d /tmp/adversar-lint-gate.XXXXXX)"
trap 'rm -rf "$dir"' EXIT
mkdir -p "$dir/src"
cat >"$dir/Cargo.toml" <<'TOML'
[package]
name = "lint-gate"
version = "0.1.0"
edition = "2024"
publish = false
[workspace]
TOML
build() { CARGO_TARGET_DIR="$dir/target" cargo build --quiet --offline --manifest-path "$dir/Cargo.toml" 2>&1; }

echo 'fn main() { let v = vec![1, 2]; println!("{}", v.len()); }' >"$dir/src/main.rs"
if out="$(build)"; then
  echo "lint gate: a crate with clippy::useless_vec built, so warnings would pass unnoticed" >&2
  exit 1
fi
grep -q 'clippy::useless.vec' <<<"$out" || { echo "lint gate: the build failed, but not on clippy's lint:" >&2; echo "$out" >&2; exit 1; }

echo 'fn main() { let v = [1, 2]; println!("{}", v.len()); }' >"$dir/src/main.rs"
out="$(build)" || { echo "lint gate: a clean crate did not build:" >&2; echo "$out" >&2; exit 1; }
echo "lint gate: clippy denies warnings through the wrapper ($RUSTC_WORKSPACE_WRAPPER)"
