#!/bin/sh
# Does `tendon run --reference` cover the true error, and how tightly? The reference run of one
# model of a scene (meshes N/8 to N, at RTOL) against the continuum value from runs at 1,600, 3,200
# and 6,400 cells (rtol 1e-11): Richardson from 3,200 and 6,400 with the order observed on the three,
# pointwise (order 1.8 where the observed ratio is outside 2..8), at every probe and output time.
# Per column: the points covered (within the bar and the column's round-off, 1e-14 of its largest
# value), the largest error and bar, the largest error/bar above the round-off, and among the
# points whose true error is above the continuum's own accuracy (1e-10 of the column's largest
# value) the worst and median bar/error and how many bars are more than 10 times the error.
# Usage: bench/reference_check.sh [CELLS] [RTOL] [SCENE] [MODEL]
#   (after cargo build --release; about 40 s for figure 6b's FIB)
set -e
cd "$(dirname "$0")/.."
cells=${1:-1600}
rtol=${2:-1e-10}
scene=${3:-scenarios/fig6b_load_unload_long.toml}
model=${4:-FIB}
atol=$(awk -v r="$rtol" 'BEGIN { printf "%g", r * 1e-3 }')
dir=${TMPDIR:-/tmp}/tendon_reference_check/$(basename "$scene" .toml)_$model
mkdir -p "$dir"
sed "s/^models = .*/models = [\"$model\"]/" "$scene" > "$dir/scene.toml"
lower=$(echo "$model" | tr 'A-Z' 'a-z')
echo "tendon run $scene --reference --cells $cells --rtol $rtol --atol $atol ($model)"
start=$(date +%s.%N)
./target/release/tendon run "$dir/scene.toml" --reference --cells "$cells" --rtol "$rtol" --atol "$atol" --out "$dir/reference" --force > "$dir/reference.log"
end=$(date +%s.%N)
awk -v a="$start" -v b="$end" 'BEGIN { printf "wall %.2f s\n", b - a }'
for n in 1600 3200 6400; do
  [ -f "$dir/truth_$n/done" ] && continue
  ./target/release/tendon run "$dir/scene.toml" --cells $n --rtol 1e-11 --atol 1e-14 --out "$dir/truth_$n" --force > /dev/null
  touch "$dir/truth_$n/done"
done
# Columns of <model>_probes.csv: t, Z, then (value, error bar) per quantity; the runs: t, Z, quantities.
awk -F, '
  FNR == 1 { file++; if (file == 1) { nq = NF - 2; for (c = 3; c <= NF; c++) name[c] = $c }; next }
  file <= 3 { for (c = 3; c <= nq + 2; c++) u[file, $1 "," $2, c] = $c; next }
  {
    key = $1 "," $2
    for (c = 3; c <= nq + 2; c++) {
      d1 = u[2, key, c] - u[1, key, c]; d2 = u[3, key, c] - u[2, key, c]
      r = (d2 != 0) ? d1 / d2 : 0
      if (r < 2 || r > 8) r = 2 ^ 1.8
      truth = u[3, key, c] + d2 / (r - 1)
      v = $(2 * c - 3); bar = $(2 * c - 2); e = v - truth; if (e < 0) e = -e
      row++; value[row] = truth; col[row] = c; err[row] = e; bars[row] = bar
      n[c]++
      if (e > maxe[c]) maxe[c] = e
      if (bar > maxb[c]) maxb[c] = bar
      if (name[c] == "R_c" && key == "21.0,1.0") printf "R_c(1, 21) = %.12f +- %.2e; continuum %.12f; error %.2e\n", v, bar, truth, e
    }
  }
  END {
    for (k = 1; k <= row; k++) { a = value[k] < 0 ? -value[k] : value[k]; if (a > scale[col[k]]) scale[col[k]] = a }
    # Covered: within the bar and the round-off of the column (1e-14 of its largest value).
    for (k = 1; k <= row; k++) {
      c = col[k]; if (err[k] <= bars[k] + 1e-14 * scale[c]) ok[c]++
      if (err[k] > 1e-14 * scale[c] && err[k] / bars[k] > worst[c]) worst[c] = err[k] / bars[k]
    }
    printf "%-7s %7s %10s %10s %9s %6s %8s %8s %6s\n", "column", "covered", "max error", "max bar", "error/bar", "judged", "bar/err", "median", "> 10x"
    for (c = 3; c <= nq + 2; c++) {
      m = 0; wide = 0; top = 0
      for (k = 1; k <= row; k++) if (col[k] == c && err[k] > 1e-10 * scale[c]) { x = bars[k] / err[k]; m++; ratio[m] = x; if (x > top) top = x; if (x > 10) wide++ }
      # Median by insertion sort (a few dozen points).
      for (i = 2; i <= m; i++) { x = ratio[i]; for (j = i - 1; j >= 1 && ratio[j] > x; j--) ratio[j + 1] = ratio[j]; ratio[j + 1] = x }
      med = (m == 0) ? 0 : (m % 2 ? ratio[(m + 1) / 2] : (ratio[m / 2] + ratio[m / 2 + 1]) / 2)
      printf "%-7s %3d/%-3d %10.2e %10.2e %9.3f %6d %8.1f %8.1f %6d\n", name[c], ok[c], n[c], maxe[c], maxb[c], worst[c], m, top, med, wide
    }
  }' "$dir/truth_1600/${lower}_probes.csv" "$dir/truth_3200/${lower}_probes.csv" "$dir/truth_6400/${lower}_probes.csv" "$dir/reference/${lower}_probes.csv"
