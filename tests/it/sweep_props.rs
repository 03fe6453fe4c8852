//! Property-based tests of the sweep parser: whatever value any key of a sweep file takes, reading it
//! never panics, and a rejection is one line naming the sweep file and a key.

use crate::common::scratch;
use crate::scenario_props::value;
use proptest::prelude::*;
use std::path::Path;
use tendon::sweep::spec::read;

/// A small valid base scene, beside the sweep.
const BASE: &str = "models = [\"FIB\"]\n[load]\nkind = \"load-unload\"\ns_star = 0.069\nt1 = 1.0\nt2 = 2.0\n\
[mesh]\ncells = 20\n[output]\nprobes = [1.0]\nprobe_fields = [\"phi\"]\n";

/// A valid sweep touching each of its sections; the properties mutate it.
const GOOD: &str = r#"base = "base.toml"
[vary]
"load.s_star" = [0.01, 0.07]
"mesh.cells" = [20, 40]
[zip]
"material.theta_0" = [0.2, 0.3]
"material.c_f" = [0.5, 0.6]
[metrics]
phi_end = { field = "phi", Z = 1.0, t = 2.0 }
half = { field = "phi", Z = 1.0, fraction = 0.5 }
flux = { integral = "abs_Q" }
"#;

/// Every `key = value` line of the template, by line index.
fn key_lines() -> Vec<usize> {
    GOOD.lines().enumerate().filter(|(_, l)| l.contains(" = ")).map(|(i, _)| i).collect()
}

/// Reads `text` as `sweep.toml` in `dir` (beside the base scene).
fn parse(dir: &Path, text: &str) -> Result<(), tendon::sweep::SweepError> {
    let file = dir.join("sweep.toml");
    std::fs::write(&file, text).unwrap();
    read(&file).map(|_| ())
}

/// A fresh folder `name` holding the base scene (each test its own: they run in parallel).
fn folder(name: &str) -> std::path::PathBuf {
    let dir = scratch("sweep-props", name);
    std::fs::write(dir.join("base.toml"), BASE).unwrap();
    dir
}

#[test]
fn the_sweep_template_is_valid() {
    parse(&folder("template"), GOOD).expect("the template reads");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Any value of any type for any key of the sweep: read, or refused in one line naming the file
    /// and a key (never a panic).
    #[test]
    fn any_value_for_any_sweep_key(line in prop::sample::select(key_lines()), value in value()) {
        let dir = folder("cases");
        let mut lines: Vec<String> = GOOD.lines().map(str::to_string).collect();
        let key = lines[line].split(" = ").next().unwrap().to_string();
        lines[line] = format!("{key} = {value}");
        if let Err(e) = parse(&dir, &lines.join("\n")) {
            let message = e.to_string();
            prop_assert!(e.file.contains("sweep.toml"), "{message}");
            prop_assert!(!e.key.is_empty() || e.file.contains("sweep.toml:"), "{message}");
            prop_assert!(!message.contains('\n'), "{message}");
        }
    }
}
