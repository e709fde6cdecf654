"""scripts/figure-5-4-2.py draws the expert's and a GMMIL run's trajectories on the navigation task
and measures how far apart they are."""

import json
import os
import subprocess
import sys

import pytest


def batchirl_binary():
    build = os.environ.get("BATCHIRL_BUILD_DIR")
    if not build or not os.access(os.path.join(build, "batchirl"), os.X_OK):
        pytest.skip("set BATCHIRL_BUILD_DIR to a build tree with the batchirl CLI")
    return os.path.join(build, "batchirl")


def gmmil_run(cli, tmp_path, env_id):
    demos = tmp_path / "demos"
    subprocess.run([cli, "demos", "--env", env_id, "--policy", "expert", "--episodes", "3",
                    "--seed", "0", "--out", str(demos)], check=True, capture_output=True)
    cfg = tmp_path / "tiny.toml"
    cfg.write_text("eval_episodes = 2\n[trpo]\nbatch_steps = 300\nhidden = [16]\n"
                   "vf_hidden = [16]\n")
    run = tmp_path / ("run-" + env_id)
    subprocess.run([cli, "gmmil", "--env", env_id, "--data", str(demos / f"{env_id}-3.h5"),
                    "--out", str(run), "--iterations", "2", "--config", str(cfg), "--quiet"],
                   check=True, capture_output=True)
    return run


def test_trajectories_and_their_distance(repo, tmp_path):
    cli = batchirl_binary()
    run = gmmil_run(cli, tmp_path, "HypercubeNav-d5-v0")
    out = tmp_path / "fig"
    p = subprocess.run([sys.executable, str(repo / "scripts/figure-5-4-2.py"), str(run), str(out),
                        "--episodes", "6", "--batchirl", cli], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    stats = json.loads((out / "stats.json").read_text())
    assert stats["env"] == "HypercubeNav-d5-v0"
    assert stats["expert"]["episodes"] == 6 and stats["gmmil"]["episodes"] == 6
    # The expert moves the lagging group, so it never strays more than one step off the diagonal
    # (a misread group-B coordinate would put it far off); a 2-iteration GMMIL wanders.
    assert stats["expert"]["mean_diagonal_distance"] <= 1.0
    assert 20 <= stats["expert"]["mean_steps"] < 40
    assert 0.0 <= stats["gmmil_points_off_expert"] <= 1.0
    assert (out / "figure.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in (out / "figure.svg").read_bytes()[:400]
    # One block of points per episode, ending at the goal for the expert.
    blocks = [b for b in (out / "expert.dat").read_text().split("\n\n\n") if b.strip()]
    assert len(blocks) == 6


def test_noisy_env_and_missing_run_are_one_line_errors(repo, tmp_path):
    cli = batchirl_binary()
    run = gmmil_run(cli, tmp_path, "HypercubeNav-d50-Noise1-v0")
    for target in (run, tmp_path / "nowhere"):
        p = subprocess.run([sys.executable, str(repo / "scripts/figure-5-4-2.py"), str(target),
                            str(tmp_path / "fig"), "--batchirl", cli], capture_output=True,
                           text=True, timeout=120)
        assert p.returncode == 2
        assert p.stderr.count("\n") == 1 and p.stderr.startswith("figure-5-4-2: error: ")
