//! The muscle end Z = 0: its condition ([`MuscleEnd`]), the boundary value phi_b = B(end, phi_0)
//! that the condition gives (the law inverted, or the face-flux condition solved), the inflow through
//! the muscle face, and why a boundary value may not exist ([`BoundaryError`]).

use super::FiniteVolume;
use crate::physics::{invert_stress, root, NoPreimage, Permeability};

/// The condition at the muscle end Z = 0 at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MuscleEnd {
    /// Applied stress: s'(phi_b) = s*(t), and the face flux Q_0 = -m(phi_b) (s'_0 - s*) / (h/2).
    Stress(f64),
    /// Applied displacement: the inflow Q_0 = du/dt is prescribed, and phi_b obeys the face-flux
    /// condition -m(phi_b) (s'_0 - s'(phi_b)) / (h/2) = du/dt.
    Inflow(f64),
}

impl From<f64> for MuscleEnd {
    /// A bare number is an applied stress s*.
    fn from(s_star: f64) -> Self {
        MuscleEnd::Stress(s_star)
    }
}

/// Why the muscle-end condition has no boundary value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BoundaryError {
    /// The law cannot reach the applied stress.
    #[error("{0}")]
    Unreachable(#[source] NoPreimage),
    /// Fluid cannot cross the muscle face at the prescribed rate: the face flux from cell 0 is at most
    /// `limit` in that direction (the mobility vanishes with the porosity, or the flux turns over).
    /// `closest` is the boundary value that comes nearest (where the face flux turns over).
    #[error(
        "the prescribed {} rate du/dt = {inflow:e} is infeasible: the permeability lets at most {:e} through the muscle face",
        direction(*inflow),
        limit.abs()
    )]
    Infeasible {
        /// The rate asked for.
        inflow: f64,
        /// The largest rate the face lets through.
        limit: f64,
        /// The closest boundary value reached.
        closest: f64,
    },
}

/// The direction of a prescribed displacement rate, in words.
fn direction(inflow: f64) -> &'static str {
    if inflow < 0.0 {
        "shortening"
    } else {
        "extension"
    }
}

impl FiniteVolume {
    /// Q_0 = -m(phi_b) (s'_0 - s*) / (h/2): the flux through the muscle face (the inflow), given the
    /// stress s'_0 of the first cell.
    pub(super) fn muscle_flux(&self, phi_b: f64, s_star: f64, stress_0: f64) -> f64 {
        -self.face_mobility(0, phi_b).0 * (stress_0 - s_star) / (0.5 * self.h)
    }

    /// The inflow Q_0 and its rate dQ_0/dt, from the boundary value, the first cell and their rates
    /// (O(1) work), given the muscle-end condition and its rate (ds*/dt, or d^2u/dt^2). The rates
    /// should be the integrator's own (BDF) derivatives: the scheme's exact d phi_0/dt at a slightly
    /// perturbed state carries the fast boundary-cell mode, amplified by 2/h.
    pub fn inflow_and_rate(
        &self,
        phi_b: f64,
        dphi_b: f64,
        end: impl Into<MuscleEnd>,
        end_rate: f64,
        phi_0: f64,
        dphi_0: f64,
    ) -> (f64, f64) {
        let s_star = match end.into() {
            MuscleEnd::Stress(s_star) => s_star,
            MuscleEnd::Inflow(q) => return (q, end_rate),
        };
        let (s0, ds0) = self.cell_stress_and_slope(0, phi_0);
        let (m, dm) = self.face_mobility(0, phi_b);
        let q0 = self.muscle_flux(phi_b, s_star, s0);
        let rate = -(dm * dphi_b * (s0 - s_star) + m * (ds0 * dphi_0 - end_rate)) / (0.5 * self.h);
        (q0, rate)
    }

    /// The total stress at the muscle end (uniform in Z since P(0, t) = 0): s* under stress control,
    /// the reaction s'(phi_b) under displacement control.
    pub fn total_stress(&self, phi_b: f64, end: MuscleEnd) -> f64 {
        match end {
            MuscleEnd::Stress(s_star) => s_star,
            MuscleEnd::Inflow(_) => self.law.stress(phi_b),
        }
    }

    /// The boundary value phi_b = B(end, phi_0) that the muscle-end condition gives, and dB/dphi_0.
    /// Stress: the inverted law (0 slope). Inflow: the root of G(phi_b) = m(phi_b) (s'(phi_b) - s'_0)
    /// = q h/2 on the branch through phi_b = phi_0 where G increases, and dB/dphi_0 = m s'(phi_0)/G'.
    pub fn boundary_value(&mut self, end: impl Into<MuscleEnd>, phi_0: f64) -> Result<(f64, f64), BoundaryError> {
        match end.into() {
            MuscleEnd::Stress(s_star) => {
                if let Some((s, phi_b)) = self.inverted {
                    if s == s_star {
                        return Ok((phi_b, 0.0));
                    }
                }
                let phi_b = match self.boundary_inverse(s_star) {
                    Some(inverse) => inverse,
                    None => invert_stress(self.law.as_ref(), s_star),
                };
                let phi_b = phi_b.map_err(BoundaryError::Unreachable)?;
                self.inverted = Some((s_star, phi_b));
                Ok((phi_b, 0.0))
            }
            MuscleEnd::Inflow(q) => {
                let (s0, ds0) = self.cell_law(0).stress_and_slope(phi_0);
                let phi_b = self.solve_face_flux(q, phi_0, s0)?;
                let (m, dm) = self.face_mobility(0, phi_b);
                let (sb, dsb) = self.law.stress_and_slope(phi_b);
                Ok((phi_b, m * ds0 / (dm * (sb - s0) + m * dsb)))
            }
        }
    }

    /// phi_b with m(phi_b) (s'(phi_b) - s0) = q h/2: bracketing outward from G = 0 while the face
    /// flux keeps growing, then Newton safeguarded by bisection to round-off ([`root`]).
    fn solve_face_flux(&self, q: f64, phi_0: f64, s0: f64) -> Result<f64, BoundaryError> {
        let target = 0.5 * q * self.h;
        // g(p) = G(p) - target with G'(p) = dm (s - s0) + m ds.
        let g = |p: f64| {
            let (m, dm) = self.face_mobility(0, p);
            let (s, ds) = self.law.stress_and_slope(p);
            (m * (s - s0) - target, dm * (s - s0) + m * ds)
        };
        // G vanishes where the boundary's stress equals cell 0's: at phi_0 itself in a homogeneous
        // tendon; in a heterogeneous one (cell 0's law is not the law at Z = 0) at the boundary law's
        // preimage of s0, from which the branch where G increases starts.
        let start = match &self.medium {
            None => phi_0,
            Some(_) => invert_stress(self.law.as_ref(), s0).map_err(BoundaryError::Unreachable)?,
        };
        if target == 0.0 {
            return Ok(start);
        }
        // The physical range: J > 0, and under Kozeny-Carman a positive porosity (the mobility is zero
        // at phi = -Phi_0).
        let floor = match self.permeability {
            Permeability::KozenyCarman { phi_0: p0 } => -p0.min(1.0),
            Permeability::Constant | Permeability::ConstantMobility => -1.0,
        };
        let direction = target.signum();
        let (mut inner, mut step) = (start, 1e-3 * (1.0 + start.abs()));
        let mut best = 0.0_f64;
        let outer = loop {
            let mut trial = inner + direction * step;
            if trial <= floor {
                trial = 0.5 * (inner + floor);
                if trial == inner {
                    return Err(BoundaryError::Infeasible { inflow: q, limit: 2.0 * best / self.h, closest: inner });
                }
            }
            let (value, slope) = g(trial);
            if value * direction >= 0.0 {
                break trial;
            }
            if slope <= 0.0 {
                // The face flux turns over between `inner` (G' > 0) and `trial`: find where, by bisection
                // on the sign of G'. The rate is feasible only if G reaches the target before that.
                let (mut rising, mut falling) = (inner, trial);
                for _ in 0..100 {
                    let mid = 0.5 * (rising + falling);
                    if mid == rising || mid == falling {
                        break;
                    }
                    if g(mid).1 > 0.0 {
                        rising = mid;
                    } else {
                        falling = mid;
                    }
                }
                let (value, _) = g(rising);
                if value * direction >= 0.0 {
                    break rising;
                }
                return Err(BoundaryError::Infeasible {
                    inflow: q,
                    limit: 2.0 * (value + target) / self.h,
                    closest: rising,
                });
            }
            best = value + target;
            inner = trial;
            step *= 2.0;
            if step > 1e6 {
                return Err(BoundaryError::Infeasible { inflow: q, limit: 2.0 * best / self.h, closest: inner });
            }
        };
        // G increases on the bracket in either direction.
        let (lo, hi) = if inner < outer { (inner, outer) } else { (outer, inner) };
        Ok(root::newton_bisection(g, lo, hi).x)
    }

    /// [`Self::boundary_value`] for the residual and its Jacobian. An infeasible inflow gives the
    /// closest boundary value (with a zero slope): the cells see the prescribed inflow either way, so
    /// the integrator goes on and the driver, checking each accepted state, stops at the first that is
    /// infeasible (rejecting trial steps instead made IDA creep towards the limit in ever smaller
    /// steps). An unreachable stress gives NaN, with the reason kept for
    /// [`Self::take_boundary_failure`].
    pub(super) fn recorded_boundary_value(&mut self, end: MuscleEnd, phi_0: f64) -> (f64, f64) {
        match self.boundary_value(end, phi_0) {
            Ok(value) => value,
            Err(BoundaryError::Infeasible { closest, .. }) => (closest, 0.0),
            Err(e) => {
                self.boundary_failure = Some(e);
                (f64::NAN, f64::NAN)
            }
        }
    }

    /// Why an evaluation since the last call found no boundary value, if one did.
    pub fn take_boundary_failure(&mut self) -> Option<BoundaryError> {
        self.boundary_failure.take()
    }
}
