//! A bounded Levenberg-Marquardt method for min 0.5 ||r(x)||^2 with lo <= x <= hi.
//!
//! The damped Gauss-Newton step solves min ||J d + r||^2 + mu ||D d||^2 (by QR of the stacked
//! matrix) in the variables that are free: a variable at a bound whose gradient pushes it outward
//! is held there (an active set), the step is projected onto the box, and the reduction it predicts
//! is that of the projected step. D scales the variables by the largest column norms of J seen so
//! far (Moré 1978), so a variable's units do not change the steps. mu follows the gain ratio of
//! actual to predicted reduction (Nielsen 1999): it shrinks after good steps and doubles, then
//! quadruples, after rejected ones, which bounds the step as a trust region does.
//!
//! The steps are steered by [`Accuracy::Steering`] Jacobians; where a convergence test is met, the
//! point is checked again with a [`Accuracy::Final`] one (whose gradient and covariance are
//! reported), and the method goes on from there with final Jacobians until a test is met with one.

use super::dense::{dot, least_squares, norm, Matrix};

/// How accurate a Jacobian the method asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Accuracy {
    /// Enough to steer the steps: its errors may reach the gradient, which is small near the optimum.
    Steering,
    /// Enough for the convergence tests at the optimum and the covariance there.
    Final,
}

/// What the method evaluates: residuals, and their Jacobian at a point whose residuals are known.
/// `None` when the point cannot be evaluated (the step there is rejected).
pub trait Problem {
    /// The residuals at `x`.
    fn residuals(&self, x: &[f64]) -> Option<Vec<f64>>;
    /// Their Jacobian at `x`, whose residuals are `r`, at least as accurate as asked; with the
    /// accuracy it has (`Final` where a steering one would cost the same).
    fn jacobian(&self, x: &[f64], r: &[f64], accuracy: Accuracy) -> Option<(Matrix, Accuracy)>;
}

/// When to stop.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// Trial steps, accepted or not.
    pub max_iterations: usize,
    /// Converged when a step's actual and predicted reductions of the sum of squares, relative to
    /// it, are both below this.
    pub ftol: f64,
    /// Converged when a step's scaled length is below this relative to the scaled point.
    pub xtol: f64,
    /// Converged when every free variable's gradient component, as the cosine between J's column
    /// and r, is below this.
    pub gtol: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options { max_iterations: 200, ftol: 1e-12, xtol: 1e-12, gtol: 1e-12 }
    }
}

/// Why the method stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum Stop {
    /// Relative reduction below `ftol`.
    Reduction,
    /// Step below `xtol`.
    Step,
    /// Gradient below `gtol` (or every variable held at a bound).
    Gradient,
    /// The residuals are zero.
    Zero,
    /// `max_iterations` trial steps made.
    MaxIterations,
    /// The damping grew without bound: no step reduces the sum of squares.
    Stalled,
    /// The start, or the Jacobian at an accepted point, could not be evaluated.
    Failed(String),
}

impl Stop {
    /// Whether this is a convergence (a reduction, step or gradient test met, or zero residuals).
    pub fn converged(&self) -> bool {
        matches!(self, Stop::Reduction | Stop::Step | Stop::Gradient | Stop::Zero)
    }

    /// For fit.json's `status`: "converged", or why not.
    pub fn describe(&self) -> String {
        match self {
            s if s.converged() => "converged".into(),
            Stop::MaxIterations => "max_iterations reached".into(),
            Stop::Stalled => "stalled: no step reduces chi2 (the model may be noisy at this tolerance)".into(),
            Stop::Failed(why) => why.clone(),
            _ => unreachable!("covered above"),
        }
    }
}

/// Where the method stopped.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The last accepted point.
    pub x: Vec<f64>,
    /// The residuals at `x` (empty when the start could not be evaluated).
    pub residuals: Vec<f64>,
    /// At `x` (empty when the start could not be evaluated); a final one where the method converged.
    pub jacobian: Matrix,
    /// ||r||^2.
    pub sum_of_squares: f64,
    /// Trial steps made, accepted or not.
    pub iterations: usize,
    /// Why it stopped.
    pub stop: Stop,
}

fn clamp(x: &[f64], lo: &[f64], hi: &[f64]) -> Vec<f64> {
    x.iter().zip(lo.iter().zip(hi)).map(|(x, (l, h))| x.clamp(*l, *h)).collect()
}

/// Minimise 0.5 ||r(x)||^2 over lo <= x <= hi from `x0` (clamped into the box).
pub fn minimise(problem: &dyn Problem, x0: &[f64], lo: &[f64], hi: &[f64], options: &Options) -> Outcome {
    let n = x0.len();
    let mut x = clamp(x0, lo, hi);
    let failed = |x: Vec<f64>, why: &str, iterations| Outcome {
        x,
        residuals: Vec::new(),
        jacobian: Matrix::zeros(0, n),
        sum_of_squares: f64::NAN,
        iterations,
        stop: Stop::Failed(why.into()),
    };
    let Some(mut r) = problem.residuals(&x) else { return failed(x, "the model cannot be evaluated at the start", 0) };
    // What the iterations ask for: steering Jacobians until a convergence test is first met.
    let mut asking = Accuracy::Steering;
    let Some((mut jac, mut accuracy)) = problem.jacobian(&x, &r, asking) else {
        return failed(x, "the Jacobian cannot be evaluated at the start", 0);
    };
    let mut ss = dot(&r, &r);
    let mut d = initial_scaling(&jac);
    let (mut mu, mut nu) = INITIAL_DAMPING;
    let outcome = |x, r, jac, ss, iterations, stop| Outcome {
        x,
        residuals: r,
        jacobian: jac,
        sum_of_squares: ss,
        iterations,
        stop,
    };
    let mut iteration = 0;
    loop {
        if ss == 0.0 {
            return outcome(x, r, jac, ss, iteration, Stop::Zero);
        }
        // The accuracy of the Jacobian that the tests below judge by.
        let judged = accuracy;
        let g = jac.transpose_times(&r);
        let free: Vec<usize> = (0..n)
            .filter(|&j| lo[j] < hi[j] && !(x[j] <= lo[j] && g[j] > 0.0) && !(x[j] >= hi[j] && g[j] < 0.0))
            .collect();
        let r_norm = ss.sqrt();
        let cosine = free
            .iter()
            .map(|&j| g[j].abs() / (norm(jac.column(j)) * r_norm).max(f64::MIN_POSITIVE))
            .fold(0.0, f64::max);
        let met = if free.is_empty() || cosine <= options.gtol {
            Some(Stop::Gradient)
        } else {
            if iteration == options.max_iterations {
                return outcome(x, r, jac, ss, iteration, Stop::MaxIterations);
            }
            iteration += 1;
            // The damped step in the free variables: [J_F; sqrt(mu) D_F] d = [-r; 0].
            let m = r.len();
            let mut stacked = Matrix::zeros(m + free.len(), free.len());
            for (k, &j) in free.iter().enumerate() {
                let c = stacked.column_mut(k);
                c[..m].copy_from_slice(jac.column(j));
                c[m + k] = mu.sqrt() * d[j];
            }
            let rhs: Vec<f64> = r.iter().map(|v| -v).chain(std::iter::repeat_n(0.0, free.len())).collect();
            let step_free = least_squares(&stacked, &rhs);
            let mut trial = x.clone();
            for (k, &j) in free.iter().enumerate() {
                trial[j] += step_free[k];
            }
            let trial = clamp(&trial, lo, hi);
            let step: Vec<f64> = trial.iter().zip(&x).map(|(t, x)| t - x).collect();
            let scaled = |v: &[f64]| norm(&v.iter().zip(&d).map(|(v, d)| v * d).collect::<Vec<_>>());
            let small_step = scaled(&step) <= options.xtol * (scaled(&x) + options.xtol);
            let linear: Vec<f64> = jac.times(&step).iter().zip(&r).map(|(js, r)| js + r).collect();
            let predicted = ss - dot(&linear, &linear);
            let evaluated = problem.residuals(&trial).map(|r| (dot(&r, &r), r)).filter(|(s, _)| s.is_finite());
            let actual = evaluated.as_ref().map_or(f64::NEG_INFINITY, |(s, _)| ss - s);
            let rho = if predicted > 0.0 { actual / predicted } else { -1.0 };
            if rho > 1e-4 {
                let (new_ss, new_r) = evaluated.expect("a finite reduction was evaluated");
                let small_reduction = actual <= options.ftol * ss && predicted <= options.ftol * ss;
                let met = (small_reduction || small_step).then_some(if small_reduction {
                    Stop::Reduction
                } else {
                    Stop::Step
                });
                // A test met here asks for a final Jacobian at the new point in any case.
                let asked = if met.is_some() { Accuracy::Final } else { asking };
                let Some((new_jac, new_accuracy)) = problem.jacobian(&trial, &new_r, asked) else {
                    return failed(trial, "the Jacobian cannot be evaluated at an accepted point", iteration);
                };
                (x, r, jac, ss, accuracy) = (trial, new_r, new_jac, new_ss, new_accuracy);
                for (j, dj) in d.iter_mut().enumerate() {
                    *dj = dj.max(norm(jac.column(j)));
                }
                mu *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
                nu = 2.0;
                met
            } else if small_step || (predicted.abs() <= options.ftol * ss && actual.abs() <= options.ftol * ss) {
                Some(if small_step { Stop::Step } else { Stop::Reduction })
            } else {
                mu *= nu;
                nu *= 2.0;
                if mu > 1e20 {
                    return outcome(x, r, jac, ss, iteration, Stop::Stalled);
                }
                None
            }
        };
        let Some(stop) = met else { continue };
        if judged == Accuracy::Final {
            return outcome(x, r, jac, ss, iteration, stop);
        }
        // Met by a steering Jacobian: the tests again, and the iterations on, with final ones, the
        // method started afresh from here (the scaling and damping that the steering Jacobians grew
        // would end the final iterations on a damped step short of the minimum).
        asking = Accuracy::Final;
        if accuracy != Accuracy::Final {
            let Some((final_jac, final_accuracy)) = problem.jacobian(&x, &r, Accuracy::Final) else {
                return failed(x, "the Jacobian cannot be evaluated at an accepted point", iteration);
            };
            (jac, accuracy) = (final_jac, final_accuracy);
        }
        d = initial_scaling(&jac);
        (mu, nu) = INITIAL_DAMPING;
    }
}

/// The damping mu and its growth factor nu at the start.
const INITIAL_DAMPING: (f64, f64) = (1e-3, 2.0);

/// Moré's scaling at the start: the Jacobian's column norms (1 for a zero column).
fn initial_scaling(jac: &Matrix) -> Vec<f64> {
    (0..jac.cols).map(|j| norm(jac.column(j))).map(|c| if c > 0.0 { c } else { 1.0 }).collect()
}

#[cfg(test)]
mod mgh;
