//! Read-only access to a validated scene. The fields are the crate's: a scene is made only by the
//! parser ([`Scene::from_file`], [`Scene::from_toml`]) and changed only by [`Scene::replace`], so
//! every scene a caller holds has passed the checks, and what it reads here is what the run uses.

use super::{
    Heterogeneity, JacobianKind, LawParameters, LawSet, Laws, Material, Method, Model, Output, Overrides,
    PermeabilityLaw, Profile, Quantity, Scene, Sensitivity, Solver,
};
use crate::physics::recruitment::Fibrils;
use crate::physics::Permeability;
use crate::sundials::{Kernels, Tolerances};

impl Scene {
    /// The file stem, used for the default output folder.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The scenario's text, recorded so results can be traced to it.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The file it was read from, as errors name it.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// The command-line values that replaced the file's.
    pub fn overrides(&self) -> &Overrides {
        &self.overrides
    }

    /// The stress laws to run (`models`), in the scenario's order.
    pub fn models(&self) -> &[Model] {
        &self.models
    }

    /// `[material]`, non-dimensional.
    pub fn material(&self) -> &Material {
        &self.material
    }

    /// The profiles along Z (`[heterogeneity]`).
    pub fn heterogeneity(&self) -> &Heterogeneity {
        &self.heterogeneity
    }

    /// The number of finite-volume cells over 0 <= Z <= 1 (`[mesh] cells`).
    pub fn cells(&self) -> usize {
        self.cells
    }

    /// `[solver]`.
    pub fn solver(&self) -> &Solver {
        &self.solver
    }

    /// `[output]`: what a run writes.
    pub fn output(&self) -> &Output {
        &self.output
    }

    /// The stress-law tabulation of `[laws]`, if the scenario asks for one.
    pub fn laws(&self) -> Option<&Laws> {
        self.laws.as_ref()
    }
}

impl Material {
    /// E_f in GPa, the fibril modulus: the stress scale.
    pub fn e_f_gpa(&self) -> f64 {
        self.e_f_gpa
    }

    /// E_m / E_f, the non-collagenous matrix's modulus.
    pub fn e_m(&self) -> f64 {
        self.e_m
    }

    /// E_T / E_f, the tendon's Young's modulus in the neo-Hookean and linear laws.
    pub fn e_t(&self) -> f64 {
        self.e_t
    }

    /// The numbers the laws of the registry take beyond these (e.g. the `neo` law's modulus M).
    pub fn law_parameters(&self) -> &LawParameters {
        &self.law_parameters
    }

    /// c_f, the fibril volume fraction.
    pub fn c_f(&self) -> f64 {
        self.c_f
    }

    /// theta_0, the crimp angle of the outermost fibrils, in radians.
    pub fn theta_0(&self) -> f64 {
        self.theta_0
    }

    /// nu, the matrix's Poisson ratio.
    pub fn nu(&self) -> f64 {
        self.nu
    }

    /// Phi_0, the porosity scale of the permeability law.
    pub fn phi_0(&self) -> f64 {
        self.phi_0
    }

    /// The permeability k(phi) the physics evaluates.
    pub fn permeability(&self) -> Permeability {
        self.permeability
    }

    /// Which permeability law `[material] permeability` names.
    pub fn permeability_law(&self) -> PermeabilityLaw {
        self.permeability_law
    }

    /// The FIB model's recruitment law, crimped stiffness and damage.
    pub fn fibrils(&self) -> &Fibrils {
        &self.fibrils
    }
}

impl Solver {
    /// Whether the sensitivities take part in the error test (`[solver] sensitivity_error_control`).
    pub fn sensitivity_error_control(&self) -> bool {
        self.sensitivity_error_control
    }

    /// The integrator.
    pub fn method(&self) -> Method {
        self.method
    }

    /// The Jacobian's storage and linear solver.
    pub fn jacobian(&self) -> JacobianKind {
        self.jacobian
    }

    /// Whose vector operations and band LU the integrators use.
    pub fn kernels(&self) -> Kernels {
        self.kernels
    }

    /// rtol, atol, the step limits.
    pub fn tolerances(&self) -> &Tolerances {
        &self.tolerances
    }

    /// The key atol was given by (`None`: the default, fitted to the scene's porosity scale).
    pub fn atol_key(&self) -> Option<&'static str> {
        self.atol_key
    }

    /// The accuracy asked for (`[solver] target`, `--target`), a fraction of each output column's
    /// range; `None` when the mesh and rtol are the scene's own.
    pub fn target(&self) -> Option<f64> {
        self.target
    }
}

impl Output {
    /// The parameters whose derivatives the probes and the boundary also record (`[output]
    /// sensitivities`), in the order written.
    pub fn sensitivities(&self) -> &[Sensitivity] {
        &self.sensitivities
    }

    /// The output times; `None` means every internal step.
    pub fn times(&self) -> Option<&[f64]> {
        self.times.as_deref()
    }

    /// The quantities written over the whole mesh at the output times (`fields.csv`).
    pub fn fields(&self) -> &[Quantity] {
        &self.fields
    }

    /// The positions Z of the probes.
    pub fn probes(&self) -> &[f64] {
        &self.probes
    }

    /// The quantities written at the probes.
    pub fn probe_fields(&self) -> &[Quantity] {
        &self.probe_fields
    }

    /// Whether the averages over Z are written.
    pub fn averages(&self) -> bool {
        self.averages
    }

    /// Whether one row per internal step is written: its size, order and where its local error
    /// estimate peaks.
    pub fn steps(&self) -> bool {
        self.steps
    }

    /// Whether the muscle end is written at the output times: total stress, extension, inflow.
    pub fn boundary(&self) -> bool {
        self.boundary
    }

    /// Whether the porosity's extremes and the volume balance are tracked at every internal step.
    pub fn watch_steps(&self) -> bool {
        self.watch_steps
    }

    /// The outputs of one state: `quantities` over the mesh and at this output's probes, nothing
    /// else (a caller's own evaluation of a state, as the run would sample it).
    pub fn observing(&self, quantities: &[Quantity]) -> Output {
        Output {
            times: None,
            fields: quantities.to_vec(),
            probes: self.probes.clone(),
            probe_fields: quantities.to_vec(),
            ..Output::default()
        }
    }
}

impl Laws {
    /// The least porosity (strain) tabulated.
    pub fn phi_min(&self) -> f64 {
        self.phi_min
    }

    /// The largest porosity tabulated.
    pub fn phi_max(&self) -> f64 {
        self.phi_max
    }

    /// The number of points from `phi_min` to `phi_max`.
    pub fn points(&self) -> usize {
        self.points
    }

    /// The parameter sets, each tabulated for its law.
    pub fn sets(&self) -> &[LawSet] {
        &self.sets
    }
}

impl LawSet {
    /// The set's name in the table's columns.
    pub fn label(&self) -> &str {
        &self.label
    }

    /// Its stress law.
    pub fn model(&self) -> Model {
        self.model
    }

    /// Its material.
    pub fn material(&self) -> &Material {
        &self.material
    }
}

impl Heterogeneity {
    /// The multiplier of every modulus of the law along Z.
    pub fn stiffness(&self) -> Option<&Profile> {
        self.stiffness.as_ref()
    }

    /// The multiplier of the permeability k (so of the mobility k/J) along Z.
    pub fn permeability(&self) -> Option<&Profile> {
        self.permeability.as_ref()
    }

    /// c_f along Z.
    pub fn c_f(&self) -> Option<&Profile> {
        self.c_f.as_ref()
    }

    /// theta_0 along Z.
    pub fn theta_0(&self) -> Option<&Profile> {
        self.theta_0.as_ref()
    }

    /// The FIB model's broken fibril fraction along Z.
    pub fn broken(&self) -> Option<&Profile> {
        self.broken.as_ref()
    }
}
