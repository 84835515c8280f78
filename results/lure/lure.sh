#!/bin/bash
# The lure planner beside frontier, and the shared searcher taught by lure instead of frontier (the
# recipe otherwise pretrained/shared's), on the held-out grid. Run from the repository root after
# `cargo build --release -p adversar-cli`; the reference maps are found as everywhere else.
set -euo pipefail
A=$PWD/target/release/adversar
out=results/lure
# Planners only matter here: pretrained/shared plays beside them, on the maze family alone.
ADVERSAR_REFERENCE_MAPS=/nonexistent $A shared evaluate --policy pretrained/shared --maps 1 --instantiations 3 \
  --families maze --out $out/maze
train() {
  RAYON_NUM_THREADS=1 $A shared train --steps 100000 --envs 16 --seed "$1" --alpha 0.1 --teacher lure \
    --imitation 1 --imitation-steps 1000000000 --teacher-plays 20000 --adversary-teacher trap \
    --adversary-imitation 20 --adversary-imitation-steps 1000000000 --adversary-teacher-plays 20000 --trap-aim \
    --out "$out/runs/seed_$1" > "$out/runs/train_$1.log" 2>&1
}
mkdir -p $out/runs
train 0 & train 1 & wait
train 2
seeds=(--policy $out/runs/seed_0 --policy $out/runs/seed_1 --policy $out/runs/seed_2)
ADVERSAR_REFERENCE_MAPS=/nonexistent $A shared evaluate "${seeds[@]}" --maps 1 --instantiations 3 --out $out/eval
$A shared evaluate "${seeds[@]}" --maps 0 --instantiations 3 --out $out/eval-reference
# The grids are committed gzip-compressed (results.json.gz); table.py reads either.
gzip -9nf $out/maze/results.json $out/eval/results.json $out/eval-reference/results.json
python3 $out/table.py $out/maze/results.json.gz $out/eval/results.json.gz $out/eval-reference/results.json.gz > $out/tables.md
