//! A scene's identity (the content hash in run.json, by which sweeps reuse results and result folders
//! are recognised) must change with every scenario value the results depend on. A key left out of
//! `scene_content` would make a sweep over it reuse one scene's results for all (it happened with
//! `[heterogeneity]`). Every shipped scenario is perturbed one value at a time, and each perturbed
//! scene that is still valid must hash differently from the original.

use std::path::{Path, PathBuf};
use tendon::output::{content_hash, scene_content};
use tendon::scenario::Scenario;
use tendon::scene::Overrides;
use toml::Value;

/// `from` copied into `to`, so that table files named relative to a scenario still resolve.
fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let path = entry.unwrap().path();
        let target = to.join(path.file_name().unwrap());
        if path.is_dir() {
            copy_tree(&path, &target);
        } else {
            std::fs::copy(&path, &target).unwrap();
        }
    }
}

fn scenario_files(dir: &Path, files: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        // Sweep files are not scenarios; each of their scenes is a scenario varied by a path.
        if path.is_dir() && path.file_name().is_some_and(|n| n != "sweeps") {
            scenario_files(&path, files);
        } else if path.extension().is_some_and(|e| e == "toml") {
            // Fit files are not scenarios either; the scenes they name are.
            if !std::fs::read_to_string(&path).unwrap().contains("[[experiments]]") {
                files.push(path);
            }
        }
    }
}

/// One perturbation of the scenario: the value at `path` (table keys and array indices) changed.
struct Perturbed {
    path: String,
    document: Value,
}

fn perturb(value: &Value) -> Option<Value> {
    match value {
        Value::Float(x) => Some(Value::Float(x * (1.0 + 1e-3) + 1e-3)),
        Value::Integer(n) => Some(Value::Integer(n + 1)),
        Value::Boolean(b) => Some(Value::Boolean(!b)),
        _ => None,
    }
}

/// Every number and boolean of `at`, and the first and last element of every array, perturbed in
/// turn. Left alone: `[plot]` (figures only) and `[laws]` (`tendon laws` tabulates stress laws and
/// writes no run.json, so it has no identity).
fn perturbations(document: &Value, at: &mut Vec<String>, path: &mut Vec<PathStep>, out: &mut Vec<Perturbed>) {
    let here = get(document, path);
    match here {
        Value::Table(table) => {
            for key in table.keys() {
                if path.is_empty() && (key == "plot" || key == "laws") {
                    continue;
                }
                path.push(PathStep::Key(key.clone()));
                at.push(key.clone());
                perturbations(document, at, path, out);
                at.pop();
                path.pop();
            }
        }
        Value::Array(items) => {
            let mut ends = vec![0, items.len().saturating_sub(1)];
            ends.dedup();
            for k in ends.into_iter().filter(|&k| k < items.len()) {
                path.push(PathStep::Index(k));
                at.push(format!("[{k}]"));
                perturbations(document, at, path, out);
                at.pop();
                path.pop();
            }
        }
        leaf => {
            if let Some(changed) = perturb(leaf) {
                let mut document = document.clone();
                *get_mut(&mut document, path) = changed;
                out.push(Perturbed { path: at.join("."), document });
            }
        }
    }
}

#[derive(Clone)]
enum PathStep {
    Key(String),
    Index(usize),
}

fn get<'a>(mut value: &'a Value, path: &[PathStep]) -> &'a Value {
    for step in path {
        value = match step {
            PathStep::Key(k) => &value[k.as_str()],
            PathStep::Index(i) => &value[*i],
        };
    }
    value
}

fn get_mut<'a>(mut value: &'a mut Value, path: &[PathStep]) -> &'a mut Value {
    for step in path {
        value = match step {
            PathStep::Key(k) => value.get_mut(k.as_str()).unwrap(),
            PathStep::Index(i) => value.get_mut(*i).unwrap(),
        };
    }
    value
}

fn hash(file: &Path) -> Option<String> {
    hash_with(file, &Overrides::default())
}

/// [`hash`] with the command line's `overrides`.
fn hash_with(file: &Path, overrides: &Overrides) -> Option<String> {
    let scenario = Scenario::from_file(file, overrides).ok()?;
    let options = scenario.run_options(Default::default());
    Some(content_hash(&scene_content(scenario.scene(), &options, false)))
}

#[test]
fn every_scenario_value_changes_the_scene_identity() {
    let root = std::env::temp_dir().join(format!("tendon-identity-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    copy_tree(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios"), &root);
    let mut files = Vec::new();
    scenario_files(&root, &mut files);
    files.sort();

    let (mut tried, mut checked, mut unchanged) = (0, 0, Vec::new());
    for file in &files {
        let original = hash(file).unwrap_or_else(|| panic!("{} does not validate", file.display()));
        let document: Value = toml::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
        let mut out = Vec::new();
        perturbations(&document, &mut Vec::new(), &mut Vec::new(), &mut out);
        let scratch = file.with_file_name(".perturbed.toml");
        tried += out.len();
        for p in out {
            std::fs::write(&scratch, toml::to_string(&p.document).unwrap()).unwrap();
            // A perturbation the validator rejects (a time beyond t_end, say) has no identity to check.
            let Some(perturbed) = hash(&scratch) else { continue };
            checked += 1;
            if perturbed == original {
                unchanged.push(format!("{}: {}", file.strip_prefix(&root).unwrap().display(), p.path));
            }
        }
    }
    let _ = std::fs::remove_dir_all(&root);
    assert!(unchanged.is_empty(), "scenario values that do not change the scene's identity:\n{}", unchanged.join("\n"));
    // Most perturbations are valid scenes; a handful would mean the walk above lost its way.
    assert!(2 * checked > tried, "only {checked} of {tried} perturbed scenes were valid");
}

/// Shipped scenes keep their identity: the hashes run.json recorded for them before the library's
/// layers were rearranged (written by that version's `tendon run`). A new key, law, default or
/// output that changed every scene's identity would make every earlier result set look foreign.
/// The figure scenes now state a `[solver] target`; at the mesh and rtol they had before (400 cells,
/// rtol 1e-6, which set the target aside) they are the scenes they were.
#[test]
fn shipped_scenes_keep_their_identity() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let before = Overrides { cells: Some(400), rtol: Some(1e-6), ..Default::default() };
    for (scene, overrides, recorded) in [
        ("fig6b_load_unload_long.toml", &before, "cc37dca177bf05b8"),
        ("fig6a_load_unload.toml", &before, "bdb3ad97b4f2d9ef"),
        ("heterogeneous/permeability_damage_z0.5.toml", &Overrides::default(), "e865d8d7db80ba64"),
    ] {
        assert_eq!(hash_with(&root.join(scene), overrides).as_deref(), Some(recorded), "{scene}");
    }
}
