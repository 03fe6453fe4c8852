//! Drivers: a model's run as phases between load discontinuities, each started from consistent
//! initial conditions, with output served by dense interpolation (output times never shorten steps).

mod cvode;
mod ida;

use crate::discretisation::FiniteVolume;
use crate::output::{Sampler, Table};
use crate::physics::invert_stress;
use crate::scene::{Method, Model, Phase, Scene};
use crate::sundials::{Error, LinearSolverKind, Statistics, Step};
use std::time::Instant;

/// The solver side of a run, one implementation per method.
pub(crate) trait Integrator {
    /// Begin a phase from the cell porosities (continuous across load jumps).
    fn start(&mut self, phase: &Phase, phi: &[f64]) -> Result<(), Error>;
    /// One internal step, never past `t_stop`.
    fn step(&mut self, t_stop: f64) -> Result<Step, Error>;
    /// (phi_b, phi) interpolated at t within the last step.
    fn state_at(&mut self, t: f64) -> Result<(f64, &[f64]), Error>;
    /// (phi_b, phi) at the end of the last step.
    fn current(&self) -> (f64, &[f64]);
    /// Counters of the current phase.
    fn statistics(&mut self) -> Result<Statistics, Error>;
}

/// Counters and time of one load phase.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PhaseReport {
    pub t_start: f64,
    pub t_end: f64,
    #[serde(flatten)]
    pub statistics: Statistics,
    pub wall_seconds: f64,
}

/// How a model's run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    Completed,
    /// SUNDIALS gave up at `t_reached`; everything up to it was kept.
    Failed {
        t_reached: f64,
        error: Error,
    },
}

/// One model's results, in memory.
#[derive(Debug, Clone)]
pub struct ModelRun {
    pub model: Model,
    pub status: Status,
    pub phases: Vec<PhaseReport>,
    pub total: Statistics,
    pub wall_seconds: f64,
    pub fields: Option<Table>,
    pub probes: Option<Table>,
    pub averages: Option<Table>,
    /// Steady-state porosity under the largest load, and that load.
    pub phi_ss: Option<f64>,
    pub s_star_max: f64,
}

/// A scene's results.
#[derive(Debug, Clone)]
pub struct Results {
    pub models: Vec<ModelRun>,
}

impl Results {
    pub fn completed(&self) -> bool {
        self.models.iter().all(|m| m.status == Status::Completed)
    }
}

/// Run every model of the scene (a scene without a load has nothing to run).
pub fn run(scene: &Scene) -> Results {
    Results { models: scene.models.iter().map(|&m| run_model(scene, m)).collect() }
}

/// Run one model of the scene; a solver failure ends the run but keeps what was computed.
pub fn run_model(scene: &Scene, model: Model) -> ModelRun {
    let started = Instant::now();
    let material = &scene.material;
    let law = model.law(material);
    let make_fv = || FiniteVolume::new(law.clone(), material.permeability, scene.cells);
    let load = scene.load.as_ref().expect("validated scenes with models have a load");
    let mut sampler = Sampler::new(make_fv(), &scene.output);
    let mut phases = Vec::new();
    let mut total = Statistics::default();
    let (tolerances, kernels) = (&scene.solver.tolerances, scene.solver.kernels);
    let band = LinearSolverKind::Band { upper: 1, lower: 1 };
    let integrator: Result<Box<dyn Integrator>, Error> = match scene.solver.method {
        Method::Ida => {
            ida::IdaIntegrator::new(make_fv, tolerances, kernels).map(|i| Box::new(i) as Box<dyn Integrator>)
        }
        Method::Cvode => {
            cvode::CvodeIntegrator::new(make_fv, band, tolerances, kernels).map(|i| Box::new(i) as Box<dyn Integrator>)
        }
    };
    let status = match integrator {
        Ok(mut solver) => integrate(solver.as_mut(), load.phases(), scene, &mut sampler, &mut phases, &mut total),
        Err(error) => Status::Failed { t_reached: 0.0, error },
    };
    ModelRun {
        model,
        status,
        phases,
        total,
        wall_seconds: started.elapsed().as_secs_f64(),
        fields: sampler.fields_table.take(),
        probes: sampler.probes_table.take(),
        averages: sampler.averages_table.take(),
        phi_ss: invert_stress(law.as_ref(), load.s_star_max()).ok(),
        s_star_max: load.s_star_max(),
    }
}

/// Integrate phase by phase, serving the requested times (or every step) to the sampler.
fn integrate(
    solver: &mut dyn Integrator,
    load_phases: Vec<Phase>,
    scene: &Scene,
    sampler: &mut Sampler,
    reports: &mut Vec<PhaseReport>,
    total: &mut Statistics,
) -> Status {
    let times = scene.output.times.as_deref();
    let mut next = 0; // index of the next requested time
    let cells = scene.cells;
    let mut phi = vec![0.0; cells];
    let mut t_reached = 0.0;
    let max_steps = scene.solver.tolerances.max_steps;
    let mut steps = 0;
    for (k, phase) in load_phases.iter().enumerate() {
        let phase_start = Instant::now();
        let mut finish = |solver: &mut dyn Integrator, reports: &mut Vec<PhaseReport>, t_end: f64| {
            let statistics = solver.statistics().unwrap_or_default();
            total.accumulate(&statistics);
            reports.push(PhaseReport {
                t_start: phase.t_start,
                t_end,
                statistics,
                wall_seconds: phase_start.elapsed().as_secs_f64(),
            });
        };
        if let Err(error) = solver.start(phase, &phi) {
            finish(solver, reports, t_reached);
            return Status::Failed { t_reached, error };
        }
        if k == 0 {
            // The initial state: the boundary already carries the load, the interior is at rest.
            let (phi_b, phi0) = solver.current();
            match times {
                Some(ts) => {
                    while next < ts.len() && ts[next] <= phase.t_start {
                        sampler.record(ts[next], phase.piece.s_star(ts[next]), phi_b, phi0);
                        next += 1;
                    }
                }
                None => sampler.record(phase.t_start, phase.piece.s_star(phase.t_start), phi_b, phi0),
            }
        }
        loop {
            if steps == max_steps {
                finish(solver, reports, t_reached);
                return Status::Failed { t_reached, error: Error::StepLimit { limit: max_steps } };
            }
            steps += 1;
            let step = match solver.step(phase.t_end) {
                Ok(step) => step,
                Err(error) => {
                    finish(solver, reports, t_reached);
                    return Status::Failed { t_reached, error };
                }
            };
            t_reached = step.t;
            match times {
                Some(ts) => {
                    while next < ts.len() && ts[next] <= step.t {
                        let t = ts[next];
                        match solver.state_at(t) {
                            Ok((phi_b, phi_t)) => sampler.record(t, phase.piece.s_star(t), phi_b, phi_t),
                            Err(error) => {
                                finish(solver, reports, t_reached);
                                return Status::Failed { t_reached, error };
                            }
                        }
                        next += 1;
                    }
                }
                None => {
                    let (phi_b, phi_t) = solver.current();
                    sampler.record(step.t, phase.piece.s_star(step.t), phi_b, phi_t);
                }
            }
            if step.reached_stop || step.t >= phase.t_end {
                break;
            }
        }
        phi.copy_from_slice(solver.current().1);
        finish(solver, reports, phase.t_end);
    }
    Status::Completed
}
