#!/usr/bin/env bash
# Trains the shipped policies in pretrained/: the paper's cases I-IV on our training room with the
# quick preset (reference observation), one seed each. Resumable: a finished case is skipped, an
# interrupted one continues from its checkpoint.
set -euo pipefail
cd "$(dirname "$0")/.."
steps="${STEPS:-30000}"
cargo build --release --locked -p adversar-cli
bin=./target/release/adversar
for case in i ii iii iv; do
  dest="pretrained/case_$case"
  if [ -f "$dest/manifest.json" ]; then echo "case $case: done"; continue; fi
  run="runs/pretrained/case_$case"
  resume=(); [ -d "$run/checkpoint" ] && resume=(--resume)
  "$bin" train --scenario maps/training_room.txt --case "$case" --preset quick --steps "$steps" \
    --seed 0 --out "$run" --quiet "${resume[@]}"
  mkdir -p "$dest"
  cp "$run/policy.safetensors" "$run/manifest.json" "$dest/"
done
