#!/usr/bin/env python3
"""Every IRL iteration of a grid's apprenticeship-loop cells, evaluated after the fact.

    scripts/loop-iterations.py GRID_DIR [--batchirl build/batchirl] [--out GRID_DIR/iterations.csv]
                               [--reuse OLD_iterations.csv]

For each cell of GRID_DIR whose result.json has an IRL history (tril+dsfn, lstd-mu), the true return
of each π_i is read from the cell's eval.json ("iterations": the grid rolls every π_i out after the run)
or, for cells made before the grid did so, each π_i with a policy file is rolled out by `batchirl eval --model` on the cell's own evaluation start states (the
cell's eval_seed, as many episodes as the cell) with the cell's held-out episodes as the test set.
The loop itself never saw a simulator: these true returns are for the report only. Writes one CSV
row per (cell, iteration) with what the loop recorded (validation top-1, gap, matched, margin,
empirical value error, agreement with TRIL's actions) beside the true normalised return, and prints
a per-(env, n, variant) summary: mean true normalised return of π0 and of the returned policy, and
how often the returned policy beat / tied / fell below π0. --reuse takes the true returns of cells
an earlier iterations.csv of the same grid already has (same binary and settings: the rollouts are
deterministic) instead of rolling them out again.
"""
import argparse
import csv
import json
import os
import subprocess
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("grid")
    ap.add_argument("--batchirl", default="build/batchirl")
    ap.add_argument("--out", default=None)
    ap.add_argument("--reuse", default=None)
    a = ap.parse_args()
    known = {}
    if a.reuse:
        for r in csv.DictReader(open(a.reuse)):
            key = (r["env"], int(r["n"]), r["method"], r["variant"], int(r["seed"]),
                   int(r["iteration"]), r["policy"])
            v = r["true_normalized_return"]
            known[key] = float(v) if v not in ("", "None") else None
    out = a.out or os.path.join(a.grid, "iterations.csv")
    rows = []
    for root, dirs, files in os.walk(a.grid):
        dirs.sort()
        if "eval.json" not in files or "result.json" not in files:
            continue
        ev = json.load(open(os.path.join(root, "eval.json")))
        res = json.load(open(os.path.join(root, "result.json")))
        if "history" not in res:
            continue
        heldout = os.path.join(a.grid, "demos", ev["env"], "seed-%d-heldout.h5" % ev["seed"])
        # Cells made since session 7 carry their π_i's true returns (eval.json "iterations",
        # rolled out by the grid after the run on the same starts): no policy files needed.
        in_cell = {it["iteration"]: it.get("normalized_return")
                   for it in ev.get("iterations", [])}
        for h in res["history"]:
            true_norm = None
            key = (ev["env"], ev["n"], ev["method"], ev.get("variant", ""), ev["seed"],
                   h["iteration"], h["policy"] or "uniform")
            if h["iteration"] in in_cell:
                true_norm = in_cell[h["iteration"]]
            elif key in known:
                true_norm = known[key]
            elif h["policy"]:
                cmd = [a.batchirl, "eval", "--env", ev["env"], "--model",
                       os.path.join(root, h["policy"]), "--episodes", str(ev["eval_episodes"]),
                       "--seed", str(ev["eval_seed"]), "--demos", heldout, "--json"]
                p = subprocess.run(cmd, capture_output=True, text=True)
                if p.returncode != 0:
                    sys.exit("%s: %s" % (" ".join(cmd), p.stderr.strip()))
                true_norm = json.loads(p.stdout.strip().splitlines()[-1])["normalized_return"]
            rows.append({
                "env": ev["env"], "n": ev["n"], "method": ev["method"],
                "variant": ev.get("variant", ""), "seed": ev["seed"],
                "iteration": h["iteration"], "chosen": int(h["iteration"] == res["chosen"]),
                "policy": h["policy"] or "uniform",
                "validation_top1": h["validation_top1"], "gap": h.get("gap"),
                "matched": int(bool(h.get("matched"))), "margin": h["margin"],
                "empirical_value_error": h.get("empirical_value_error"),
                "same_action_as_behavior": h.get("same_action_as_behavior"),
                "true_normalized_return": true_norm,
                "stop_reason": res.get("stop_reason"),
                "multi_action_share": (res.get("support") or {}).get("multi_action_share"),
            })
    tmp = out + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, out)

    # Per group: π0's true return vs the returned policy's.
    groups = {}
    for r in rows:
        key = (r["env"], r["n"], r["method"], r["variant"])
        cell = groups.setdefault(key, {}).setdefault(r["seed"], {})
        if r["iteration"] == 0:
            cell["pi0"] = r["true_normalized_return"]
        if r["chosen"]:
            cell["chosen"] = r["true_normalized_return"]
        cell["share"] = r["multi_action_share"]
        cell["iters"] = max(cell.get("iters", 0), r["iteration"])
    print("| env | n | variant | cells | iterations | pi0 true | returned true | better / same / worse "
          "than pi0 | multi-action share |")
    print("|---|---|---|---|---|---|---|---|---|")
    for key in sorted(groups):
        cells = groups[key].values()
        def mean(xs):
            xs = [x for x in xs if x is not None]
            return "%.3f" % (sum(xs) / len(xs)) if xs else "n/a"
        b = s = wo = 0
        for c in cells:
            if c.get("pi0") is None or c.get("chosen") is None:
                continue
            d = c["chosen"] - c["pi0"]
            b, s, wo = b + (d > 1e-9), s + (abs(d) <= 1e-9), wo + (d < -1e-9)
        print("| %s | %d | %s | %d | %s | %s | %s | %d / %d / %d | %s |" % (
            key[0], key[1], key[3] or key[2], len(cells), mean(c["iters"] for c in cells),
            mean(c.get("pi0") for c in cells), mean(c.get("chosen") for c in cells), b, s, wo,
            mean(c["share"] for c in cells)))


if __name__ == "__main__":
    main()
