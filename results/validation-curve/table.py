"""Tables of the validation-curve experiment: for every run folder given (`<variant>_s<seed>`, each
with the `metrics.jsonl` that `adversar shared train` writes), the validation flow time over
training beside frontier's and lure's on the same instantiations, and the learners' losses; and
`curves.jsonl.gz`, the lines the tables are made from, small enough to keep."""

from __future__ import annotations

import gzip
import json
import statistics
import sys
from pathlib import Path

LOSSES = ["losses/entropy", "losses/alpha", "losses/qf_loss", "losses/policy_loss"]


def read(folder: Path):
    """The validation lines and per-50k means of the searcher's losses of one run."""
    evals, losses = [], {}
    with open(folder / "metrics.jsonl") as f:
        for line in f:
            d = json.loads(line)
            name = d["name"]
            if name.startswith("eval/"):
                evals.append(d)
            elif name in LOSSES:
                losses.setdefault((d["global_step"] // 50_000 * 50_000, name), []).append(d["value"])
    means = [{"global_step": s, "name": n, "value": statistics.fmean(v)} for (s, n), v in sorted(losses.items())]
    return evals, means


def main(folders: list[str]) -> None:
    runs = {}
    kept = []
    for folder in map(Path, folders):
        evals, means = read(folder)
        runs[folder.name] = (evals, means)
        kept += [{"run": folder.name, **d} for d in evals + means]
    with gzip.open(Path(__file__).with_name("curves.jsonl.gz"), "wt") as f:
        for d in kept:
            f.write(json.dumps(d) + "\n")
    print("| run | first (25k) | at 200k | best (step) | last 10% | frontier | lure | last / lure |")
    print("|---|---|---|---|---|---|---|---|")
    for name, (evals, _) in runs.items():
        curve = [(d["global_step"], d["value"]) for d in evals if d["name"] == "eval/flow_time"]
        planner = {d["name"].split("/")[-1]: d["value"] for d in evals if d["name"].startswith("eval/planner/")}
        total = curve[-1][0]
        tail = [v for s, v in curve if s >= 0.9 * total]
        at200 = min(curve, key=lambda c: abs(c[0] - 200_000))[1]
        best = min(curve, key=lambda c: c[1])
        last = statistics.fmean(tail)
        print(f"| {name} | {curve[0][1]:.1f} | {at200:.1f} | {best[1]:.1f} ({best[0] // 1000}k) | {last:.1f} | "
              f"{planner['frontier']:.1f} | {planner['lure']:.1f} | {last / planner['lure']:.2f}x |")
    print()
    print("The searcher's losses, mean per 50,000 steps (entropy, alpha, qf_loss, policy_loss = -Q - alpha H):")
    print()
    print("| run | step | entropy | alpha | qf_loss | policy_loss |")
    print("|---|---|---|---|---|---|")
    for name, (_, means) in runs.items():
        steps = sorted({m["global_step"] for m in means})
        for s in steps[::2]:
            row = {m["name"]: m["value"] for m in means if m["global_step"] == s}
            print(f"| {name} | {s // 1000}k | " + " | ".join(f"{row.get(n, float('nan')):.3f}" for n in LOSSES) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
