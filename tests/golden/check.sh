#!/usr/bin/env bash
# CTest golden_outputs: a refactoring changes no numbers. Regenerates tests/golden/outputs.sh's
# files with the given binary and diffs them against tests/golden/expected/ (recorded on main
# before the architecture change of issue 8; to accept an intended change of numbers, rerun
# `tests/golden/outputs.sh build/batchirl tests/golden/expected` and say why in the commit).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
got=$(mktemp -d)
trap 'rm -rf "$got"' EXIT
"$here/outputs.sh" "$1" "$got/out"
if ! diff -r "$here/expected" "$got/out"; then
  echo "golden outputs differ from tests/golden/expected (diff above)" >&2
  exit 1
fi
echo "golden outputs identical ($(find "$here/expected" -type f | wc -l) files)"
