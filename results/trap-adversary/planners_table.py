"""The planners' mean flow time per set against shadow and the trap (unfinished counted as the cap)."""
import collections, glob, json, os, sys

root = sys.argv[1]
means = collections.defaultdict(dict)
for n in (1, 2):
    for adv in ("shadow", "trap"):
        flows = collections.defaultdict(list)
        for path in sorted(glob.glob(f"{root}/{adv}-{n}/*.json")):
            family_side = os.path.basename(path)[:-5].rsplit("-", 1)[0]
            for row in json.load(open(path)):
                ft = [3000 if x is None else x for x in row["flow_times"]]
                flows[(family_side, row["cooperative"])] += ft
                flows[("all", row["cooperative"])] += ft
        for key, v in flows.items():
            means[(n,) + key][adv] = (sum(v) / len(v), sum(x >= 3000 for x in v), len(v))
print("| adversaries | set | frontier, shadow | frontier, trap | nearest, shadow | nearest, trap | trap slows both more |")
print("|---|---|---|---|---|---|---|")
sets = sorted({k[1] for k in means if k[1] != "all"}) + ["all"]
for n in (1, 2):
    for s in sets:
        f, q = means[(n, s, "frontier")], means[(n, s, "nearest")]
        cell = lambda m: f"{m[0]:.1f}" + (f" ({m[1]}/{m[2]} unfinished)" if m[1] else "")
        more = f["trap"][0] > f["shadow"][0] and q["trap"][0] > q["shadow"][0]
        print(f"| {n} | {s} | {cell(f['shadow'])} | {cell(f['trap'])} | {cell(q['shadow'])} | {cell(q['trap'])} | {'yes' if more else '**no**'} |")
