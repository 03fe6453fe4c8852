//! The layering of ARCHITECTURE.md holds: no module of `src/` uses a module of its own layer or of
//! one above it. The layers are read from ARCHITECTURE.md itself, and the imports from every
//! `crate::` path (and every `super::` path that climbs to the crate root) in the sources.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The declared layers: module name -> layer number (1 at the bottom), from the numbered items of
/// the "## Layers" section, each naming its modules in backticks before its first colon.
fn declared_layers(architecture: &str) -> BTreeMap<String, usize> {
    let section = architecture.split("\n## Layers").nth(1).expect("ARCHITECTURE.md has a ## Layers section");
    let section = section.split("\n## ").next().unwrap_or_default();
    let mut layers = BTreeMap::new();
    for line in section.lines() {
        let Some((number, rest)) = line.split_once(". ") else { continue };
        let Ok(layer) = number.trim().parse::<usize>() else { continue };
        let head = rest.split(':').next().unwrap_or_default();
        for (k, name) in head.split('`').enumerate() {
            if k % 2 == 1 {
                assert!(layers.insert(name.to_string(), layer).is_none(), "{name} is in two layers");
            }
        }
    }
    layers
}

/// The module path of a source file below `src/` (`drive/mod.rs` -> [drive], `drive/ida.rs` ->
/// [drive, ida]); the top-level module is its first element.
fn module_path(relative: &Path) -> Vec<String> {
    let mut parts: Vec<String> = relative.iter().map(|p| p.to_string_lossy().into_owned()).collect();
    let last = parts.pop().unwrap_or_default();
    if last != "mod.rs" {
        parts.push(last.trim_end_matches(".rs").to_string());
    }
    parts
}

/// Every top-level module a source file's code refers to, with the line: `crate::x`, `crate::{x,
/// ..}` and `super::` chains that climb out of the top-level module (`known` tells a top-level
/// module from an item of a module declared inline, which such a chain may also reach). Comments
/// are skipped.
fn references(source: &str, path: &[String], known: &BTreeMap<String, usize>) -> Vec<(usize, String)> {
    let mut found = Vec::new();
    for (i, line) in source.lines().enumerate() {
        let code = line.split("//").next().unwrap_or_default();
        let mut rest = code;
        while let Some(at) = rest.find("crate::") {
            let after = &rest[at + "crate::".len()..];
            let word = |s: &str| s.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect::<String>();
            if let Some(group) = after.strip_prefix('{') {
                let inner = group.split('}').next().unwrap_or_default();
                found.extend(inner.split(',').map(|item| (i + 1, word(item.trim()))));
            } else {
                found.push((i + 1, word(after)));
            }
            rest = after;
        }
        let mut rest = code;
        while let Some(at) = rest.find("super::") {
            let preceded = rest[..at].chars().next_back().is_some_and(|c| c.is_alphanumeric() || c == '_');
            let chain = &rest[at..];
            let mut supers = 0;
            while chain["super::".len() * supers..].starts_with("super::") {
                supers += 1;
            }
            if !preceded && supers >= path.len() {
                let after = &chain["super::".len() * supers..];
                let name: String = after.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
                if known.contains_key(&name) {
                    found.push((i + 1, name));
                }
            }
            rest = &chain["super::".len() * supers.max(1)..];
        }
    }
    found.retain(|(_, name)| !name.is_empty() && name != "self");
    found
}

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Each import against the layers, as `file:line: a uses b (layer m, not below n)`.
fn violations(layers: &BTreeMap<String, usize>, files: &[(PathBuf, String)]) -> Vec<String> {
    let mut wrong = Vec::new();
    for (relative, source) in files {
        let path = module_path(relative);
        let Some(own) = path.first() else { continue };
        let Some(&level) = layers.get(own) else { continue };
        for (line, used) in references(source, &path, layers) {
            if &used == own {
                continue;
            }
            match layers.get(&used) {
                Some(&other) if other < level => {}
                Some(&other) => wrong.push(format!(
                    "{}:{line}: {own} (layer {level}) uses {used} (layer {other}): only layers below {level} may be used",
                    relative.display()
                )),
                None => wrong.push(format!("{}:{line}: {own} uses {used}, which no layer lists", relative.display())),
            }
        }
    }
    wrong
}

#[test]
fn no_module_uses_one_of_its_own_layer_or_above() {
    let architecture = std::fs::read_to_string(Path::new(ROOT).join("ARCHITECTURE.md")).unwrap();
    let layers = declared_layers(&architecture);
    let src = Path::new(ROOT).join("src");
    let mut paths = Vec::new();
    sources(&src, &mut paths);
    let files: Vec<(PathBuf, String)> = paths
        .iter()
        .map(|p| (p.strip_prefix(&src).unwrap().to_path_buf(), std::fs::read_to_string(p).unwrap()))
        // The crate root, and the command line (`src/bin/`), which sits on top of every layer.
        .filter(|(relative, _)| relative != Path::new("lib.rs") && !relative.starts_with("bin"))
        .collect();
    // Every top-level module is in a layer, and every layer's module exists.
    let mut top: Vec<String> = files.iter().filter_map(|(r, _)| module_path(r).first().cloned()).collect();
    top.sort();
    top.dedup();
    let listed: Vec<String> = layers.keys().cloned().collect();
    assert_eq!(top, listed, "the top-level modules of src/ and the modules ARCHITECTURE.md lists differ");
    let wrong = violations(&layers, &files);
    assert!(wrong.is_empty(), "imports against ARCHITECTURE.md's layers:\n{}", wrong.join("\n"));
}

/// The checker sees each form an import can take, so that the test above cannot pass by missing one.
#[test]
fn a_planted_back_import_is_found_in_each_form() {
    let layers: BTreeMap<String, usize> =
        [("physics", 1), ("scene", 3), ("plot", 6)].into_iter().map(|(m, l)| (m.to_string(), l)).collect();
    let planted = |file: &str, code: &str| violations(&layers, &[(PathBuf::from(file), code.to_string())]);
    for (file, code) in [
        ("physics/fib.rs", "use crate::plot::Dash;"),
        ("physics/mod.rs", "let x = crate::scene::QUANTITIES;"),
        ("physics/fib.rs", "use crate::{physics::Fib, scene::Model};"),
        ("physics/recruitment/mod.rs", "use super::super::scene::Model;"),
        ("scene/mod.rs", "use crate::plot::PlotOptions;"),
        ("scene/load/mod.rs", "fn f() -> super::super::super::plot::Dash { todo!() }"),
        ("physics/fib.rs", "use crate::sweep::Sweep;"),
    ] {
        assert_eq!(planted(file, code).len(), 1, "{file}: {code}");
    }
    // Downward imports, a module's own paths, comments and `super::` within a module are fine.
    for (file, code) in [
        ("scene/mod.rs", "use crate::physics::Fib;"),
        ("plot/style.rs", "use crate::scene::Dash; use crate::plot::Figure;"),
        ("physics/fib.rs", "// see crate::plot::Dash"),
        ("scene/load/mod.rs", "use super::Material;"),
        ("physics/recruitment/paper.rs", "use super::super::Fib;"),
    ] {
        assert_eq!(planted(file, code), Vec::<String>::new(), "{file}: {code}");
    }
}
