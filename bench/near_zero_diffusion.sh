#!/bin/sh
# IDA against CVODE as the matrix modulus goes to zero: the paper's FIB load-unload scene (figure 6b,
# 400 cells, rtol 1e-6, atol 1e-8) at E_m from 2.8e-2 down to 1e-12 GPa, steps and wall seconds of each
# method from the run summary lines.
# Usage: bench/near_zero_diffusion.sh   (after cargo build --release; writes into a temporary folder)
set -e
cd "$(dirname "$0")/.."
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
echo "| E_m (GPa) | IDA steps | IDA s | IDA unloading steps | CVODE steps | CVODE s | CVODE unloading steps |"
echo "|---:|---:|---:|---:|---:|---:|---:|"
for em in 2.8e-2 2.8e-6 2.8e-10 1e-11 3e-12 1e-12; do
  sed -e "s/^E_m = .*/E_m = $em/" -e 's/^atol = .*/atol = 1e-8/' -e 's/^models = .*/models = ["FIB"]/' \
    scenarios/fig6b_load_unload_long.toml > "$dir/em.toml"
  row="| $em"
  for method in ida cvode; do
    row="$row $(./target/release/tendon run "$dir/em.toml" --method $method --out "$dir/out_$method" --force |
      awk '/^FIB/ { steps = $4; s = $(NF - 1) } /phase t = 3\.\./ { unload = $5 } END { printf "| %s | %s | %s", steps, s, unload }')"
  done
  echo "$row |"
done
