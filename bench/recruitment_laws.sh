#!/bin/sh
# The recruitment laws compared on the paper's load-unload scene (t1 = 3, t2 = 21, 200 cells): the taut
# area fraction at Z = 1 against time for every scenarios/recruitment/ scene, and R_c(1, 21), as a
# Markdown table (README, *Recruitment laws*).
# Usage: bench/recruitment_laws.sh   (after cargo build --release; writes into a temporary folder)
set -e
cd "$(dirname "$0")/.."
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
times="1 3 4 6 10 15 21"
printf "| scene |"; for t in $times; do printf " t = %s |" "$t"; done; echo " R_c(1, 21) |"
printf "|---|"; for t in $times; do printf -- "---:|"; done; echo "---:|"
for f in scenarios/recruitment/*.toml; do
  name=$(basename "$f" .toml)
  [ "$name" = laws ] && continue
  ./target/release/tendon run "$f" --out "$dir/$name" > /dev/null
  awk -F, -v times="$times" -v name="$name" '
    NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
    $col["Z"] == 1 { taut[$col["t"] + 0] = $col["taut_area_fraction"]; rc[$col["t"] + 0] = $col["R_c"] }
    END {
      n = split(times, ts, " "); row = "| " name " |"
      for (k = 1; k <= n; k++) row = row ((ts[k] in taut) ? sprintf(" %.4f |", taut[ts[k]]) : " - |")
      print row sprintf(" %.4f |", rc[21])
    }' "$dir/$name/fib_probes.csv"
done
