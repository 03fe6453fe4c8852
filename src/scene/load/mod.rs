//! Load histories at the muscle boundary, an applied stress s*(t) or an applied extension u(t), split
//! into phases at their discontinuities.
//!
//! A load kind is a value implementing [`LoadKind`] in a file of its own, with one row in [`KINDS`]
//! (its scenario name, the `[load]` keys it takes and its parser). Everything else a run needs (the
//! stress range, the time span, whether the tendon is only ever stretched) follows from the phases.

mod constant;
mod cyclic;
mod load_unload;
mod piecewise;
mod piecewise_displacement;
mod protocol;
mod ramp_hold_displacement;

use super::raw::Checker;
use super::SceneError;
use crate::discretisation::MuscleEnd;
use crate::toml_read::Node;
use serde::de::DeserializeOwned;
use std::sync::Arc;

/// A kind of load history, non-dimensional (stress over E_f; extension u = -U(0, t) = the integral
/// of phi).
pub trait LoadKind: std::fmt::Debug + Send + Sync {
    /// The phases between discontinuities of the load or of its slope, from t = 0.
    fn phases(&self) -> Vec<Phase>;
    /// The parameters for run.json (and the scene's identity), stresses also in GPa (`e_f`).
    fn describe(&self, e_f: f64) -> serde_json::Value;
    /// Whether each phase's value is the extension itself, from rest (then [`LoadHistory::extension_at`]
    /// is known in advance; a protocol's ramps start from the extension reached).
    fn prescribes_extension(&self) -> bool {
        false
    }
    /// The stresses the load applies with the section of the scenario that applies each, so that a
    /// load no law can reach is reported where it was written.
    fn applied_stresses(&self, phases: &[Phase]) -> Vec<(String, f64)> {
        stress_range(phases).map_or(Vec::new(), |(lo, hi)| vec![("[load]".into(), lo), ("[load]".into(), hi)])
    }
}

/// One row of the registry: a kind's scenario name, the `[load]` keys it takes, and its parser.
pub struct Kind {
    pub name: &'static str,
    /// The keys the kind reads: the fields of its raw struct, where they are written once.
    pub keys: fn() -> &'static [&'static str],
    parse: fn(&KindReader) -> Result<Arc<dyn LoadKind>, SceneError>,
}

/// The field names of a struct's derived `Deserialize`, which hands them to `deserialize_struct`:
/// asked of a probe that records them and reads nothing.
pub(crate) fn fields_of<T: DeserializeOwned>() -> &'static [&'static str] {
    use serde::de::{Error, Visitor};
    struct Probe<'a>(&'a mut &'static [&'static str]);
    impl<'de> serde::Deserializer<'de> for Probe<'_> {
        type Error = serde::de::value::Error;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Self::Error> {
            Err(Error::custom("not a struct"))
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Self::Error> {
            *self.0 = fields;
            Err(Error::custom("fields read"))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf option
            unit unit_struct newtype_struct seq tuple tuple_struct map enum identifier ignored_any
        }
    }
    let mut fields: &'static [&'static str] = &[];
    let _ = T::deserialize(Probe(&mut fields));
    fields
}

/// Every load kind, in the order the scenario documentation lists them.
pub const KINDS: &[Kind] = &[
    constant::KIND,
    load_unload::KIND,
    cyclic::KIND,
    piecewise::KIND,
    cyclic::DISPLACEMENT_KIND,
    ramp_hold_displacement::KIND,
    piecewise_displacement::KIND,
    protocol::KIND,
];

/// What a kind's parser reads: the `[load]` table (without `kind`) and the checks of its file.
pub(super) struct KindReader<'a> {
    checker: &'a Checker<'a>,
    kind: &'static str,
    /// The section without `kind`.
    table: &'a Node,
    /// E_f in GPa: scenario stresses are divided by it.
    e_f: f64,
}

impl KindReader<'_> {
    /// The table as the kind's own raw struct (types checked, in the scenario's words).
    fn typed<T: DeserializeOwned>(&self) -> Result<T, SceneError> {
        self.checker.read(self.table)
    }

    fn err(&self, key: &str, message: impl Into<String>) -> SceneError {
        self.checker.err(&format!("[load] {key}"), message)
    }

    fn required(&self, key: &str, value: Option<f64>) -> Result<f64, SceneError> {
        value.ok_or_else(|| self.err(key, format!("missing: load kind \"{}\" needs it", self.kind)))
    }

    fn check(&self, key: &str, value: f64, ok: bool, range: &str) -> Result<f64, SceneError> {
        self.checker.check(&format!("[load] {key}"), value, ok, range)
    }

    /// A required positive time.
    fn time(&self, key: &str, value: Option<f64>) -> Result<f64, SceneError> {
        let v = self.required(key, value)?;
        self.checker.time(&format!("[load] {key}"), v)
    }

    /// A required stress in GPa, non-dimensional.
    fn stress(&self, key: &str, value: Option<f64>) -> Result<f64, SceneError> {
        let v = self.required(key, value)?;
        self.check(key, v, true, "a finite stress in GPa").map(|v| v / self.e_f)
    }

    /// A required extension (a strain): phi = -1 is J = 0, so an extension of the tendon's length or
    /// more either way is no strain.
    fn strain(&self, key: &str, value: Option<f64>) -> Result<f64, SceneError> {
        let v = self.required(key, value)?;
        self.check(key, v, v != 0.0 && v.abs() < 1.0, "a non-zero extension in (-1, 1)")
    }

    /// A required positive angular frequency.
    fn omega(&self, value: Option<f64>) -> Result<f64, SceneError> {
        let omega = self.required("omega", value)?;
        self.check("omega", omega, omega > 0.0, "a positive angular frequency")
    }
}

/// A `[load]` section's kind; the other keys are the kind's.
#[derive(serde::Deserialize)]
struct RawLoad {
    kind: String,
}

/// The load history of a `[load]` section: its kind's keys checked, then parsed by its kind.
pub(super) fn parse(checker: &Checker, node: &Node, e_f: f64) -> Result<LoadHistory, SceneError> {
    let raw: RawLoad = checker.read(&node.only(&["kind"]))?;
    let kind = raw.kind.as_str();
    let Some(row) = KINDS.iter().find(|k| k.name == kind) else {
        let names: Vec<&str> = KINDS.iter().map(|k| k.name).collect();
        return Err(checker.err(
            "[load] kind",
            format!("\"{kind}\" is not allowed: must be {}", crate::toml_read::alternatives(&names)),
        ));
    };
    let table = node.without(&["kind"]);
    // Keys that belong to other kinds are mistakes: say so rather than ignore them.
    let keys = (row.keys)();
    if let Some((name, _)) = table.entries().unwrap_or_default().iter().find(|(k, _)| !keys.contains(&k.as_str())) {
        return Err(checker.err(
            &format!("[load] {name}"),
            format!("not used by load kind \"{kind}\" (which takes {})", keys.join(", ")),
        ));
    }
    let reader = KindReader { checker, kind: row.name, table: &table, e_f };
    let kind = (row.parse)(&reader)?;
    Ok(LoadHistory { name: row.name, phases: kind.phases(), kind })
}

/// A load history: its kind and the phases it runs as.
#[derive(Debug, Clone)]
pub struct LoadHistory {
    /// The kind's name as in scenario files.
    name: &'static str,
    kind: Arc<dyn LoadKind>,
    phases: Vec<Phase>,
}

impl PartialEq for LoadHistory {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name && self.phases == other.phases && self.kind.describe(1.0) == other.kind.describe(1.0)
    }
}

/// The least and largest stress of the stress-controlled phases (the extremes of a piecewise-linear
/// or cosine history); `None` when no phase prescribes the stress.
fn stress_range(phases: &[Phase]) -> Option<(f64, f64)> {
    phases.iter().filter(|p| p.control == Control::Stress).fold(None, |range, p| {
        let (a, b) = match p.piece {
            LoadPiece::Constant(s) => (s, s),
            LoadPiece::Linear { s0, s1, .. } => (s0.min(s1), s0.max(s1)),
            LoadPiece::Cosine { amplitude, .. } => (amplitude.min(0.0), amplitude.max(0.0)),
            LoadPiece::RampFromCurrent { .. } => return range,
        };
        Some(range.map_or((a, b), |(lo, hi): (f64, f64)| (lo.min(a), hi.max(b))))
    })
}

impl LoadHistory {
    /// The phases between discontinuities of the load or of its slope.
    pub fn phases(&self) -> &[Phase] {
        &self.phases
    }

    /// The parameters as run.json records them.
    pub fn describe(&self, e_f: f64) -> serde_json::Value {
        self.kind.describe(e_f)
    }

    /// The stresses applied, each with the section of the scenario that applies it.
    pub fn applied_stresses(&self) -> Vec<(String, f64)> {
        self.kind.applied_stresses(&self.phases)
    }

    /// The prescribed extension u(t) of a displacement-controlled kind (`None` for other kinds, and
    /// for protocols, whose ramps start from the extension reached).
    pub fn extension_at(&self, t: f64) -> Option<f64> {
        if !self.kind.prescribes_extension() {
            return None;
        }
        self.phases.iter().find(|p| t <= p.t_end).map(|p| p.piece.value(t))
    }

    /// Whether any phase prescribes the extension.
    pub fn has_displacement(&self) -> bool {
        self.phases.iter().any(|p| p.control == Control::Displacement)
    }

    /// Whether the tendon is never shortened: every applied stress >= 0 and every applied extension
    /// non-decreasing. Then the exact porosity stays >= 0 (a maximum principle).
    pub fn tension_only(&self) -> bool {
        self.phases.iter().all(|p| match (p.control, p.piece) {
            (Control::Stress, _) => self.range().0 >= 0.0,
            (Control::Displacement, LoadPiece::Constant(_)) => true,
            (Control::Displacement, LoadPiece::Linear { s0, s1, .. }) => s1 >= s0,
            (Control::Displacement, LoadPiece::Cosine { .. } | LoadPiece::RampFromCurrent { .. }) => false,
        })
    }

    /// Whether the applied stress never jumps, from rest at t = 0 (an extension never jumps: the
    /// inflow it drives is its rate, which stays bounded). A stress jump drives an inflow
    /// ~ 1/sqrt(t - t_jump), whose discrete peak is the mesh's, not the model's.
    pub fn continuous(&self) -> bool {
        let mut previous: Option<&Phase> = None;
        self.phases.iter().all(|p| {
            let ok = match (p.control, previous) {
                (Control::Displacement, _) => true,
                (Control::Stress, None) => p.piece.value(p.t_start) == 0.0,
                (Control::Stress, Some(q)) => {
                    q.control == Control::Stress && q.piece.value(q.t_end) == p.piece.value(p.t_start)
                }
            };
            previous = Some(p);
            ok
        })
    }

    /// s* when the load is a constant stress applied at t = 0 and held.
    pub fn constant_stress(&self) -> Option<f64> {
        match self.phases.as_slice() {
            [p] if p.control == Control::Stress => match p.piece {
                LoadPiece::Constant(s) => Some(s),
                _ => None,
            },
            _ => None,
        }
    }

    /// (s*, t1, t2) when the load is the paper's: s* applied at t = 0, removed at t1, the tendon left
    /// to recover until t2.
    pub fn load_unload(&self) -> Option<(f64, f64, f64)> {
        match self.phases.as_slice() {
            [a, b] if a.control == Control::Stress && b.control == Control::Stress => match (a.piece, b.piece) {
                (LoadPiece::Constant(s), LoadPiece::Constant(0.0)) if s != 0.0 => Some((s, a.t_end, b.t_end)),
                _ => None,
            },
            _ => None,
        }
    }

    /// The end of the last phase.
    pub fn t_end(&self) -> f64 {
        self.phases.last().map_or(0.0, |p| p.t_end)
    }

    /// The least and largest stress applied; (0, 0) when only the extension is prescribed.
    pub fn range(&self) -> (f64, f64) {
        stress_range(&self.phases).unwrap_or((0.0, 0.0))
    }

    /// The load of largest magnitude, whose steady state normalises porosity in the paper's figures.
    pub fn s_star_max(&self) -> f64 {
        let (lo, hi) = self.range();
        if hi.abs() >= lo.abs() {
            hi
        } else {
            lo
        }
    }

    /// The kind's name as in scenario files.
    pub fn kind(&self) -> &'static str {
        self.name
    }
}

/// What the muscle end prescribes during a phase.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Control {
    /// The stress s*(t) (the piece's value).
    Stress,
    /// The extension u(t) (the piece's value), i.e. the inflow du/dt.
    Displacement,
}

/// The load within one phase: smooth, so the integrator can run through it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum LoadPiece {
    /// A constant value.
    Constant(f64),
    /// From (t0, s0) to (t1, s1).
    Linear {
        /// The start.
        t0: f64,
        /// The value at the start.
        s0: f64,
        /// The end.
        t1: f64,
        /// The value at the end.
        s1: f64,
    },
    /// A/2 (1 - cos(omega (t - t0))).
    Cosine {
        /// A, the peak value.
        amplitude: f64,
        /// omega, the angular frequency.
        omega: f64,
        /// The start of the cycles.
        t0: f64,
    },
    /// From the extension reached when the phase starts to `to` at t1 (a protocol's displacement
    /// ramp): [`Phase::from_extension`] makes it a `Linear` piece.
    RampFromCurrent {
        /// The start.
        t0: f64,
        /// The end.
        t1: f64,
        /// The extension at the end.
        to: f64,
    },
}

impl LoadPiece {
    /// The rate (d s*/dt or du/dt) within the piece.
    pub fn rate(&self, t: f64) -> f64 {
        match *self {
            LoadPiece::Constant(_) => 0.0,
            LoadPiece::Linear { t0, s0, t1, s1 } => (s1 - s0) / (t1 - t0),
            LoadPiece::Cosine { amplitude, omega, t0 } => 0.5 * amplitude * omega * (omega * (t - t0)).sin(),
            LoadPiece::RampFromCurrent { .. } => f64::NAN,
        }
    }

    /// The longest step that resolves the piece, if it has a time scale of its own: a tenth of a
    /// cosine's period. Without a bound, a step that happens to be a whole number of periods sees the
    /// same load at both ends, and so does every later one: the integrator steps over the load and
    /// reports the unloaded state. Ten steps a period sample every quarter of the cycle and let the
    /// error test see the load's curvature; accuracy within a period is then the error test's job.
    pub fn max_step(&self) -> Option<f64> {
        match *self {
            LoadPiece::Constant(_) | LoadPiece::Linear { .. } | LoadPiece::RampFromCurrent { .. } => None,
            LoadPiece::Cosine { omega, .. } => Some(std::f64::consts::TAU / omega.abs() / 10.0),
        }
    }

    /// The second derivative within the piece (the rate of the inflow du/dt).
    pub fn curvature(&self, t: f64) -> f64 {
        match *self {
            LoadPiece::Constant(_) | LoadPiece::Linear { .. } => 0.0,
            LoadPiece::Cosine { amplitude, omega, t0 } => 0.5 * amplitude * omega * omega * (omega * (t - t0)).cos(),
            LoadPiece::RampFromCurrent { .. } => f64::NAN,
        }
    }

    /// The value (s* or u) at t.
    pub fn value(&self, t: f64) -> f64 {
        match *self {
            LoadPiece::Constant(s) => s,
            LoadPiece::Linear { t0, s0, t1, s1 } => s0 + (s1 - s0) * (t - t0) / (t1 - t0),
            LoadPiece::Cosine { amplitude, omega, t0 } => 0.5 * amplitude * (1.0 - (omega * (t - t0)).cos()),
            LoadPiece::RampFromCurrent { .. } => f64::NAN,
        }
    }
}

/// [t_start, t_end] with the load that holds on it (including both ends: at a jump, the end of a
/// phase still sees its own load, the next phase the new one).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Phase {
    /// The phase's start.
    pub t_start: f64,
    /// The phase's end.
    pub t_end: f64,
    /// The load on it.
    pub piece: LoadPiece,
    /// What the load prescribes.
    pub control: Control,
}

impl Phase {
    pub(crate) fn stress(t_start: f64, t_end: f64, piece: LoadPiece) -> Self {
        Phase { t_start, t_end, piece, control: Control::Stress }
    }

    /// The phase as it runs from the extension reached at its start (only a ramp from the current
    /// extension depends on it).
    pub fn from_extension(&self, extension: f64) -> Phase {
        match self.piece {
            LoadPiece::RampFromCurrent { t0, t1, to } => {
                Phase { piece: LoadPiece::Linear { t0, s0: extension, t1, s1: to }, ..*self }
            }
            _ => *self,
        }
    }

    /// The muscle-end condition at t.
    pub fn muscle_end(&self, t: f64) -> MuscleEnd {
        match self.control {
            Control::Stress => MuscleEnd::Stress(self.piece.value(t)),
            Control::Displacement => MuscleEnd::Inflow(self.piece.rate(t)),
        }
    }

    /// The rate of the condition at t: ds*/dt, or d^2u/dt^2.
    pub fn muscle_end_rate(&self, t: f64) -> f64 {
        match self.control {
            Control::Stress => self.piece.rate(t),
            Control::Displacement => self.piece.curvature(t),
        }
    }
}

/// Phases of linear interpolation between (t, value) points, constant where two values are equal.
pub(crate) fn piecewise_phases(points: &[(f64, f64)], control: Control) -> Vec<Phase> {
    points
        .windows(2)
        .map(|w| {
            let ((t0, s0), (t1, s1)) = (w[0], w[1]);
            let piece = if s0 == s1 { LoadPiece::Constant(s0) } else { LoadPiece::Linear { t0, s0, t1, s1 } };
            Phase { t_start: t0, t_end: t1, piece, control }
        })
        .collect()
}

impl Phase {
    /// The step bound within the phase: the load's own ([`LoadPiece::max_step`]) or the scene's
    /// `[solver] max_step`, whichever is smaller.
    pub fn max_step(&self, scene_max_step: Option<f64>) -> Option<f64> {
        match (self.piece.max_step(), scene_max_step) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A kind's keys are its raw struct's fields, renamed ones by their scenario names; each kind
    /// reads at least one.
    #[test]
    fn the_keys_of_a_kind_are_its_raw_fields() {
        #[derive(serde::Deserialize)]
        #[allow(dead_code)]
        struct Raw {
            a: Option<f64>,
            #[serde(rename = "t_end")]
            end: f64,
        }
        assert_eq!(fields_of::<Raw>(), ["a", "t_end"]);
        assert_eq!(fields_of::<f64>(), [] as [&str; 0], "not a struct: no fields");
        for kind in KINDS {
            assert!(!(kind.keys)().is_empty(), "{}", kind.name);
        }
        assert_eq!((KINDS[1].keys)(), ["s_star", "t1", "t2"], "load-unload");
    }

    /// The load of a `[load]` section given as TOML text.
    pub(super) fn load(text: &str) -> Result<LoadHistory, SceneError> {
        let root = crate::toml_read::parse(&format!("[load]\n{text}")).unwrap();
        parse(&Checker { file: "test.toml" }, root.get("load").unwrap(), 1.0)
    }

    #[test]
    fn phases_split_at_discontinuities_and_see_their_own_load() {
        let h = load("kind = \"load-unload\"\ns_star = 0.02\nt1 = 3.0\nt2 = 21.0").unwrap();
        let p = h.phases();
        assert_eq!(p.len(), 2);
        assert_eq!((p[0].piece.value(3.0), p[1].piece.value(3.0)), (0.02, 0.0));
        assert_eq!(h.load_unload(), Some((0.02, 3.0, 21.0)));
        let pw = load("kind = \"piecewise\"\npoints = [[0, 0], [1, 0.01], [2, 0.01], [4, 0]]").unwrap();
        let p = pw.phases();
        assert_eq!(p.len(), 3);
        assert_eq!(p[0].piece.value(0.5), 0.005);
        assert_eq!(p[1].piece, LoadPiece::Constant(0.01));
        assert_eq!(p[2].piece.value(3.0), 0.005);
        assert_eq!(pw.range(), (0.0, 0.01));
        assert!(pw.continuous() && !h.continuous() && pw.load_unload().is_none());
        let c = load("kind = \"cyclic\"\namplitude = 0.02\nomega = 10.0\nt_end = 5.0").unwrap();
        assert!((c.phases()[0].piece.value(std::f64::consts::PI / 10.0) - 0.02).abs() < 1e-15);
        assert_eq!((c.range(), c.t_end(), c.kind()), ((0.0, 0.02), 5.0, "cyclic"));
    }

    #[test]
    fn cyclic_phases_bound_the_step_to_a_tenth_of_the_period_and_others_keep_the_scene_bound() {
        let c = load("kind = \"cyclic\"\namplitude = 0.02\nomega = 1e4\nt_end = 5.0").unwrap().phases()[0];
        let period = 2.0 * std::f64::consts::PI / 1e4;
        assert!((c.max_step(None).unwrap() - period / 10.0).abs() < 1e-18);
        assert_eq!(c.max_step(Some(1e-9)), Some(1e-9));
        let l = load("kind = \"load-unload\"\ns_star = 0.02\nt1 = 3.0\nt2 = 21.0").unwrap().phases()[1];
        assert_eq!((l.max_step(None), l.max_step(Some(0.5))), (None, Some(0.5)));
    }

    #[test]
    fn a_key_of_another_kind_and_an_unknown_kind_are_named() {
        let e = load("kind = \"load-unload\"\ns_star = 0.02\nt1 = 3.0\nt2 = 21.0\nomega = 1.0").unwrap_err();
        assert_eq!(e.key, "[load] omega");
        assert_eq!(e.message, "not used by load kind \"load-unload\" (which takes s_star, t1, t2)");
        let e = load("kind = \"ramp\"").unwrap_err();
        assert_eq!(e.key, "[load] kind");
        assert!(
            e.message.starts_with("\"ramp\" is not allowed: must be \"constant\", \"load-unload\""),
            "{}",
            e.message
        );
        assert!(e.message.ends_with("\"piecewise-displacement\" or \"protocol\""), "{}", e.message);
        let e = load("kind = \"constant\"\ns_star = \"big\"\nt_end = 1.0").unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.message.as_str()),
            ("[load] s_star", "expected a number, found the string \"big\"")
        );
        // The line of a kind's key, from the tree the whole file was read into.
        let text = "models = [\"FIB\"]\n[load]\nkind = \"constant\"\nt_end = 1.0\n\ns_star = []";
        let root = crate::toml_read::parse(text).unwrap();
        let e = parse(&Checker { file: "test.toml" }, root.get("load").unwrap(), 1.0).unwrap_err();
        assert_eq!((e.file.as_str(), e.key.as_str()), ("test.toml:6", "[load] s_star"));
    }
}
