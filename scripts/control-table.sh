#!/usr/bin/env bash
# Issue-4 results: BC, TRIL and TRIL+DSFN on CartPole-v0, MountainCar-v0, Acrobot-v1 with 1, 10 and 100
# expert demonstration episodes, 3 seeds (demonstrations differ per seed), evaluated on 100 simulator
# episodes from reset(5000 + k). Test top-1 is action match on 10 held-out expert episodes per seed
# (start states reset(900000 + 1000·seed + k), never seen by training or selection).
# Writes OUT/results.jsonl and prints a Markdown table.
# Usage: scripts/control-table.sh OUT_DIR [BATCHIRL]   (from the repository root after building)
set -euo pipefail
out=${1:?usage: scripts/control-table.sh OUT_DIR}
B=${2:-./build/batchirl}
mkdir -p "$out"
: > "$out/results.jsonl"
for seed in 0 1 2; do
  for env in CartPole-v0 MountainCar-v0 Acrobot-v1; do
    $B demos --env $env --model models/experts/$env/model.h5 --episodes 1,10,100 \
      --seed $((100 + 1000 * seed)) --out "$out/demos-$seed" > /dev/null
    $B demos --env $env --model models/experts/$env/model.h5 --episodes 10 \
      --seed $((900000 + 1000 * seed)) --out "$out/heldout-$seed" > /dev/null
    for n in 1 10 100; do
      for m in bc tril tril+dsfn; do
        d="$out/run-$env-$n-$m-$seed"
        t0=$(date +%s.%N)
        $B irl --data "$out/demos-$seed/$env-$n.h5" --method $m --seed $seed --out "$d" --quiet > "$d.log" 2>&1
        t1=$(date +%s.%N)
        j=$($B eval --env $env --run "$d" --episodes 100 --seed 5000 \
          --demos "$out/heldout-$seed/$env-10.h5" --json)
        # IRL iterations made (history rows after π0); null for methods without a loop.
        it=$(python3 -c 'import json,sys; h=json.load(open(sys.argv[1])).get("history"); print(len(h)-1 if h else "null")' "$d/result.json")
        printf '{"env":"%s","n":%d,"method":"%s","seed":%d,"wall":%s,"iterations":%s,"eval":%s}\n' \
          $env $n $m $seed "$(echo "$t1 - $t0" | bc -l | sed 's/^\./0./')" "$it" "$j" >> "$out/results.jsonl"
      done
    done
  done
done
python3 scripts/control-table.py "$out/results.jsonl"
