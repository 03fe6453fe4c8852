//! The walk through a run's load phases: each started from the state reached, stepped to its end,
//! its output times served by dense interpolation.

use super::dense::Dense;
use super::sensitivity::CopySamplers;
use super::{error_peak, Cancel, Integrator, PhaseReport, Sampler, Status, Stop, VolumeBalance};
use crate::discretisation::FiniteVolume;
use crate::scene::{Phase, Scene};
use crate::sundials::{Error, Statistics};
use std::time::Instant;

/// Where the walk through the phases has got to.
pub(super) struct Walk {
    /// Index of the next requested output time.
    next: usize,
    steps: u64,
    t_reached: f64,
    inflow: f64,
    throughput: f64,
    phi: Vec<f64>,
    /// Counters of the phase's restarts before the current one (events restart the integrator).
    carried: Statistics,
    /// Polled between steps.
    cancel: Cancel,
}

impl Walk {
    pub(super) fn new(cells: usize, cancel: Cancel) -> Self {
        Walk {
            next: 0,
            steps: 0,
            t_reached: 0.0,
            inflow: 0.0,
            throughput: 0.0,
            phi: vec![0.0; cells],
            carried: Statistics::default(),
            cancel,
        }
    }
}

/// The sampler of the scene's output times, and the one of its figure times if any.
pub(super) struct Samplers<'a> {
    pub(super) csv: &'a mut Sampler,
    pub(super) dense: Option<&'a mut Dense>,
    /// The samplers of the grid's copies, for the sensitivities (none for a plain run).
    pub(super) copies: &'a mut [CopySamplers],
}

/// Record the copies' outputs at t from the cell porosities `phi` and their sensitivities there
/// (interpolated when `interpolated`, else the current ones).
fn record_copies(
    solver: &mut dyn Integrator,
    copies: &mut [CopySamplers],
    t: f64,
    phi: &[f64],
    interpolated: bool,
) -> Result<(), Stop> {
    let ys = if interpolated { solver.sensitivities_at(t)? } else { solver.sensitivities()? };
    for ((copy, samplers), ys) in solver.perturbed().iter_mut().zip(copies.iter_mut()).zip(&ys) {
        copy.record(samplers, t, phi, ys).map_err(|error| Stop::Infeasible { t, error })?;
    }
    Ok(())
}

/// Integrate phase by phase, serving the requested times (or every step) to the sampler.
pub(super) fn integrate(
    solver: &mut dyn Integrator,
    load_phases: &[Phase],
    scene: &Scene,
    fv: &FiniteVolume,
    samplers: &mut Samplers,
    mut walk: Walk,
    (reports, total): (&mut Vec<PhaseReport>, &mut Statistics),
) -> (Status, VolumeBalance) {
    let mut status = Status::Completed;
    for (k, phase) in load_phases.iter().enumerate() {
        let started = Instant::now();
        // A protocol's displacement ramp starts from the extension the run has reached.
        let phase = &phase.from_extension(walk.phi.iter().sum::<f64>() * fv.h());
        let switches_before = solver.grid().history().map(|h| h.switches());
        let outcome = integrate_phase(solver, phase, k == 0, scene, fv, samplers, &mut walk);
        let mut statistics = std::mem::take(&mut walk.carried);
        statistics.accumulate(&solver.statistics().unwrap_or_default());
        let sensitivity = solver.sensitivity_statistics().unwrap_or_default();
        total.accumulate(&statistics);
        let switches = solver.grid().history().map(|h| h.switches()).zip(switches_before).map(|(a, b)| a - b);
        reports.push(PhaseReport {
            t_start: phase.t_start,
            t_end: walk.t_reached,
            statistics,
            wall_seconds: started.elapsed().as_secs_f64(),
            switches,
            sensitivity,
        });
        walk.phi.copy_from_slice(solver.current().1);
        if let Err(error) = outcome {
            // A step refused after it was taken leaves the integrator past the last state kept: the
            // volume is taken there, at the time the inflow was integrated to.
            if let Ok((_, phi)) = solver.state_at(walk.t_reached) {
                walk.phi.copy_from_slice(phi);
            }
            status = Status::Failed { t_reached: walk.t_reached, error };
            break;
        }
    }
    let volume = walk.phi.iter().sum::<f64>() * fv.h();
    (status, VolumeBalance { volume, inflow: walk.inflow, error: volume - walk.inflow, throughput: walk.throughput })
}

fn integrate_phase(
    solver: &mut dyn Integrator,
    phase: &Phase,
    first: bool,
    scene: &Scene,
    fv: &FiniteVolume,
    samplers: &mut Samplers,
    walk: &mut Walk,
) -> Result<(), Stop> {
    let times = scene.output.times.as_deref();
    let sampler = &mut *samplers.csv;
    let max_steps = scene.solver.tolerances.max_steps;
    // Where a step that reached an infeasible or unphysical state is reported: it ends the run before
    // its outputs are served.
    let stop = |solver: &mut dyn Integrator, t: f64| -> Result<(), Stop> {
        let floor = -scene.material.phi_0.min(1.0);
        if solver.current().0.is_nan() {
            if let Some((t, error)) = solver.boundary_failure() {
                return Err(Stop::Infeasible { t, error });
            }
        }
        let (phi_b, phi) = solver.current();
        let (z, least) =
            phi.iter().enumerate().fold(
                (0.0, phi_b),
                |(z, least), (i, &p)| {
                    if p < least {
                        (fv.centre(i), p)
                    } else {
                        (z, least)
                    }
                },
            );
        if least <= floor {
            return Err(Stop::OutOfRange { t, z, phi: least, floor });
        }
        Ok(())
    };
    // A solver failure the boundary explains is reported as the boundary's.
    let explain = |solver: &dyn Integrator, e: Error| match solver.boundary_failure() {
        Some((t, error)) => Stop::Infeasible { t, error },
        None => e.into(),
    };
    // Before `start`: IDA's initial-condition solve takes its step scale from the bound too.
    solver.set_max_step(phase.max_step(scene.solver.tolerances.max_step))?;
    solver.start(phase, &walk.phi, false).map_err(|e| explain(solver, e))?;
    follow_history(solver, sampler, samplers.dense.as_deref_mut())?;
    stop(solver, phase.t_start)?;
    if first {
        // The initial state: the boundary already carries the load, the interior is at rest.
        let (phi_b, phi0) = solver.current();
        let phi0 = phi0.to_vec();
        let mut initial = Vec::new();
        match times {
            Some(ts) => {
                while walk.next < ts.len() && ts[walk.next] <= phase.t_start {
                    sampler.record(ts[walk.next], phase.muscle_end(ts[walk.next]), phi_b, &phi0);
                    initial.push(ts[walk.next]);
                    walk.next += 1;
                }
            }
            None => {
                sampler.record(phase.t_start, phase.muscle_end(phase.t_start), phi_b, &phi0);
                initial.push(phase.t_start);
            }
        }
        if !samplers.copies.is_empty() {
            for t in initial {
                record_copies(solver, samplers.copies, t, &phi0, false)?;
            }
        }
        if let Some(d) = samplers.dense.as_deref_mut() {
            while d.next < d.times.len() && d.times[d.next] <= phase.t_start {
                d.sampler.record(d.times[d.next], phase.muscle_end(d.times[d.next]), phi_b, &phi0);
                d.next += 1;
            }
        }
    }
    let inflow_at = |solver: &mut dyn Integrator, t: f64| -> Result<(f64, f64), Error> {
        let (dphi_b, dphi_0) = solver.boundary_rates()?;
        let (phi_b, phi) = solver.current();
        let phi_0 = phi[0];
        // The integrator's grid: its laws carry the history of progressive breaking.
        let grid = solver.grid();
        Ok(grid.inflow_and_rate(phi_b, dphi_b, phase.muscle_end(t), phase.muscle_end_rate(t), phi_0, dphi_0))
    };
    let (mut t_previous, mut q_previous) = (phase.t_start, inflow_at(solver, phase.t_start)?);
    // Restarts on events that switched nothing since the last switch (see IDLE_RESTARTS).
    let mut idle = 0;
    loop {
        if let Some(signal) = walk.cancel.requested() {
            return Err(Stop::Interrupted { signal });
        }
        if walk.steps == max_steps {
            return Err(Stop::StepLimit { limit: max_steps });
        }
        walk.steps += 1;
        let step = solver.step(phase.t_end).map_err(|e| explain(solver, e))?;
        stop(solver, step.t)?;
        walk.t_reached = step.t;
        if sampler.records_steps() {
            let errors = solver.local_errors()?;
            let (last, peak) = (errors.step, error_peak(&errors));
            let (phi_b, phi) = solver.current();
            sampler.record_step(step.t, last, peak, phi_b, phi);
        }
        let mut q = inflow_at(solver, step.t)?;
        let dt = step.t - t_previous;
        let gained = 0.5 * dt * (q_previous.0 + q.0) + dt * dt / 12.0 * (q_previous.1 - q.1);
        walk.inflow += gained;
        walk.throughput += gained.abs();
        sampler.watch_step(solver.current().1, walk.inflow);
        match times {
            Some(ts) => {
                while walk.next < ts.len() && ts[walk.next] <= step.t {
                    let t = ts[walk.next];
                    let (phi_b, phi) = solver.state_at(t)?;
                    sampler.record(t, phase.muscle_end(t), phi_b, phi);
                    if !samplers.copies.is_empty() {
                        let phi = phi.to_vec();
                        record_copies(solver, samplers.copies, t, &phi, true)?;
                    }
                    walk.next += 1;
                }
            }
            None => {
                let (phi_b, phi) = solver.current();
                sampler.record(step.t, phase.muscle_end(step.t), phi_b, phi);
                if !samplers.copies.is_empty() {
                    let phi = phi.to_vec();
                    record_copies(solver, samplers.copies, step.t, &phi, false)?;
                }
            }
        }
        if let Some(d) = samplers.dense.as_deref_mut() {
            while d.next < d.times.len() && d.times[d.next] <= step.t {
                let t = d.times[d.next];
                let (phi_b, phi) = solver.state_at(t)?;
                d.sampler.record(t, phase.muscle_end(t), phi_b, phi);
                d.next += 1;
            }
        }
        if step.root {
            // An event of progressive breaking: switch the modes, then restart from this state.
            let found = solver.root_info()?;
            let phi = solver.current().1.to_vec();
            let switches = solver.grid().history().map(|h| h.switches());
            solver.grid().switch(step.t, phase.muscle_end(step.t), &phi, &found);
            if let Some((t, z)) = solver.grid().history().and_then(|h| h.ill_posed()) {
                return Err(Stop::IllPosed { t, z });
            }
            idle = if solver.grid().history().map(|h| h.switches()) == switches { idle + 1 } else { 0 };
            if idle == IDLE_RESTARTS {
                let k = found.iter().position(|&f| f != 0).unwrap_or(0);
                let (z, event) = solver.grid().event(k);
                return Err(Stop::EventStall { t: step.t, z, event, restarts: idle });
            }
            // Restart even when nothing switched (a crossing in the other direction): SUNDIALS then
            // sets aside event functions that stay zero, as a load's flat peak leaves them. (At the
            // phase's end the next phase's start restarts.)
            if !(step.reached_stop || step.t >= phase.t_end) {
                walk.carried.accumulate(&solver.statistics()?);
                let rest = Phase { t_start: step.t, ..*phase };
                solver.start(&rest, &phi, true).map_err(|e| explain(solver, e))?;
                follow_history(solver, sampler, samplers.dense.as_deref_mut())?;
                // The next step's inflow rule starts from the rate in the new modes: dQ_0/dt jumps
                // with the slope of s' at a switch.
                q = inflow_at(solver, step.t)?;
            }
        } else {
            let phi_b = solver.current().0;
            solver.grid().reached(phi_b);
        }
        if step.reached_stop || step.t >= phase.t_end {
            return Ok(());
        }
        (t_previous, q_previous) = (step.t, q);
    }
}

/// Restarts on events that switch nothing, since the last switch, at which a run stops: such roots
/// are round-off about a flat maximum just after a freeze, a few in a row at most, while an event
/// function that hovers at zero would end every step on one and the run would make no progress.
pub(super) const IDLE_RESTARTS: u64 = 100;

/// Give the samplers the integrator's history (after it switched), and stop where it softened.
fn follow_history(solver: &mut dyn Integrator, csv: &mut Sampler, dense: Option<&mut Dense>) -> Result<(), Stop> {
    let Some(history) = solver.grid().history() else { return Ok(()) };
    if let Some((t, z)) = history.ill_posed() {
        return Err(Stop::IllPosed { t, z });
    }
    csv.set_history(Some(history));
    if let Some(d) = dense {
        d.sampler.set_history(Some(history));
    }
    Ok(())
}
