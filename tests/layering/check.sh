#!/usr/bin/env bash
# CTest layering: library code depends only downward,
#   core → nn, data, env → rl → il, irl → methods, eval → exp → cli
# (a layer may include itself and any lower layer, never its own rank's neighbours or above).
# Tests and test-only headers (*_test.cc, test_*.h, *_test_util.h) may use higher layers for
# fixtures, e.g. simulator demonstrations in a batch learner's test.
set -euo pipefail
src=$(cd "$(dirname "$0")/../../src/batchirl" && pwd)
declare -A rank=([core]=0 [nn]=1 [data]=1 [env]=1 [rl]=2 [il]=3 [irl]=3 [methods]=4 [eval]=4
                 [exp]=5 [cli]=6)
bad=0
for dir in "$src"/*/; do
  layer=$(basename "$dir")
  [[ -v rank[$layer] ]] || { echo "layering: unknown layer src/batchirl/$layer (add it here)"; bad=1; continue; }
  for f in "$dir"*; do
    case $(basename "$f") in *_test.cc | test_*.h | *test_util.h) continue ;; esac
    while IFS= read -r used; do
      [[ $used == "$layer" ]] && continue
      if [[ ! -v rank[$used] ]] || (( rank[$used] >= rank[$layer] )); then
        echo "layering: ${f#"$src"/} includes batchirl/$used/ (rank ${rank[$used]:-?} >= $layer's ${rank[$layer]})"
        bad=1
      fi
    done < <(grep -oE '#include "batchirl/[a-z_]+/' "$f" | sed -E 's#.*batchirl/([a-z_]+)/#\1#' | sort -u)
  done
done
(( bad == 0 )) && echo "layering: every library include points downward"
exit $bad
