#!/usr/bin/env bash
# A/B of pass cost: builds commit REV (once, in a worktree with its own
# target folder under ${AB_DIR:-/tmp/caustics-ab}) and this checkout, then
# renders with both binaries in turn, ROUNDS times, and prints each run's
# mean ms a pass by stage (from --stats). Interleaving keeps the drift of a
# shared host out of the comparison; compare only within one run.
#   benches/ab.sh REV [ROUNDS] -- RENDER FLAGS...
#   benches/ab.sh d0d8315 3 -- --scene scenes/pool.toml --photons 256 --passes 4
set -euo pipefail
rev=$1; shift
rounds=3
if [ "${1:-}" != "--" ] && [ $# -gt 0 ]; then rounds=$1; shift; fi
[ "${1:-}" = "--" ] && shift
cd "$(dirname "$0")/.."
root=$(pwd)
dir=${AB_DIR:-/tmp/caustics-ab}/$rev
if [ ! -x "$dir/target/release/caustics" ]; then
  rm -rf "$dir"; mkdir -p "$(dirname "$dir")"
  git worktree add --detach "$dir" "$rev" >/dev/null
  (cd "$dir" && cargo build --release --bin caustics >/dev/null)
fi
cargo build --release --bin caustics >/dev/null
old=$dir/target/release/caustics new=$root/target/release/caustics
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
for round in $(seq "$rounds"); do
  for side in old new; do
    bin=${!side}
    "$bin" render "$@" --out "$work/$side.exr" --stats "$work/$side.json" 2>/dev/null
    python3 - "$side" "$round" "$work/$side.json" <<'PY'
import json, sys
side, round_, path = sys.argv[1:]
t = json.load(open(path))["timings_ms"]
stages = " ".join(f"{k} {v:.1f}" for k, v in t.items() if v and k != "total")
print(f"round {round_} {side:3}: total {t['total']:.1f} ms a pass | {stages}")
PY
  done
done
cmp -s "$work/old.exr" "$work/new.exr" && echo "images: byte for byte the same" || echo "images: differ"
