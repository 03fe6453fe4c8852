//! The stress suite's invariants hold on every scene in scenarios/stress/. The 100,000-cell scene
//! runs here at 4,000 cells (its full size is for `tendon stress`, minutes long); everything else runs
//! as written.

use std::path::Path;
use tendon::analysis::stress::stress_scene;
use tendon::scene::{Overrides, Scene};

const TEST_MAX_CELLS: usize = 4000;

#[test]
fn every_stress_scene_keeps_its_invariants() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/stress");
    let mut files: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    assert!(files.len() >= 12, "the suite has its scenes");
    let mut failures = Vec::new();
    for file in files.iter().filter(|p| p.extension().is_some_and(|e| e == "toml")) {
        let mut scene = Scene::from_file(file, &Overrides::default()).unwrap();
        if scene.cells() > TEST_MAX_CELLS {
            scene = scene.replace(&[("mesh.cells", toml::Value::Integer(TEST_MAX_CELLS as i64))]).unwrap();
        }
        let report = stress_scene(&scene);
        assert!(report.checks.len() >= 6, "{}: checks ran", report.scene);
        for c in report.checks.iter().filter(|c| !c.passed) {
            failures.push(format!("{}: {}: {}", report.scene, c.name, c.detail));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
