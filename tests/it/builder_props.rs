//! The validated builder holds by construction: any key of the scenario reference (docs/scenarios.md)
//! set to any TOML value through `Scene::replace` is refused with a one-line SceneError that names
//! the file and a key, or gives a scene whose runs (every law of the registry), steady states, laws
//! and output plans complete or stop with a typed failure. Never a panic.

use proptest::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use tendon::scene::{Model, Overrides, Scene, MODELS};
use toml::Value;

const FILE: &str = "builder.toml";

/// Small scenes writing every kind of output: 12 cells, a short load, few steps allowed; one plain,
/// one with profiles along Z and a broken fraction, one with a recruitment law and progressive
/// breaking under a stress protocol.
const BASES: [&str; 3] = [
    r#"models = ["FIB", "NH"]
[load]
kind = "constant"
s_star = 0.02
t_end = 0.5
[mesh]
cells = 12
[solver]
max_steps = 3000
[output]
times = [0.0, 0.25, 0.5]
fields = ["phi", "stress", "U", "Q", "R_c"]
probes = [0.0, 1.0]
probe_fields = ["phi", "R_c"]
averages = true
boundary = true
steps = true
"#,
    r#"models = ["FIB", "neo"]
[material]
permeability = "constant-mobility"
[material.breaking]
broken = { fraction = { shape = "linear", at_0 = 0.1, at_1 = 0.3 }, which = "uniform" }
[heterogeneity]
stiffness = { shape = "gaussian", location = 0.5, depth = 0.3, width = 0.2 }
c_f = { shape = "linear", at_0 = 0.6, at_1 = 0.7 }
permeability = 2.0
[load]
kind = "load-unload"
s_star = 0.02
t1 = 0.2
t2 = 0.5
[mesh]
cells = 16
[solver]
method = "cvode"
max_steps = 3000
[output]
fields = ["phi", "D", "c_f", "broken_fraction"]
probes = [0.5]
probe_fields = ["stress"]
averages = true
"#,
    r#"models = ["FIB"]
[material.recruitment]
distribution = "uniform"
lambda_max = 1.06
[material.breaking]
failure_strain = 0.02
[load]
kind = "protocol"
[[load.phases]]
control = "stress"
duration = 0.2
shape = "ramp"
from = 0.0
to = 0.01
[[load.phases]]
control = "stress"
duration = 0.3
shape = "constant"
value = 0.01
[mesh]
cells = 10
[solver]
max_steps = 3000
jacobian = "sparse"
[output]
times = [0.1, 0.5]
probes = [1.0]
probe_fields = ["phi", "R_c", "intact_fraction"]
boundary = true
"#,
];

/// The keys of the scenario reference: every backquoted dotted path of a section, and the sections.
fn reference_keys() -> Vec<String> {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/scenarios.md")).unwrap();
    let sections = ["material", "heterogeneity", "load", "mesh", "solver", "output", "laws"];
    let mut keys: Vec<String> = text
        .split('`')
        .skip(1)
        .step_by(2)
        .map(|k| k.trim_start_matches('[').trim_end_matches(']'))
        .filter(|k| {
            let mut parts = k.split('.');
            let first = parts.next().unwrap_or_default();
            (*k == "models" || sections.contains(&first))
                && k.split('.').all(|p| !p.is_empty() && p.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'))
        })
        .map(str::to_string)
        .collect();
    // A profile's own keys, under each key a profile may be given at.
    for profile in ["heterogeneity.stiffness", "heterogeneity.c_f", "material.breaking.broken.fraction"] {
        for leaf in ["shape", "value", "location", "depth", "width", "base", "at_0", "at_1", "file"] {
            keys.push(format!("{profile}.{leaf}"));
        }
    }
    keys.sort();
    keys.dedup();
    keys
}

/// The dotted paths of a scene's own keys (an array of tables, `[[load.phases]]`, as one value).
fn own_keys(table: &toml::Table, path: &str, out: &mut Vec<String>) {
    for (key, value) in table {
        let key = if path.is_empty() { key.clone() } else { format!("{path}.{key}") };
        match value {
            Value::Table(t) => own_keys(t, &key, out),
            _ => out.push(key),
        }
    }
}

fn scalar() -> impl Strategy<Value = Value> {
    let integers = [-1, 0, 1, 2, 3, 5, 16, 40, 100, i64::MAX, i64::MIN];
    let floats = [
        -1.0,
        -0.3,
        0.0,
        1e-300,
        1e-9,
        1e-3,
        0.02,
        0.3,
        0.5,
        0.99,
        1.0,
        1.5,
        3.0,
        40.0,
        1e15,
        1e300,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    let strings = [
        "",
        "x",
        "FIB",
        "NH",
        "neo",
        "ida",
        "cvode",
        "sparse",
        "sundials",
        "constant",
        "cyclic",
        "load-unload",
        "piecewise",
        "protocol",
        "ramp-hold-displacement",
        "table",
        "gaussian",
        "linear",
        "uniform",
        "weibull",
        "paper",
        "constant-mobility",
        "phi",
        "R_c",
        "first-recruited",
        "Cargo.toml",
        "/dev/null",
        "scenarios/recruitment/damaged_band.csv",
    ];
    prop_oneof![
        2 => proptest::sample::select(integers.to_vec()).prop_map(Value::Integer),
        4 => proptest::sample::select(floats.to_vec()).prop_map(Value::Float),
        1 => any::<bool>().prop_map(Value::Boolean),
        2 => proptest::sample::select(strings.to_vec()).prop_map(|s| Value::String(s.into())),
        1 => Just(Value::Datetime("1979-05-27T07:32:00Z".parse().unwrap())),
    ]
}

/// A change of one key: a new value, or the scene's own value times a factor (so that many changed
/// scenes are valid and run). Values stay where runs are short: no mesh between 100 cells and the
/// 1e15 the memory guard refuses.
#[derive(Debug, Clone)]
enum Change {
    Set(Value),
    Scale(f64),
}

fn change() -> impl Strategy<Value = Change> {
    let factors = [0.0, -1.0, 0.1, 0.5, 0.9, 1.1, 2.0, 3.0];
    prop_oneof![
        1 => value().prop_map(Change::Set),
        2 => proptest::sample::select(factors.to_vec()).prop_map(Change::Scale),
    ]
}

/// Any TOML value: a scalar, an array (of scalars or of [t, value] pairs), or a table of them.
fn value() -> impl Strategy<Value = Value> {
    let keys = ["shape", "value", "location", "depth", "width", "fraction", "which", "distribution", "max", "x"];
    prop_oneof![
        8 => scalar(),
        1 => proptest::collection::vec(scalar(), 0..4).prop_map(Value::Array),
        1 => proptest::collection::vec(proptest::collection::vec(scalar(), 2), 0..4)
            .prop_map(|rows| Value::Array(rows.into_iter().map(Value::Array).collect())),
        1 => proptest::collection::vec((proptest::sample::select(keys.to_vec()), scalar()), 0..4)
            .prop_map(|entries| Value::Table(entries.into_iter().map(|(k, v)| (k.to_string(), v)).collect())),
    ]
}

/// What a caller can do with an accepted scene: run it and every law of the registry on it, read its
/// steady states and laws, plan its outputs. Failures are typed; nothing here may panic.
fn exercise(scene: &Scene) {
    let results = tendon::run(scene);
    assert_eq!(results.models.len(), scene.models().len());
    let options = tendon::drive::RunOptions { figure_courses: true, ..Default::default() };
    for spec in &MODELS {
        let model = Model::parse(spec.name).unwrap();
        let run = tendon::drive::run_model(scene, model, &options);
        if let tendon::drive::Status::Failed { error, .. } = &run.status {
            assert!(!error.to_string().is_empty());
        }
        let _ = scene.phi_ss(model);
        for z in [-1.0, 0.0, 0.5, 1.0, 2.0, f64::NAN] {
            let _ = scene.law_at(model, z).stress(0.01);
            let _ = scene.progressive_at(model, z);
        }
    }
    let _ = tendon::output::scene_content(scene, &options, true);
    let _ = tendon::output::planned_files(scene, &options);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn any_replaced_key_is_refused_by_name_or_runs_without_panic(
        (base, changes) in proptest::sample::select(BASES.to_vec()).prop_flat_map(|base| {
            let mut own = Vec::new();
            own_keys(&toml::from_str(base).unwrap(), "", &mut own);
            // Half the keys the scene's own (a changed value of a key it has), half any of the reference.
            let key = prop_oneof![proptest::sample::select(own), proptest::sample::select(reference_keys())];
            (Just(base), proptest::collection::vec((key, change()), 1..3))
        })
    ) {
        let base = Scene::from_toml(base, FILE, "builder", &Overrides::default()).unwrap();
        let pairs: Vec<(&str, Value)> = changes
            .iter()
            .map(|(k, change)| {
                let value = match (change, base.source_value(k)) {
                    (Change::Set(v), _) => v.clone(),
                    (Change::Scale(f), Some(Value::Float(x))) => Value::Float(x * f),
                    (Change::Scale(f), Some(Value::Integer(n))) => Value::Float(n as f64 * f),
                    (Change::Scale(f), _) => Value::Float(*f),
                };
                (k.as_str(), value)
            })
            .collect();
        let outcome = catch_unwind(AssertUnwindSafe(|| match base.replace(&pairs) {
            Ok(scene) => {
                exercise(&scene);
                Ok(())
            }
            Err(e) => Err(e),
        }));
        match outcome {
            Err(_) => prop_assert!(false, "panicked on {pairs:?}"),
            Ok(Ok(())) => {}
            Ok(Err(e)) => {
                let line = e.to_string();
                prop_assert!(e.file.starts_with(FILE), "{pairs:?}: {line}");
                prop_assert!(!e.key.is_empty() && !e.message.is_empty(), "{pairs:?}: no key named: {line}");
                prop_assert!(!line.contains('\n'), "{pairs:?}: more than one line: {line}");
            }
        }
    }
}

/// The reference's keys were found (the property draws from them), the sections among them.
#[test]
fn the_reference_keys_cover_every_section() {
    let keys = reference_keys();
    for key in
        ["models", "material.E_f", "material.recruitment", "load.s_star", "mesh.cells", "solver.rtol", "output.fields"]
    {
        assert!(keys.iter().any(|k| k == key), "{key} not among {keys:?}");
    }
    assert!(keys.len() > 60, "{}", keys.len());
}

/// A scene without a load (`[laws]` only) can still be handed to a run: it completes at once with
/// nothing recorded, for every law.
#[test]
fn a_scene_without_a_load_runs_nothing() {
    let text = "[laws]\nphi_min = 0.0\nphi_max = 0.1\npoints = 5\n[[laws.sets]]\nlabel = \"a\"\nmodel = \"NH\"\n";
    let scene = Scene::from_toml(text, FILE, "laws", &Overrides::default()).unwrap();
    assert!(scene.load().is_none() && scene.models().is_empty());
    for spec in &MODELS {
        let run = tendon::drive::run_model(&scene, Model::parse(spec.name).unwrap(), &Default::default());
        assert_eq!(run.status, tendon::drive::Status::Completed);
        assert!(run.phases.is_empty() && run.total.steps == 0, "{}", spec.name);
        assert_eq!(run.phi_ss, None);
    }
}
