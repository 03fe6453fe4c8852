//! `tendon stress`.

use crate::args::StressArgs;
use crate::common::*;
use std::path::PathBuf;
use tendon::scenario::Scenario;
use tendon::scene::Overrides;

pub fn stress(args: StressArgs) -> Result<(), Failure> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(&args.dir)
        .map_err(|e| Failure::input(format!("{}: cannot read the folder: {e}", args.dir.display())))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(Failure::input(format!("{}: no .toml scenes", args.dir.display())));
    }
    if let Some(cap) = args.max_cells.filter(|&n| n < 2) {
        return Err(Failure::input(format!("--max-cells: {cap} is not allowed: a mesh needs at least 2 cells")));
    }
    // Every scene is read and checked before any runs (a laws-only scenario has nothing to run).
    let mut scenes = Vec::new();
    for file in &files {
        let mut scene = Scenario::from_file(file, &Overrides::default()).map_err(Failure::of)?.into_scene();
        tendon::analysis::stress::runnable(&scene).map_err(|e| Failure::input(format!("{}: {e}", file.display())))?;
        if let Some(cap) = args.max_cells.filter(|&cap| cap < scene.cells() as i64) {
            scene = scene.replace(&[("mesh.cells", toml::Value::Integer(cap))]).map_err(Failure::of)?;
        }
        scenes.push(scene);
    }
    let mut reports = Vec::new();
    for scene in &scenes {
        let report = tendon::analysis::stress::stress_scene(scene);
        progress(&format!("{} {}", report.scene, if report.passed() { "pass" } else { "FAIL" }));
        reports.push(report);
    }
    say!("{}", tendon::analysis::stress::format_reports(&reports).trim_end());
    if reports.iter().all(|r| r.passed()) {
        Ok(())
    } else {
        Err(Failure { code: EXIT_SOLVER, message: "some stress scenes failed".into() })
    }
}
