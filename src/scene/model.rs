//! The model registry: one row per stress law. A new law is its file in `src/physics/` and a row in
//! [`MODELS`]; scenario validation, messages, output file names, figures and checks read the table.

use super::Material;
use crate::physics::{Linear, Neo, NeoHookean, NeoHookeanCoefficients, StressLaw};
use std::sync::Arc;

/// Line pattern in figures; models and load phases are told apart by it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    /// A solid line.
    Solid,
    /// A dashed line.
    Dashed,
    /// A dotted line.
    Dotted,
    /// Long dashes.
    Long,
}

/// A number a law takes beyond the shared material: a key of `[material]` and `[[laws.sets]]` that
/// the law's row owns, with its default, its allowed values and its place in the scene's identity.
#[derive(Debug)]
pub struct LawParameter {
    /// The key as written in a scenario, in messages and in run.json's `material`.
    pub key: &'static str,
    /// A modulus is written in GPa and kept over E_f; anything else is kept as written.
    pub modulus: bool,
    /// The kept value when the scenario does not give one, from the rest of the material.
    pub default: fn(&Material) -> f64,
    /// Whether a written value is allowed, and the allowed values as a message says them.
    pub allowed: (fn(f64) -> bool, &'static str),
    /// Recorded in run.json's `material`, and so in the scene's identity, even when not given: for
    /// a parameter that scenes recorded before its law's row owned it. Any other is recorded only
    /// when given, so that adding a law changes no existing `scene_hash`.
    pub always_recorded: bool,
}

/// The values of every registered law parameter in a material (kept units), each with whether the
/// scenario gave it. A parameter missing here (a hand-built material) takes its default.
#[derive(Debug, Clone, Default)]
pub struct LawParameters(Vec<(&'static LawParameter, f64, bool)>);

impl LawParameters {
    /// `parameter`'s kept value in `material`.
    pub fn value(&self, parameter: &LawParameter, material: &Material) -> f64 {
        match self.0.iter().find(|(p, _, _)| p.key == parameter.key) {
            Some(&(_, value, _)) => value,
            None => (parameter.default)(material),
        }
    }

    /// Sets `parameter` to `value` (kept units), `given` by the scenario or not.
    pub(crate) fn set(&mut self, parameter: &'static LawParameter, value: f64, given: bool) {
        self.0.retain(|(p, _, _)| p.key != parameter.key);
        self.0.push((parameter, value, given));
    }

    /// Whether the scenario gave `parameter`.
    pub fn given(&self, parameter: &LawParameter) -> bool {
        self.0.iter().any(|(p, _, given)| p.key == parameter.key && *given)
    }
}

impl PartialEq for LawParameters {
    fn eq(&self, other: &Self) -> bool {
        let key = |v: &Self| v.0.iter().map(|(p, value, given)| (p.key, *value, *given)).collect::<Vec<_>>();
        key(self) == key(other)
    }
}

/// As the entries of run.json's `material`: the parameters given, and those always recorded.
impl serde::Serialize for LawParameters {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let recorded: Vec<_> = self.0.iter().filter(|(p, _, given)| *given || p.always_recorded).collect();
        let mut map = serializer.serialize_map(Some(recorded.len()))?;
        for (p, value, _) in recorded {
            map.serialize_entry(p.key, value)?;
        }
        map.end()
    }
}

/// Every registered law parameter, in [`MODELS`] order (their keys are unique: a test checks it).
pub fn law_parameters() -> impl Iterator<Item = &'static LawParameter> {
    MODELS.iter().flat_map(|m| m.parameters.iter())
}

/// A positive modulus in GPa (kept over E_f).
const POSITIVE_MODULUS: (fn(f64) -> bool, &str) = (|v| v > 0.0, "a positive modulus in GPa");

/// What the rest of the tool needs to know about one law.
#[derive(Debug)]
pub struct ModelSpec {
    /// The name in scenario files (`models`), messages and run.json.
    pub name: &'static str,
    /// Lower-case prefix of the output files (`fib_fields.csv`, ...).
    pub file_prefix: &'static str,
    /// The law for a material (moduli over E_f) and the values of the row's `parameters`, in order.
    pub law: fn(&Material, &[f64]) -> Arc<dyn StressLaw>,
    /// The numbers this law takes beyond the shared material.
    pub parameters: &'static [LawParameter],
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
        law: |m, _| m.fibrils.law(m.c_f, m.theta_0, m.e_m, m.nu).expect("fibril parameters are validated"),
        parameters: &[],
        dash: Dash::Solid,
        bench_peers: true,
    },
    ModelSpec {
        name: "NH",
        file_prefix: "nh",
        law: |m, _| Arc::new(NeoHookean::new(NeoHookeanCoefficients::new(m.e_t, m.nu))),
        parameters: &[],
        dash: Dash::Dashed,
        bench_peers: false,
    },
    ModelSpec {
        name: "linear",
        file_prefix: "linear",
        law: |m, _| Arc::new(Linear::new(m.e_t)),
        parameters: &[],
        dash: Dash::Dotted,
        bench_peers: false,
    },
    ModelSpec {
        name: "neo",
        file_prefix: "neo",
        law: |m, p| Arc::new(Neo::new(p[0], m.nu)),
        // M, the oedometric modulus; by default E_T, so that neo and NH start with the same stiffness.
        parameters: &[LawParameter {
            key: "M",
            modulus: true,
            default: |m| m.e_t,
            allowed: POSITIVE_MODULUS,
            always_recorded: true,
        }],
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

    /// The model's row of [`MODELS`].
    pub fn spec(self) -> &'static ModelSpec {
        self.0
    }

    /// The name in scenario files, messages and run.json.
    pub fn name(self) -> &'static str {
        self.0.name
    }

    /// The prefix of its output files.
    pub fn file_prefix(self) -> &'static str {
        self.0.file_prefix
    }

    /// This model's stress law for a material.
    pub fn law(self, material: &Material) -> Arc<dyn StressLaw> {
        let values: Vec<f64> = self.0.parameters.iter().map(|p| material.law_parameters.value(p, material)).collect();
        (self.0.law)(material, &values)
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
    use crate::physics::{invert_stress, steady_state, Stiffened};
    use crate::scene::{Overrides, Scene};

    /// The paper's base material, as a scenario without `[material]` gets it.
    fn paper_material() -> Material {
        let text =
            "models = [\"FIB\"]\n[load]\nkind = \"constant\"\ns_star = 0.069\nt_end = 1.0\n[output]\naverages = true\n";
        Scene::from_toml(text, "paper.toml", "paper", &Overrides::default()).unwrap().material
    }

    /// Every registered law at the paper's parameters (with its parameters' defaults).
    fn registered_laws() -> Vec<Arc<dyn StressLaw>> {
        let material = paper_material();
        Model::all().map(|m| m.law(&material)).collect()
    }

    /// A law names itself in messages (`NoPreimage`) as its row and scenario files name it; a
    /// stiffened law by the law it scales.
    #[test]
    fn laws_are_named_as_their_rows() {
        for (law, row) in registered_laws().iter().zip(&MODELS) {
            assert_eq!(law.name(), row.name);
            assert_eq!(Stiffened::new(law.clone(), 0.5).name(), row.name);
        }
    }

    #[test]
    fn inversion_round_trips_for_every_law() {
        for law in &registered_laws() {
            for &s in &[-0.01, -1e-4, 0.0, 1e-8, 1e-4, 0.0025, 0.014, 0.024642857142857144, 0.25, 0.5] {
                let phi = invert_stress(law.as_ref(), s).unwrap();
                let back = law.stress(phi);
                // A few ulps: the law sums two or three terms of similar size.
                assert!(
                    (back - s).abs() <= 8.0 * f64::EPSILON * s.abs().max(1e-300),
                    "{} s={s} phi={phi} back={back}",
                    law.name()
                );
            }
        }
    }

    /// A law claims a linear modulus E (which makes `converge` call the consolidation series exact)
    /// exactly when its stress is E phi: the linear law's secant is its modulus at every strain, and
    /// the others' secants differ between strains, so they claim none.
    #[test]
    fn only_a_linear_law_claims_a_linear_modulus() {
        for law in &registered_laws() {
            let secants: Vec<f64> = [-0.02, 0.01, 0.05].iter().map(|&phi| law.stress(phi) / phi).collect();
            let linear = secants.iter().all(|s| (s - secants[0]).abs() <= 1e-14 * secants[0].abs());
            match law.linear_modulus() {
                Some(e) => assert!(linear && (e - secants[0]).abs() <= 1e-14 * e, "{}: E = {e}", law.name()),
                None => assert!(!linear, "{} is linear but claims no modulus", law.name()),
            }
        }
    }

    /// A law whose slope stays positive (scanned over -0.5 < phi < 2) claims no softening point, and
    /// its steady state is its inverse.
    #[test]
    fn an_increasing_law_does_not_soften() {
        for law in &registered_laws() {
            assert!((0..=2500).all(|i| law.dstress(-0.5 + 0.001 * i as f64) > 0.0), "{}", law.name());
            assert_eq!(law.softens_at(), None, "{}", law.name());
            for s in [-0.01, 0.02, 0.5] {
                let phi = steady_state(law.as_ref(), s).expect("a preimage");
                assert!((law.stress(phi) - s).abs() <= 1e-14, "{}: s'({phi}) vs {s}", law.name());
            }
        }
    }

    #[test]
    fn batch_evaluation_is_the_pointwise_one() {
        let mut laws = registered_laws();
        laws.extend(registered_laws().into_iter().map(|law| Arc::new(Stiffened::new(law, 0.4)) as Arc<dyn StressLaw>));
        // Every FIB branch (slack, toe, taut) and the switches between them.
        let phi_c = crate::physics::Fib::paper().phi_c();
        let phi: Vec<f64> = (0..200).map(|i| -0.05 + 0.001 * i as f64).chain([0.0, phi_c, -0.0]).collect();
        for law in &laws {
            let (mut s, mut d) = (vec![f64::NAN; phi.len()], vec![f64::NAN; phi.len()]);
            law.stress_and_slope_into(&phi, &mut s, &mut d);
            for (i, &p) in phi.iter().enumerate() {
                let (si, di) = law.stress_and_slope(p);
                assert_eq!((s[i].to_bits(), d[i].to_bits()), (si.to_bits(), di.to_bits()), "{} phi={p}", law.name());
            }
        }
    }

    /// A law parameter's key is its own: no two rows share one, and none is a key the material
    /// section already takes; its default is allowed.
    #[test]
    fn law_parameters_have_their_own_keys_and_allowed_defaults() {
        let material = paper_material();
        let keys: Vec<&str> = law_parameters().map(|p| p.key).collect();
        let fixed = ["E_f", "E_m", "E_T", "c_f", "theta_0", "nu", "Phi_0", "permeability", "crimped_stiffness"];
        for (i, p) in law_parameters().enumerate() {
            assert!(!keys[i + 1..].contains(&p.key) && !fixed.contains(&p.key), "{}", p.key);
            let scale = if p.modulus { material.e_f_gpa } else { 1.0 };
            assert!((p.allowed.0)((p.default)(&material) * scale), "{}'s default", p.key);
        }
    }

    /// The neo law's modulus M: by default E_T (neo and NH start with the same stiffness), given in
    /// GPa and kept over E_f, inherited by a law set, refused out of range naming its key, listed
    /// among the keys a material takes.
    #[test]
    fn the_neo_modulus_is_its_rows_parameter() {
        let scene = |material: &str| {
            let text = format!(
                "models = [\"neo\"]\n[material]\n{material}\n[load]\nkind = \"constant\"\ns_star = 0.069\nt_end = 1.0\n[output]\naverages = true\n"
            );
            Scene::from_toml(&text, "neo.toml", "neo", &Overrides::default())
        };
        let neo = Model::parse("neo").unwrap();
        let m = &neo.spec().parameters[0];
        let paper = scene("").unwrap().material;
        assert_eq!(paper.law_parameters.value(m, &paper), paper.e_t);
        assert_eq!(neo.law(&paper).dstress(0.0), paper.e_t);
        let given = scene("M = 1.4").unwrap().material;
        assert_eq!(given.law_parameters.value(m, &given), 0.5);
        assert_eq!(neo.law(&given).dstress(0.0), 0.5);
        let refused = scene("M = -1.0").unwrap_err().to_string();
        assert!(refused.contains("[material] M") && refused.contains("a positive modulus in GPa"), "{refused}");
        let unknown = scene("Q = 1.0").unwrap_err().to_string();
        assert!(unknown.contains(", M"), "{unknown}");
        // Recorded in the scene's identity as it was before the row owned it.
        let json = serde_json::to_value(&given).unwrap();
        assert_eq!(json["M"], serde_json::json!(0.5));
        assert_eq!(serde_json::to_value(&paper).unwrap()["M"], serde_json::json!(paper.e_t));
    }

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
        let last = MODELS.last().unwrap().name;
        let choices = Model::choices();
        assert!(
            choices.starts_with(r#""FIB", "NH", "linear""#) && choices.ends_with(&format!(r#" or "{last}""#)),
            "{choices}"
        );
    }
}
