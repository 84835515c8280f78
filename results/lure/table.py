"""Per held-out set: each searcher's mean flow time (an unfinished instantiation counted as the cap),
as `adversar shared evaluate`'s RESULTS.md counts it, with the lure planner beside frontier.

    python3 results/lure/table.py results/lure/eval/results.json.gz [more results.json(.gz) ...]

A path ending in `.gz` is read through gzip (the committed grids are compressed).

The shared searcher's and, in the learned cells, the planners' means are taken per training seed
and given as mean ± standard deviation over the seeds; unfinished instantiations are summed.
"""

import gzip
import json
import statistics
import sys
from collections import defaultdict

SEARCHERS = ["shared", "nearest", "nearest-trusting", "frontier", "lure"]


def table(path):
    d = json.load(gzip.open(path, "rt") if path.endswith(".gz") else open(path))
    cap, cells, seeds = d["cap"], d["cells"], len(d["policies"])
    # (group, searcher, seed) -> [sum, n]; a row no policy played in counts for every seed.
    sums = defaultdict(lambda: [0.0, 0])
    unfinished = defaultdict(int)
    sets, teams = [], []
    for row in d["rows"]:
        cell = cells[row["cell"]]
        team = f'{cell["searchers"]} searchers'
        for kind, name in ((sets, cell["set"]), (teams, team)):
            if name not in kind:
                kind.append(name)
        for group in (cell["set"], team, "all"):
            for seed in range(seeds):
                if row["policy"] is not None and row["policy"] != seed:
                    continue
                acc = sums[(group, row["searcher"], seed)]
                acc[0] += sum(cap if t is None else t for t in row["flow_times"])
                acc[1] += len(row["flow_times"])
            unfinished[(group, row["searcher"])] += sum(t is None for t in row["flow_times"])
    lines = ["| group | " + " | ".join(SEARCHERS) + " |", "|---" * (len(SEARCHERS) + 1) + "|"]
    for group in sets + sorted(teams) + ["all"]:
        out = []
        for s in SEARCHERS:
            means = [sums[(group, s, k)][0] / sums[(group, s, k)][1] for k in range(seeds) if sums[(group, s, k)][1]]
            if not means:
                out.append("-")
                continue
            spread = f" ± {statistics.stdev(means):.1f}" if len(set(means)) > 1 else ""
            u = unfinished[(group, s)]
            out.append(f"{statistics.mean(means):.1f}{spread}" + (f" ({u} unfinished)" if u else ""))
        lines.append(f"| {group} | " + " | ".join(out) + " |")
    return "\n".join(lines)


for path in sys.argv[1:]:
    print(f"\n{path}\n")
    print(table(path))
