#!/usr/bin/env bash
# Trains the shipped policies in pretrained/ with `adversar reproduce`: cases I-IV on our training
# room with the paper's reference observation (case_i ... case_iv) and with the team memory
# (case_i_memory ... case_iv_memory), quick preset, seeds 0-2, the map-general policy (memory
# observation, generated maps) and the shared searcher (any team, kickstarted by frontier, on its
# held-out grid); the seed-0 policies are copied into pretrained/ with their evaluation. Resumable: finished runs are skipped, an interrupted one continues from its checkpoint.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked -p adversar-cli
export RAYON_NUM_THREADS="${RAYON_NUM_THREADS:-1}"
./target/release/adversar reproduce --preset quick --seeds "${SEEDS:-3}" --jobs 2 --out "${OUT:-runs/pretrained}" \
  --pretrained pretrained "$@"
./target/release/adversar reproduce --preset quick --seeds "${SEEDS:-3}" --jobs 2 --observation memory --no-shared \
  --out "${OUT:-runs/pretrained}-memory" --pretrained pretrained "$@"
