#![warn(clippy::undocumented_unsafe_blocks)]
//! The only unsafe code of the crate: owned SUNDIALS objects (context, vectors, matrices, linear
//! solvers, IDA and CVODE) with Rust closures as residuals, right-hand sides and Jacobians.
//!
//! IDA and CVODE are linked from IDAS and CVODES, their supersets with sensitivity analysis, which
//! export the same functions (so a binary links one of each pair, never both); a run without
//! sensitivities takes the same steps on either.
//!
//! Closures reach C through `user_data` trampolines that catch panics; every failing return flag
//! becomes an [`Error`] naming the flag.

mod callback;
mod context;
mod core;
mod cvode;
mod error;
mod floor;
mod ida;
mod linear;
#[cfg(test)]
mod roots;
mod rust_band;
mod rust_band_matrix;
mod rust_vector;
mod sensitivity;
#[cfg(test)]
mod soundness;
mod sparse;
#[cfg(test)]
mod test_rng;
mod vector;

mod ffi {
    #![allow(non_camel_case_types, non_upper_case_globals, dead_code)]
    include!(concat!(env!("OUT_DIR"), "/shim.rs"));
}

pub use callback::{CallbackError, CallbackResult};
pub use context::sundials_version;
pub use cvode::{Cvode, OdeClosures, OdeEquations};
pub use error::{Error, FlagKind, Module};
pub use floor::{SolveError, StepKernels};
pub use ida::{DaeClosures, DaeEquations, Ida};
pub use linear::{LinearSolverKind, MatrixSink};
pub use sensitivity::{SensitivityOptions, SensitivityStatistics};
pub use sparse::Pattern;
pub use vector::NVector;

/// e_i w_i into `errors` (the estimated local error of the last step times the error weight, whose
/// root mean square is the error test's norm), given SUNDIALS' e in `errors` and w in `weights`.
fn weight_errors(errors: &mut NVector, weights: &NVector) {
    for (e, w) in errors.as_mut_slice().iter_mut().zip(weights.as_slice()) {
        *e *= w;
    }
}

/// Whose vector operations and band linear solver an integrator uses.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kernels {
    /// Vectors, the band matrix operations and the band LU written in Rust (`rust_vector`,
    /// `rust_band_matrix`, `rust_band`), compiled optimised.
    #[default]
    Rust,
    /// SUNDIALS' serial N_Vector and `SUNLinSol_Band`.
    Sundials,
}

/// Error control and step limits common to IDA and CVODE, then each method's own options: an
/// integrator reads only its own (a scene that gives one method's option to the other is refused
/// when it is read, naming the key). The defaults are a scenario's (docs/scenarios.md, `[solver]`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Tolerances {
    /// The relative tolerance.
    pub rtol: f64,
    /// The absolute tolerance, in porosity units.
    pub atol: f64,
    /// The internal steps allowed in all.
    pub max_steps: u64,
    /// The BDF order limit (`None`: SUNDIALS' 5).
    pub max_order: Option<u32>,
    /// The first step (`None`: SUNDIALS' estimate).
    pub initial_step: Option<f64>,
    /// The largest step (`None`: unbounded).
    pub max_step: Option<f64>,
    /// CVODE's own options.
    #[serde(flatten)]
    pub cvode: CvodeOptions,
    /// IDA's own options.
    #[serde(flatten)]
    pub ida: IdaOptions,
}

impl Default for Tolerances {
    /// rtol 1e-6, atol 1e-9 (in porosity units), a million steps; the order, the first and the
    /// largest step left to SUNDIALS.
    fn default() -> Self {
        Tolerances {
            rtol: 1e-6,
            atol: 1e-9,
            max_steps: 1_000_000,
            max_order: None,
            initial_step: None,
            max_step: None,
            cvode: CvodeOptions::default(),
            ida: IdaOptions::default(),
        }
    }
}

/// Tight error control for the wrapper's own tests, on problems whose solution is known.
#[cfg(test)]
pub(crate) fn test_tolerances() -> Tolerances {
    Tolerances { rtol: 1e-10, atol: 1e-12, max_steps: 10_000, ..Tolerances::default() }
}

/// Options only CVODE has.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CvodeOptions {
    /// A new Jacobian and linear-solver setup at least every this many steps
    /// (`CVodeSetLSetupFrequency` and `CVodeSetJacEvalFrequency`); None keeps SUNDIALS' 20 and 51.
    pub jacobian_every: Option<u32>,
}

impl Default for CvodeOptions {
    /// Every 3 steps: the tridiagonal Jacobian costs about what a right-hand side does, and a fresh
    /// one keeps Newton converging at the FIB front; against SUNDIALS' 20/51 the figure 6b scene takes
    /// a third fewer steps and half the evaluations (docs/performance.md, *Solver settings*).
    fn default() -> Self {
        CvodeOptions { jacobian_every: Some(3) }
    }
}

/// Options only IDA has.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct IdaOptions {
    /// A new Jacobian and setup whenever c_j = alpha / h has changed by more than this fraction
    /// since the last one (`IDASetDeltaCjLSetup`); None keeps SUNDIALS' 0.25.
    pub delta_cj: Option<f64>,
}

impl Default for IdaOptions {
    /// 1%, for the same reason as [`CvodeOptions::default`] (SUNDIALS' own is 25%).
    fn default() -> Self {
        IdaOptions { delta_cj: Some(0.01) }
    }
}

/// The result of one internal step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Where the step ended.
    pub t: f64,
    /// The step ended exactly at the stop time.
    pub reached_stop: bool,
    /// The step ended at a root of the event functions (`root_info` says which).
    pub root: bool,
}

/// The last step as the error test saw it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LastStep {
    /// Its size.
    pub h: f64,
    /// Its order.
    pub order: u32,
}

/// Integrator counters, as SUNDIALS reports them.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Statistics {
    /// Internal steps.
    pub steps: u64,
    /// Residual (IDA) or right-hand side (CVODE) evaluations.
    pub rhs_evals: u64,
    /// Jacobian evaluations.
    pub jac_evals: u64,
    /// Linear solver setups.
    pub lin_setups: u64,
    /// Nonlinear (Newton) iterations.
    pub nonlin_iters: u64,
    /// Nonlinear convergence failures.
    pub nonlin_conv_fails: u64,
    /// Error test failures.
    pub err_test_fails: u64,
    /// The order of the last step.
    pub last_order: u32,
    /// The size of the last step.
    pub last_step: f64,
}

impl Statistics {
    /// Sum the counters of consecutive phases; order and step are the last phase's.
    pub fn accumulate(&mut self, other: &Statistics) {
        self.steps += other.steps;
        self.rhs_evals += other.rhs_evals;
        self.jac_evals += other.jac_evals;
        self.lin_setups += other.lin_setups;
        self.nonlin_iters += other.nonlin_iters;
        self.nonlin_conv_fails += other.nonlin_conv_fails;
        self.err_test_fails += other.err_test_fails;
        self.last_order = other.last_order;
        self.last_step = other.last_step;
    }
}
