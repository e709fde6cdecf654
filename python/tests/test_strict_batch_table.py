"""scripts/strict-batch-table: the headline table of results/strict-batch/README.md is generated
from the committed summaries, so it cannot drift from them."""

import csv
import shutil
import subprocess
import sys


def table(repo, *args):
    return subprocess.run([sys.executable, str(repo / "scripts/strict-batch-table"), *args],
                          capture_output=True, text=True, timeout=60)


def copy_results(repo, tmp_path):
    res = tmp_path / "res"
    res.mkdir()
    for stem in ("cartpole-v1", "acrobot-v1", "lunarlander-v3"):
        shutil.copy(repo / f"results/strict-batch/{stem}-summary.csv", res)
    readme = tmp_path / "README.md"
    shutil.copy(repo / "results/strict-batch/README.md", readme)
    return res, readme


def test_committed_readme_matches_the_summaries(repo):
    p = table(repo, "--results", str(repo / "results/strict-batch"),
              "--check", str(repo / "results/strict-batch/README.md"))
    assert p.returncode == 0, p.stdout + p.stderr


def test_rows_come_from_the_summary(repo, tmp_path):
    res, readme = copy_results(repo, tmp_path)
    text = table(repo, "--results", str(res)).stdout
    # CartPole N = 1: TRIL k-fold is the best of the columns, 384 ± 55 against the published 458.
    row = next(line for line in text.splitlines() if line.startswith("| 1 | 170 ± 50 (170)"))
    assert "**384 ± 55**" in row and row.endswith("| TRIL (k-fold) | −74 (−1.4 s.e.) |")
    # A changed summary makes the README's block stale: --check fails, naming the file; --write
    # brings it back in line.
    path = res / "cartpole-v1-summary.csv"
    rows = list(csv.DictReader(open(path, newline="")))
    for r in rows:
        if r["method"] == "bc" and r["variant"] == "validation" and r["n"] == "1":
            r["return_mean"] = "480.0"
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    p = table(repo, "--results", str(res), "--check", str(readme))
    assert p.returncode != 0 and str(readme) in p.stderr and "differs" in p.stderr
    assert table(repo, "--results", str(res), "--write", str(readme)).returncode == 0
    assert "| 1 | **480 ± 50** (170) |" in readme.read_text()
    assert table(repo, "--results", str(res), "--check", str(readme)).returncode == 0


def test_bad_input_is_one_line_and_leaves_the_file(repo, tmp_path):
    res, readme = copy_results(repo, tmp_path)
    path = res / "acrobot-v1-summary.csv"
    lines = path.read_text().splitlines(keepends=True)
    lines[3] = lines[3].replace(lines[3].split(",")[6], "n/a", 1)  # return_mean of data row 3
    path.write_text("".join(lines))
    before = readme.read_bytes()
    p = table(repo, "--results", str(res), "--write", str(readme))
    assert p.returncode != 0 and f"{path}:4: unreadable row" in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and readme.read_bytes() == before
    # A README without the markers is refused, unchanged.
    (tmp_path / "b").mkdir()
    res2, readme2 = copy_results(repo, tmp_path / "b")
    readme2.write_text("# no markers\n")
    p = table(repo, "--results", str(res2), "--write", str(readme2))
    assert p.returncode != 0 and "needs one line" in p.stderr
    assert readme2.read_text() == "# no markers\n"
    # A missing summary names its path.
    (res2 / "lunarlander-v3-summary.csv").unlink()
    p = table(repo, "--results", str(res2))
    assert p.returncode != 0 and "lunarlander-v3-summary.csv" in p.stderr


def offset_table(repo, *args):
    return subprocess.run([sys.executable, str(repo / "scripts/strict-batch-offset-table"), *args],
                          capture_output=True, text=True, timeout=60)


def test_offset_table_committed_block(repo):
    p = offset_table(repo, "--main", str(repo / "results/strict-batch/cells"),
                     "--offset", str(repo / "results/strict-batch/offset/cells"),
                     "--check", str(repo / "results/strict-batch/README.md"))
    assert p.returncode == 0, p.stdout + p.stderr


def test_offset_table_pairs_trials(repo, tmp_path):
    # Two trials per cell: the protocol's returns (100, 300), the other phase's (200, 100).
    import json
    labels = ["bc@validation", "bc@kfold-10000", "tril@validation", "tril@kfold-10000",
              "tril+dsfn@caps-quarter-tau", "iq-learn@zscore", "rcal@regularised", "avril",
              "valuedice", "edm@ebm-raw"]
    for root, values in (("main", (100.0, 300.0)), ("off", (200.0, 100.0))):
        for env in ("CartPole-v1", "Acrobot-v1", "LunarLander-v3"):
            for n in (1, 3):
                for key in labels:
                    for trial, v in enumerate(values):
                        d = tmp_path / root / env / str(n) / key / f"seed-{trial}"
                        d.mkdir(parents=True)
                        (d / "eval.json").write_text(json.dumps({"mean_return": v}))
    p = offset_table(repo, "--main", str(tmp_path / "main"), "--offset", str(tmp_path / "off"))
    assert p.returncode == 0, p.stderr
    # Means 200 ± 100 and 150 ± 50; differences +100 and −200: −50 ± 150; mean |change| 150;
    # s.d. of (100, 300) 141.
    assert "| 1 | BC | 200 ± 100 | 150 ± 50 | −50 ± 150 | 150 | 141 |" in p.stdout
    assert "N = 1: 150 against 141; N = 3: 150 against 141." in p.stdout
    # A trial missing on one side is named, one line.
    (tmp_path / "off/Acrobot-v1/3/avril/seed-1/eval.json").unlink()
    p = offset_table(repo, "--main", str(tmp_path / "main"), "--offset", str(tmp_path / "off"))
    assert p.returncode != 0 and "Acrobot-v1/3/avril: trials [0, 1]" in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1
    (tmp_path / "off/Acrobot-v1/3/avril/seed-1/eval.json").write_text("{not json")
    p = offset_table(repo, "--main", str(tmp_path / "main"), "--offset", str(tmp_path / "off"))
    assert p.returncode != 0 and "seed-1/eval.json: unreadable" in p.stderr
