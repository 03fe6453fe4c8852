#!/usr/bin/env bash
# The comparison a user meets: whole processes, start-up and output included. `tendon run` of the
# figure 6b load-unload (FIB only, its outputs as shipped) against the C CVODE-band program on
# Debian's SUNDIALS (bench/peers/cvode_band.c, the same discretisation, which writes only its final
# profile), on the same rtol grid (atol = 1e-3 rtol), at each mesh. Each time is the median over
# REPEAT runs of the process's wall time; beside it the solve's own time (tendon's run.json
# wall_seconds, the C program's wall_s). The error is |R_c(1, 21) - the continuum value|, the latter
# from `tendon run --reference --cells 1600 --rtol 1e-10`. Then per mesh the ratio at the target
# error, interpolated in log-log along each curve, and between the cheapest runs within it, by the
# whole process and by the solve alone.
# Usage: bench/whole_process.sh [TENDON] [REPEAT]   (CELLS="400 1600", RTOLS="1e-4 ... 1e-8", TARGET=1e-6)
set -euo pipefail
cd "$(dirname "$0")/.."
tendon=${1:-target/dist/tendon}
repeat=${2:-3}
cells_list=${CELLS:-400 1600}
rtols=${RTOLS:-1e-4 1e-5 1e-6 1e-7 1e-8}
target=${TARGET:-1e-6}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
make -s -C bench/peers cvode_band >/dev/null
peer=bench/peers/cvode_band

sed 's/^models = .*/models = ["FIB"]/' scenarios/fig6b_load_unload_long.toml > "$dir/fib.toml"
"$tendon" run "$dir/fib.toml" --reference --cells 1600 --rtol 1e-10 --atol 1e-13 --out "$dir/reference" > /dev/null
# fib_probes.csv of a reference run: t, Z, then (value, bar) per column; R_c and its bar are the last two.
read -r continuum bar < <(awk -F, '$1 == 21 && $2 == 1 { print $(NF - 1), $NF }' "$dir/reference/fib_probes.csv")
echo "continuum R_c(1, 21) = $continuum +- $bar (tendon run --reference --cells 1600 --rtol 1e-10 --atol 1e-13)"

now() { date +%s.%N; }
median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

rows=$dir/rows
: > "$rows"
for n in $cells_list; do
  for rtol in $rtols; do
    atol=$(awk -v r="$rtol" 'BEGIN { printf "%g", r * 1e-3 }')
    for solver in tendon C; do
      : > "$dir/process"
      : > "$dir/solve"
      for _ in $(seq "$repeat"); do
        start=$(now)
        if [ "$solver" = tendon ]; then
          "$tendon" run "$dir/fib.toml" --cells "$n" --rtol "$rtol" --atol "$atol" --out "$dir/run" --force > /dev/null
        else
          "$peer" "$n" "$rtol" "$atol" "$dir/peer.csv" > "$dir/peer.log"
        fi
        end=$(now)
        awk -v a="$start" -v b="$end" 'BEGIN { print b - a }' >> "$dir/process"
        if [ "$solver" = tendon ]; then
          python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["models"][0]["wall_seconds"])' \
            "$dir/run/run.json" >> "$dir/solve"
          value=$(awk -F, '$1 == 21 && $2 == 1 { print $NF }' "$dir/run/fib_probes.csv")
        else
          sed -n 's/.*wall_s=\([^ ]*\).*/\1/p' "$dir/peer.log" >> "$dir/solve"
          value=$(sed -n 's/.*rc1=\([^ ]*\).*/\1/p' "$dir/peer.log")
        fi
      done
      error=$(awk -v v="$value" -v c="$continuum" 'BEGIN { e = v - c; if (e < 0) e = -e; printf "%.3e", e }')
      echo "$solver $n $rtol $(median < "$dir/process") $(median < "$dir/solve") $error" >> "$rows"
    done
  done
done

printf '%-7s %6s %7s %11s %9s %11s\n' solver cells rtol "process s" "solve s" "error R_c"
awk '{ printf "%-7s %6d %7s %11.4f %9.4f %11s\n", $1, $2, $3, $4, $5, $6 }' "$rows"
echo
# Per mesh and clock (4 = whole process, 5 = solve): the time at the target error interpolated in
# log-log between the runs that bracket its last crossing, and the cheapest run within it; the ratio C / tendon.
awk -v target="$target" '
  { key = $1 " " $2; n[key]++; t[key, n[key]] = $4; s[key, n[key]] = $5; e[key, n[key]] = $6; r[key, n[key]] = $3; mesh[$2] = 1 }
  function at_target(key, clock,   i, best, x0, x1, y0, y1) {
    best = -1
    # The last crossing (rows go from the loosest rtol to the tightest): a loose run that lands
    # within the target by a cancellation of errors does not count.
    for (i = n[key] - 1; i >= 1; i--) {
      if (e[key, i] > target && e[key, i + 1] <= target && e[key, i + 1] > 0) {
        x0 = log(e[key, i]); x1 = log(e[key, i + 1])
        y0 = log(clock == 4 ? t[key, i] : s[key, i]); y1 = log(clock == 4 ? t[key, i + 1] : s[key, i + 1])
        best = exp(y0 + (y1 - y0) * (log(target) - x0) / (x1 - x0))
        break
      }
    }
    return best
  }
  function cheapest(key, clock,   i, best, v) {
    best = -1
    for (i = 1; i <= n[key]; i++) if (e[key, i] <= target) {
      v = clock == 4 ? t[key, i] : s[key, i]
      if (best < 0 || v < best) { best = v; rt[key, clock] = r[key, i] }
    }
    return best
  }
  END {
    for (m in mesh) for (clock = 4; clock <= 5; clock++) {
      name = clock == 4 ? "whole process" : "solve alone"
      a = at_target("tendon " m, clock); b = at_target("C " m, clock)
      ca = cheapest("tendon " m, clock); cb = cheapest("C " m, clock)
      printf "%d cells, error %g in R_c(1, 21), %s: ", m, target, name
      if (a > 0 && b > 0) printf "interpolated tendon %.4f s, C %.4f s (%.1fx)", a, b, b / a; else printf "interpolated: not bracketed"
      if (ca > 0 && cb > 0) printf "; cheapest within it tendon %.4f s (rtol %s), C %.4f s (rtol %s) (%.1fx)\n", ca, rt["tendon " m, clock], cb, rt["C " m, clock], cb / ca
      else printf "; cheapest: none within it\n"
    }
  }' "$rows" | sort -s -n -k1,1
