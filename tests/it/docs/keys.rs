//! Every scenario key the parser accepts is in the scenario reference, and the documents' examples are valid: their scenarios parse, and the README's library example is the crate's doctest.

use super::*;

/// Every leaf of a TOML value as a dotted path; arrays of tables (`[[load.phases]]`) without index.
fn leaves(value: &toml::Value, path: &str, out: &mut BTreeSet<String>) {
    let join = |k: &str| if path.is_empty() { k.to_string() } else { format!("{path}.{k}") };
    match value {
        toml::Value::Table(t) => t.iter().for_each(|(k, v)| leaves(v, &join(k), out)),
        toml::Value::Array(items) if !items.is_empty() && items.iter().all(toml::Value::is_table) => {
            items.iter().for_each(|v| leaves(v, path, out))
        }
        _ => {
            out.insert(path.to_string());
        }
    }
}

/// The TOML files under a folder, recursively.
fn toml_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            toml_files(&path, out);
        } else if path.extension().is_some_and(|x| x == "toml") {
            out.push(path);
        }
    }
}

/// The keys whose value is a profile along Z (documented once, in *Profiles along Z*).
const PROFILES: [&str; 5] = [
    "heterogeneity.stiffness",
    "heterogeneity.permeability",
    "heterogeneity.c_f",
    "heterogeneity.theta_0",
    "material.breaking.broken.fraction",
];

/// The axis names a figure's options may set besides the output quantities.
const AXES: [&str; 4] = ["relative", "s_avg", "e_avg", "s_total"];

/// A document and its sections by heading.
struct Doc {
    name: &'static str,
    text: String,
}

impl Doc {
    fn new(name: &'static str) -> Doc {
        Doc { name, text: read(&Path::new(ROOT).join(name)) }
    }

    /// Whether `word` appears in backquotes, alone or as a `[section]`.
    fn has(&self, word: &str) -> bool {
        [format!("`{word}`"), format!("`[{word}]`"), format!("`[[{word}]]`")].iter().any(|w| self.text.contains(w))
    }

    /// The text from the heading that contains `heading` to the next heading of its level or above.
    fn section(&self, heading: &str) -> String {
        let lines: Vec<&str> = self.text.lines().collect();
        let level = |l: &str| l.chars().take_while(|&c| c == '#').count();
        let Some(start) = lines.iter().position(|l| l.starts_with('#') && l.contains(heading)) else {
            return String::new();
        };
        let end = lines[start + 1..]
            .iter()
            .position(|l| l.starts_with('#') && level(l) <= level(lines[start]))
            .map_or(lines.len(), |k| start + 1 + k);
        lines[start..end].join("\n")
    }
}

/// What is missing from docs/scenarios.md for the scenario key `path` (empty when documented).
fn undocumented(doc: &Doc, path: &str) -> Vec<String> {
    let missing = |word: &str| (!doc.has(word)).then(|| format!("{}: `{word}`", doc.name));
    if let Some(rest) = path.strip_prefix("laws.sets.").filter(|r| !["label", "model"].contains(r)) {
        // A law set takes the [material] keys.
        return undocumented(doc, &format!("material.{rest}"));
    }
    if let Some(p) = PROFILES.iter().find(|p| path.starts_with(&format!("{p}."))) {
        let leaf = &path[p.len() + 1..];
        let profiles = doc.section("Profiles along Z");
        let mut out: Vec<String> = missing(p).into_iter().collect();
        if !profiles.contains(&format!("`{leaf}`")) {
            out.push(format!("{}: `{leaf}` in *Profiles along Z* (for `{path}`)", doc.name));
        }
        return out;
    }
    let parts: Vec<&str> = path.split('.').collect();
    if parts[0] == "plot" && parts.len() >= 3 {
        let option = parts[2..].join(".");
        let is_axis = AXES.contains(&option.as_str()) || tendon::scene::Quantity::parse(&option).is_some();
        let generic = if is_axis { "plot.<figure>.<axis>".to_string() } else { format!("plot.<figure>.{option}") };
        return [missing(parts[1]), missing(&generic), is_axis.then(|| missing(&option)).flatten()]
            .into_iter()
            .flatten()
            .collect();
    }
    missing(path).into_iter().collect()
}

/// The error message of scenario text that must not parse.
fn refused(text: &str) -> String {
    let file = format!("{ROOT}/scenarios/probe.toml");
    match Scenario::from_toml(text, &file, "probe", &Overrides::default()) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.message,
    }
}

/// The names a message lists after `marker`, up to a closing parenthesis: `a, b or c`, `a and b`,
/// `"a", "b"`.
fn listed(message: &str, marker: &str) -> Vec<String> {
    let Some((_, rest)) = message.split_once(marker) else { return Vec::new() };
    let rest = rest.split(['(', ')']).next().unwrap_or(rest);
    rest.replace(" or ", ", ")
        .replace(" and ", ", ")
        .split(", ")
        .map(|s| s.trim().trim_matches('"').to_string())
        .filter(|s| !s.is_empty() && !s.contains(' '))
        .collect()
}

/// A valid scene, with `extra` appended (or prepended when it has no section of its own).
const BASE: &str =
    "models = [\"FIB\"]\n[load]\nkind = \"constant\"\ns_star = 0.01\nt_end = 1.0\n[output]\nprobes = [1.0]\n";

fn with(extra: &str) -> String {
    format!("{BASE}{extra}\n")
}

/// The names a refused scenario's message lists after `marker`, at least `least` of them.
fn names(text: &str, marker: &str, least: usize) -> Vec<String> {
    let message = refused(text);
    let names = listed(&message, marker);
    assert!(names.len() >= least, "expected {least} or more names after {marker:?} in: {message}");
    names
}

/// The keys, kinds and values the parser lists in its messages, each in the form that must appear
/// in docs/scenarios.md.
fn parser_lists() -> Vec<String> {
    let mut keys = Vec::new();
    let quoted = |v: &String| format!("\"{v}\"");
    let top = names(&format!("zzz = 1\n{BASE}"), "allowed here: ", 9);
    assert!(top.iter().any(|t| t == "laws"), "{top:?}");
    keys.extend(top);
    for section in ["material", "heterogeneity", "mesh", "solver"] {
        let found = names(&with(&format!("[{section}]\nzzz = 1")), "allowed here: ", 1);
        keys.extend(found.iter().map(|k| format!("{section}.{k}")));
    }
    keys.extend(names(&with("zzz = 1"), "allowed here: ", 7).iter().map(|k| format!("output.{k}")));
    keys.extend(names(&with("[laws]\nzzz = 1\nsets = []"), "allowed here: ", 4).iter().map(|k| format!("laws.{k}")));
    let breaking = names(&with("[material.breaking]\nzzz = 1"), "takes ", 2);
    keys.extend(breaking.iter().map(|k| format!("material.breaking.{k}")));
    let broken = "[material.breaking]\nbroken = { fraction = 0.1, which = \"uniform\", zzz = 1 }";
    keys.extend(names(&with(broken), "takes ", 2).iter().map(|k| format!("material.breaking.broken.{k}")));
    // Values, each documented in quotes.
    for (text, least) in [
        ("[solver]\nmethod = \"zzz\"", 2),
        ("[solver]\njacobian = \"zzz\"", 2),
        ("[solver]\nkernels = \"zzz\"", 2),
        ("[material]\npermeability = \"zzz\"", 3),
        ("[material.breaking]\nbroken = { fraction = 0.1, which = \"zzz\" }", 3),
        ("[plot.probes]\nunits = \"zzz\"", 2),
    ] {
        keys.extend(names(&with(text), "must be ", least).iter().map(quoted));
    }
    keys.extend(names(&BASE.replace("[\"FIB\"]", "[\"zzz\"]"), "must be ", 4).iter().map(quoted));
    // The load kinds and the keys of each.
    let constant = "kind = \"constant\"\ns_star = 0.01\nt_end = 1.0";
    let kinds = names(&BASE.replace("\"constant\"", "\"zzz\""), "must be ", 8);
    keys.extend(kinds.iter().map(quoted));
    for kind in &kinds {
        let text = BASE.replace(constant, &format!("kind = \"{kind}\"\nzzz = 1"));
        keys.extend(names(&text, "(which takes ", 1).iter().map(|k| format!("load.{k}")));
    }
    let protocol = |phase: &str| {
        let phases = format!("kind = \"protocol\"\n[[load.phases]]\ncontrol = \"stress\"\nduration = 1.0\n{phase}\n");
        BASE.replace(constant, &phases)
    };
    let phase = names(&protocol("shape = \"constant\"\nvalue = 0.01\nzzz = 1"), "allowed here: ", 9);
    keys.extend(phase.iter().map(|k| format!("load.phases.{k}")));
    keys.extend(names(&protocol("shape = \"zzz\""), "must be ", 4).iter().map(quoted));
    let control = protocol("shape = \"constant\"\nvalue = 0.01").replace("\"stress\"", "\"zzz\"");
    keys.extend(names(&control, "must be ", 2).iter().map(quoted));
    // Output quantities, figures and their options.
    keys.extend(names(&with("fields = [\"zzz\"]"), "must be one of ", 10));
    keys.extend(names(&with("[plot]\nfigures = [\"zzz\"]"), "expected one of: ", 10));
    let options = names(&with("[plot.probes]\nzzz = 1"), "expected ", 8);
    assert!(options.iter().any(|o| o == "inset"), "{options:?}");
    keys.extend(options.iter().map(|o| format!("plot.<figure>.{o}")));
    keys.push("plot.<figure>.<axis>".into());
    keys.extend(names(&with("[plot.probes]\nzzz = 1"), "an axis (", 10));
    let inset = names(&with("[plot.probes]\ninset = { zzz = 1 }"), "expected ", 3);
    keys.extend(inset.iter().map(|k| format!("plot.<figure>.inset.{k}")));
    // Distributions of critical stretch and of failure strain, and the keys of each.
    let recruitment = |rest: &str| with(&format!("[material.recruitment]\ndistribution = {rest}"));
    let distributions = names(&recruitment("\"zzz\""), "must be ", 8);
    keys.extend(distributions.iter().map(quoted));
    keys.push("material.recruitment.distribution".into());
    for name in &distributions {
        let found = names(&recruitment(&format!("\"{name}\"\nzzz = 1")), "(which takes ", 0);
        keys.extend(found.iter().map(|k| format!("material.recruitment.{k}")));
    }
    let strain = |rest: &str| with(&format!("[material.breaking]\nfailure_strain = {{ distribution = {rest} }}"));
    let strains = names(&strain("\"zzz\""), "must be ", 6);
    keys.extend(strains.iter().map(quoted));
    keys.push("material.breaking.failure_strain.distribution".into());
    for name in &strains {
        let found = names(&strain(&format!("\"{name}\", zzz = 1")), "(which takes ", 1);
        keys.extend(found.iter().map(|k| format!("material.breaking.failure_strain.{k}")));
    }
    keys
}

/// Profile shapes and their keys, from the parser's messages: documented in *Profiles along Z*.
fn profile_lists() -> Vec<String> {
    let mut keys = Vec::new();
    let message = refused(&with("[heterogeneity]\nstiffness = { shape = \"zzz\" }"));
    let shapes = listed(&message, "with shape = ");
    assert!(shapes.len() >= 4, "{message}");
    for shape in shapes {
        keys.push(format!("\"{shape}\""));
        let message = refused(&with(&format!("[heterogeneity]\nstiffness = {{ shape = \"{shape}\", zzz = 1 }}")));
        let names = listed(&message, "(which takes ");
        assert!(!names.is_empty(), "{message}");
        keys.extend(names);
    }
    keys
}

#[test]
fn every_scenario_key_is_in_the_scenario_reference() {
    let doc = Doc::new("docs/scenarios.md");
    let sweeps = Doc::new("docs/sweeps.md");
    let mut files = Vec::new();
    toml_files(&Path::new(ROOT).join("scenarios"), &mut files);
    assert!(files.len() >= 60, "the shipped scenarios: {}", files.len());
    let mut missing = BTreeSet::new();
    let fits = Doc::new("docs/fit.md");
    let (mut scenario_keys, mut sweep_keys) = (BTreeSet::new(), BTreeSet::new());
    for file in &files {
        let value: toml::Value = toml::from_str(&read(file)).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        if let Some(table) = value.as_table().filter(|t| t.contains_key("experiments")) {
            // A fit file: its own keys in docs/fit.md, the scenario paths it fits in docs/scenarios.md.
            for (section, entries) in table {
                for (key, entry) in entries
                    .as_table()
                    .into_iter()
                    .flatten()
                    .chain(entries.as_array().into_iter().flatten().filter_map(|e| e.as_table()).flatten())
                {
                    let word = if section == "parameters" {
                        missing.extend(undocumented(&doc, key));
                        entry
                            .as_table()
                            .into_iter()
                            .flatten()
                            .map(|(leaf, _)| format!("parameters.\"<path>\".{leaf}"))
                            .collect()
                    } else {
                        vec![format!("{section}.{key}")]
                    };
                    missing.extend(word.into_iter().filter(|w| !fits.has(w)).map(|w| format!("{}: `{w}`", fits.name)));
                }
            }
            continue;
        }
        let is_sweep = value.get("base").is_some();
        leaves(&value, "", if is_sweep { &mut sweep_keys } else { &mut scenario_keys });
    }
    assert!(scenario_keys.len() >= 80, "{}", scenario_keys.len());
    for key in &scenario_keys {
        missing.extend(undocumented(&doc, key));
    }
    // A sweep file: its own keys in docs/sweeps.md, the scenario paths it varies in docs/scenarios.md.
    for key in &sweep_keys {
        let (head, rest) = key.split_once('.').unwrap_or((key, ""));
        match head {
            "vary" | "zip" | "sample" if !["n", "seed"].contains(&rest) => {
                let (path, how) = match rest.rsplit_once('.') {
                    Some((p, h @ ("linspace" | "logspace" | "log"))) => (p, Some(h)),
                    _ => (rest, None),
                };
                missing.extend(undocumented(&doc, path));
                for word in [Some(head), how].into_iter().flatten() {
                    if !sweeps.has(word) {
                        missing.insert(format!("{}: `{word}`", sweeps.name));
                    }
                }
            }
            "metrics" => {
                let leaf = key.rsplit('.').next().unwrap();
                if !sweeps.has(&format!("metrics.<name>.{leaf}")) {
                    missing.insert(format!("{}: `metrics.<name>.{leaf}`", sweeps.name));
                }
            }
            "plot" => missing.extend(undocumented(&doc, key)),
            _ if !sweeps.has(key) => {
                missing.insert(format!("{}: `{key}`", sweeps.name));
            }
            _ => {}
        }
    }
    for key in parser_lists() {
        if !doc.has(&key) {
            missing.insert(format!("{}: `{key}` (from the parser's messages)", doc.name));
        }
    }
    let profiles = doc.section("Profiles along Z");
    for word in profile_lists() {
        if !profiles.contains(&format!("`{word}`")) {
            missing.insert(format!("{}: `{word}` in *Profiles along Z*", doc.name));
        }
    }
    assert!(missing.is_empty(), "undocumented:\n{}", missing.into_iter().collect::<Vec<_>>().join("\n"));
}

#[test]
fn the_key_check_sees_a_missing_key() {
    let text = "## Profiles along Z\n`shape` `depth`\n## Next\n\
                `material.E_f` `heterogeneity.stiffness` `laws.sets.label` `plot.<figure>.t` `probes`\n";
    let doc = Doc { name: "test", text: text.into() };
    for documented in
        ["material.E_f", "laws.sets.E_f", "heterogeneity.stiffness.depth", "plot.probes.t", "laws.sets.label"]
    {
        assert!(undocumented(&doc, documented).is_empty(), "{documented}");
    }
    for missing in [
        "material.E_m",
        "heterogeneity.stiffness.width",
        "heterogeneity.c_f.depth",
        "plot.probes.Z",
        "plot.hysteresis.t",
    ] {
        assert!(!undocumented(&doc, missing).is_empty(), "{missing}");
    }
    assert_eq!(listed("must be \"ida\" or \"cvode\"", "must be "), ["ida", "cvode"]);
    assert_eq!(listed("x (which takes s_star, t1, t2)", "(which takes "), ["s_star", "t1", "t2"]);
}

/// The TOML blocks of a document that are whole scenarios (they name their models, or are a `[laws]`
/// table).
fn scenario_examples(doc: &str) -> Vec<String> {
    let mut blocks = Vec::new();
    let mut current: Option<String> = None;
    for line in read(&Path::new(ROOT).join(doc)).lines() {
        match (&mut current, line.trim_start()) {
            (None, l) if l.starts_with("```toml") => current = Some(String::new()),
            (Some(block), l) if l.starts_with("```") => {
                if block.lines().any(|l| l.starts_with("models =")) || block.starts_with("[laws]") {
                    blocks.push(std::mem::take(block));
                }
                current = None;
            }
            (Some(block), _) => {
                block.push_str(line);
                block.push('\n');
            }
            _ => {}
        }
    }
    blocks
}

#[test]
fn the_scenario_examples_are_valid_scenarios() {
    let mut count = 0;
    for doc in ["README.md", "docs/scenarios.md"] {
        for block in scenario_examples(doc) {
            let file = format!("{ROOT}/scenarios/example.toml");
            if let Err(e) = Scenario::from_toml(&block, &file, "example", &Overrides::default()) {
                panic!("{doc}: an example is not a valid scenario: {e}\n{block}");
            }
            count += 1;
        }
    }
    assert!(count >= 3, "{count} examples");
}

/// The README's library example is the crate's doctest (which `cargo test --doc` runs), so that it
/// cannot fall behind the library: the lines of `src/lib.rs`'s example, less its hidden lines.
#[test]
fn the_readme_s_library_example_is_the_crate_s_doctest() {
    let readme = read(&Path::new(ROOT).join("README.md"));
    let example = readme.split("```rust\n").nth(1).and_then(|rest| rest.split("\n```").next());
    let lib = read(&Path::new(ROOT).join("src/lib.rs"));
    let doc: Vec<&str> =
        lib.lines().filter_map(|l| l.strip_prefix("//!")).map(|l| l.strip_prefix(' ').unwrap_or(l)).collect();
    let start = doc.iter().position(|l| *l == "```").expect("src/lib.rs has an example") + 1;
    let end = start + doc[start..].iter().position(|l| *l == "```").expect("the example ends");
    let doctest: Vec<&str> = doc[start..end].iter().copied().filter(|l| !l.starts_with("# ")).collect();
    assert_eq!(example, Some(doctest.join("\n").as_str()), "README.md's ```rust block and src/lib.rs's example differ");
}
