#!/usr/bin/env bash
# Sweep benchmark: the same 200-scene, 100-cell sweep (bench/sweep_100_cells.toml) with --jobs 1 and
# --jobs 2, each into a fresh folder, the median of REPEAT runs (default 3) by wall time; prints the
# speed-up and what a scene costs besides its solve (from the sweep's own summary lines).
# Usage: bench/sweep_speedup.sh [TENDON] [REPEAT]
set -euo pipefail
cd "$(dirname "$0")/.."
tendon=${1:-target/release/tendon}
repeat=${2:-3}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
for jobs in 1 2; do
  for k in $(seq "$repeat"); do
    rm -rf "$out/run"
    "$tendon" sweep bench/sweep_100_cells.toml --out "$out/run" --jobs "$jobs" | tr '\n' ' '
    echo
  done | awk -v jobs="$jobs" '
    { for (i = 1; i <= NF; i++) {
        if ($i == "scenes:") n = $(i-1)
        if ($i == "s" && $(i+1) == "on") wall = $(i-1)
        if ($i == "validate") v = $(i+1)
        if ($i == "free") s = $(i+1)
        if ($i == "solve") so = $(i+1)
        if ($i == "metrics") m = $(i+1)
        if ($i == "file") f = $(i+1)
      }
      print wall, jobs, n, v, s, so, m, f }' | sort -g | awk -v m=$(( (repeat + 1) / 2 )) 'NR == m'
done | awk '
  BEGIN { printf "%-5s %7s %8s %9s %12s %14s %9s %11s %15s %12s\n", "jobs", "scenes", "wall s", "speed-up", "validate ms", "set up+free ms", "solve ms", "metrics ms", "result file ms", "overhead ms" }
  { if (NR == 1) w1 = $1
    up = NR == 1 ? "-" : sprintf("%.2fx", w1 / $1)
    # Overhead: what a scene costs besides its solve.
    printf "%-5s %7s %8s %9s %12s %14s %9s %11s %15s %12.3f\n", $2, $3, $1, up, $4, $5, $6, $7, $8, $4 + $5 + $7 + $8 }'
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
