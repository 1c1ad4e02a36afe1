#!/usr/bin/env bash
# What a mesh costs against the analytic shape it stands for: a glass sphere
# over a tiled floor (scenes/glass.toml's, alone), as the `sphere` shape and
# as icospheres of 20·4^N triangles, rendered interleaved, ROUNDS times each;
# prints each run's photon-pass and pass-2 milliseconds a pass.
#   benches/mesh-cost.sh [BINARY] [ROUNDS] [N...]   (default: 3 rounds, N = 6 7)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/release/caustics}; rounds=${2:-3}; shift $(( $# > 2 ? 2 : $# ))
levels=("$@"); [ ${#levels[@]} -eq 0 ] && levels=(6 7)
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
head=$(sed -n '1,/^\[\[surface\]\]/p' scenes/glass.toml | sed '$d')
printf '%s\n[[surface]]\nkind = "sphere"\nmaterial = "glass"\ncentre = [-0.35, 0.0, 0.45]\nradius = 0.3\n' "$head" > "$work/sphere.toml"
for n in "${levels[@]}"; do
  cargo run -q --release --example meshes -- icosphere "$n" "$work/ico$n.ply" >/dev/null
  printf '%s\n[[surface]]\nkind = "mesh"\nfile = "ico%s.ply"\nmaterial = "glass"\nscale = 0.3\ntranslate = [-0.35, 0.0, 0.45]\n' "$head" "$n" > "$work/ico$n.toml"
done
for r in $(seq "$rounds"); do
  for s in sphere "${levels[@]/#/ico}"; do
    line=$("$bin" render --scene "$work/$s.toml" --passes 4 --out "$work/$s.exr" 2>&1 | grep '^ms:')
    photon=$(sed -E 's/.*photon pass ([0-9.]+).*/\1/' <<<"$line")
    gather=$(sed -E 's/.*gather ([0-9.]+).*/\1/' <<<"$line")
    echo "round $r  $s  photon pass $photon ms  pass 2 $gather ms"
  done
done
