#!/usr/bin/env python3
"""The reward-transfer report's table from a grid's evals.jsonl (or a grid directory).

    scripts/reward-transfer-table.py GRID_DIR_OR_EVALS_JSONL

One row per (env, n, method): cells, the returned policy's own normalised return ("imitation"),
the normalised true return of an online DQN trained on each [transfer] reward (learned, random w,
zero), value error (Definition 2), and the loop's stop reasons. Mean ± standard error over the
trials (sample sd / sqrt(k)). Cells are read from each cell's eval.json when given a directory.
"""
import glob
import json
import math
import os
import sys
from collections import OrderedDict


def load(path):
    if os.path.isdir(path):
        rows = []
        for f in sorted(glob.glob(os.path.join(path, "*", "*", "*", "seed-*", "eval.json"))):
            with open(f) as fh:
                rows.append(json.load(fh))
        return rows
    with open(path) as fh:
        return [json.loads(line)["eval"] for line in fh if line.strip()]


def mean_se(xs):
    xs = [x for x in xs if x is not None]
    if not xs:
        return "n/a"
    m = sum(xs) / len(xs)
    if len(xs) < 2:
        return f"{m:.3f}"
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1))
    return f"{m:.3f} ± {sd / math.sqrt(len(xs)):.3f}"


def main():
    rows = load(sys.argv[1])
    envs = ["CartPole-v0", "MountainCar-v0", "Acrobot-v1"]
    methods = ["tril+dsfn", "lstd-mu", "scirl"]
    groups = OrderedDict()
    for r in sorted(rows, key=lambda r: (envs.index(r["env"]) if r["env"] in envs else 99, r["n"],
                                         methods.index(r["method"]) if r["method"] in methods else 99,
                                         r["seed"])):
        groups.setdefault((r["env"], r["n"], r["method"]), []).append(r)
    print("| env | n | method | cells | imitation (normalised) | transfer: learned | random w | zero "
          "| value error | stop reasons |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for (env, n, method), cells in groups.items():
        def tr(kind):
            return [c.get("transfer", {}).get(kind, {}).get("normalized_return") for c in cells]
        reasons = OrderedDict()
        for c in cells:
            k = c.get("irl", {}).get("stop_reason", "n/a")
            reasons[k] = reasons.get(k, 0) + 1
        print(f"| {env} | {n} | {method} | {len(cells)} | "
              f"{mean_se([c['normalized_return'] for c in cells])} | {mean_se(tr('learned'))} | "
              f"{mean_se(tr('random'))} | {mean_se(tr('zero'))} | "
              f"{mean_se([c.get('value_error') for c in cells])} | "
              f"{', '.join(f'{k}:{v}' for k, v in reasons.items())} |")


if __name__ == "__main__":
    main()
