//! Drivers: a model's run as phases between load discontinuities, each started from consistent
//! initial conditions, with output served by dense interpolation (output times never shorten steps).

mod cancel;
mod cvode;
mod dense;
mod failure;
mod grid;
mod ida;
mod phases;
mod sampler;
mod sensitivity;
mod volume;

pub use cancel::{signal_name, Cancel};
pub use dense::figure_times;
pub use failure::{FailureKind, Stop};
pub use grid::finite_volume;
pub use sampler::{Sampler, StepExtremes, STEP_COLUMNS};
pub use volume::VolumeBalance;

use crate::discretisation::{BoundaryError, FiniteVolume};
use crate::physics::steady_state;
use crate::scene::{JacobianKind, Method, Model, Output, Phase, Scene};
use crate::sundials::{Error, LastStep, LinearSolverKind, NVector, SensitivityStatistics, Statistics, Step};
use crate::table::Table;
use dense::Dense;
use phases::{integrate, Samplers, Walk};
use std::cell::RefCell;
use std::rc::Rc;
use std::sync::Arc;
use std::time::Instant;

/// The first time the muscle-end condition had no boundary value, shared with the callbacks.
#[derive(Clone, Default)]
struct BoundaryFailure(Rc<RefCell<Option<(f64, BoundaryError)>>>);

impl BoundaryFailure {
    fn record(&self, t: f64, error: BoundaryError) {
        self.0.borrow_mut().get_or_insert((t, error));
    }

    fn get(&self) -> Option<(f64, BoundaryError)> {
        self.0.borrow().clone()
    }
}

/// A trial state outside the laws' domain (J <= 0) or not a number: the integrator retries a smaller
/// step.
fn admissible(phi: &[f64]) -> Result<(), crate::sundials::CallbackError> {
    if phi.iter().all(|&p| p > -1.0) {
        Ok(())
    } else {
        Err(crate::sundials::CallbackError::Recoverable)
    }
}

/// The solver side of a run, one implementation per method.
pub(crate) trait Integrator {
    /// Bound the steps of the phases that follow (`None`: no bound).
    fn set_max_step(&mut self, h_max: Option<f64>) -> Result<(), Error>;
    /// Begin a phase from the cell porosities (continuous across load jumps), or restart it after
    /// an event (`event`: the modes the event switched stand; at a phase start they are settled
    /// for the new load).
    fn start(&mut self, phase: &Phase, phi: &[f64], event: bool) -> Result<(), Error>;
    /// One internal step, never past `t_stop`.
    fn step(&mut self, t_stop: f64) -> Result<Step, Error>;
    /// (phi_b, phi) interpolated at t within the last step.
    fn state_at(&mut self, t: f64) -> Result<(f64, &[f64]), Error>;
    /// (phi_b, phi) at the end of the last step; phi_b is NaN where the muscle-end condition has no
    /// boundary value ([`Self::boundary_failure`] says why).
    fn current(&mut self) -> (f64, &[f64]);
    /// The first time and reason the muscle-end condition had no boundary value, if it had none.
    fn boundary_failure(&self) -> Option<(f64, BoundaryError)>;
    /// (d phi_b/dt, d phi_0/dt) at the end of the last step (or the phase start), as the integrator
    /// sees them.
    fn boundary_rates(&mut self) -> Result<(f64, f64), Error>;
    /// Counters of the current phase (since the last start).
    fn statistics(&mut self) -> Result<Statistics, Error>;
    /// Which event functions had a root at the last step (after a step that ended at one).
    fn root_info(&mut self) -> Result<Vec<i32>, Error>;
    /// The grid the equations evaluate (its history switches at events).
    fn grid(&mut self) -> &mut FiniteVolume;
    /// The last step's size, order and weighted local error estimate (only for scenes that ask).
    fn local_errors(&mut self) -> Result<LocalErrors<'_>, Error>;
    /// The cell porosities' sensitivities at the end of the last step (or the phase start), one per
    /// parameter; none for a plain run.
    fn sensitivities(&mut self) -> Result<Vec<Vec<f64>>, Error>;
    /// The same, interpolated at t within the last step.
    fn sensitivities_at(&mut self, t: f64) -> Result<Vec<Vec<f64>>, Error>;
    /// The grid's copies the sensitivities are taken through, one per parameter.
    fn perturbed(&mut self) -> &mut [sensitivity::Perturbed];
    /// Sensitivity counters of the current phase; `None` for a plain run.
    fn sensitivity_statistics(&mut self) -> Result<Option<crate::sundials::SensitivityStatistics>, Error>;
}

/// The last step's local error estimate times the error weights, e_i w_i, whose root mean square
/// over all unknowns is the norm SUNDIALS' error test holds below 1.
pub(crate) struct LocalErrors<'a> {
    pub step: LastStep,
    /// At the muscle boundary (IDA's algebraic unknown; zero for CVODE, which eliminates it).
    pub boundary: f64,
    pub cells: &'a [f64],
}

/// Where the weighted local error peaks (`None`: at the boundary unknown; `Some(i)`: in cell i), and
/// the share of the squared norm carried by that unknown and its three neighbours on either side.
fn error_peak(e: &LocalErrors) -> (Option<usize>, f64) {
    // Unknown k: the boundary for k = 0, cell k - 1 after it.
    let value = |k: usize| if k == 0 { e.boundary } else { e.cells[k - 1] };
    let n = e.cells.len() + 1;
    let peak = (0..n).fold(0, |best, k| if value(k).abs() > value(best).abs() { k } else { best });
    let square = |k: usize| value(k) * value(k);
    let total: f64 = (0..n).map(square).sum();
    let near: f64 = (peak.saturating_sub(3)..n.min(peak + 4)).map(square).sum();
    let share = if total > 0.0 { near / total } else { 1.0 };
    (peak.checked_sub(1), share)
}

/// Two scratch vectors for SUNDIALS' local errors and weights, made on first use.
#[derive(Default)]
struct ErrorScratch(Option<(NVector, NVector)>);

impl ErrorScratch {
    fn get(&mut self, make: impl Fn() -> Result<NVector, Error>) -> Result<&mut (NVector, NVector), Error> {
        if self.0.is_none() {
            self.0 = Some((make()?, make()?));
        }
        Ok(self.0.as_mut().expect("just made"))
    }
}

/// Counters and time of one load phase.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PhaseReport {
    /// The phase's start.
    pub t_start: f64,
    /// Where it ended (its end, or where the run stopped).
    pub t_end: f64,
    /// The integrator's counters over the phase.
    #[serde(flatten)]
    pub statistics: Statistics,
    /// Wall time, seconds.
    pub wall_seconds: f64,
    /// Progressive breaking's mode switches in the phase (each restarts the integrator).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub switches: Option<u64>,
    /// The sensitivities' counters, for a run with sensitivities.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensitivity: Option<SensitivityStatistics>,
}

/// How a model's run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// The run reached its end.
    Completed,
    /// The run stopped at `t_reached`; everything up to it was kept.
    Failed {
        /// The last time reached.
        t_reached: f64,
        /// Why it stopped.
        error: Stop,
    },
}

/// One model's results, in memory.
#[derive(Debug, Clone)]
pub struct ModelRun {
    /// The stress law.
    pub model: Model,
    /// How the run ended.
    pub status: Status,
    /// Each load phase's counters.
    pub phases: Vec<PhaseReport>,
    /// The counters over the run.
    pub total: Statistics,
    /// Wall time, seconds.
    pub wall_seconds: f64,
    /// The fields over the mesh at the output times (`[output] fields`).
    pub fields: Option<Table>,
    /// The probes' time courses (`[output] probes`).
    pub probes: Option<Table>,
    /// The averages over Z (`[output] averages`).
    pub averages: Option<Table>,
    /// The step log, if the scene asked for it.
    pub steps: Option<Table>,
    /// The muscle end at the output times (`[output] boundary`).
    pub boundary: Option<Table>,
    /// The probes' derivatives with respect to `[output] sensitivities`, a block per parameter.
    pub sensitivities: Option<Table>,
    /// The boundary's derivatives with respect to `[output] sensitivities`, a block per parameter.
    pub boundary_sensitivities: Option<Table>,
    /// The sensitivities' counters over the run, for a run with sensitivities.
    pub sensitivity_total: Option<SensitivityStatistics>,
    /// Extremes over every internal step, if watched.
    pub step_extremes: Option<StepExtremes>,
    /// The time courses at the dense times of the scene's time-course figures ([`figure_times`]):
    /// (`probes_dense`, ...) with their tables, written beside the CSVs at `[output] times`.
    pub dense: Vec<(&'static str, Table)>,
    /// The fluid volume balance.
    pub volume_balance: VolumeBalance,
    /// Steady-state porosity under the largest load, and that load.
    pub phi_ss: Option<f64>,
    /// The load of largest magnitude (over E_f).
    pub s_star_max: f64,
}

impl ModelRun {
    /// The tables at `[output] times` by kind (`fields`, `probes`, ...), in run.json's order; absent
    /// ones as `None`. Every reader of a run's tables (the writer, the Python package) lists them here.
    pub fn tables(&self) -> [(&'static str, &Option<Table>); 7] {
        [
            ("fields", &self.fields),
            ("probes", &self.probes),
            ("averages", &self.averages),
            ("steps", &self.steps),
            ("boundary", &self.boundary),
            ("sensitivities", &self.sensitivities),
            ("boundary_sensitivities", &self.boundary_sensitivities),
        ]
    }
}

/// A scene's results.
#[derive(Debug, Clone)]
pub struct Results {
    /// One run per model, in the scene's order.
    pub models: Vec<ModelRun>,
}

impl Results {
    /// Whether every model's run reached its end.
    pub fn completed(&self) -> bool {
        self.models.iter().all(|m| m.status == Status::Completed)
    }
}

/// How to run a scene, beyond what the scene says.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Also record the time courses at the scene's [`figure_times`], for time-course figures.
    pub figure_courses: bool,
    /// Stop between steps once this is set.
    pub cancel: Cancel,
}

/// Run every model of the scene with the default options (a scene without a load has nothing to
/// run).
pub fn run(scene: &Scene) -> Results {
    run_with(scene, &RunOptions::default())
}

/// Run every model of the scene.
pub fn run_with(scene: &Scene, options: &RunOptions) -> Results {
    Results { models: scene.models.iter().map(|&m| run_model(scene, m, options)).collect() }
}

/// Run one model of the scene (any model of the registry, with the scene's material); a solver
/// failure ends the run but keeps what was computed. A scene without a load (`[laws]` only) has no
/// phase to run: its run completes at t = 0 with nothing recorded.
pub fn run_model(scene: &Scene, model: Model, options: &RunOptions) -> ModelRun {
    let started = Instant::now();
    // The parameters along Z are sampled here, once; every copy shares them.
    let base = finite_volume(scene, model);
    let law = base.law_arc();
    let load = scene.load.as_ref();
    let local = |z| (scene.law_at(model, z), scene.parameters_at(z));
    let mut sampler = Sampler::new(base.clone(), &scene.output, local);
    let mut dense = figure_times(scene, options).map(|times| {
        // The time courses only: the fields stay at the scene's times, the step log is written once.
        let output = Output { fields: Vec::new(), steps: false, watch_steps: false, ..scene.output.clone() };
        Dense { sampler: Sampler::new(base.clone(), &output, local), times, next: 0 }
    });
    let mut phases = Vec::new();
    let mut total = Statistics::default();
    let (tolerances, kernels) = (&scene.solver.tolerances, scene.solver.kernels);
    // Under tension the exact porosity never goes below zero (a maximum principle): enforce it, so
    // that undershoots of the size of atol cannot push cells into the slack, near-zero-diffusion state.
    let nonnegative = load.is_none_or(|l| l.tension_only());
    // The grid's copies for the sensitivities (the scene was checked to make them when it was read).
    let (copies, mut copy_samplers) = match scene.output.sensitivities.is_empty() {
        true => (Ok(None), Vec::new()),
        false => match sensitivity::copies(scene, model) {
            Ok((copies, samplers, options)) => (Ok(Some((copies, options))), samplers),
            Err(e) => (Err(Error::Argument { function: "[output] sensitivities", message: e.to_string() }), Vec::new()),
        },
    };
    let integrator: Result<Box<dyn Integrator>, Error> = copies.and_then(|copies| match scene.solver.method {
        Method::Ida => ida::IdaIntegrator::new(
            base.clone(),
            linear_solver(scene.solver.jacobian, || base.dae_pattern_for(load.is_some_and(|l| l.has_displacement()))),
            tolerances,
            nonnegative,
            kernels,
            copies,
        )
        .map(|i| Box::new(i) as Box<dyn Integrator>),
        Method::Cvode => cvode::CvodeIntegrator::new(
            base.clone(),
            linear_solver(scene.solver.jacobian, || base.ode_pattern()),
            tolerances,
            nonnegative,
            kernels,
            copies,
        )
        .map(|i| Box::new(i) as Box<dyn Integrator>),
    });
    let (status, volume_balance) = match integrator {
        Ok(mut solver) => {
            let samplers =
                &mut Samplers { csv: &mut sampler, dense: dense.as_mut(), copies: copy_samplers.as_mut_slice() };
            let walk = Walk::new(scene.cells, options.cancel.clone());
            let load_phases = load.map_or(&[][..], |l| l.phases());
            integrate(solver.as_mut(), load_phases, scene, &base, samplers, walk, (&mut phases, &mut total))
        }
        Err(error) => (Status::Failed { t_reached: 0.0, error: error.into() }, VolumeBalance::default()),
    };
    let (sensitivities, boundary_sensitivities) = sensitivity::tables(scene, copy_samplers);
    let sensitivity_total = phases.iter().filter_map(|p: &PhaseReport| p.sensitivity.as_ref()).fold(None, |sum, s| {
        let mut sum: SensitivityStatistics = sum.unwrap_or_default();
        sum.accumulate(s);
        Some(sum)
    });
    ModelRun {
        model,
        status,
        phases,
        total,
        wall_seconds: started.elapsed().as_secs_f64(),
        fields: sampler.fields_table.take(),
        probes: sampler.probes_table.take(),
        averages: sampler.averages_table.take(),
        steps: sampler.steps_table.take(),
        boundary: sampler.boundary_table.take(),
        sensitivities,
        boundary_sensitivities,
        sensitivity_total,
        step_extremes: sampler.step_extremes,
        dense: dense.map(Dense::tables).unwrap_or_default(),
        volume_balance,
        phi_ss: load.and_then(|l| steady_state(law.as_ref(), l.s_star_max())),
        s_star_max: load.map_or(0.0, |l| l.s_star_max()),
    }
}

/// The Jacobian's matrix and solver: both forms are tridiagonal; the sparse one takes its pattern
/// from the discretisation.
fn linear_solver(jacobian: JacobianKind, pattern: impl FnOnce() -> crate::sundials::Pattern) -> LinearSolverKind {
    match jacobian {
        JacobianKind::Band => LinearSolverKind::Band { upper: 1, lower: 1 },
        JacobianKind::Sparse => LinearSolverKind::Sparse(Arc::new(pattern())),
    }
}

#[cfg(test)]
mod tests {
    use super::phases::IDLE_RESTARTS;
    use super::*;

    fn errors(boundary: f64, cells: &[f64]) -> LocalErrors<'_> {
        LocalErrors { step: LastStep { h: 1e-3, order: 2 }, boundary, cells }
    }

    /// A real integrator whose every step claims a root of cell 0's event function falling, the
    /// crossing a frozen cell ignores: an event function hovering at zero, as IDA's y' once did.
    struct Hovering(Box<dyn Integrator>);

    impl Integrator for Hovering {
        fn set_max_step(&mut self, h_max: Option<f64>) -> Result<(), Error> {
            self.0.set_max_step(h_max)
        }
        fn start(&mut self, phase: &Phase, phi: &[f64], event: bool) -> Result<(), Error> {
            self.0.start(phase, phi, event)
        }
        fn step(&mut self, t_stop: f64) -> Result<Step, Error> {
            Ok(Step { root: true, ..self.0.step(t_stop)? })
        }
        fn state_at(&mut self, t: f64) -> Result<(f64, &[f64]), Error> {
            self.0.state_at(t)
        }
        fn current(&mut self) -> (f64, &[f64]) {
            self.0.current()
        }
        fn boundary_failure(&self) -> Option<(f64, BoundaryError)> {
            self.0.boundary_failure()
        }
        fn boundary_rates(&mut self) -> Result<(f64, f64), Error> {
            self.0.boundary_rates()
        }
        fn statistics(&mut self) -> Result<Statistics, Error> {
            self.0.statistics()
        }
        fn root_info(&mut self) -> Result<Vec<i32>, Error> {
            let mut found = vec![0; self.0.grid().root_count()];
            found[0] = -1;
            Ok(found)
        }
        fn grid(&mut self) -> &mut FiniteVolume {
            self.0.grid()
        }
        fn local_errors(&mut self) -> Result<LocalErrors<'_>, Error> {
            self.0.local_errors()
        }
        fn sensitivities(&mut self) -> Result<Vec<Vec<f64>>, Error> {
            self.0.sensitivities()
        }
        fn sensitivities_at(&mut self, t: f64) -> Result<Vec<Vec<f64>>, Error> {
            self.0.sensitivities_at(t)
        }
        fn perturbed(&mut self) -> &mut [sensitivity::Perturbed] {
            self.0.perturbed()
        }
        fn sensitivity_statistics(&mut self) -> Result<Option<crate::sundials::SensitivityStatistics>, Error> {
            self.0.sensitivity_statistics()
        }
    }

    /// Steps that end on roots switching nothing stop the run after IDLE_RESTARTS of them, naming
    /// the cell (its centre) and its event, well before max_steps.
    #[test]
    fn restarts_that_switch_nothing_stop_the_run_naming_the_cell_and_the_event() {
        let text = r#"
            models = ["FIB"]
            [material.recruitment]
            distribution = "uniform"
            lambda_max = 1.06
            [material.breaking]
            failure_strain = 0.02
            [load]
            kind = "piecewise"
            points = [[0.0, 0.0], [1.0, 0.008], [10.0, 0.008]]
            [mesh]
            cells = 8
            [solver]
            method = "cvode"
            [output]
            probes = [0.5]
            probe_fields = ["phi"]
        "#;
        let scene = Scene::from_toml(text, "hover.toml", "hover", &crate::scene::Overrides::default()).unwrap();
        let (model, load) = (scene.models[0], scene.load.as_ref().unwrap());
        let base = finite_volume(&scene, model);
        let inner = cvode::CvodeIntegrator::new(
            base.clone(),
            linear_solver(scene.solver.jacobian, || base.ode_pattern()),
            &scene.solver.tolerances,
            true,
            scene.solver.kernels,
            None,
        )
        .unwrap();
        let mut solver = Hovering(Box::new(inner));
        let local = |z| (scene.law_at(model, z), scene.parameters_at(z));
        let mut sampler = Sampler::new(base.clone(), &scene.output, local);
        let samplers = &mut Samplers { csv: &mut sampler, dense: None, copies: &mut [] };
        let walk = Walk::new(scene.cells, Cancel::default());
        let (mut phases, mut total) = (Vec::new(), Statistics::default());
        let (status, _) =
            integrate(&mut solver, load.phases(), &scene, &base, samplers, walk, (&mut phases, &mut total));
        match status {
            Status::Failed { t_reached, error: Stop::EventStall { t, z, event, restarts } } => {
                assert_eq!((restarts, z, t), (IDLE_RESTARTS, base.centre(0), t_reached));
                assert!(t > 0.0 && t < 1.0, "{t}");
                assert!(event.starts_with("cell 0: frozen"), "{event}");
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(total.steps, IDLE_RESTARTS);
    }

    #[test]
    fn the_error_peak_is_the_largest_weighted_error_and_its_share_is_of_the_squared_norm() {
        // A peak in cell 5 holding 16 of 16 + 1 + 1 (the 1s four and six cells away, both outside the
        // seven-point window).
        let mut cells = vec![0.0; 12];
        cells[5] = -4.0;
        cells[1] = 1.0;
        cells[11] = 1.0;
        let (peak, share) = error_peak(&errors(0.0, &cells));
        assert_eq!(peak, Some(5));
        // Window: unknowns 3..=9, i.e. cells 2..=8: only the peak.
        assert!((share - 16.0 / 18.0).abs() < 1e-15, "{share}");
        // The boundary unknown can be the peak; its window is itself and cells 0..=2.
        let (peak, share) = error_peak(&errors(3.0, &[1.0, 0.0, 0.0, 1.0]));
        assert_eq!(peak, None);
        assert!((share - 10.0 / 11.0).abs() < 1e-15, "{share}");
        // No error at all: the share is 1 by convention.
        assert_eq!(error_peak(&errors(0.0, &[0.0; 3])), (None, 1.0));
    }
}
