//! Property-based tests of the scenario parser and validator: no input panics, and every rejection
//! names a key or a line.

use proptest::prelude::*;
use tendon::scene::{Overrides, Scene, SceneError};

/// A valid scene touching every section; the properties mutate it.
const GOOD: &str = r#"models = ["FIB", "NH"]
[material]
E_f = 2.8
nu = 0.3
theta_0 = 0.29
Phi_0 = 0.55
[load]
kind = "load-unload"
s_star = 0.069
t1 = 3.0
t2 = 6.0
[mesh]
cells = 50
[solver]
rtol = 1e-6
atol = 1e-9
max_order = 5
[output]
times = [1.0, 6.0]
fields = ["phi"]
probes = [1.0]
probe_fields = ["phi", "R_c"]
averages = true
"#;

/// Every `key = value` line of the template, by line index.
fn key_lines() -> Vec<usize> {
    GOOD.lines().enumerate().filter(|(_, l)| l.contains(" = ")).map(|(i, _)| i).collect()
}

fn parse(text: &str) -> Result<Scene, SceneError> {
    Scene::from_toml(text, "scene.toml", "scene", &Overrides::default())
}

/// A rejection names a key, or the line (`scene.toml:N`), and is one line.
fn names_key_or_line(e: &SceneError) -> bool {
    let line = e.file.strip_prefix("scene.toml:").is_some_and(|n| n.parse::<usize>().is_ok_and(|n| n >= 1));
    (line || !e.key.is_empty()) && !e.to_string().contains('\n')
}

/// TOML values of every type, including the awkward numbers.
pub(crate) fn value() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        any::<i64>().prop_map(|v| v.to_string()),
        any::<f64>().prop_map(|v| format!("{v:e}")),
        prop_oneof![Just("nan"), Just("inf"), Just("-inf"), Just("0.0"), Just("-0.0"), Just("1e-300"), Just("1e300")]
            .prop_map(str::to_string),
        any::<bool>().prop_map(|v| v.to_string()),
        "[a-zA-Z_ -]{0,12}".prop_map(|s| format!("\"{s}\"")),
    ];
    leaf.prop_recursive(2, 8, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(|v| format!("[{}]", v.join(", "))),
            prop::collection::vec(inner, 0..3).prop_map(|v| {
                let pairs: Vec<String> = v.iter().enumerate().map(|(i, x)| format!("k{i} = {x}")).collect();
                format!("{{ {} }}", pairs.join(", "))
            }),
        ]
    })
}

#[test]
fn the_template_is_valid() {
    parse(GOOD).expect("the template parses");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    /// Any value of any type for any key: accepted, or rejected naming that key or its line.
    #[test]
    fn any_value_for_any_key(line in prop::sample::select(key_lines()), value in value()) {
        let mut lines: Vec<String> = GOOD.lines().map(str::to_string).collect();
        let key = lines[line].split(" = ").next().unwrap_or_default().to_string();
        lines[line] = format!("{key} = {value}");
        let text = lines.join("\n");
        if let Err(e) = parse(&text) {
            prop_assert!(names_key_or_line(&e), "{e}");
            // A value of the wrong type is reported at its own key.
            if e.message.starts_with("expected ") {
                prop_assert!(e.key.contains(&key), "{e} does not name {key}");
                prop_assert_eq!(e.file.clone(), format!("scene.toml:{}", line + 1));
            }
        }
    }

    /// Lines dropped, repeated or swapped: never a panic, every rejection located.
    #[test]
    fn shuffled_lines(ops in prop::collection::vec((0usize..3, 0usize..24, 0usize..24), 1..6)) {
        let mut lines: Vec<&str> = GOOD.lines().collect();
        for (op, a, b) in ops {
            let (a, b) = (a % lines.len(), b % lines.len());
            match op {
                0 if lines.len() > 1 => {
                    lines.remove(a);
                }
                1 => lines.insert(b, lines[a]),
                _ => lines.swap(a, b),
            }
        }
        if let Err(e) = parse(&lines.join("\n")) {
            prop_assert!(names_key_or_line(&e), "{e}");
        }
    }

    /// Arbitrary text, and the template with arbitrary bytes spliced in: never a panic.
    #[test]
    fn arbitrary_text(junk in ".{0,40}", at in 0usize..1000) {
        for text in [junk.clone(), {
            let mut t = GOOD.to_string();
            let at = (0..=at.min(t.len())).rev().find(|&i| t.is_char_boundary(i)).unwrap_or(0);
            t.insert_str(at, &junk);
            t
        }] {
            if let Err(e) = parse(&text) {
                prop_assert!(names_key_or_line(&e), "{e}");
            }
        }
    }

    /// Command-line overrides of any value: accepted only when valid, else named as from the flag.
    #[test]
    fn any_override(cells in any::<i64>(), rtol in any::<f64>(), atol in any::<f64>()) {
        let overrides = Overrides { cells: Some(cells), rtol: Some(rtol), atol: Some(atol), ..Default::default() };
        match Scene::from_toml(GOOD, "scene.toml", "scene", &overrides) {
            Ok(scene) => {
                prop_assert!(cells >= 2 && scene.cells() as i64 == cells);
                prop_assert!(rtol > 0.0 && rtol < 1.0 && atol > 0.0 && atol.is_finite());
            }
            Err(e) => prop_assert!(e.key.contains("(from --"), "{e}"),
        }
    }
}
