#!/usr/bin/env bash
# Sweep benchmark: the same 200-scene, 100-cell sweep (bench/sweep_100_cells.toml) with --jobs 1 and
# --jobs 2, each into a fresh folder, median of REPEAT runs (default 3); prints the speed-up and the
# per-scene costs that are not the solve. Usage: bench/sweep_speedup.sh [TENDON] [REPEAT]
set -euo pipefail
cd "$(dirname "$0")/.."
tendon=${1:-target/release/tendon}
repeat=${2:-3}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
printf '%-5s %8s %8s %9s %12s %10s %10s %12s %12s\n' jobs scenes "wall s" speed-up "validate ms" "setup ms" "solve ms" "metrics ms" "overhead ms"
for jobs in 1 2; do
  runs=()
  for k in $(seq "$repeat"); do
    rm -rf "$out/$jobs"
    runs+=("$("$tendon" sweep bench/sweep_100_cells.toml --out "$out/$jobs" --jobs "$jobs" | tr '\n' ' ')")
  done
  # Median by wall time.
  line=$(printf '%s\n' "${runs[@]}" | awk '{ for (i = 1; i <= NF; i++) if ($i == "s" && $(i+1) == "on") print $(i-1), $0 }' | sort -g | awk -v m=$(( (repeat + 1) / 2 )) 'NR == m { $1 = ""; print }')
  echo "$line" | awk -v jobs="$jobs" '
    { for (i = 1; i <= NF; i++) {
        if ($i == "scenes:") n = $(i-1)
        if ($i == "s" && $(i+1) == "on") wall = $(i-1)
        if ($i == "validate") v = $(i+1)
        if ($i == "up") s = $(i+1)
        if ($i == "solve") so = $(i+1)
        if ($i == "file") m = $(i+1)
      } }
    END {
      if (jobs == 1) { print wall > "/dev/stderr" }
      # Overhead: everything a scene costs besides its solve (validate, set up, metrics and result file).
      printf "%-5s %8s %8s %9s %12s %10s %10s %12s %12.3f\n", jobs, n, wall, "-", v, s, so, m, v + s + m
    }' 2> "$out/wall1.$jobs"
done | awk -v dir="$out" 'NR == 1 { w1 = $3 } { if (NR == 2) $4 = sprintf("%.2fx", w1 / $3); printf "%-5s %8s %8s %9s %12s %10s %10s %12s %12s\n", $1, $2, $3, $4, $5, $6, $7, $8, $9 }'
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
