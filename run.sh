#!/usr/bin/env bash
# Sets up and runs the main job on a fresh machine (README's first command).
# For now: evaluate the classical baselines on the shipped obstacle map with a shadowing adversary.
set -euo pipefail
cd "$(dirname "$0")"
cargo build --release --locked -p adversar-cli
exec ./target/release/adversar eval --scenario maps/map_a.txt --adversaries 1 --adversary shadow "$@"
