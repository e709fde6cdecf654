#!/usr/bin/env python3
"""The tables of results/loop-ablation/README.md, from a grid directory's files.

    scripts/loop-ablation-tables.py GRID_DIR

Reads GRID_DIR/summary.csv (`batchirl report GRID_DIR`) and GRID_DIR/iterations.csv
(scripts/loop-iterations.py GRID_DIR) and prints, as Markdown:
1. per (env, n, variant): cells, the returned policy's normalised true return, learned-reward
   transfer, value error and stop reasons (mean ± one standard error over the trials);
2. per (env, n, variant): mean iterations, π0's and the returned policy's true normalised return,
   how many cells the returned policy beat / tied / fell below π0 (|Δ| ≤ 1e-9 is a tie), the best
   π_i of the loop in hindsight (which the loop cannot know), and the support constraint's
   multi-action share.
Variants are listed in the order of experiments/loop-ablation.toml (the default first).
"""
import csv
import math
import os
import sys

ORDER = ["noise", "thesis", "all-iterations", "no-constraint", "pi0-bc", "pi0-uniform",
         "uniform-model", "uniform-off-policy"]
ENVS = ["CartPole-v0", "MountainCar-v0", "Acrobot-v1"]


def fnum(v):
    return float(v) if v not in ("", "None", None) else None


def mean_se(xs):
    xs = [x for x in xs if x is not None]
    if not xs:
        return "n/a"
    m = sum(xs) / len(xs)
    if len(xs) < 2:
        return f"{m:.3f}"
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1))
    return f"{m:.3f} ± {sd / math.sqrt(len(xs)):.3f}"


def key(env, n, variant):
    return (ENVS.index(env) if env in ENVS else 99, int(n),
            ORDER.index(variant) if variant in ORDER else 99, variant)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    grid = sys.argv[1]
    for f in ("summary.csv", "iterations.csv"):
        if not os.path.isfile(os.path.join(grid, f)):
            sys.exit(f"loop-ablation-tables: {os.path.join(grid, f)}: missing (run `batchirl report "
                     f"{grid}` and scripts/loop-iterations.py {grid} first)")
    summary = list(csv.DictReader(open(os.path.join(grid, "summary.csv"), encoding="utf-8")))
    summary.sort(key=lambda r: key(r["env"], r["n"], r["variant"]))
    print("| env | n | variant | cells | returned policy (normalised) | transfer: learned | "
          "value error | stop reasons |")
    print("|---|---|---|---|---|---|---|---|")
    for r in summary:
        def ms(col):
            m = r.get(col + "_mean", "")
            if m == "":
                return "n/a"
            se = r.get(col + "_se", "")
            return f"{float(m):.3f} ± {float(se or 0):.3f}"
        print(f"| {r['env']} | {r['n']} | {r['variant']} | {r['cells']} | {ms('normalized')} | "
              f"{ms('transfer_learned_normalized')} | {ms('value_error')} | "
              f"{r['stop_reasons'].replace(':', ': ').replace(',', ', ')} |")

    rows = list(csv.DictReader(open(os.path.join(grid, "iterations.csv"), encoding="utf-8")))
    groups = {}
    for r in rows:
        g = groups.setdefault((r["env"], r["n"], r["variant"]), {})
        c = g.setdefault(r["seed"], {"all": []})
        t = fnum(r["true_normalized_return"])
        it = int(r["iteration"])
        c["iters"] = max(c.get("iters", 0), it)
        if it == 0:
            c["pi0"] = t
        if r["chosen"] == "1":
            c["chosen"] = t
        if t is not None:
            c["all"].append(t)
        c["share"] = fnum(r["multi_action_share"])
    print()
    print("| env | n | variant | cells | mean iterations | π0 true | returned true | "
          "better / same / worse than π0 | best π_i in hindsight | multi-action share |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for k in sorted(groups, key=lambda k: key(*k)):
        cells = list(groups[k].values())
        b = s = w = 0
        for c in cells:
            if c.get("pi0") is None or c.get("chosen") is None:
                continue
            d = c["chosen"] - c["pi0"]
            b, s, w = b + (d > 1e-9), s + (abs(d) <= 1e-9), w + (d < -1e-9)
        iters = sum(c.get("iters", 0) for c in cells) / len(cells)
        print(f"| {k[0]} | {k[1]} | {k[2]} | {len(cells)} | {iters:.1f} | "
              f"{mean_se([c.get('pi0') for c in cells])} | "
              f"{mean_se([c.get('chosen') for c in cells])} | {b} / {s} / {w} | "
              f"{mean_se([max(c['all']) if c['all'] else None for c in cells])} | "
              f"{mean_se([c.get('share') for c in cells])} |")


if __name__ == "__main__":
    main()
