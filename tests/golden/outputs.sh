#!/usr/bin/env bash
# Writes the outputs that a refactoring must leave byte-identical, timings removed:
#   smoke/summary.csv        the smoke grid's report (experiments/smoke.toml)
#   <method>/result.json     a fixed-seed `batchirl irl` run per method on recorded CartPole-v0
#   <method>/history.csv, <method>/reward_weights.json   demonstrations (loop forced to run)
# and, with --eval, `batchirl eval --json` of each run.
# usage: tests/golden/outputs.sh BATCHIRL_BINARY OUT_DIR     (run from the repository root)
# tests/golden/check.sh compares these with tests/golden/expected/ (CTest test golden_outputs).
set -euo pipefail
bin=$(realpath "$1")
out=$2
root=$(cd "$(dirname "$0")/../.." && pwd)
rm -rf "$out"
mkdir -p "$out"
out=$(realpath "$out")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$root"

strip_json() {  # drop wall-clock fields, keep everything else byte for byte
  python3 - "$1" "$2" <<'PY'
import json, sys
def strip(x):
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items() if k not in ("seconds", "wall_seconds")}
    if isinstance(x, list):
        return [strip(v) for v in x]
    return x
with open(sys.argv[1]) as f:
    j = json.load(f)
with open(sys.argv[2], "w") as f:
    json.dump(strip(j), f, indent=1, sort_keys=True)
    f.write("\n")
PY
}

# 1. The smoke grid: summary.csv with its seconds column removed.
"$bin" experiment experiments/smoke.toml --out "$work/smoke" --jobs 1 >/dev/null 2>&1
mkdir -p "$out/smoke"
python3 - "$work/smoke/summary.csv" "$out/smoke/summary.csv" <<'PY'
import csv, sys
rows = list(csv.reader(open(sys.argv[1])))
keep = [i for i, name in enumerate(rows[0]) if "seconds" not in name]
with open(sys.argv[2], "w", newline="") as f:
    w = csv.writer(f, lineterminator="\n")
    for r in rows:
        w.writerow([r[i] for i in keep])
PY

# 2. One short run per method on 3 CartPole-v0 expert episodes; margin 0 so the loop runs.
"$bin" demos --env CartPole-v0 --model models/experts/CartPole-v0/model.h5 --episodes 3 \
  --seed 4242 --out "$work/demos" >/dev/null 2>&1
cat > "$work/short.toml" <<'TOML'
[tril]
max_iterations = 400
eval_every = 100
[dsfn]
max_iterations = 300
eval_every = 100
[dqn]
max_iterations = 300
val_check_every = 100
[al]
max_iterations = 2
margin_tolerance = 0.0
TOML
for method in tril+dsfn tril bc lstd-mu scirl random; do
  run="$work/runs/$method"
  "$bin" irl --data "$work/demos/CartPole-v0-3.h5" --method "$method" --config "$work/short.toml" \
    --seed 11 --out "$run" --quiet >/dev/null 2>&1
  mkdir -p "$out/$method"
  strip_json "$run/result.json" "$out/$method/result.json"
  python3 - "$out/$method/result.json" "$work/demos/CartPole-v0-3.h5" <<'PY'
import json, sys
p = sys.argv[1]; j = json.load(open(p))
if j.get("data") == sys.argv[2]: j["data"] = "DEMOS"   # temporary path
json.dump(j, open(p, "w"), indent=1, sort_keys=True); open(p, "a").write("\n")
PY
  for f in history.csv reward_weights.json; do
    [ -f "$run/$f" ] && cp "$run/$f" "$out/$method/$f"
  done
  if [ "${3:-}" = "--eval" ] || [ "${GOLDEN_EVAL:-1}" = 1 ]; then
    "$bin" eval --env CartPole-v0 --run "$run" --episodes 5 --seed 77 --json 2>/dev/null \
      | tail -n 1 > "$work/eval.json"
    strip_json "$work/eval.json" "$out/$method/eval.json"
  fi
done
