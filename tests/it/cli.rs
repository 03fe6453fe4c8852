//! Every bundled scenario runs from the CLI and writes what the output contract says.

use std::path::{Path, PathBuf};
use std::process::Command;
use tendon::scene::{Overrides, Quantity, Scene};

fn tendon() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tendon"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tendon-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// The top-level scenarios and those of scenarios/recruitment/.
fn scenarios() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut files: Vec<PathBuf> = [dir.clone(), dir.join("recruitment")]
        .iter()
        .flat_map(|d| std::fs::read_dir(d).unwrap())
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut reader = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header = reader.headers().unwrap().iter().map(String::from).collect();
    let rows = reader.records().map(|r| r.unwrap().iter().map(|v| v.parse::<f64>().unwrap()).collect()).collect();
    (header, rows)
}

#[test]
fn every_scenario_runs_and_follows_the_contract() {
    for file in scenarios() {
        let scene = Scene::from_file(&file, &Overrides::default()).unwrap();
        let out = scratch(scene.name());
        let command = if scene.models().is_empty() { "laws" } else { "run" };
        let status = crate::common::limited(tendon().arg(command).arg(&file).arg("--out").arg(&out));
        assert!(status.status.success(), "{}: {}", file.display(), String::from_utf8_lossy(&status.stderr));
        if let Some(laws) = scene.laws() {
            let mut reader = csv::Reader::from_path(out.join("laws.csv")).unwrap();
            assert_eq!(reader.headers().unwrap().iter().collect::<Vec<_>>(), tendon::output::LAWS_COLUMNS);
            assert_eq!(reader.records().count(), laws.points() * laws.sets().len());
        }
        for model in scene.models() {
            let prefix = model.file_prefix();
            let times = scene.output().times();
            // Laws without fibrils have no fibril quantities: those columns (or the file) are left out.
            let applicable = |qs: &[Quantity]| -> Vec<String> {
                qs.iter()
                    .filter(|q| model.has_fibrils(scene.material()) || !q.needs_fibrils())
                    .map(|q| q.name().to_string())
                    .collect()
            };
            let fields = applicable(scene.output().fields());
            let fields_file = out.join(format!("{prefix}_fields.csv"));
            assert_eq!(fields_file.exists(), !fields.is_empty(), "{}", fields_file.display());
            if !fields.is_empty() {
                let (header, rows) = read_csv(&fields_file);
                assert_eq!(&header[..2], ["t", "Z"]);
                assert_eq!(header[2..], fields[..]);
                // The mesh run: the scene's, or the one its `[solver] target` chose (in run.json).
                let record: serde_json::Value =
                    serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
                let rows_per_time = record["mesh"]["cells"].as_u64().unwrap() as usize + 2;
                assert_eq!(rows.len(), rows_per_time * times.unwrap().len(), "{}", file.display());
                for (k, &t) in times.unwrap().iter().enumerate() {
                    let block = &rows[k * rows_per_time..(k + 1) * rows_per_time];
                    assert!(block.iter().all(|r| r[0] == t), "{}: times read back exactly", file.display());
                    assert_eq!((block[0][1], block[rows_per_time - 1][1]), (0.0, 1.0));
                    assert!(block.iter().all(|r| r.iter().all(|v| v.is_finite())));
                }
            }
            if !scene.output().probes().is_empty() {
                let (header, rows) = read_csv(&out.join(format!("{prefix}_probes.csv")));
                assert_eq!(&header[..2], ["t", "Z"]);
                assert_eq!(header[2..], applicable(scene.output().probe_fields())[..]);
                let probes = scene.output().probes();
                let expected_times = rows.len() / probes.len();
                if let Some(ts) = times {
                    assert_eq!(expected_times, ts.len());
                }
                for (k, row) in rows.iter().enumerate() {
                    assert_eq!(row[1], probes[k % probes.len()], "{}: probe Z read back exactly", file.display());
                    if let Some(ts) = times {
                        assert_eq!(row[0], ts[k / probes.len()]);
                    }
                }
            }
            if scene.output().averages() {
                let (header, rows) = read_csv(&out.join(format!("{prefix}_averages.csv")));
                assert_eq!(header, ["t", "s_avg", "e_avg"]);
                assert!(!rows.is_empty());
            }
            assert_eq!(out.join(format!("{prefix}_steps.csv")).exists(), scene.output().steps(), "{}", file.display());
        }
        if !scene.models().is_empty() {
            let json: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
            assert_eq!(json["status"], "completed");
            match scene.solver().target() {
                Some(_) => assert_eq!(json["mesh"]["cells"], json["target"]["chosen"]["cells"]),
                None => assert_eq!(json["mesh"]["cells"], scene.cells()),
            }
            assert!(
                json["sundials"]["runtime"].as_str().unwrap().starts_with('6')
                    || json["sundials"]["runtime"].as_str().unwrap().starts_with('7')
            );
            for m in json["models"].as_array().unwrap() {
                assert!(m["statistics"]["steps"].as_u64().unwrap() > 0);
            }
        }
        let _ = std::fs::remove_dir_all(&out);
    }
}

/// `[output] steps = true`: one row per internal step of every phase, whose h is the time between
/// rows and whose error peak is a point of the mesh.
#[test]
fn the_step_log_has_a_row_per_step() {
    let text = r#"
models = ["FIB"]
[load]
kind = "load-unload"
s_star = 0.069
t1 = 0.5
t2 = 1.0
[mesh]
cells = 100
[output]
probes = [1.0]
steps = true
"#;
    for method in ["ida", "cvode"] {
        let out = scratch(&format!("steps-{method}"));
        std::fs::create_dir_all(&out).unwrap();
        let file = out.join("scene.toml");
        std::fs::write(&file, text).unwrap();
        let status =
            crate::common::limited(tendon().arg("run").arg(&file).args(["--method", method, "--out"]).arg(&out));
        assert!(status.status.success(), "{method}: {}", String::from_utf8_lossy(&status.stderr));
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
        let steps = json["models"][0]["statistics"]["steps"].as_u64().unwrap() as usize;
        let (header, rows) = read_csv(&out.join("fib_steps.csv"));
        assert_eq!(header, tendon::drive::STEP_COLUMNS);
        assert_eq!(rows.len(), steps, "{method}: a row per step of both phases");
        let mut t_previous = 0.0;
        for row in &rows {
            let [t, h, order, z, phi, share] = row[..] else { panic!("{method}: {row:?}") };
            assert!(t > t_previous && h > 0.0, "{method}: {row:?}");
            assert!(
                (t - t_previous - h).abs() <= 1e-12 * t,
                "{method}: h = {h:e} but the step is {:e}",
                t - t_previous
            );
            assert!((1.0..=5.0).contains(&order) && order.fract() == 0.0, "{method}: {row:?}");
            let cell = z * 100.0 - 0.5;
            assert!(z == 0.0 || (cell.round() - cell).abs() < 1e-9, "{method}: Z {z} is not a cell centre");
            assert!(phi.is_finite() && share > 0.0 && share <= 1.0 + 1e-12, "{method}: {row:?}");
            t_previous = t;
        }
        assert_eq!(t_previous, 1.0, "{method}: the log ends at t2");
        let _ = std::fs::remove_dir_all(&out);
    }
}
