#!/bin/sh
# Fewer steps at the same error? The figure 6b scene (FIB and NH, 400 cells) with one solver setting
# changed at a time, at rtol 1e-5 ... 1e-8: error weights (atol as a multiple of rtol x phi_ss, the
# problem's own porosity scale: phi_ss = 0.060 FIB, 0.024 NH; the default atol = 1e-3 rtol is 0.017 and
# 0.042 rtol phi_ss), IDA's Jacobian age (delta_cj), CVODE's (jacobian_every) and the order limit.
# Errors are the time-integration errors (against the same mesh at rtol 1e-10, atol 1e-13) of phi
# at Z = 0.5 and 1 at the end of loading (t = 3) and early in unloading (t = 4), and of R_c(1, 21);
# then, for each variant, its steps and errors over the default's at the same rtol, and whether it
# dominates (no more steps, no larger error, at every rtol and for both models).
# Usage: bench/step_study.sh [CELLS]   (after cargo build --release; about a minute)
set -e
cd "$(dirname "$0")/.."
cells=${1:-400}
dir=${TMPDIR:-/tmp}/tendon_step_study
mkdir -p "$dir"
tendon=./target/release/tendon
# The scene: probes at the phase ends only, no figures.
sed -e 's/^times = .*/times = [3.0, 4.0, 21.0]/' -e 's/^probes = .*/probes = [0.5, 1.0]/' \
    -e 's/^probe_fields = .*/probe_fields = ["phi", "R_c"]/' -e 's/^averages = .*/averages = false/' \
    -e '/^\[plot\]/,$d' scenarios/fig6b_load_unload_long.toml > "$dir/base.toml"
# variant name, then extra [solver] lines ("|" separates lines); "atol=K" sets atol = K rtol phi_ss.
variants='ida default|
ida atol=0.001|
ida atol=0.1|
ida atol=1|
ida delta_cj=0.001|delta_cj = 0.001
ida delta_cj=0.05|delta_cj = 0.05
ida delta_cj=0.25|delta_cj = 0.25
ida max_order=3|max_order = 3
ida max_order=4|max_order = 4
cvode default|method = "cvode"
cvode atol=0.1|method = "cvode"
cvode jacobian_every=1|method = "cvode"|jacobian_every = 1
cvode jacobian_every=10|method = "cvode"|jacobian_every = 10
cvode jacobian_every=51|method = "cvode"|jacobian_every = 51
cvode max_order=4|method = "cvode"|max_order = 4'
scene() { # $1 = extra [solver] lines
  printf '%s\n' "$1" | tr '|' '\n' > "$dir/extra"
  sed "/^\[solver\]/r $dir/extra" "$dir/base.toml"
}
scene "" > "$dir/ref.toml"
$tendon run "$dir/ref.toml" --cells "$cells" --rtol 1e-10 --atol 1e-13 --out "$dir/ref" --force > /dev/null
echo "figure 6b, $cells cells; errors: time-integration, max over Z = 0.5, 1 (phi) at t = 3 (load) and t = 4 (unload)"
printf '%-23s %-5s %6s %6s %6s %5s %8s %10s %10s %10s\n' variant model rtol steps res jac wall_s "phi t=3" "phi t=4" "R_c(1,21)"
: > "$dir/rows"
printf '%s\n' "$variants" | while IFS='|' read -r name rest; do
  method=${name%% *}; label=${name#* }
  for rtol in 1e-5 1e-6 1e-7 1e-8; do
    scene "$rest" | sed '/^atol = /d' > "$dir/v.toml"
    for model in FIB NH; do
      phi_ss=$([ $model = FIB ] && echo 0.059944 || echo 0.024028)
      case "$label" in
        atol=*) atol=$(awk -v k="${label#atol=}" -v r="$rtol" -v p="$phi_ss" 'BEGIN { printf "%.3g", k * r * p }') ;;
        *) atol=$(awk -v r="$rtol" 'BEGIN { printf "%.3g", r * 1e-3 }') ;;
      esac
      fields=$([ $model = FIB ] && echo '"phi", "R_c"' || echo '"phi"')
      sed -e "s/^models = .*/models = [\"$model\"]/" -e "s/^probe_fields = .*/probe_fields = [$fields]/" "$dir/v.toml" > "$dir/m.toml"
      $tendon run "$dir/m.toml" --cells "$cells" --rtol "$rtol" --atol "$atol" --out "$dir/run" --force > "$dir/log"
      prefix=$(echo $model | tr A-Z a-z)
      awk -F, -v name="$method $label" -v model=$model -v rtol=$rtol -v logf="$dir/log" '
        FNR == 1 { file++; next }
        file == 1 { ref[$1 "," $2] = $3; rc[$1 "," $2] = $4; next }
        {
          k = $1 "," $2; e = $3 - ref[k]; if (e < 0) e = -e
          if ($1 + 0 == 3 && e > e3) e3 = e
          if ($1 + 0 == 4 && e > e4) e4 = e
          if ($1 + 0 == 21 && $2 + 0 == 1 && model == "FIB") { r = $4 - rc[k]; if (r < 0) r = -r; erc = sprintf("%10.2e", r) }
        }
        END {
          getline line < logf; split(line, w, /[ ,]+/)
          # "FIB 400 cells: S steps, R residual evals, J Jacobian evals, L linear setups, T s"
          printf "%-23s %-5s %6s %6s %6s %5s %8s %10.2e %10.2e %10s\n", name, model, rtol, w[4], w[6], w[9], w[15], e3, e4, (erc == "" ? "-" : erc)
        }' "$dir/ref/${prefix}_probes.csv" "$dir/run/${prefix}_probes.csv" | tee -a "$dir/rows"
    done
  done
done
# Against the default of the same method at the same rtol: ranges over rtol and both models.
echo
printf '%-23s %13s %13s %13s %13s  %s\n' variant "steps" "err phi t=3" "err phi t=4" "err R_c" verdict
sed 's/^\(ida\|cvode\) /\1_/' "$dir/rows" | awk '
  function lo(a, b) { return (a == "" || b < a) ? b : a }
  function hi(a, b) { return (a == "" || b > a) ? b : a }
  # Errors below 1e-12 (NH relaxed to zero) are round-off: compared as equal.
  function ratio(x, y) { return (x < 1e-12 && y < 1e-12) ? 1 : (y > 0 ? x / y : 1e9) }
  {
    # $1 method_variant, $2 model, $3 rtol, $4 steps, $8 phi t=3, $9 phi t=4, $10 R_c(1,21)
    split($1, m, "_"); key = m[1] SUBSEP $2 SUBSEP $3
    if (m[2] == "default") { steps[key] = $4; e3[key] = $8; e4[key] = $9; rc[key] = $10; next }
    v = $1; if (!(v in seen)) { seen[v] = 1; list[++n] = v; bad[v] = 0 }
    r = ratio($4, steps[key]); slo[v] = lo(slo[v], r); shi[v] = hi(shi[v], r)
    a = ratio($8, e3[key]); alo[v] = lo(alo[v], a); ahi[v] = hi(ahi[v], a)
    b = ratio($9, e4[key]); blo[v] = lo(blo[v], b); bhi[v] = hi(bhi[v], b)
    c = 1; if ($10 != "-") { c = ratio($10, rc[key]); clo[v] = lo(clo[v], c); chi[v] = hi(chi[v], c) }
    if (r > 1 || a > 1 || b > 1 || c > 1) bad[v] = 1
  }
  END {
    for (i = 1; i <= n; i++) {
      v = list[i]; name = v; sub(/_/, " ", name)
      printf "%-23s %5.2f-%-7.2f %5.2f-%-7.2f %5.2f-%-7.2f %5.2f-%-7.2f  %s\n", name, slo[v], shi[v], alo[v], ahi[v], blo[v], bhi[v], clo[v], chi[v], bad[v] ? "does not dominate" : "dominates"
    }
  }'
echo "command: bench/step_study.sh $cells"
