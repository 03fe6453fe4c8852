//! `[solver] target`: the mesh and rtol chosen from the pilot. The estimated error of every column
//! covers the true error: against the consolidation series (the linear law with constant mobility
//! under a constant load) and against a fine run of the paper's figure 6b; and every figure scene run
//! with its target agrees with the same scene at 400 cells and rtol 1e-6 within the target's
//! fraction of each column's range (the profiles at the points both meshes share).

use std::path::Path;
use tendon::analysis::consolidation::consolidation_phi;
use tendon::analysis::target::{choose, Choice};
use tendon::drive::{run_model, ModelRun, RunOptions, Status};
use tendon::scenario::Scenario;
use tendon::scene::{Overrides, Scene};
use tendon::table::Table;

/// The chosen scene's run: the pilot's when it was reused, else run now.
fn run_choice(choice: &Choice, options: &RunOptions) -> Vec<ModelRun> {
    let runs = choice
        .run
        .clone()
        .unwrap_or_else(|| choice.scene.models().iter().map(|&m| run_model(&choice.scene, m, options)).collect());
    assert!(runs.iter().all(|m| m.status == Status::Completed));
    runs
}

/// The estimate (space + time) of a column.
fn estimate(choice: &Choice, model: &str, file: &str, column: &str) -> f64 {
    let e = choice
        .estimates
        .iter()
        .find(|e| e.model == model && e.file == file && e.column == column)
        .unwrap_or_else(|| panic!("no estimate of {model} {file} {column}"));
    assert!(e.fraction <= choice.target, "{e:?} above the target");
    e.space + e.time
}

#[test]
fn the_estimate_covers_the_error_against_the_consolidation_series() {
    let text = r#"
models = ["linear"]
[material]
permeability = "constant-mobility"
[load]
kind = "constant"
s_star = 0.069
t_end = 1.0
[solver]
target = 1e-3
[output]
times = [0.01, 0.03, 0.1, 0.3, 1.0]
fields = ["phi"]
probes = [0.0, 0.5, 1.0]
"#;
    let scene = Scene::from_toml(text, "linear.toml", "linear", &Overrides::default()).unwrap();
    let choice = choose(&scene, &RunOptions::default(), &|_| {}).unwrap();
    let runs = run_choice(&choice, &RunOptions::default());
    let (d, phi_star) = (scene.material().e_t(), runs[0].phi_ss.unwrap());
    for (file, table) in [("fields", runs[0].fields.as_ref()), ("probes", runs[0].probes.as_ref())] {
        let table = table.unwrap();
        let (t, z, phi) = (table.column("t").unwrap(), table.column("Z").unwrap(), table.column("phi").unwrap());
        let error =
            (0..phi.len()).map(|k| (phi[k] - consolidation_phi(z[k], t[k], d, phi_star)).abs()).fold(0.0, f64::max);
        let bar = estimate(&choice, "linear", file, "phi");
        println!("{file} phi: error {error:.3e}, estimate {bar:.3e} at {} cells", choice.scene.cells());
        assert!(error <= bar, "{file}: error {error:e} above the estimate {bar:e}");
    }
}

/// The rows of a table outside the times `skip`.
fn rows_outside(table: &Table, skip: &[f64]) -> Vec<usize> {
    let t = table.column("t").unwrap();
    (0..t.len()).filter(|&i| !skip.contains(&t[i])).collect()
}

#[test]
fn the_estimate_covers_the_error_of_figure_6b_against_a_fine_run() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/fig6b_load_unload_long.toml");
    let scene = Scene::from_file(&path, &Overrides { target: Some(1e-3), ..Default::default() }).unwrap();
    assert_eq!(scene.solver().target(), Some(1e-3));
    let options = RunOptions::default();
    let choice = choose(&scene, &options, &|_| {}).unwrap();
    let runs = run_choice(&choice, &options);
    let fine_overrides = Overrides { cells: Some(1600), rtol: Some(1e-9), atol: Some(1e-12), ..Default::default() };
    let fine = Scene::from_file(&path, &fine_overrides).unwrap();
    assert_eq!(fine.solver().target(), None, "--cells and --rtol set the target aside");
    // The load's jumps (t = 0 and the unloading at t1 = 3) are not estimated.
    let skip = [0.0, 3.0];
    for (run, &model) in runs.iter().zip(fine.models()) {
        let reference = run_model(&fine, model, &options);
        for ((file, ours), (_, theirs)) in run.tables().into_iter().zip(reference.tables()) {
            let (Some(ours), Some(theirs)) = (ours, theirs) else { continue };
            let rows = rows_outside(ours, &skip);
            for column in ours.columns().iter().filter(|c| *c != "t" && *c != "Z") {
                let (a, b) = (ours.column(column).unwrap(), theirs.column(column).unwrap());
                let error = rows.iter().map(|&i| (a[i] - b[i]).abs()).fold(0.0, f64::max);
                let bar = estimate(&choice, model.name(), file, column);
                println!("{} {file} {column}: error {error:.3e}, estimate {bar:.3e}", model.name());
                assert!(error <= bar, "{} {file} {column}: error {error:e} above the estimate {bar:e}", model.name());
            }
        }
    }
}

/// The fields column at the points both meshes share, the wall and the end, at every time (each
/// time a block of rows with Z ascending): the cell centres of two meshes differ, and interpolating
/// a profile with kinks (R_c where fibrils start or finish straightening) between them would
/// measure the interpolation, not the runs; the profiles' own accuracy is the estimator's, checked
/// against the series above. Without the rows at the times `skip`.
fn fields_ends(table: &Table, column: &str, skip: &[f64]) -> Vec<f64> {
    let (t, v) = (table.column("t").unwrap(), table.column(column).unwrap());
    let end = |i: usize| i == 0 || i + 1 == t.len() || t[i] != t[i - 1] || t[i] != t[i + 1];
    (0..t.len()).filter(|&i| end(i) && !skip.contains(&t[i])).map(|i| v[i]).collect()
}

/// (ours, theirs) of a column recorded at every internal step: `theirs` linear in t at each of
/// `ours`'s rows (same Z) inside its span, outside the times `skip`.
fn in_time(ours: &Table, theirs: &Table, column: &str, skip: &[f64]) -> Vec<(f64, f64)> {
    let (ot, ov, oz) = (ours.column("t").unwrap(), ours.column(column).unwrap(), ours.column("Z"));
    let (tt, tv, tz) = (theirs.column("t").unwrap(), theirs.column(column).unwrap(), theirs.column("Z"));
    (0..ot.len())
        .filter(|&i| !skip.contains(&ot[i]))
        .filter_map(|i| {
            let same: Vec<usize> =
                (0..tt.len()).filter(|&k| tz.is_none_or(|z| Some(z[k]) == oz.map(|o| o[i]))).collect();
            let j = same.partition_point(|&k| tt[k] <= ot[i]);
            let (k0, k1) = (*same.get(j.checked_sub(1)?)?, *same.get(j)?);
            let w = if tt[k1] > tt[k0] { (ot[i] - tt[k0]) / (tt[k1] - tt[k0]) } else { 0.0 };
            Some((ov[i], (1.0 - w) * tv[k0] + w * tv[k1]))
        })
        .collect()
}

/// A column's range over the run, or its largest |value| where the range is 0.
fn range(values: &[f64]) -> f64 {
    let (lo, hi) = values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    if hi > lo {
        hi - lo
    } else {
        lo.abs().max(hi.abs())
    }
}

/// The accuracy each figure needs, as a fraction of the plotted range: a curve is read to about 1e-3
/// of it; figure 3 shares each panel among ten profiles, the earliest (t = 0.001) a front a few
/// hundredths wide that the 400-cell run itself resolves only to about 5e-3, so 1e-2. Figures 5
/// and 7 at s* = 0.25 are left out: the pilot cannot vouch for their R_c profiles at any target
/// (the recruitment front is steeper than its meshes resolve).
const FIGURE_TARGETS: [(&str, f64); 9] = [
    ("fig3_loading_profiles.toml", 1e-2),
    ("fig3_loading_profiles_nu0.toml", 1e-2),
    ("fig4a_approach_to_steady_state.toml", 1e-3),
    ("fig6a_load_unload.toml", 1e-3),
    ("fig6a_load_unload_insets.toml", 1e-3),
    ("fig6b_load_unload_long.toml", 1e-3),
    ("fig6b_unloading_z1.toml", 1e-3),
    ("fig7_three_loads_s0.0025.toml", 1e-3),
    ("fig7_three_loads_s0.025.toml", 1e-3),
];

/// Each figure scene run with its target (`--target`) agrees with the scene as shipped (400 cells,
/// rtol 1e-6) within the target, at every plotted point the two runs share.
#[test]
fn every_figure_scene_with_its_target_agrees_with_the_shipped_settings_within_the_target() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    for (name, target) in FIGURE_TARGETS {
        let path = dir.join(name);
        let scenario = Scenario::from_file(&path, &Overrides { target: Some(target), ..Default::default() }).unwrap();
        let scene = scenario.scene();
        assert_eq!(scene.solver().target(), Some(target), "{name}");
        let options = scenario.run_options(tendon::drive::Cancel::new());
        let choice = choose(scene, &options, &|_| {}).unwrap_or_else(|e| panic!("{e}"));
        let runs = run_choice(&choice, &options);
        // The shipped settings.
        let old = Scenario::from_file(&path, &Overrides::default()).unwrap();
        assert_eq!((old.scene().cells(), old.scene().solver().target()), (400, None), "{name}");
        let skip: Vec<f64> = scene.load().unwrap().phases().iter().map(|p| p.t_start).collect();
        let mut worst: f64 = 0.0;
        for (run, &model) in runs.iter().zip(old.scene().models()) {
            let reference = run_model(old.scene(), model, &options);
            assert_eq!(reference.status, Status::Completed);
            let pairs = run
                .tables()
                .into_iter()
                .zip(reference.tables())
                .filter_map(|((kind, a), (_, b))| (kind != "steps").then_some((kind, a.as_ref()?, b.as_ref()?)));
            let dense = run.dense.iter().zip(&reference.dense).map(|((kind, a), (_, b))| (*kind, a, b));
            for (kind, ours, theirs) in pairs.chain(dense) {
                if ours.column("t") != theirs.column("t") && kind != "fields" {
                    // Rows at every internal step (no output times): the old run interpolated in t.
                    for column in ours.columns().iter().filter(|c| *c != "t" && *c != "Z") {
                        let (a, b) = (in_time(ours, theirs, column, &skip), theirs.column(column).unwrap());
                        let error = a.iter().map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
                        let fraction = error / range(b);
                        worst = worst.max(fraction);
                        assert!(fraction <= target, "{name}: {} {kind} {column}: {fraction:.2e} apart", model.name());
                    }
                    continue;
                }
                let rows = rows_outside(ours, &skip);
                for column in ours.columns().iter().filter(|c| *c != "t" && *c != "Z") {
                    if kind == "fields" {
                        let (a, b) = (fields_ends(ours, column, &skip), fields_ends(theirs, column, &skip));
                        let error = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
                        let fraction = error / range(theirs.column(column).unwrap());
                        worst = worst.max(fraction);
                        assert!(
                            fraction <= target,
                            "{name}: {} fields {column} (wall, end): {fraction:.2e} apart",
                            model.name()
                        );
                        continue;
                    }
                    let (a, b) = (ours.column(column).unwrap(), theirs.column(column).unwrap());
                    let error = rows.iter().map(|&i| (a[i] - b[i]).abs()).fold(0.0, f64::max);
                    let fraction = error / range(&rows.iter().map(|&i| b[i]).collect::<Vec<_>>());
                    worst = worst.max(fraction);
                    assert!(
                        fraction <= target,
                        "{}: {} {kind} {column}: {fraction:.2e} of its range apart at {} cells, rtol {:e}",
                        path.display(),
                        model.name(),
                        choice.scene.cells(),
                        choice.scene.solver().tolerances().rtol
                    );
                }
            }
        }
        println!(
            "{}: target {target:e}: {} cells, rtol {:e}; largest difference {worst:.2e} of a range",
            name,
            choice.scene.cells(),
            choice.scene.solver().tolerances().rtol
        );
    }
}
