"""Tables of the goal searcher's training runs: for every run folder given (each with the
`metrics.jsonl` that `adversar goal train` writes), the validation flow time over training beside
frontier's and lure's on the same instantiations, per family, and the learner's own figures (the
critic's value against the Monte Carlo return of the same decisions, entropy, KL, losses); and
`curves.jsonl.gz`, the lines the tables are made from, small enough to keep (beside this script, or
in the folder `--out DIR` names)."""

from __future__ import annotations

import gzip
import json
import statistics
import sys
from pathlib import Path

LEARNER = ["values/value", "values/return", "losses/entropy", "losses/approx_kl", "losses/value_loss",
           "losses/grad_norm", "charts/episode_length", "charts/goal_steps"]
FAMILIES = ["bars", "rooms", "maze", "caves"]
BUCKET = 100_000


def read(folder: Path):
    """The validation lines and per-100k means of the learner's figures of one run."""
    evals, figures = [], {}
    with open(folder / "metrics.jsonl") as f:
        for line in f:
            d = json.loads(line)
            if d["name"].startswith("eval/"):
                evals.append(d)
            elif d["name"] in LEARNER:
                figures.setdefault((d["global_step"] // BUCKET * BUCKET, d["name"]), []).append(d["value"])
    means = [{"global_step": s, "name": n, "value": statistics.fmean(v)} for (s, n), v in sorted(figures.items())]
    return evals, means


def curve(evals, name="eval/flow_time"):
    return [(d["global_step"], d["value"]) for d in evals if d["name"] == name]


def spread(xs):
    return f"{statistics.fmean(xs):.1f} ± {statistics.stdev(xs) if len(xs) > 1 else 0.0:.1f}"


def main(args: list[str]) -> None:
    out = Path(__file__).parent
    if args[:1] == ["--out"]:
        out, args = Path(args[1]), args[2:]
    folders = args
    runs = {}
    kept = []
    for folder in map(Path, folders):
        evals, means = read(folder)
        runs[folder.name] = (evals, means)
        kept += [{"run": folder.name, **d} for d in evals + means]
    with gzip.open(out / "curves.jsonl.gz", "wt") as f:
        for d in kept:
            f.write(json.dumps(d) + "\n")
    print("Validation flow time (mean over the validation set, an unfinished episode at its cap of 600):\n")
    print("| run | at 200k | best (step) | last 10% | last 10% / best | frontier | lure | last / lure |")
    print("|---|---|---|---|---|---|---|---|")
    lasts = []
    for name, (evals, _) in runs.items():
        c = curve(evals)
        planner = {d["name"].split("/")[-1]: d["value"] for d in evals if d["name"].startswith("eval/planner/")}
        total = c[-1][0]
        tail = [v for s, v in c if s >= 0.9 * total]
        at200 = min(c, key=lambda x: abs(x[0] - 200_000))[1]
        best = min(c, key=lambda x: x[1])
        last = statistics.fmean(tail)
        lasts.append(last)
        print(f"| {name} | {at200:.1f} | {best[1]:.1f} ({best[0] // 1000}k) | {last:.1f} | {last / best[1]:.3f} | "
              f"{planner['frontier']:.1f} | {planner['lure']:.1f} | {last / planner['lure']:.2f}x |")
    print(f"\nLast 10% over the seeds: {spread(lasts)}.\n")
    print("Per family, last 10% of training (mean over its validations), and at 200k:\n")
    print("| run | " + " | ".join(f"{f} (200k → last)" for f in FAMILIES) + " |")
    print("|---|" + "---|" * len(FAMILIES))
    for name, (evals, _) in runs.items():
        cells = []
        for fam in FAMILIES:
            c = curve(evals, f"eval/flow_time/{fam}")
            total = c[-1][0]
            tail = statistics.fmean([v for s, v in c if s >= 0.9 * total])
            at200 = min(c, key=lambda x: abs(x[0] - 200_000))[1]
            cells.append(f"{at200:.0f} → {tail:.0f}")
        print(f"| {name} | " + " | ".join(cells) + " |")
    print("\nThe learner per 100,000 steps: the critic's mean value at the batch's decisions against the mean "
          "Monte Carlo (GAE, λ 0.95) return of the same decisions, the policy's entropy, KL, value loss:\n")
    print("| run | step | value | return | entropy | approx KL | value loss | episode length | steps per goal |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, (_, means) in runs.items():
        steps = sorted({m["global_step"] for m in means})
        for s in steps[:: max(1, len(steps) // 5)]:
            v = {m["name"]: m["value"] for m in means if m["global_step"] == s}
            print(f"| {name} | {s // 1000}k | {v['values/value']:.3f} | {v['values/return']:.3f} | "
                  f"{v['losses/entropy']:.2f} | {v['losses/approx_kl']:.4f} | {v['losses/value_loss']:.4f} | "
                  f"{v['charts/episode_length']:.0f} | {v['charts/goal_steps']:.2f} |")


if __name__ == "__main__":
    main(sys.argv[1:])
