//! Scenario files: the TOML schema, its validation (every key checked before any work, errors naming
//! the file, the key and what is allowed), and the resolved, non-dimensional [`Scene`].

mod accessors;
mod checks;
mod fibrils;
mod heterogeneity;
mod load;
pub mod memory;
mod model;
mod raw;
pub use raw::number;
mod replace;
pub use replace::{get_path, set_path};
/// A TOML value, as [`Scene::replace`] sets a key to.
pub use toml::Value;
mod scales;
mod sensitivity;
pub use sensitivity::{Sensitivity, SENSITIVITY_STEP};

pub use heterogeneity::{Heterogeneity, Parameters, Profile};
pub use load::{Control, LoadHistory, LoadPiece, Phase};
pub use model::{law_parameters, Dash, LawParameter, LawParameters, Model, ModelSpec, MODELS};

use crate::physics::{diffusivity, invert_stress, steady_state, Components, Permeability, StressLaw};
use std::path::Path;
use std::sync::Arc;

/// A scenario file that cannot be run: one line naming the file, the key and what is allowed.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    /// The file, with the line where known (`file.toml:12`).
    pub file: String,
    /// The key, as `[section] key`.
    pub key: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl std::fmt::Display for SceneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.key.is_empty() {
            write!(f, "{}: {}", self.file, self.message)
        } else {
            write!(f, "{}: {}: {}", self.file, self.key, self.message)
        }
    }
}

impl std::error::Error for SceneError {}

impl crate::exit::Classified for SceneError {
    fn class(&self) -> crate::exit::ErrorClass {
        crate::exit::ErrorClass::Input
    }
}

/// Material parameters, moduli non-dimensional (over E_f), as the physics uses them.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Material {
    /// E_f in GPa: the stress scale.
    #[serde(rename = "E_f_GPa")]
    pub(crate) e_f_gpa: f64,
    /// E_m / E_f.
    #[serde(rename = "E_m")]
    pub(crate) e_m: f64,
    /// E_T / E_f.
    #[serde(rename = "E_T")]
    pub(crate) e_t: f64,
    /// The numbers the laws of the registry take beyond these (e.g. the `neo` law's modulus M, over
    /// E_f), recorded beside them.
    #[serde(flatten)]
    pub(crate) law_parameters: LawParameters,
    pub(crate) c_f: f64,
    pub(crate) theta_0: f64,
    pub(crate) nu: f64,
    #[serde(rename = "Phi_0")]
    pub(crate) phi_0: f64,
    #[serde(skip)]
    pub(crate) permeability: Permeability,
    #[serde(rename = "permeability")]
    pub(crate) permeability_law: PermeabilityLaw,
    /// The FIB model's recruitment law, crimped stiffness and damage (default: the paper's). Recorded
    /// only when not the default, so that the paper's scenes keep the identity (scene_hash) they had.
    #[serde(skip_serializing_if = "crate::physics::recruitment::Fibrils::is_paper")]
    pub(crate) fibrils: crate::physics::recruitment::Fibrils,
}

/// `[material] permeability`: which law the permeability follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PermeabilityLaw {
    /// (phi/Phi_0 + 1)^3, the paper's.
    #[default]
    KozenyCarman,
    /// k = 1.
    Constant,
    /// k = J: the mobility k/J is constant.
    ConstantMobility,
}

/// Which integrator to use: `[solver] method`, `--method`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// IDA, on the DAE with the algebraic muscle boundary.
    #[default]
    Ida,
    /// CVODE, on the ODE with the boundary eliminated.
    Cvode,
}

impl Method {
    /// The name in scenario files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Method::Ida => "ida",
            Method::Cvode => "cvode",
        }
    }
}

impl JacobianKind {
    /// The name in scenario files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            JacobianKind::Band => "band",
            JacobianKind::Sparse => "sparse",
        }
    }
}

/// The Jacobian's storage and linear solver: `[solver] jacobian`, `--jacobian`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum JacobianKind {
    /// SUNDIALS' band matrix and band LU.
    #[default]
    Band,
    /// SUNDIALS' CSC sparse matrix, factored by faer's sparse LU.
    Sparse,
}

/// Whose vector operations and band LU the integrators use: `[solver] kernels`.
pub use crate::sundials::Kernels;

/// `[solver]`; its default is a scenario's without one.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Solver {
    pub(crate) method: Method,
    pub(crate) jacobian: JacobianKind,
    pub(crate) kernels: Kernels,
    #[serde(flatten)]
    pub(crate) tolerances: crate::sundials::Tolerances,
    /// The key atol was given by (`None`: the default, fitted to the scene's porosity scale).
    #[serde(skip)]
    pub(crate) atol_key: Option<&'static str>,
    /// Whether sensitivities take part in the error test (`[solver] sensitivity_error_control`);
    /// recorded only when off, so that other scenes keep their identity.
    #[serde(skip_serializing_if = "is_true")]
    pub(crate) sensitivity_error_control: bool,
    /// `[solver] target`: the accuracy asked for, as a fraction of each output column's range, from
    /// which `tendon run` chooses the mesh and rtol; recorded only when given, so that other scenes
    /// keep their identity.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) target: Option<f64>,
}

fn is_true(b: &bool) -> bool {
    *b
}

impl Default for Solver {
    fn default() -> Self {
        Solver {
            method: Method::default(),
            jacobian: JacobianKind::default(),
            kernels: Kernels::default(),
            tolerances: crate::sundials::Tolerances::default(),
            atol_key: None,
            sensitivity_error_control: true,
            target: None,
        }
    }
}

/// What a quantity needs of the law.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Requires {
    /// Every law has it.
    Any,
    /// Only laws with fibrils have it (the column is left out for the others).
    Fibrils,
}

/// One output quantity: its column name, its figure panel's title and axis label, what it needs and
/// how it is evaluated.
#[derive(Debug)]
pub struct QuantitySpec {
    /// The quantity.
    pub quantity: Quantity,
    /// The CSV column and the name in `[output] fields`.
    pub name: &'static str,
    /// Its figure panel's title.
    pub title: &'static str,
    /// Its symbol, for axis labels.
    pub symbol: &'static str,
    /// What it needs of the law.
    pub requires: Requires,
    /// How it is evaluated.
    pub evaluation: Evaluation,
}

/// How the sampler evaluates a quantity.
#[derive(Debug, Clone, Copy)]
pub enum Evaluation {
    /// From the state at one output point alone.
    Local(fn(&Point) -> f64),
    /// The displacement U, integrated over the cells once per output time.
    Displacement,
    /// The fluid flux Q, from the face fluxes once per output time.
    Flux,
}

/// The state at one output point, all an [`Evaluation::Local`] quantity may read.
pub struct Point<'a> {
    /// The porosity.
    pub phi: f64,
    /// The law there (with progressive breaking, in the point's own mode).
    pub law: &'a dyn StressLaw,
    /// The material parameters there.
    pub parameters: &'a Parameters,
    /// The permeability law, before the point's `permeability_factor`.
    pub permeability: Permeability,
    /// The total stress, uniform in Z.
    pub s_star: f64,
}

impl Point<'_> {
    /// A part of the fibril decomposition; NaN for a law without fibrils: a visible gap, never
    /// another quantity's value.
    fn fibril(&self, part: fn(&Components) -> f64) -> f64 {
        self.law.components(self.phi).as_ref().map_or(f64::NAN, part)
    }
}

use Evaluation::{Displacement, Flux, Local};
use Requires::{Any, Fibrils};

/// The output quantities, one row each: the [`Quantity`] enum and its [`QUANTITIES`] row are made
/// from the same line, so a quantity cannot exist without its row (and the row of `q` is
/// `QUANTITIES[q as usize]`).
macro_rules! quantities {
    ($($quantity:ident, $name:literal, $title:literal, $symbol:literal, $requires:expr, $evaluation:expr;)*) => {
        /// A derived quantity that can be written (named as in docs/model.md, *Derived quantities*).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum Quantity {
            $(#[doc = $title] $quantity,)*
        }

        /// Every output quantity, in the paper's panel order (figures draw panels in this order);
        /// columns, `[output]` validation, figure panels and the sampler read this list.
        pub const QUANTITIES: [QuantitySpec; [$(Quantity::$quantity),*].len()] = [$(QuantitySpec {
            quantity: Quantity::$quantity,
            name: $name,
            title: $title,
            symbol: $symbol,
            requires: $requires,
            evaluation: $evaluation,
        }),*];

        impl Quantity {
            /// Every quantity, in [`QUANTITIES`] order.
            pub const ALL: [Quantity; QUANTITIES.len()] = [$(Quantity::$quantity),*];
        }
    };
}

#[rustfmt::skip]
quantities! {
    Stress, "stress", "effective stress", "s′/E_f", Any, Local(|p| p.law.stress(p.phi));
    Phi, "phi", "porosity (strain)", "φ", Any, Local(|p| p.phi);
    U, "U", "displacement", "U", Any, Displacement;
    P, "P", "pressure", "P/E_f", Any, Local(|p| p.law.stress(p.phi) - p.s_star);
    Q, "Q", "fluid flux", "Q", Any, Flux;
    SF, "s_f", "fibril stress", "s_f/E_f", Fibrils, Local(|p| p.fibril(|c| c.s_f));
    SM, "s_m", "matrix (NCM) stress", "s_m/E_f", Fibrils, Local(|p| p.fibril(|c| c.s_m));
    EF, "e_f", "fibril strain", "e_f", Fibrils, Local(|p| p.fibril(|c| c.e_f));
    EM, "e_m", "matrix (NCM) strain", "e_m", Fibrils, Local(|p| p.fibril(|c| c.e_m));
    RC, "R_c", "taut fibril fraction", "R_c", Fibrils, Local(|p| p.fibril(|c| c.r_c));
    D, "D", "diffusivity", "D", Any,
        Local(|p| p.parameters.permeability_factor * diffusivity(p.law, p.permeability, p.phi));
    Stiffness, "stiffness", "stiffness multiplier", "a", Any, Local(|p| p.parameters.stiffness);
    PermeabilityFactor, "permeability_factor", "permeability multiplier", "κ", Any,
        Local(|p| p.parameters.permeability_factor);
    CF, "c_f", "fibril fraction", "c_f", Fibrils, Local(|p| p.parameters.c_f);
    Theta0, "theta_0", "crimp angle", "θ₀", Fibrils, Local(|p| p.parameters.theta_0);
    TautArea, "taut_area_fraction", "taut fibril area fraction", "F", Fibrils, Local(|p| p.fibril(|c| c.taut_area));
    Broken, "broken_fraction", "broken fibril fraction", "β", Fibrils, Local(|p| p.fibril(|c| c.broken));
    Intact, "intact_fraction", "intact fibril fraction", "1 − β", Fibrils, Local(|p| p.fibril(|c| 1.0 - c.broken));
}

impl Quantity {
    /// The quantity's row of [`QUANTITIES`].
    pub fn spec(self) -> &'static QuantitySpec {
        &QUANTITIES[self as usize]
    }

    /// The CSV column and the name in `[output] fields`.
    pub fn name(self) -> &'static str {
        self.spec().name
    }

    /// The quantity of a column name, if any.
    pub fn parse(name: &str) -> Option<Self> {
        QUANTITIES.iter().find(|q| q.name == name).map(|q| q.quantity)
    }

    /// Quantities that only laws with fibrils have.
    pub fn needs_fibrils(self) -> bool {
        self.spec().requires == Requires::Fibrils
    }
}

/// What a run writes. Nothing else is computed.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Output {
    /// Output times; `None` means every internal step.
    pub(crate) times: Option<Vec<f64>>,
    pub(crate) fields: Vec<Quantity>,
    pub(crate) probes: Vec<f64>,
    pub(crate) probe_fields: Vec<Quantity>,
    pub(crate) averages: bool,
    /// One row per internal step: its size, order and where its local error estimate peaks.
    pub(crate) steps: bool,
    /// The muscle end at the output times: total stress, extension, inflow.
    pub(crate) boundary: bool,
    /// The parameters whose derivatives the probes and the boundary also record.
    pub(crate) sensitivities: Vec<Sensitivity>,
    /// Track the porosity's extremes and the volume balance at every internal step (the stress
    /// suite's checks; not a scenario key).
    pub(crate) watch_steps: bool,
}

/// One parameter set of `tendon laws`.
#[derive(Debug, Clone, PartialEq)]
pub struct LawSet {
    pub(crate) label: String,
    pub(crate) model: Model,
    pub(crate) material: Material,
}

/// The stress-law tabulation asked for by a `[laws]` section.
#[derive(Debug, Clone, PartialEq)]
pub struct Laws {
    pub(crate) phi_min: f64,
    pub(crate) phi_max: f64,
    pub(crate) points: usize,
    pub(crate) sets: Vec<LawSet>,
}

/// A validated scenario, non-dimensional.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The file stem, used for the default output folder.
    pub(crate) name: String,
    /// The scenario's text, recorded so results can be traced to it.
    pub(crate) source: String,
    /// The file it was read from, as errors name it (relative data files are found beside it).
    pub(crate) file: String,
    /// The command-line values that replaced the file's (kept by [`Scene::replace`]).
    pub(crate) overrides: Overrides,
    pub(crate) models: Vec<Model>,
    pub(crate) material: Material,
    /// Profiles along Z (`[heterogeneity]`); uniform when the section is absent.
    pub(crate) heterogeneity: Heterogeneity,
    pub(crate) load: Option<LoadHistory>,
    pub(crate) cells: usize,
    pub(crate) solver: Solver,
    pub(crate) output: Output,
    pub(crate) laws: Option<Laws>,
}

impl Scene {
    /// Read and validate a scenario file, with command-line overrides applied before validation.
    pub fn from_file(path: &Path, overrides: &Overrides) -> Result<Self, SceneError> {
        let file = path.display().to_string();
        let text = crate::table::read_to_string_capped(path, crate::table::DATA_FILE_CAP).map_err(|e| SceneError {
            file: file.clone(),
            key: String::new(),
            message: format!("cannot read: {e}"),
        })?;
        // Bytes that are not UTF-8 become `_`, not U+FFFD, so the default output folder is a plain name.
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().replace(char::REPLACEMENT_CHARACTER, "_"))
            .unwrap_or_else(|| "scene".into());
        Self::from_toml(&text, &file, &name, overrides)
    }

    /// Parse and validate scenario text; `file` names it in errors, `name` becomes [`Scene::name`].
    /// A scene whose run would not fit in memory is refused here, before anything is allocated.
    pub fn from_toml(text: &str, file: &str, name: &str, overrides: &Overrides) -> Result<Self, SceneError> {
        Self::checked(text, file, name, overrides).map_err(|e| with_line(e, text, file))
    }

    /// [`Self::from_toml`] without the lines of keys that are read without one (a changed scene's text
    /// is not the user's file, whose lines would be wrong).
    fn checked(text: &str, file: &str, name: &str, overrides: &Overrides) -> Result<Self, SceneError> {
        let mut scene = raw::parse(text, file, name, overrides)?;
        scales::fit_atol(&mut scene, file)?;
        memory::check(&scene, scene.cells, file, overrides.cells.is_some())?;
        sensitivity::resolve(&mut scene)?;
        Ok(scene)
    }

    /// The load history; `run` needs one (a laws-only scenario has none).
    pub fn load(&self) -> Option<&LoadHistory> {
        self.load.as_ref()
    }

    /// Porosity in steady state under the largest load, per model (normalises the paper's figures),
    /// with the parameters at Z = 0.
    pub fn phi_ss(&self, model: Model) -> Option<f64> {
        let s = self.load.as_ref()?.s_star_max();
        steady_state(self.law_at(model, 0.0).as_ref(), s)
    }

    /// The material parameters at Z. The profiles are validated on the tendon, 0 <= Z <= 1: a Z
    /// outside it is taken at its nearer end (a NaN at Z = 0).
    pub fn parameters_at(&self, z: f64) -> Parameters {
        self.heterogeneity.parameters_at(&self.material, on_tendon(z))
    }

    /// The model's law with the parameters at Z (as [`Self::parameters_at`] takes Z).
    pub fn law_at(&self, model: Model, z: f64) -> Arc<dyn StressLaw> {
        self.heterogeneity.law_at(model, &self.material, on_tendon(z))
    }

    /// The model's law with progressive breaking, if its fibrils break (`[material.breaking]
    /// failure_strain`).
    pub fn progressive(&self, model: Model) -> Option<Arc<crate::physics::recruitment::Progressive>> {
        let m = &self.material;
        if !model.has_fibrils(m) {
            return None;
        }
        m.fibrils.progressive(m.c_f, m.theta_0, m.e_m, m.nu).expect("fibril parameters are validated")
    }

    /// [`Self::progressive`] with the parameters at Z (c_f, theta_0 and the stiffness multiplier of
    /// `[heterogeneity]`; validated at the profiles' extremes, and the law is built as
    /// `[material]`'s).
    pub fn progressive_at(&self, model: Model, z: f64) -> Option<Arc<crate::physics::recruitment::Progressive>> {
        let m = &self.material;
        self.progressive(model)?;
        let p = self.parameters_at(z);
        let law = m.fibrils.progressive(p.c_f, p.theta_0, m.e_m, m.nu).expect("fibril parameters are validated")?;
        let law = Arc::try_unwrap(law).expect("a new law");
        Some(Arc::new(law.with_stiffness(p.stiffness)))
    }
}

/// An error about a key of the file gets the key's line (or its section's, for a missing key) where
/// it does not have one yet; a value from the command line (`(from --cells)`) has none.
fn with_line(mut e: SceneError, text: &str, file: &str) -> SceneError {
    if e.file == file && !e.key.is_empty() {
        if let Some(line) = crate::toml_read::parse(text).ok().and_then(|root| root.line_of(&e.key)) {
            e.file = format!("{file}:{line}");
        }
    }
    e
}

/// Z on the tendon, 0 <= Z <= 1, where the profiles were validated.
fn on_tendon(z: f64) -> f64 {
    if z.is_nan() {
        0.0
    } else {
        z.clamp(0.0, 1.0)
    }
}

/// Values given on the command line, which replace the file's before validation.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overrides {
    /// Signed, so that a negative `--cells` reaches the validator and is reported as such.
    pub cells: Option<i64>,
    /// `--rtol`.
    pub rtol: Option<f64>,
    /// `--atol`.
    pub atol: Option<f64>,
    /// `--method`.
    pub method: Option<Method>,
    /// `--jacobian`.
    pub jacobian: Option<JacobianKind>,
    /// `--target`.
    pub target: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scenario without `[solver]` gets the solver options' defaults.
    #[test]
    fn a_scene_without_solver_options_has_the_defaults() {
        let text =
            "models = [\"FIB\"]\n[load]\nkind = \"constant\"\ns_star = 0.069\nt_end = 1.0\n[output]\naverages = true\n";
        let scene = Scene::from_toml(text, "defaults.toml", "defaults", &Overrides::default()).unwrap();
        assert_eq!(scene.solver, Solver::default());
    }

    /// The rows' evaluations at a point of the linear law s' = E phi (no fibrils) with the constant
    /// permeability (mobility 1/J), against the closed forms; the fibril parts are NaN there.
    #[test]
    fn local_quantities_evaluate_their_closed_forms() {
        let (e, phi, s_star) = (3.0, 0.2, 0.5);
        let law = crate::physics::Linear::new(e);
        let parameters = Parameters { stiffness: 1.5, permeability_factor: 0.25, c_f: 0.6, theta_0: 0.3 };
        let point = Point { phi, law: &law, parameters: &parameters, permeability: Permeability::Constant, s_star };
        let expected = |q: Quantity| match q {
            Quantity::Phi => Some(phi),
            Quantity::Stress => Some(e * phi),
            Quantity::P => Some(e * phi - s_star),
            Quantity::D => Some(0.25 * e / (1.0 + phi)),
            Quantity::Stiffness => Some(1.5),
            Quantity::PermeabilityFactor => Some(0.25),
            Quantity::CF => Some(0.6),
            Quantity::Theta0 => Some(0.3),
            _ => None,
        };
        for row in &QUANTITIES {
            match (row.evaluation, expected(row.quantity)) {
                (Evaluation::Local(f), Some(value)) => {
                    assert!((f(&point) - value).abs() <= 1e-15 * value.abs(), "{}: {}", row.name, f(&point))
                }
                (Evaluation::Local(f), None) => {
                    assert!(row.requires == Requires::Fibrils && f(&point).is_nan(), "{}", row.name)
                }
                (Evaluation::Displacement, _) => assert_eq!(row.quantity, Quantity::U),
                (Evaluation::Flux, _) => assert_eq!(row.quantity, Quantity::Q),
            }
        }
    }
}
