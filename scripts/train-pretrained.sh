#!/usr/bin/env bash
# Trains the shipped policies in pretrained/ with `adversar reproduce`: cases I-IV on our training
# room (reference observation, quick preset, seeds 0-2) and the map-general policy (local
# observation, generated maps); the seed-0 policies are copied into pretrained/ with their
# evaluation. Resumable: finished runs are skipped, an interrupted one continues from its checkpoint.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked -p adversar-cli
./target/release/adversar reproduce --preset quick --seeds "${SEEDS:-3}" --out "${OUT:-runs/pretrained}" \
  --pretrained pretrained "$@"
