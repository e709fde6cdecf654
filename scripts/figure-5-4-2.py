#!/usr/bin/env python3
"""Thesis Figure 5.4.2: trajectories of the hand-crafted expert and of a GMMIL policy on the
navigation task, and how far apart their state distributions are.

    scripts/figure-5-4-2.py RUN OUT [--episodes 20] [--seed 990000] [--batchirl build/batchirl]

RUN is a `batchirl gmmil` run directory (or a gmmil cell of experiments/table-5-4-1.toml) on a
HypercubeNav env. The expert's episodes come from `batchirl demos --policy expert`, GMMIL's from
`batchirl env rollout --stochastic` (it acts as it was trained), both from reset(seed + k). Each
episode is drawn in the plane of the two axis groups (env/hypercube_nav.h: "right" moves group A,
"up" group B), read off the first coordinate of each group; the noise-free envs only, where that
coordinate is the position. Paths on the lattice overlap, so each episode is shifted by a small
offset of its own to show how many take each path. OUT gets expert.dat and gmmil.dat (the plotted paths), figure.png,
figure.svg and stats.json: mean steps, mean distance from the diagonal |a − b| per visited
state, and the share of GMMIL's visited lattice points the expert never visits.
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile


def fail(msg):
    print(f"figure-5-4-2: error: {msg}", file=sys.stderr)
    sys.exit(2)


def run_env(run):
    cfg = os.path.join(run, "config.toml")
    if not os.path.isfile(cfg):
        fail(f"{run}: no config.toml (not a gmmil run directory)")
    with open(cfg) as f:
        for line in f:
            if line.startswith("# env = "):
                return line[len("# env = "):].strip()
    fail(f"{cfg}: no '# env = ' line (not written by batchirl gmmil)")


def episodes_of(path, group_b):
    """Per episode, the (a, b) positions visited: every obs, then the last next_obs."""
    rows = []
    with open(path) as f:
        lines = [l for l in f if not l.startswith("#")]
    for r in csv.DictReader(lines):
        rows.append(r)
    eps = {}
    for r in rows:
        e = int(r["episode"])
        eps.setdefault(e, []).append(r)
    out = []
    for e in sorted(eps):
        rs = eps[e]
        pts = [(float(r["obs_0"]), float(r[f"obs_{group_b}"])) for r in rs]
        pts.append((float(rs[-1]["next_obs_0"]), float(rs[-1][f"next_obs_{group_b}"])))
        out.append(pts)
    return out


def stats(eps, grid=10):
    lattice = lambda p: (round(p[0] * grid), round(p[1] * grid))
    visited = [lattice(p) for ep in eps for p in ep]
    return {
        "episodes": len(eps),
        "mean_steps": sum(len(ep) - 1 for ep in eps) / len(eps),
        "mean_diagonal_distance": sum(abs(a - b) for a, b in visited) / len(visited),
        "lattice_points": sorted(set(visited)),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run")
    ap.add_argument("out")
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=990000)
    ap.add_argument("--batchirl", default="build/batchirl")
    a = ap.parse_args()
    if a.episodes < 1:
        fail(f"--episodes must be >= 1, got {a.episodes}")
    env = run_env(a.run)
    if not env.startswith("HypercubeNav-") or "Noise" in env:
        fail(f"{a.run}: env {env} is not a noise-free HypercubeNav env")
    policy = os.path.join(a.run, "policies", "gmmil.h5")
    if not os.path.isfile(policy):
        fail(f"{a.run}: no policies/gmmil.h5")
    if not os.access(a.batchirl, os.X_OK):
        fail(f"{a.batchirl}: not an executable (build first, or pass --batchirl)")
    dim = int(env.split("-d")[1].split("-")[0])
    group_b = (dim + 1) // 2  # first coordinate of group B
    os.makedirs(a.out, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        def call(*args):
            p = subprocess.run([a.batchirl, *args], capture_output=True, text=True)
            if p.returncode != 0:
                fail(f"{' '.join(args[:2])}: {p.stderr.strip().splitlines()[-1]}")
        call("demos", "--env", env, "--policy", "expert", "--episodes", str(a.episodes),
             "--seed", str(a.seed), "--out", tmp)
        call("data", "convert", os.path.join(tmp, f"{env}-{a.episodes}.h5"),
             os.path.join(tmp, "expert.csv"))
        call("env", "rollout", "--env", env, "--policy", policy, "--episodes", str(a.episodes),
             "--seed", str(a.seed), "--stochastic", "--out", os.path.join(tmp, "gmmil.csv"))
        series = {k: episodes_of(os.path.join(tmp, f"{k}.csv"), group_b)
                  for k in ("expert", "gmmil")}
    result = {"env": env, "run": a.run, "seed": a.seed}
    for k, eps in series.items():
        result[k] = stats(eps)
        # Trajectories, one block per episode, shifted by its own small offset.
        with open(os.path.join(a.out, f"{k}.dat"), "w") as f:
            for i, ep in enumerate(eps):
                off = 0.03 * ((i % 7) - 3) / 3
                for x, y in ep:
                    f.write(f"{x + off:.4f} {y - off:.4f}\n")
                f.write("\n\n")
    exp_pts = set(map(tuple, result["expert"]["lattice_points"]))
    g_pts = set(map(tuple, result["gmmil"]["lattice_points"]))
    result["gmmil_points_off_expert"] = len(g_pts - exp_pts) / len(g_pts)
    for k in ("expert", "gmmil"):
        result[k]["lattice_points"] = len(result[k]["lattice_points"])
    with open(os.path.join(a.out, "stats.json"), "w") as f:
        json.dump(result, f, indent=2)
    body = "set multiplot layout 1,2\n"
    for k, title, color in (("expert", "expert (hand-crafted)", "#c0392b"),
                            ("gmmil", "GMMIL (sampling, as trained)", "#c0392b")):
        body += (f"set title '{title}'\nset xlabel 'group A position (right)'\n"
                 "set ylabel 'group B position (up)'\nset xrange [-0.1:1.1]\nset yrange [-0.1:1.1]\n"
                 "set size square\nset key off\n"
                 f"plot '{os.path.join(a.out, k + '.dat')}' with lines lc rgb '{color}' lw 1, "
                 "'-' with points pt 7 ps 2 lc rgb '#2e86c1'\n1 1\ne\n")
    body += "unset multiplot\n"
    script = ""
    for term, ext in (("pngcairo size 1000,500", "png"), ("svg size 1000,500", "svg")):
        script += f"set terminal {term}\nset output '{os.path.join(a.out, 'figure.' + ext)}'\n"
        script += body + "set output\n"
    p = subprocess.run(["gnuplot"], input=script, capture_output=True, text=True)
    if p.returncode != 0:
        fail(f"gnuplot: {p.stderr.strip()}")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
