//! The model registry: one row per stress law. A new law is its file in `src/physics/` and a row in
//! [`MODELS`]; scenario validation, messages, output file names, figures and checks read the table.

use super::Material;
use crate::physics::{Linear, Neo, NeoHookean, NeoHookeanCoefficients, StressLaw};
use std::sync::Arc;

/// Line pattern in figures; models and load phases are told apart by it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    Solid,
    Dashed,
    Dotted,
    Long,
}

/// What the rest of the tool needs to know about one law.
#[derive(Debug)]
pub struct ModelSpec {
    /// The name in scenario files (`models`), messages and run.json.
    pub name: &'static str,
    /// Lower-case prefix of the output files (`fib_fields.csv`, ...).
    pub file_prefix: &'static str,
    /// The law for a material (moduli over E_f).
    pub law: fn(&Material) -> Arc<dyn StressLaw>,
    /// Line pattern in figures (the paper's convention: FIB solid, NH dashed).
    pub dash: Dash,
    /// The benchmark's C and SciPy peers (`bench/peers/`) implement this law.
    pub bench_peers: bool,
}

/// Every law a scenario can name, in the order messages list them.
pub const MODELS: [ModelSpec; 4] = [
    ModelSpec {
        name: "FIB",
        file_prefix: "fib",
        // Validated when the scene was read (a distribution's parameters do not depend on theta_0).
        law: |m| m.fibrils.law(m.c_f, m.theta_0, m.e_m, m.nu).expect("fibril parameters are validated"),
        dash: Dash::Solid,
        bench_peers: true,
    },
    ModelSpec {
        name: "NH",
        file_prefix: "nh",
        law: |m| Arc::new(NeoHookean::new(NeoHookeanCoefficients::new(m.e_t, m.nu))),
        dash: Dash::Dashed,
        bench_peers: false,
    },
    ModelSpec {
        name: "linear",
        file_prefix: "linear",
        law: |m| Arc::new(Linear::new(m.e_t)),
        dash: Dash::Dotted,
        bench_peers: false,
    },
    ModelSpec {
        name: "neo",
        file_prefix: "neo",
        law: |m| Arc::new(Neo::new(m.m, m.nu)),
        dash: Dash::Long,
        bench_peers: false,
    },
];

/// A stress law of the registry, by its row.
#[derive(Clone, Copy)]
pub struct Model(&'static ModelSpec);

impl Model {
    /// Every registered model.
    pub fn all() -> impl Iterator<Item = Model> {
        MODELS.iter().map(Model)
    }

    /// The model a scenario names (exact spelling).
    pub fn parse(name: &str) -> Option<Self> {
        Self::all().find(|m| m.name() == name)
    }

    /// The model a figure's file prefix or law column names (either spelling, any case).
    pub fn from_key(key: &str) -> Option<Self> {
        Self::all().find(|m| m.name().eq_ignore_ascii_case(key) || m.file_prefix().eq_ignore_ascii_case(key))
    }

    /// The registered names as a message lists them: `"FIB", "NH", "linear" or "neo"`.
    pub fn choices() -> String {
        let names: Vec<String> = Self::all().map(|m| format!("\"{}\"", m.name())).collect();
        match names.split_last() {
            Some((last, [])) => last.clone(),
            Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
            None => String::new(),
        }
    }

    pub fn spec(self) -> &'static ModelSpec {
        self.0
    }

    pub fn name(self) -> &'static str {
        self.0.name
    }

    pub fn file_prefix(self) -> &'static str {
        self.0.file_prefix
    }

    /// This model's stress law for a material.
    pub fn law(self, material: &Material) -> Arc<dyn StressLaw> {
        (self.0.law)(material)
    }

    /// Whether the law has fibrils (and so s_f, s_m, e_f, e_m, R_c), asked of the law itself.
    pub fn has_fibrils(self, material: &Material) -> bool {
        self.law(material).components(0.0).is_some()
    }
}

impl PartialEq for Model {
    fn eq(&self, other: &Self) -> bool {
        self.name() == other.name()
    }
}

impl Eq for Model {}

impl std::hash::Hash for Model {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.name().hash(state)
    }
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl serde::Serialize for Model {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_prefixes_are_unique_and_round_trip() {
        for (i, a) in MODELS.iter().enumerate() {
            for b in &MODELS[i + 1..] {
                assert!(a.name != b.name && a.file_prefix != b.file_prefix, "{} / {}", a.name, b.name);
            }
            let m = Model::parse(a.name).unwrap();
            assert_eq!(
                (m.name(), Model::from_key(a.file_prefix), Model::from_key(&a.name.to_uppercase())),
                (a.name, Some(m), Some(m))
            );
        }
        assert_eq!(Model::parse("fib"), None);
        assert_eq!(Model::choices(), r#""FIB", "NH", "linear" or "neo""#);
    }
}
