#!/bin/sh
# Redraws docs/figures/ from the shipped scenarios with the tool itself (run from the repository
# root after `cargo build --release`; about half a minute). tests/it/gallery.rs checks the result.
set -eu
tendon=${TENDON:-target/release/tendon}
tmp=${TMPDIR:-/tmp}/tendon-gallery
mkdir -p docs/figures "$tmp"
# scenario  figure file(s)
while read -r scenario files; do
    "$tendon" run "scenarios/$scenario.toml" --out "$tmp/$scenario" --force --plot --format svg >/dev/null
    for f in $files; do cp "$tmp/$scenario/figures/$f.svg" "docs/figures/$scenario-$f.svg"; done
done <<LIST
fig3_loading_profiles profiles
fig3_loading_profiles_nu0 profiles
fig4a_approach_to_steady_state relative_porosity
fig5_fibril_ncm_components fib_profiles
fig5_fibril_ncm_components_nu0 fib_profiles
fig6a_load_unload_insets probes
fig6b_unloading_z1 relative_porosity
LIST
for scenario in fig2_stress_laws_nu03 fig2_stress_laws_nu0 fig4b_dstress_vs_phi; do
    "$tendon" laws "scenarios/$scenario.toml" --out "$tmp/$scenario" --plot --format svg >/dev/null
done
cp "$tmp/fig2_stress_laws_nu03/figures/stress_laws.svg" docs/figures/fig2_stress_laws_nu03-stress_laws.svg
cp "$tmp/fig2_stress_laws_nu0/figures/stress_laws.svg" docs/figures/fig2_stress_laws_nu0-stress_laws.svg
cp "$tmp/fig4b_dstress_vs_phi/figures/diffusivity.svg" docs/figures/fig4b_dstress_vs_phi-diffusivity.svg
# Figure 7: one sweep over the three loads, every scene kept, overlaid.
rm -rf "$tmp/fig7_three_loads"
"$tendon" sweep scenarios/sweeps/fig7_three_loads.toml --keep all --plot --format svg --out "$tmp/fig7_three_loads" >/dev/null
for f in hysteresis rc_heatmap_fib relative_porosity; do
    cp "$tmp/fig7_three_loads/figures/$f.svg" "docs/figures/fig7_three_loads-$f.svg"
done
