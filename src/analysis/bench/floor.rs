//! The floor of a step: each kernel of a step timed alone.

use super::*;

/// What the kernels of one step cost at one mesh, each timed alone outside an integrator (seconds,
/// the fastest of several batches): the floor a run's cost per step is compared with.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Floor {
    /// The mesh, in cells.
    pub cells: usize,
    /// IDA's residual and CVODE's right-hand side.
    pub residual: f64,
    /// CVODE's right-hand side.
    pub rhs: f64,
    /// IDA's Jacobian (dr/dy + c_j dr/dy') and CVODE's (d rhs / d phi), zeroed, filled and saved.
    pub jacobian_ida: f64,
    /// CVODE's Jacobian.
    pub jacobian_cvode: f64,
    /// IDA's setup (a fresh copy of the Jacobian as evaluated, then its factorisation) and CVODE's
    /// (the copy made I - gamma J, then the factorisation): every timed setup factors the same
    /// unfactored matrix on both kernels, the copy timed with it ([`crate::sundials::StepKernels::setup`]).
    pub setup_ida: f64,
    /// CVODE's setup.
    pub setup_cvode: f64,
    /// One solve with the factored matrix.
    pub solve: f64,
    /// The vector operations of a CVODE step of order 2 outside and inside a Newton iteration.
    pub step_vectors: f64,
    /// The vector operations inside a Newton iteration.
    pub iteration_vectors: f64,
}

impl Floor {
    /// What a band-path run's counters cost at the floor, per step: the step's vector operations,
    /// and per step as often as the run made them, residuals, Jacobians, setups, and Newton
    /// iterations (a solve and the iteration's vector operations each). None for the sparse paths.
    pub fn per_step(&self, row: &BenchRow) -> Option<f64> {
        let (residual, jacobian, setup) = match row.solver.as_str() {
            "tendon ida/band" => (self.residual, self.jacobian_ida, self.setup_ida),
            "tendon cvode/band" => (self.rhs, self.jacobian_cvode, self.setup_cvode),
            _ => return None,
        };
        let per = |count: u64| count as f64 / row.steps.max(1) as f64;
        Some(
            self.step_vectors
                + per(row.rhs_evals) * residual
                + per(row.jac_evals) * jacobian
                + per(row.lin_setups) * setup
                + per(row.nonlin_iters) * (self.solve + self.iteration_vectors),
        )
    }
}

/// The fastest of 5 batches of `f`, each about 20 ms (at least 10 calls), per call.
fn time_kernel(mut f: impl FnMut()) -> f64 {
    let started = Instant::now();
    f();
    let once = started.elapsed().as_secs_f64().max(1e-9);
    let calls = ((0.02 / once) as usize).clamp(10, 1_000_000);
    (0..5)
        .map(|_| {
            let started = Instant::now();
            (0..calls).for_each(|_| f());
            started.elapsed().as_secs_f64() / calls as f64
        })
        .fold(f64::INFINITY, f64::min)
}

/// Time the kernels of one step for `model` on `cells` cells, at a loading profile (phi falling from
/// half the boundary value, as a front does) under the scene's largest applied stress.
pub fn floor(scene: &Scene, model: Model, cells: usize) -> Result<Floor, String> {
    use crate::discretisation::MuscleEnd;
    let mut s = scene.clone();
    s.cells = cells;
    let mut fv = crate::drive::finite_volume(&s, model);
    let s_star = scene.load.as_ref().map_or(0.0, |l| l.s_star_max());
    let end = MuscleEnd::Stress(s_star);
    let phi_b = fv.boundary_value(end, 0.0).map_err(|e| format!("floor: {e}"))?.0;
    let h = 1.0 / cells as f64;
    let phi: Vec<f64> = (0..cells).map(|i| 0.5 * phi_b * (-((i as f64 + 0.5) * h) / 0.2).exp()).collect();
    let y: Vec<f64> = std::iter::once(phi_b).chain(phi.iter().copied()).collect();
    let (yp, mut r, mut dphi) = (vec![0.0; cells + 1], vec![0.0; cells + 1], vec![0.0; cells]);
    let kernels = scene.solver.kernels;
    let residual = time_kernel(|| fv.residual(end, &y, &yp, &mut r));
    let rhs = time_kernel(|| fv.rhs(phi_b, end, &phi, &mut dphi));
    let err = |e: crate::sundials::Error| format!("floor: {e}");
    let mut ida = crate::sundials::StepKernels::new(&y, kernels).map_err(err)?;
    let mut cvode = crate::sundials::StepKernels::new(&phi, kernels).map_err(err)?;
    let (mut fail_ida, mut fail_cvode) = (Ok(()), Ok(()));
    let jacobian_ida =
        time_kernel(|| fail_ida = ida.jacobian(|jac| fv.residual_jacobian(end, 1e3, &y, jac)).and(fail_ida.clone()));
    let jacobian_cvode = time_kernel(|| {
        fail_cvode = cvode.jacobian(|jac| fv.rhs_jacobian(phi_b, end, &phi, jac)).and(fail_cvode.clone())
    });
    let setup_ida = time_kernel(|| fail_ida = ida.setup(None).and(fail_ida.clone()));
    let setup_cvode = time_kernel(|| fail_cvode = cvode.setup(Some(1e-3)).and(fail_cvode.clone()));
    let mut fail_solve = Ok(());
    let solve = time_kernel(|| fail_solve = cvode.solve().and(fail_solve.clone()));
    fail_ida.and(fail_cvode).map_err(err)?;
    fail_solve.map_err(|e| format!("floor: {e}"))?;
    let step_vectors = time_kernel(|| cvode.step_vectors());
    let iteration_vectors = time_kernel(|| cvode.iteration_vectors());
    Ok(Floor {
        cells,
        residual,
        rhs,
        jacobian_ida,
        jacobian_cvode,
        setup_ida,
        setup_cvode,
        solve,
        step_vectors,
        iteration_vectors,
    })
}

/// The floors as a table, microseconds.
pub fn format_floors(floors: &[Floor]) -> String {
    let mut out = format!(
        "{:>6} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}\n",
        "cells", "residual", "rhs", "jac ida", "jac cvode", "setup ida", "setup cv", "solve", "vec step", "vec iter"
    );
    for f in floors {
        let us = [
            f.residual,
            f.rhs,
            f.jacobian_ida,
            f.jacobian_cvode,
            f.setup_ida,
            f.setup_cvode,
            f.solve,
            f.step_vectors,
            f.iteration_vectors,
        ]
        .map(|t| format!("{:>9.2}", t * 1e6));
        out.push_str(&format!("{:>6} {}\n", f.cells, us.join(" ")));
    }
    out
}
