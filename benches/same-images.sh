#!/usr/bin/env bash
# Renders every scene file, the exact-answer scenes and the built-in pool
# (1 and 3 passes; staged pass 2, the CPU sort and the sorted gather on the
# pool) with two binaries and says whether each pair of EXRs is byte for
# byte the same. A refactor that claims "no behaviour change" runs this.
#   benches/same-images.sh OLD_BINARY NEW_BINARY [--size 256]
set -euo pipefail
old=$1 new=$2; shift 2
extra=("$@")
[ ${#extra[@]} -eq 0 ] && extra=(--size 256)
cd "$(dirname "$0")/.."
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
cases=()
for f in scenes/*.toml tests/data/*.toml; do
  cases+=("--scene $f --passes 1" "--scene $f --passes 3")
done
cases+=("--passes 1" "--passes 3" "--passes 2 --pass2 staged" "--passes 2 --sort cpu"
        "--passes 2 --gather sorted --sort cpu --emit uniform --photons 256 --epsilon 0.015"
        "--passes 2 --light rect" "--passes 1 --aov irradiance" "--passes 1 --depth 4")
differ=0
for i in "${!cases[@]}"; do
  c=${cases[$i]}
  # A scene the old binary cannot read (a feature it predates) is skipped.
  # shellcheck disable=SC2086
  if ! "$old" render $c "${extra[@]}" --quiet --out "$work/old$i.exr" 2>/dev/null; then
    echo "new only $c"; continue
  fi
  # shellcheck disable=SC2086
  "$new" render $c "${extra[@]}" --quiet --out "$work/new$i.exr" 2>/dev/null
  if cmp -s "$work/old$i.exr" "$work/new$i.exr"; then
    echo "same     $c"
  else
    echo "DIFFERS  $c"; differ=1
  fi
done
exit $differ
