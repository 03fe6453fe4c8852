#!/usr/bin/env bash
# What forward sensitivities cost: the paper's load-unload (scenarios/fig6b_load_unload_long.toml,
# FIB and NH) plain and with 1, 2 and 3 sensitivities (material.E_f, material.theta_0, load.s_star),
# at 200 and 400 cells (CELLS="..." for others), both methods. Each cell is the median over REPEAT
# runs of the wall seconds summed over both models; "x" is against the plain run of the same row, and
# the goal line is 1 + 0.6 N_p. The last columns are FIB's steps plain and with 1 sensitivity.
# ERROR_CONTROL=false runs the sensitivities outside the error test.
# Usage: bench/sensitivity_cost.sh [TENDON] [REPEAT]   (after cargo build --release)
set -euo pipefail
cd "$(dirname "$0")/.."
tendon=${1:-target/release/tendon}
repeat=${2:-3}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT

base=scenarios/fig6b_load_unload_long.toml
parameters=('' '"material.E_f"' '"material.E_f", "material.theta_0"'
  '"material.E_f", "material.theta_0", "load.s_star"')
for k in 0 1 2 3; do
  if [ "$k" -eq 0 ]; then
    cp "$base" "$dir/s$k.toml"
  else
    sed -e "s/^\[output\]/[output]\nsensitivities = [${parameters[$k]}]/" \
      -e "s/^\[solver\]/[solver]\nsensitivity_error_control = ${ERROR_CONTROL:-true}/" "$base" > "$dir/s$k.toml"
  fi
done

# One run's "wall seconds (both models) FIB-steps".
run_once() { # $1 = scene, $2 = cells, $3 = method
  "$tendon" run "$1" --cells "$2" --method "$3" --out "$dir/out" --force |
    awk '/^(FIB|NH) / { wall += $(NF - 1) } /^FIB / { steps = $4 } END { print wall, steps }'
}
median_of() {
  for _ in $(seq "$repeat"); do run_once "$@"; done | sort -g | awk -v m=$(( (repeat + 1) / 2 )) 'NR == m'
}

echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
echo "| cells | method | plain s | 1 | 2 | 3 | FIB steps, plain -> 1 |"
echo "|---:|---|---:|---:|---:|---:|---|"
for cells in ${CELLS:-200 400}; do
  for method in cvode ida; do
    for k in 0 1 2 3; do median_of "$dir/s$k.toml" "$cells" "$method"; done |
      awk -v cells="$cells" -v method="$method" '
        { wall[NR] = $1; steps[NR] = $2 }
        END { printf "| %s | %s | %.3f | %.3f (%.2fx) | %.3f (%.2fx) | %.3f (%.2fx) | %s -> %s |\n", cells, method,
              wall[1], wall[2], wall[2] / wall[1], wall[3], wall[3] / wall[1], wall[4], wall[4] / wall[1],
              steps[1], steps[2] }'
  done
done
echo "goal: 1.6x, 2.2x, 2.8x"
