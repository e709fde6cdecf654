#!/usr/bin/env python3
"""How far to trust off-policy evaluation: `batchirl ope` against the true value, cell by cell.

For every cell of a grid directory (Figure 4.5.1's control tasks, or a Sepsis-Sim-v2 grid such as
Table 4.5.2's) the cell's returned policy is evaluated off-policy and compared with its truth:

- control tasks: FQE with the recorded (true) reward on the grid's held-out expert episodes of the
  cell's trial (`demos/<env>/seed-<s>-heldout.h5`, never seen by the run), against the discounted
  return of the cell's 100 simulator episodes (eval.json `discounted_return`, γ of the run);
- Sepsis-Sim-v2: FQE and WIS (behaviour: the run's π0, where it has one) on the cohort's test
  patients, against the exact value of the policy in the simulator's MDP over its 20-step horizon
  (eval.json `sepsis.true_value_gamma_0.99`, `sepsis.true_value_horizon`): WIS's estimand; FQE
  bootstraps the time-limit cut and so estimates the infinite-horizon value, which is a little
  higher where the policy's patients are still in hospital at step 20.

Writes OUT/calibration.csv (one row per cell and estimator), OUT/summary.md (per env and estimator:
cells, Spearman rank correlation, mean absolute error, mean signed error, interval coverage) and
OUT/figure.png / figure.svg (estimate against truth, one panel per env, the diagonal drawn).

Usage: scripts/ope-calibration.py GRID_DIR OUT_DIR [--batchirl build/batchirl] [--sizes 1,10]
       [--methods tril+dsfn,tril,...] [--jobs 2] [--iterations N]
"""

import argparse
import concurrent.futures as cf
import csv
import glob
import json
import math
import os
import subprocess
import sys


def rank(values):
    order = sorted(range(len(values)), key=lambda i: values[i])
    ranks = [0.0] * len(values)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and values[order[j + 1]] == values[order[i]]:
            j += 1
        for k in range(i, j + 1):  # ties share their mean rank
            ranks[order[k]] = (i + j) / 2.0
        i = j + 1
    return ranks


def spearman(x, y):
    if len(x) < 3:
        return float("nan")
    rx, ry = rank(x), rank(y)
    mx, my = sum(rx) / len(rx), sum(ry) / len(ry)
    sxy = sum((a - mx) * (b - my) for a, b in zip(rx, ry))
    sxx = sum((a - mx) ** 2 for a in rx)
    syy = sum((b - my) ** 2 for b in ry)
    return sxy / math.sqrt(sxx * syy) if sxx > 0 and syy > 0 else float("nan")


def cells(grid, sizes, methods):
    for path in sorted(glob.glob(os.path.join(grid, "*", "*", "*", "seed-*", "eval.json"))):
        cell = os.path.dirname(path)
        env, n, method = cell.split(os.sep)[-4:-1]
        method = method.split("@")[0]
        if sizes and int(n) not in sizes:
            continue
        if methods and method not in methods:
            continue
        yield cell, env, int(n), method, int(cell.rsplit("-", 1)[1])


def run_one(batchirl, grid, cell, env, n, method, seed, iterations):
    with open(os.path.join(cell, "eval.json"), encoding="utf-8") as f:
        ev = json.load(f)
    sepsis = "sepsis" in ev
    if sepsis:
        data = os.path.join(grid, "demos", env, f"seed-{seed}.h5")
        estimators = "both" if os.path.exists(os.path.join(cell, "tril.h5")) else "fqe"
        extra = ["--episodes", "test"]
    else:
        # WIS too where the run has a π0 (its behaviour model of the expert): the held-out
        # episodes' actions are the expert's greedy ones.
        data = os.path.join(grid, "demos", env, f"seed-{seed}-heldout.h5")
        estimators = "both" if os.path.exists(os.path.join(cell, "tril.h5")) else "fqe"
        extra = ["--episodes", "all", "--reward", "recorded"]
    cmd = [batchirl, "ope", "--data", data, "--run", cell, "--method", estimators, "--json",
           "--seed", str(seed)] + extra
    if iterations:
        cmd += ["--iterations", str(iterations)]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        return [], f"{cell}: {p.stderr.strip().splitlines()[-1] if p.stderr.strip() else p.returncode}"
    out = json.loads(p.stdout.strip().splitlines()[-1])
    rows = []
    for est in ("fqe", "wis"):
        r = out.get(est)
        if not r or r.get("estimate") is None:
            continue
        if sepsis:
            # The exact value over the simulator's horizon (20 steps): WIS's estimand; FQE, which
            # bootstraps the time-limit cut, estimates the infinite-horizon value, a little more.
            horizon = ev["sepsis"].get("true_value_horizon", "?")
            truth, truth_kind = ev["sepsis"]["true_value_gamma_0.99"], f"exact, {horizon} steps"
        else:
            truth, truth_kind = ev["discounted_return"], "rollouts"
        rows.append({"env": env, "n": n, "method": method, "seed": seed, "estimator": est,
                     "estimate": r["estimate"], "ci_low": r.get("ci_low"),
                     "ci_high": r.get("ci_high"), "truth": truth, "truth_kind": truth_kind,
                     "gamma": out["gamma"], "episodes": out["episode_count"],
                     "support_share": out.get("support", {}).get("support_share"),
                     "logged_action_share": out.get("support", {}).get("logged_action_share"),
                     "seconds": out["seconds"]})
    return rows, None


def plot(rows, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    envs = sorted({r["env"] for r in rows})
    fig, axes = plt.subplots(1, len(envs), figsize=(4.2 * len(envs), 4), squeeze=False)
    markers = {"fqe": "o", "wis": "^"}
    for ax, env in zip(axes[0], envs):
        sel = [r for r in rows if r["env"] == env]
        # The axes span the true values (FQE off the batch's support can run to thousands): an
        # estimate beyond them is drawn on the border as a cross and counted in the title.
        lo, hi = min(r["truth"] for r in sel), max(r["truth"] for r in sel)
        pad = 0.5 * (hi - lo) + 1e-3 * max(1.0, abs(hi))
        lo, hi = lo - pad, hi + pad
        ax.plot([lo, hi], [lo, hi], color="grey", lw=1)
        off = 0
        for est in ("fqe", "wis"):
            pts = [r for r in sel if r["estimator"] == est]
            if not pts:
                continue
            inside = [r for r in pts if lo <= r["estimate"] <= hi]
            outside = [r for r in pts if not lo <= r["estimate"] <= hi]
            off += len(outside)
            ax.scatter([r["truth"] for r in inside], [r["estimate"] for r in inside], s=14,
                       marker=markers[est], alpha=0.7, label=est.upper())
            if outside:
                ax.scatter([r["truth"] for r in outside],
                           [min(max(r["estimate"], lo), hi) for r in outside], s=24, marker="x",
                           color="red", label=f"{est.upper()} off the chart")
        ax.set_xlim(lo, hi)
        ax.set_ylim(lo, hi)
        ax.set_title(env + (f" ({off} estimates off the chart)" if off else ""), fontsize=10)
        ax.set_xlabel("true value (γ-discounted)")
        ax.set_ylabel("OPE estimate")
        ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(os.path.join(out, f"figure.{ext}"), dpi=90)


def summarise(rows, errors, out):
    lines = ["| env | estimator | truth | cells | Spearman ρ | MAE | median abs. error | "
             "mean error (est − truth) | interval covers truth |",
             "|---|---|---|---|---|---|---|---|---|"]
    for env in sorted({r["env"] for r in rows}):
        for est in ("fqe", "wis"):
            sel = [r for r in rows if r["env"] == env and r["estimator"] == est]
            if not sel:
                continue
            x = [r["truth"] for r in sel]
            y = [r["estimate"] for r in sel]
            mae = sum(abs(b - c) for b, c in zip(y, x)) / len(sel)
            errs = sorted(abs(b - c) for b, c in zip(y, x))
            mid = len(errs) // 2
            med = errs[mid] if len(errs) % 2 else (errs[mid - 1] + errs[mid]) / 2
            bias = sum(b - c for b, c in zip(y, x)) / len(sel)
            cov = [r for r in sel if r["ci_low"] is not None and r["ci_high"] is not None]
            covered = sum(1 for r in cov if r["ci_low"] <= r["truth"] <= r["ci_high"])
            kinds = ", ".join(sorted({r["truth_kind"] for r in sel}))
            lines.append(f"| {env} | {est.upper()} | {kinds} | {len(sel)} | {spearman(x, y):.3f} | "
                         f"{mae:.3f} | {med:.3f} | {bias:+.3f} | {covered}/{len(cov)} |")
    # Does `ope`'s support warning (support share < 0.8) mark the estimates not to trust?
    split = ["", "By the batch's support of the policy's actions (`ope` warns below 0.8):", "",
             "| env | estimator | support | cells | median abs. error | MAE | Spearman ρ |",
             "|---|---|---|---|---|---|---|"]
    any_support = False
    for env in sorted({r["env"] for r in rows}):
        for est in ("fqe", "wis"):
            for label, keep in (("≥ 0.8", lambda v: v >= 0.8), ("< 0.8 (warned)", lambda v: v < 0.8)):
                sel = [r for r in rows if r["env"] == env and r["estimator"] == est
                       and r.get("support_share") not in (None, "")
                       and keep(float(r["support_share"]))]
                if not sel:
                    continue
                any_support = True
                errs = sorted(abs(r["estimate"] - r["truth"]) for r in sel)
                mid = len(errs) // 2
                med = errs[mid] if len(errs) % 2 else (errs[mid - 1] + errs[mid]) / 2
                x = [r["truth"] for r in sel]
                y = [r["estimate"] for r in sel]
                split.append(f"| {env} | {est.upper()} | {label} | {len(sel)} | {med:.3f} | "
                             f"{sum(errs) / len(errs):.3f} | {spearman(x, y):.3f} |")
    if any_support:
        lines += split
    summary = "\n".join(lines) + "\n"
    if errors:
        summary += "\nCells OPE refused (one line each):\n\n" + "\n".join(f"- {e}" for e in errors) + "\n"
    with open(os.path.join(out, "summary.md"), "w", encoding="utf-8") as f:
        f.write(summary)
    print(summary)
    plot(rows, out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("grid")
    ap.add_argument("out")
    ap.add_argument("--batchirl", default="build/batchirl")
    ap.add_argument("--sizes", default="", help="comma-separated demonstration counts (default all)")
    ap.add_argument("--methods", default="", help="comma-separated methods (default all)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--iterations", type=int, default=0, help="FQE steps (default: ope's)")
    ap.add_argument("--from-csv", action="store_true",
                    help="only redo summary.md and the figure from OUT/calibration.csv")
    a = ap.parse_args()
    if a.from_csv:
        with open(os.path.join(a.out, "calibration.csv"), newline="", encoding="utf-8") as f:
            rows = []
            for r in csv.DictReader(f):
                for k in ("estimate", "truth"):
                    r[k] = float(r[k])
                for k in ("ci_low", "ci_high"):
                    r[k] = float(r[k]) if r[k] not in ("", "None") else None
                rows.append(r)
        summarise(rows, [], a.out)
        return
    sizes = {int(s) for s in a.sizes.split(",") if s}
    methods = {m for m in a.methods.split(",") if m}
    todo = list(cells(a.grid, sizes, methods))
    if not todo:
        sys.exit(f"ope-calibration: {a.grid}: no cells with eval.json match")
    os.makedirs(a.out, exist_ok=True)
    rows, errors = [], []
    with cf.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        futures = [pool.submit(run_one, a.batchirl, a.grid, *c, a.iterations) for c in todo]
        for i, fut in enumerate(cf.as_completed(futures), 1):
            r, err = fut.result()
            rows += r
            if err:
                errors.append(err)
            print(f"ope-calibration: {i}/{len(todo)} cells", file=sys.stderr, end="\r")
    print(file=sys.stderr)
    rows.sort(key=lambda r: (r["env"], r["n"], r["method"], r["seed"], r["estimator"]))
    with open(os.path.join(a.out, "calibration.csv"), "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    summarise(rows, errors, a.out)
    print(f"ope-calibration: {len(rows)} estimates of {len(todo)} cells -> {a.out}")


if __name__ == "__main__":
    main()
