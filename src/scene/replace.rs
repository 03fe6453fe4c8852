//! A scene with some of its scenario's keys set to new values, validated as a file would be: the
//! one way a caller changes a scene (a sweep's scenes, a fit's parameters, a sensitivity's
//! perturbations), so that every changed scene has passed the parser's checks.

use super::{Overrides, Scene, SceneError};
use toml::{Table, Value};

/// Set `value` at the dotted `path` in `table`, making the tables on the way; returns the value set.
/// An integral float replaces an integer key as an integer (so `linspace` can vary `mesh.cells`).
/// A mesh or rtol set (`mesh.cells`, `solver.rtol`) is the one run, as `--cells` and `--rtol`: it
/// removes `[solver] target`, which would choose them.
pub fn set_path(table: &mut Table, path: &str, value: &Value) -> Result<Value, String> {
    let mut parts: Vec<&str> = path.split('.').collect();
    let last = parts.pop().unwrap_or_default();
    if last.is_empty() || parts.iter().any(|p| p.is_empty()) {
        return Err(format!("{path:?} is not a dotted key path (e.g. material.E_f)"));
    }
    if matches!(path, "mesh.cells" | "solver.rtol") {
        if let Some(Value::Table(solver)) = table.get_mut("solver") {
            solver.remove("target");
        }
    }
    let mut at = table;
    for (depth, part) in parts.iter().enumerate() {
        let entry = at.entry(part.to_string()).or_insert_with(|| Value::Table(Table::new()));
        at = match entry {
            Value::Table(t) => t,
            _ => return Err(format!("{} is not a table in the base scenario", parts[..=depth].join("."))),
        };
    }
    let value = match (at.get(last), value) {
        (Some(Value::Integer(_)), Value::Float(x)) if x.fract() == 0.0 && x.abs() < 9e15 => Value::Integer(*x as i64),
        _ => value.clone(),
    };
    at.insert(last.to_string(), value.clone());
    Ok(value)
}

/// The value at the dotted `path` of a scenario's text, if the file sets it.
pub fn get_path<'a>(table: &'a Table, path: &str) -> Option<&'a Value> {
    let mut parts = path.split('.');
    let mut at = table.get(parts.next()?)?;
    for part in parts {
        at = at.as_table()?.get(part)?;
    }
    Some(at)
}

impl Scene {
    /// This scene with the keys at the dotted `paths` (`"material.E_f"`, `"mesh.cells"`) set to the
    /// values given, read and validated again from the changed text with the same command-line
    /// overrides, but for those of the keys set here (a value set here is the value run): the same
    /// checks and messages as the file itself (the key named by its path). Setting `mesh.cells` or
    /// `solver.rtol` sets the scene's `[solver] target` aside, as `--cells` and `--rtol` do.
    pub fn replace(&self, values: &[(&str, Value)]) -> Result<Scene, SceneError> {
        let err = |key: &str, message: String| SceneError { file: self.file.clone(), key: key.to_string(), message };
        let mut table: Table = toml::from_str(&self.source).map_err(|e| err("", e.message().replace('\n', " ")))?;
        let mut overrides = self.overrides.clone();
        for (path, value) in values {
            set_path(&mut table, path, value).map_err(|m| err(path, m))?;
            overrides.release(path);
            // A mesh or rtol set here is the one run (set_path removed the file's target).
            if matches!(*path, "mesh.cells" | "solver.rtol") {
                overrides.target = None;
            }
        }
        let text = toml::to_string(&table).map_err(|e| err("", e.to_string()))?;
        Scene::checked(&text, &self.file, &self.name, &overrides).map_err(|mut e| {
            // Type errors carry a line of the changed text, which is not the user's file.
            e.file.clone_from(&self.file);
            e
        })
    }

    /// The value the scenario's text gives at a dotted key path (`None` where the default applies).
    pub fn source_value(&self, path: &str) -> Option<Value> {
        let table: Table = toml::from_str(&self.source).ok()?;
        get_path(&table, path).cloned()
    }
}

impl Overrides {
    /// Drop the command-line value of the key at the dotted `path`, which a caller sets instead.
    fn release(&mut self, path: &str) {
        match path {
            "mesh.cells" => self.cells = None,
            "solver.rtol" => self.rtol = None,
            "solver.atol" => self.atol = None,
            "solver.method" => self.method = None,
            "solver.jacobian" => self.jacobian = None,
            "solver.target" => self.target = None,
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Overrides;

    #[test]
    fn paths_make_missing_tables_keep_integers_and_refuse_to_descend_into_values() {
        let mut t: Table = toml::from_str("[mesh]\ncells = 400\n[load]\ns_star = 0.1\n").unwrap();
        assert_eq!(set_path(&mut t, "mesh.cells", &Value::Float(50.0)), Ok(Value::Integer(50)));
        assert_eq!(t["mesh"]["cells"], Value::Integer(50));
        set_path(&mut t, "solver.rtol", &Value::Float(1e-4)).unwrap();
        assert_eq!(t["solver"]["rtol"], Value::Float(1e-4));
        assert_eq!(get_path(&t, "solver.rtol"), Some(&Value::Float(1e-4)));
        assert_eq!(get_path(&t, "solver.atol"), None);
        let e = set_path(&mut t, "load.s_star.x", &Value::Float(1.0)).unwrap_err();
        assert!(e.contains("load.s_star is not a table"), "{e}");
        assert!(set_path(&mut t, "load.", &Value::Float(1.0)).is_err());
    }

    const BASE: &str = "models = [\"FIB\"]\n[material]\nE_f = 2.0\n[load]\nkind = \"constant\"\ns_star = 0.069\nt_end = 1.0\n[output]\naverages = true\n";

    /// A replaced key reaches the scene as a file with that value would give it, the overrides
    /// still apply, and a value the parser refuses is refused with its key.
    #[test]
    fn a_replaced_scene_is_the_scene_of_the_changed_file() {
        let overrides = Overrides { cells: Some(20), ..Default::default() };
        let scene = Scene::from_toml(BASE, "base.toml", "base", &overrides).unwrap();
        let replaced =
            scene.replace(&[("material.E_f", Value::Float(3.0)), ("material.nu", Value::Float(0.3))]).unwrap();
        let direct =
            Scene::from_toml(&BASE.replace("E_f = 2.0", "E_f = 3.0\nnu = 0.3"), "base.toml", "base", &overrides)
                .unwrap();
        assert_eq!(replaced.material, direct.material);
        assert_eq!(replaced.material.e_f_gpa, 3.0);
        assert_eq!(replaced.cells, 20);
        // A key the command line also set takes the value set here.
        assert_eq!(scene.replace(&[("mesh.cells", Value::Integer(12))]).unwrap().cells, 12);
        assert_eq!(replaced.source_value("material.E_f"), Some(Value::Float(3.0)));
        let e = scene.replace(&[("material.nu", Value::Float(0.7))]).unwrap_err();
        assert_eq!(e.file, "base.toml");
        assert!(e.key.contains("nu"), "{e}");
        let e = scene.replace(&[("material.bogus", Value::Float(1.0))]).unwrap_err();
        assert!(e.to_string().contains("bogus"), "{e}");
    }
}
