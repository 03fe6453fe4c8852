#!/usr/bin/env bash
# What a scene kind costs per step: the paper's FIB load-unload scene (figure 6b, t1 = 3, t2 = 21) as
# it is (homogeneous), through the heterogeneous path with profiles that are exactly 1 (gaussian,
# depth 0: the same physics, so the same steps), with the authors' damage at Z = 0.5 (stiffness and
# permeability, depth 0.5, width 0.1), and displacement-controlled (scenarios/displacement/
# stretch_and_return_fib.toml with the same material), at 1,600 and 6,400 cells (CELLS="..." for others), both methods. Each row
# is the median of REPEAT runs by wall time; "per step" is wall seconds over steps and "ratio" is
# against the homogeneous row of the same mesh and method. With BASELINE (another tendon executable,
# e.g. one built from a commit before heterogeneous materials) the homogeneous scene is also run with it.
# Usage: bench/scene_cost.sh [TENDON] [REPEAT] [BASELINE]   (after cargo build --release)
set -euo pipefail
cd "$(dirname "$0")/.."
tendon=${1:-target/release/tendon}
repeat=${2:-5}
baseline=${3:-}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT

base=scenarios/fig6b_load_unload_long.toml
sed -e 's/^models = .*/models = ["FIB"]/' "$base" > "$dir/homogeneous.toml"
with_profiles() { # $1 = depth
  sed -e '/^\[load\]/,$d' "$dir/homogeneous.toml"
  printf '[heterogeneity]\nstiffness = { shape = "gaussian", location = 0.5, depth = %s, width = 0.1 }\n' "$1"
  printf 'permeability = { shape = "gaussian", location = 0.5, depth = %s, width = 0.1 }\n\n' "$1"
  sed -n -e '/^\[load\]/,$p' "$dir/homogeneous.toml"
}
with_profiles 0.0 > "$dir/identity_profiles.toml"
with_profiles 0.5 > "$dir/damaged.toml"
{
  sed -e '/^\[load\]/,$d' "$dir/homogeneous.toml"
  sed -n -e '/^\[load\]/,/^\[output\]/p' scenarios/displacement/stretch_and_return_fib.toml | sed '$d'
  printf '[mesh]\ncells = 400\n\n[solver]\nrtol = 1e-6\natol = 1e-9\n\n[output]\ntimes = [0.0, 12.0]\nboundary = true\n'
} > "$dir/displacement.toml"

# One run's "steps seconds" from its summary line.
run_once() { # $1 = executable, $2 = scene, $3 = cells, $4 = method
  "$1" run "$2" --cells "$3" --method "$4" --out "$dir/out" --force |
    awk '/^FIB/ { print $4, $(NF - 1) }'
}
median_of() {
  for _ in $(seq "$repeat"); do run_once "$@"; done | sort -k2 -g | awk -v m=$(( (repeat + 1) / 2 )) 'NR == m'
}

echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
echo "| cells | method | scene | steps | wall s | per step (us) | ratio |"
echo "|---:|---|---|---:|---:|---:|---:|"
for cells in ${CELLS:-1600 6400}; do
  for method in ida cvode; do
    {
      echo "homogeneous $(median_of "$tendon" "$dir/homogeneous.toml" "$cells" "$method")"
      if [ -n "$baseline" ]; then
        echo "homogeneous-baseline $(median_of "$baseline" "$dir/homogeneous.toml" "$cells" "$method")"
      fi
      for scene in identity_profiles damaged displacement; do
        echo "$scene $(median_of "$tendon" "$dir/$scene.toml" "$cells" "$method")"
      done
    } | awk -v cells="$cells" -v method="$method" '
      { per = 1e6 * $3 / $2; if (NR == 1) first = per
        printf "| %s | %s | %s | %s | %s | %.1f | %.2f |\n", cells, method, $1, $2, $3, per, per / first }'
  done
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "command: bench/scene_cost.sh $tendon $repeat $baseline"
