#!/bin/bash
# The trapping adversary against shadow, played by nearest and frontier on generated maps from
# seeds no training ever drew: 2 maps of each family at 16, 20 and 32, 4 start digits and 2 targets,
# 12 instantiations each, capped at 3000 steps; one and two adversaries (the last start digits).
# Usage: results/trap-adversary/planners.sh [ADVERSAR]   (from the repository root; writes planners/)
set -euo pipefail
exe=${1:-target/release/adversar}
here=results/trap-adversary
maps=$(mktemp -d)
f=0
for family in bars rooms maze caves; do
  for side in 16 20 32; do
    for k in 0 1; do
      "$exe" map generate --seed $((0xA11CE0000 + 100 * f + side * 3 + k)) --family $family --size ${side}x${side} \
        --agents 4 --targets 2 > "$maps/$family-$side-$k.txt"
    done
  done
  f=$((f + 1))
done
for adversary in shadow trap; do
  for n in 1 2; do
    out=$here/planners/$adversary-$n
    mkdir -p "$out"
    for m in "$maps"/*.txt; do
      "$exe" eval --scenario "$m" --policy nearest,frontier --adversary $adversary --adversaries $n \
        --envs 12 --cap 3000 --json > "$out/$(basename "$m" .txt).json"
    done
  done
done
rm -r "$maps"
python3 $here/planners_table.py $here/planners
