#!/bin/sh
# Does `tendon run --reference` cover the true error? The figure 6b reference run (meshes 200 to
# 1,600 cells, rtol 1e-10) against the continuum value from FIB runs at 1,600, 3,200 and 6,400 cells
# (rtol 1e-11): Richardson from 3,200 and 6,400 with the order observed on the three, pointwise
# (order 1.8 where the observed ratio is outside 2..8), at every probe and output time.
# Usage: bench/reference_check.sh [CELLS] [RTOL]   (after cargo build --release; about 40 s)
set -e
cd "$(dirname "$0")/.."
cells=${1:-1600}
rtol=${2:-1e-10}
atol=$(awk -v r="$rtol" 'BEGIN { printf "%g", r * 1e-3 }')
dir=${TMPDIR:-/tmp}/tendon_reference_check
mkdir -p "$dir"
scene=scenarios/fig6b_load_unload_long.toml
sed 's/^models = .*/models = ["FIB"]/' "$scene" > "$dir/fib.toml"
echo "tendon run $scene --reference --cells $cells --rtol $rtol --atol $atol"
start=$(date +%s.%N)
./target/release/tendon run "$scene" --reference --cells "$cells" --rtol "$rtol" --atol "$atol" --out "$dir/reference" --force > "$dir/reference.log"
end=$(date +%s.%N)
awk -v a="$start" -v b="$end" 'BEGIN { printf "wall %.2f s\n", b - a }'
for n in 1600 3200 6400; do
  ./target/release/tendon run "$dir/fib.toml" --cells $n --rtol 1e-11 --atol 1e-14 --out "$dir/fib_$n" --force > /dev/null
done
# Columns of fib_probes.csv: t, Z, then (value, error bar) for phi, stress, R_c; the runs: t, Z, phi, stress, R_c.
awk -F, '
  FNR == 1 { file++; next }
  file <= 3 { for (c = 3; c <= 5; c++) u[file, $1 "," $2, c] = $c; next }
  {
    key = $1 "," $2
    for (c = 3; c <= 5; c++) {
      d1 = u[2, key, c] - u[1, key, c]; d2 = u[3, key, c] - u[2, key, c]
      r = (d2 != 0) ? d1 / d2 : 0
      if (r < 2 || r > 8) r = 2 ^ 1.8
      truth = u[3, key, c] + d2 / (r - 1)
      v = $(2 * c - 3); bar = $(2 * c - 2); e = v - truth; if (e < 0) e = -e
      n[c]++; if (e <= bar) ok[c]++
      if (e > maxe[c]) maxe[c] = e
      if (bar > maxb[c]) maxb[c] = bar
      if (bar > 0 && e / bar > worst[c]) worst[c] = e / bar
      if (c == 5 && key == "21.0,1.0") printf "R_c(1, 21) = %.12f +- %.2e; continuum %.12f; error %.2e\n", v, bar, truth, e
    }
  }
  END {
    name[3] = "phi"; name[4] = "stress"; name[5] = "R_c"
    printf "%-7s %7s %11s %11s %13s\n", "column", "covered", "max error", "max bar", "max error/bar"
    for (c = 3; c <= 5; c++) printf "%-7s %3d/%-3d %11.2e %11.2e %13.3f\n", name[c], ok[c], n[c], maxe[c], maxb[c], worst[c]
  }' "$dir/fib_1600/fib_probes.csv" "$dir/fib_3200/fib_probes.csv" "$dir/fib_6400/fib_probes.csv" "$dir/reference/fib_probes.csv"
