//! The gallery's figures (docs/gallery.md), re-drawn from the shipped scenarios and checked as the
//! paper draws them: their panels, lines and axis ranges, read from the plotted data (not pixels),
//! against the paper's captions and closed-form values. Runs use coarse meshes where the checks do
//! not depend on the mesh; each gallery file must exist and carry the panel titles drawn here.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;
use tendon::plot::{summarise, FigureSummary, PanelSummary};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The load s* = 0.069 GPa over E_f = 2.8 GPa.
const S_STAR: f64 = 0.069 / 2.8;

fn scratch(name: &str) -> PathBuf {
    common::scratch("gallery", name)
}

use common::tendon_ok as tendon;

/// Runs a shipped scenario (on `cells` cells) and returns its folder.
fn run(scenario: &str, cells: &str) -> PathBuf {
    let out = scratch(scenario);
    let file = format!("{ROOT}/scenarios/{scenario}.toml");
    tendon(&["run", &file, "--out", out.to_str().unwrap(), "--cells", cells]);
    out
}

fn laws(scenario: &str) -> PathBuf {
    let out = scratch(scenario);
    tendon(&["laws", &format!("{ROOT}/scenarios/{scenario}.toml"), "--out", out.to_str().unwrap()]);
    out
}

/// The figures the scenario's `[plot]` names, with the options it recorded in run.json (a laws
/// folder has none: the scene's options are read from the scenario file).
fn figures(dir: &Path, scenario: &str) -> Vec<FigureSummary> {
    let text = std::fs::read_to_string(format!("{ROOT}/scenarios/{scenario}.toml")).unwrap();
    let scenario = tendon::scenario::Scenario::from_toml(&text, scenario, scenario, &Default::default()).unwrap();
    summarise(&[dir.to_path_buf()], Some(scenario.plot().figures()), Some(scenario.plot())).unwrap()
}

fn figure<'a>(all: &'a [FigureSummary], stem: &str) -> &'a FigureSummary {
    all.iter().find(|f| f.stem == stem).unwrap_or_else(|| panic!("no {stem} in {:?}", stems(all)))
}

fn stems(all: &[FigureSummary]) -> Vec<&str> {
    all.iter().map(|f| f.stem.as_str()).collect()
}

fn titles(f: &FigureSummary) -> Vec<&str> {
    f.panels.iter().map(|p| p.title.as_str()).collect()
}

/// The largest value of the lines, from an axis padded by 5% of the data's span on each side.
fn data_top(p: &PanelSummary) -> f64 {
    p.y_range.1 - 0.05 * (p.y_range.1 - p.y_range.0) / 1.1
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs()
}

/// The gallery file drawn from `scenario` exists and shows the panels drawn here.
fn in_gallery(scenario: &str, f: &FigureSummary) {
    let path = format!("{ROOT}/docs/figures/{scenario}-{}.svg", f.stem);
    let svg = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e} (run docs/gallery.sh)"));
    for t in titles(f) {
        assert!(svg.contains(t), "{path} lacks the panel \"{t}\": redraw it with docs/gallery.sh");
    }
}

/// The NH law at J = 1 + phi (docs/model.md), E = E_T over E_f.
fn nh_stress(phi: f64, e: f64, nu: f64) -> f64 {
    let (c1, d1, j) = (e / (4.0 * (1.0 + nu)), e / (6.0 * (1.0 - 2.0 * nu)), 1.0 + phi);
    2.0 * c1 * (j - 1.0 / j) + 2.0 * d1 * (j - 1.0)
}

/// The FIB law of docs/model.md at the paper's base parameters (c_f = 0.64, theta_0 = 0.29, E_m = 0.01 E_f).
fn fib_stress(phi: f64, nu: f64) -> f64 {
    let (c_f, theta, j) = (0.64, 0.29f64, 1.0 + phi);
    let s_m = (1.0 - c_f) * nh_stress(phi, 0.01, nu);
    let sin2 = theta.sin().powi(2);
    let s_f = if j < 1.0 {
        0.0
    } else if j < 1.0 / theta.cos() {
        c_f * (2.0 * j - 3.0 + j.powi(-2)) / (3.0 * sin2)
    } else {
        c_f * (2.0 * (1.0 - theta.cos().powi(3)) / (3.0 * sin2) * j - 1.0)
    };
    s_m + s_f
}

/// The porosity where a rising law reaches s* (bisection).
fn steady(law: impl Fn(f64) -> f64) -> f64 {
    steady_at(law, S_STAR)
}

/// The porosity where a rising law reaches `s_star` (bisection).
fn steady_at(law: impl Fn(f64) -> f64, s_star: f64) -> f64 {
    let (mut a, mut b) = (0.0, 0.5);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if law(m) < s_star {
            a = m
        } else {
            b = m
        }
    }
    0.5 * (a + b)
}

/// Figure 3: stress, porosity, displacement, pressure, and the flux of FIB (e) and NH (f) apart,
/// at ten times, the flux without t = 0. The porosity at the muscle end is phi_ss from the first
/// output on (the boundary condition), whatever the mesh.
#[test]
fn figure_3_at_both_poisson_ratios() {
    // The paper's numbers (docs/model.md): 0.05994 for FIB, NH 0.02403 at nu = 0.3 and 0.02902 at nu = 0.
    let nh = |nu: f64| steady(|p| nh_stress(p, 0.64 + 0.36 * 0.01, nu));
    assert!(
        close(nh(0.3), 0.024028, 1e-4)
            && close(nh(0.0), 0.02902, 1e-3)
            && close(steady(|p| fib_stress(p, 0.3)), 0.059944, 1e-4)
    );
    for (scenario, nu) in [("fig3_loading_profiles", 0.3), ("fig3_loading_profiles_nu0", 0.0)] {
        let (phi_fib, phi_nh) = (steady(|p| fib_stress(p, nu)), nh(nu));
        let dir = run(scenario, "40");
        let all = figures(&dir, scenario);
        let f = figure(&all, "profiles");
        let t = titles(f);
        assert_eq!(t.len(), 6, "{t:?}");
        for (p, (letter, word)) in t.iter().zip([
            ("(a)", "stress"),
            ("(b)", "porosity"),
            ("(c)", "displacement"),
            ("(d)", "pressure"),
            ("(e)", "flux, FIB"),
            ("(f)", "flux, NH"),
        ]) {
            assert!(p.starts_with(letter) && p.contains(word), "{p}");
        }
        let series = |i: usize| f.panels[i].series.len();
        assert_eq!((series(0), series(4), series(5)), (20, 9, 9), "two models at ten times; the flux from t > 0");
        assert!(close(data_top(&f.panels[1]), phi_fib, 1e-6), "{:?}", f.panels[1].y_range);
        let nh = figure(&all, "nh_profiles");
        assert!(close(data_top(&nh.panels[1]), phi_nh, 1e-6), "{scenario}: {:?}", nh.panels[1].y_range);
        assert_eq!(f.panels[0].x_range, (0.0, 1.0));
        in_gallery(scenario, f);
    }
}

/// Figure 5: fibril (solid) and NCM (dashed) stress in one panel, strain in another, and R_c.
#[test]
fn figure_5_overlays_fibril_and_ncm() {
    for scenario in ["fig5_fibril_ncm_components", "fig5_fibril_ncm_components_nu0"] {
        let dir = run(scenario, "40");
        let all = figures(&dir, scenario);
        let f = figure(&all, "fib_profiles");
        let t = titles(f);
        assert_eq!(t.len(), 3, "{t:?}");
        assert!(t[0].contains("s_f") && t[0].contains("s_m") && t[1].contains("e_f") && t[1].contains("e_m"), "{t:?}");
        assert_eq!((f.panels[0].series.len(), f.panels[2].series.len()), (20, 10));
        let legend: Vec<&str> = f.legend.iter().map(|l| l.0.as_str()).collect();
        assert!(legend.contains(&"fibril") && legend.contains(&"NCM"), "{legend:?}");
        // R_c runs from 0 (crimped) to 1 (taut).
        assert!(close(data_top(&f.panels[2]), 1.0, 1e-9), "{:?}", f.panels[2].y_range);
        in_gallery(scenario, f);
    }
}

/// Figure 2: theta_0 (and c_f) varied beside E_m varied, in GPa; panel (a)'s top is the NH law at
/// phi = 0.08 (the stiffest there), in GPa (E_f = 2.8 GPa, E_T = 0.64 + 0.36 * 0.01 E_f).
#[test]
fn figure_2_in_two_panels_and_gpa() {
    for (scenario, nu) in [("fig2_stress_laws_nu03", 0.3), ("fig2_stress_laws_nu0", 0.0)] {
        let dir = laws(scenario);
        let all = figures(&dir, scenario);
        let f = figure(&all, "stress_laws");
        assert_eq!(f.panels.len(), 2);
        assert!(f.panels.iter().all(|p| p.y_label.contains("GPa")), "{:?}", f.panels[0].y_label);
        let top = 2.8 * nh_stress(0.08, 0.64 + 0.36 * 0.01, nu);
        assert!(close(f.panels[0].y_range.1 / 1.04, top, 1e-9), "{} vs {top}", f.panels[0].y_range.1);
        // Five laws per panel, plus each distinct phi_c once (two lines at a stress, one at a strain).
        assert_eq!(f.panels[0].series.len(), 5 + 2 * 3, "three distinct theta_0 in (a)");
        assert_eq!(f.panels[1].series.len(), 5 + 2, "one theta_0 in (b), marked once");
        in_gallery(scenario, f);
    }
}

/// Figure 4b: the phi_c swatch has the colour of the dashed line it names.
#[test]
fn figure_4b_legend_glyphs_match_the_lines() {
    let dir = laws("fig4b_dstress_vs_phi");
    let all = figures(&dir, "fig4b_dstress_vs_phi");
    let f = figure(&all, "diffusivity");
    let swatch = f.legend.iter().find(|l| l.0.starts_with("φ_c")).and_then(|l| l.1.clone()).unwrap();
    assert!(f.panels[0].series.iter().any(|s| s.0 == swatch), "{swatch} is not a line's colour");
    for (label, colour) in &f.legend {
        let colour = colour.as_ref().unwrap();
        assert!(f.panels[0].series.iter().any(|s| &s.0 == colour), "{label}: {colour}");
    }
    in_gallery("fig4b_dstress_vs_phi", f);
    let dir = run("fig4a_approach_to_steady_state", "40");
    let all = figures(&dir, "fig4a_approach_to_steady_state");
    in_gallery("fig4a_approach_to_steady_state", figure(&all, "relative_porosity"));
}

/// Figure 6a: an inset per panel with NH's loading and mirrored unloading at three positions, over
/// 0 <= t <= t1 = 3.
#[test]
fn figure_6a_has_its_insets() {
    let scenario = "fig6a_load_unload_insets";
    let dir = run(scenario, "40");
    let all = figures(&dir, scenario);
    let f = figure(&all, "probes");
    assert_eq!(f.panels.len(), 2);
    for p in &f.panels {
        let inset = p.inset.as_ref().unwrap_or_else(|| panic!("{}: no inset", p.title));
        assert_eq!(inset.series.len(), 6, "{}", p.title);
        assert_eq!(inset.x_range, (0.0, 3.0));
        // Main panel: FIB and NH at three positions, drawn from the dense times.
        assert_eq!(p.series.len(), 6);
        assert!(p.series.iter().all(|s| s.1 > 300), "{:?}", p.series);
    }
    in_gallery(scenario, f);
}

/// Figure 6b: unloading only (t from 3 to 21) at Z = 1, smooth from dense output although the CSVs
/// keep the scenario's six times.
#[test]
fn figure_6b_unloading_only_from_dense_output() {
    let scenario = "fig6b_unloading_z1";
    let dir = run(scenario, "40");
    let all = figures(&dir, scenario);
    let f = figure(&all, "relative_porosity");
    assert_eq!(f.panels.len(), 2);
    assert!(f.panels.iter().all(|p| p.x_range == (3.0, 21.0)), "{:?}", f.panels[0].x_range);
    let csv = std::fs::read_to_string(dir.join("fib_probes.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 6, "the CSV keeps [output] times");
    // The dense file is part of the result's identity: 401 evenly spaced times over [0, 21] and the
    // switch t1 = 3, which is not among them (3 = 57.14 of the 400 intervals).
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run.json")).unwrap()).unwrap();
    assert_eq!(json["output"]["figure_times"], 402);
    let dense = std::fs::read_to_string(dir.join("fib_probes_dense.csv")).unwrap();
    assert_eq!(dense.lines().count(), 1 + 402);
    // 400 dense intervals over [0, 21], of which those in [3, 21].
    let lines: Vec<usize> = f.panels[1].series.iter().map(|s| s.1).collect();
    assert!(lines.iter().all(|&n| n > 300), "{lines:?}");
    in_gallery(scenario, f);
}

/// Figure 7: one sweep over three loads, kept whole and overlaid; each run named by its s*.
#[test]
fn figure_7_from_one_sweep() {
    let out = scratch("fig7");
    let sweep = format!("{ROOT}/scenarios/sweeps/fig7_three_loads.toml");
    let kept = out.join("sweep");
    tendon(&["sweep", &sweep, "--keep", "all", "--plot", "--format", "svg", "--out", kept.to_str().unwrap()]);
    let all = summarise(std::slice::from_ref(&kept), None, None).unwrap();
    assert_eq!(stems(&all), ["relative_porosity", "hysteresis", "rc_heatmap_fib"]);
    for f in &all {
        assert!(kept.join("figures").join(format!("{}.svg", f.stem)).is_file(), "one command draws {}", f.stem);
    }
    let names = ["s* = 0.0025 E_f", "s* = 0.025 E_f", "s* = 0.25 E_f"];
    let h = figure(&all, "hysteresis");
    assert_eq!(titles(h), ["(a) FIB", "(b) NH"]);
    for n in names {
        assert!(h.legend.iter().any(|l| l.0 == n), "{n} in {:?}", h.legend);
    }
    // Averages start at rest and reach the steady state: both axes span [0, 1] and a little more.
    assert!(h.panels.iter().all(|p| p.x_range.0.abs() < 1e-6 && close(p.x_range.1, 1.03, 1e-3)), "{:?}", h.panels);
    let heat = figure(&all, "rc_heatmap_fib");
    assert_eq!(heat.panels.len(), 3);
    for (p, n) in heat.panels.iter().zip(names) {
        assert!(p.title.ends_with(n), "{}", p.title);
        assert_eq!((p.x_range, p.y_range), ((0.0, 20.0), (0.0, 1.0)));
    }
    let r = figure(&all, "relative_porosity");
    assert_eq!(r.panels.len(), 3, "phi, phi/phi_ss and R_c at Z = 1");
    assert!(r.panels.iter().all(|p| p.x_range == (10.0, 20.0)), "unloading only");
    // The sweep's own [plot] zooms (a) to 0 <= phi <= phi_ss(s* = 0.0025 E_f), as the paper does.
    let (low, high) = r.panels[0].y_range;
    assert!(low == 0.0 && close(high, steady_at(|p| fib_stress(p, 0.3), 0.0025), 3e-3), "{:?}", r.panels[0]);
    // FIB only, one line per load (and the steady-state guide in the relative panel).
    assert_eq!(r.panels.iter().map(|p| p.series.len()).collect::<Vec<_>>(), [3, 4, 3]);
    for f in &all {
        in_gallery("fig7_three_loads", f);
    }
}

/// A sweep's own `[plot]` chooses the runs a figure overlays; the legend then names only those, and
/// a run the sweep does not have is refused before anything runs.
#[test]
fn a_sweep_chooses_the_runs_a_figure_overlays() {
    let out = scratch("sweep-runs");
    let base = format!("{ROOT}/scenarios/fig7_three_loads_s0.25.toml");
    let write = |name: &str, runs: &str| {
        let file = out.join(name);
        let text = format!(
            "base = {base:?}\n[vary]\n\"load.s_star\" = [0.007, 0.07, 0.7]\n\"mesh.cells\" = [40]\n\
             [metrics]\nR_c_end = {{ field = \"R_c\", Z = 1.0, t = 20.0 }}\n[plot]\nfigures = [\"hysteresis\"]\n[plot.hysteresis]\nruns = {runs}\n"
        );
        std::fs::write(&file, text).unwrap();
        file
    };
    let kept = out.join("kept");
    tendon(&["sweep", write("two.toml", "[0, 2]").to_str().unwrap(), "--keep", "all", "--out", kept.to_str().unwrap()]);
    let all = summarise(&[kept], None, None).unwrap();
    assert_eq!(stems(&all), ["hysteresis"], "the sweep's figures only");
    let legend: Vec<&str> = figure(&all, "hysteresis").legend.iter().map(|l| l.0.as_str()).collect();
    assert!(legend.contains(&"s* = 0.0025 E_f") && legend.contains(&"s* = 0.25 E_f"), "{legend:?}");
    assert!(!legend.contains(&"s* = 0.025 E_f"), "run 1 is not asked for: {legend:?}");

    let bad = write("bad.toml", "[0, 3]");
    let run = crate::common::limited(Command::new(env!("CARGO_BIN_EXE_tendon")).args([
        "sweep",
        bad.to_str().unwrap(),
        "--out",
        out.join("bad").to_str().unwrap(),
    ]));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("[plot.hysteresis] runs: 3 is not allowed: the sweep's scenes are 0 to 2"), "{stderr}");
    assert!(!out.join("bad").exists(), "nothing ran");
}

/// The broken fibril fraction over (Z, t): the static damaged band's profile (30% broken in the
/// band, damaged_band.csv) is the top of the colour bar, over the whole run and the whole tendon.
#[test]
fn broken_fraction_heat_map_spans_the_damage() {
    let dir = run("recruitment/static_damaged_band", "40");
    let all = summarise(&[dir], Some(&["broken-heatmap".parse().unwrap()]), None).unwrap();
    let heat = figure(&all, "broken_heatmap_fib");
    assert_eq!(heat.panels.len(), 1);
    let p = &heat.panels[0];
    assert!(p.title.starts_with("Broken fibril fraction (Z, t), FIB"), "{}", p.title);
    assert_eq!((p.x_range, p.y_range), ((0.0, 21.0), (0.0, 1.0)));
    assert_eq!(heat.legend[0].0, "broken_fraction");
    let (low, high) = heat.colour_bar.unwrap();
    assert!(low == 0.0 && close(high, 0.3, 1e-12), "{:?}", heat.colour_bar);
}
