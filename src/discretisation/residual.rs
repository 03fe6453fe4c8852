//! The DAE residual and the ODE right-hand side: the stresses at the cells, the fluxes at the faces,
//! and their differences (module docs of `discretisation`).

use super::{FiniteVolume, MuscleEnd};
use crate::physics::Permeability;

/// Q_f = -m((phi_{f-1} + phi_f)/2) (s_f - s_{f-1}) / h into `flux[f - 1]` for f = 1..N-1.
#[inline(always)]
fn interior_fluxes(flux: &mut [f64], phi: &[f64], stress: &[f64], h: f64, mobility: impl Fn(f64) -> f64) {
    let (left, right) = (phi.iter().zip(stress), phi.iter().zip(stress).skip(1));
    for (q, ((&p0, &s0), (&p1, &s1))) in flux.iter_mut().zip(left.zip(right)) {
        *q = -mobility(0.5 * (p0 + p1)) * (s1 - s0) / h;
    }
}

impl FiniteVolume {
    /// Evaluate s' at every cell and the fluxes at every face (Q_N = 0), unless they are of these
    /// inputs already. Progressive breaking's modes change between evaluations: with a history they
    /// are always evaluated.
    pub(super) fn update_fluxes(&mut self, phi_b: f64, end: MuscleEnd, phi: &[f64]) {
        if self.history.is_some() {
            self.evaluated.forget();
        } else if self.evaluated.holds(phi_b, end, phi) {
            return;
        } else {
            self.evaluated.set(phi_b, end, phi);
        }
        match (&self.medium, self.history.as_deref()) {
            // With progressive breaking each cell's law and mode (a heterogeneous tendon's too).
            (_, Some(h)) => {
                let cells =
                    phi.iter().zip(h.cells.iter().zip(&h.cell_laws)).zip(self.stress.iter_mut().zip(&mut self.slope));
                for ((&p, (mode, law)), (s, d)) in cells {
                    (*s, *d) = law.stress_and_slope_in(p, mode);
                }
            }
            (None, None) => self.law.stress_and_slope_into(phi, &mut self.stress, &mut self.slope),
            (Some(medium), None) => match &medium.common {
                Some((law, stiffness)) => {
                    law.stress_and_slope_into(phi, &mut self.stress, &mut self.slope);
                    for ((s, d), a) in self.stress.iter_mut().zip(&mut self.slope).zip(stiffness) {
                        (*s, *d) = (a * *s, a * *d);
                    }
                }
                None => {
                    for (((law, &p), s), d) in medium.cells.iter().zip(phi).zip(&mut self.stress).zip(&mut self.slope) {
                        (*s, *d) = law.stress_and_slope(p);
                    }
                }
            },
        }
        let h = self.h;
        self.flux[0] = match end {
            MuscleEnd::Stress(s_star) => self.muscle_flux(phi_b, s_star, self.stress[0]),
            MuscleEnd::Inflow(q) => q,
        };
        // Interior faces 1..N-1 between cells f-1 and f, with the permeability's match hoisted out of
        // the loop and iterators instead of indices, so that the loop vectorises.
        let interior = &mut self.flux[1..self.cells];
        let (stress, cells) = (&self.stress[..], self.cells);
        match self.permeability {
            Permeability::KozenyCarman { phi_0 } => {
                interior_fluxes(interior, phi, stress, h, |p| Permeability::KozenyCarman { phi_0 }.mobility(p))
            }
            Permeability::Constant => interior_fluxes(interior, phi, stress, h, |p| Permeability::Constant.mobility(p)),
            Permeability::ConstantMobility => interior_fluxes(interior, phi, stress, h, |_| 1.0),
        }
        if let Some(medium) = &self.medium {
            for (q, kappa) in interior.iter_mut().zip(&medium.faces[1..cells]) {
                *q *= kappa;
            }
        }
        self.flux[cells] = 0.0;
    }

    /// The ODE right-hand side d phi_i/dt = -(Q_{i+1} - Q_i)/h with the boundary value given.
    pub fn rhs(&mut self, phi_b: f64, end: impl Into<MuscleEnd>, phi: &[f64], dphi: &mut [f64]) {
        self.update_fluxes(phi_b, end.into(), phi);
        let h = self.h;
        for (d, (&west, &east)) in dphi.iter_mut().zip(self.flux.iter().zip(self.flux.iter().skip(1))) {
            *d = -(east - west) / h;
        }
    }

    /// The DAE residual for y = (phi_b, phi_0..): r_{1+i} = phi_i' - rhs_i, and the algebraic row in
    /// porosity units, r_0 = phi_b - B(end, phi_0) ([`Self::boundary_value`]).
    ///
    /// Why not s'(phi_b) - s*: in the slack state (J near 1, all fibrils crimped) ds'/dphi is of the
    /// order of the matrix modulus, so that row's Newton entry fell to E_m (1e-12 GPa makes it 4e-13)
    /// and s' - s* near s* = 0 behaves like phi_b^2 on the toe: Newton converged linearly there and
    /// IDA took 150,000 unloading steps. r_0 = phi_b - B has the entry 1 whatever the law; B itself is
    /// solved to round-off (a scalar problem, O(1) work against the O(N) residual).
    /// Without a boundary value r_0 is NaN and [`Self::take_boundary_failure`] says why.
    pub fn residual(&mut self, end: impl Into<MuscleEnd>, y: &[f64], yp: &[f64], r: &mut [f64]) {
        let end = end.into();
        let (phi_b, phi) = (y[0], &y[1..]);
        r[0] = phi_b - self.recorded_boundary_value(end, phi[0]).0;
        self.update_fluxes(phi_b, end, phi);
        let h = self.h;
        let faces = self.flux.iter().zip(self.flux.iter().skip(1));
        for ((ri, &ypi), (&west, &east)) in r[1..].iter_mut().zip(&yp[1..]).zip(faces) {
            *ri = ypi + (east - west) / h;
        }
    }
}
