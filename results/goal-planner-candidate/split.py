"""Splits one `adversar goal evaluate` run of several variants into one results file per variant.

    python3 split.py heldout/results.json OUT_DIR NAME=0,1,2 NAME=3,4,5

Each `OUT_DIR/NAME/results.json` holds the planners' rows and the goal rows of the listed policy
indices (renumbered from 0), so `adversar goal evaluate --tables-from` judges each variant over its
own seeds. The planners played once for every variant, on the same instantiations.
"""

import json
import os
import sys


def main(source, out, *variants):
    results = json.load(open(source))
    for spec in variants:
        name, indices = spec.split("=")
        keep = [int(k) for k in indices.split(",")]
        part = dict(results)
        part["policies"] = [results["policies"][k] for k in keep]
        rows = []
        for row in results["rows"]:
            if row["policy"] is None:
                rows.append(row)
            elif row["policy"] in keep:
                rows.append(dict(row, policy=keep.index(row["policy"])))
        part["rows"] = rows
        os.makedirs(os.path.join(out, name), exist_ok=True)
        with open(os.path.join(out, name, "results.json"), "w") as f:
            json.dump(part, f, indent=1)


if __name__ == "__main__":
    main(*sys.argv[1:])
