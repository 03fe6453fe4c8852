//! The Jacobians of the residual and of the right-hand side, both tridiagonal, and the sparsity
//! patterns they write.

use super::{FiniteVolume, MuscleEnd};
use crate::sundials::{MatrixSink, Pattern};

/// dQ_f / d(left unknown) and dQ_f / d(right unknown) for one face.
#[derive(Debug, Clone, Copy, Default)]
struct FaceSlopes {
    left: f64,
    right: f64,
}

impl FiniteVolume {
    /// Slopes of face f's flux with respect to its two neighbours (for face 0, phi_b and phi_0).
    /// Needs `update_fluxes` at the same state first (for the cached stresses).
    #[inline]
    fn face_slopes(&self, f: usize, phi_b: f64, end: MuscleEnd, phi: &[f64]) -> FaceSlopes {
        let h = self.h;
        if f == 0 {
            match end {
                MuscleEnd::Stress(s_star) => {
                    let (m, dm) = self.face_mobility(0, phi_b);
                    FaceSlopes {
                        left: -dm * (self.stress[0] - s_star) / (0.5 * h),
                        right: -m * self.slope[0] / (0.5 * h),
                    }
                }
                // A prescribed inflow depends on neither.
                MuscleEnd::Inflow(_) => FaceSlopes::default(),
            }
        } else if f == self.cells {
            FaceSlopes::default()
        } else {
            let (m, dm) = self.face_mobility(f, 0.5 * (phi[f - 1] + phi[f]));
            let jump = (self.stress[f] - self.stress[f - 1]) / h;
            let mean = -0.5 * dm * jump;
            FaceSlopes { left: mean + m * self.slope[f - 1] / h, right: mean - m * self.slope[f] / h }
        }
    }

    /// d rhs / d phi (tridiagonal, N x N) written into `jac`.
    pub fn rhs_jacobian<S: MatrixSink + ?Sized>(
        &mut self,
        phi_b: f64,
        end: impl Into<MuscleEnd>,
        phi: &[f64],
        jac: &mut S,
    ) {
        let end = end.into();
        self.update_fluxes(phi_b, end, phi);
        self.cell_rows(phi_b, end, phi, 0, -1.0, 0.0, jac);
    }

    /// dr/dy + c_j dr/dy' for the DAE residual, (N + 1) x (N + 1) tridiagonal: the algebraic row is
    /// (1, -dB/dphi_0), the second entry written only for a prescribed inflow (B does not depend on
    /// phi_0 under an applied stress).
    pub fn residual_jacobian<S: MatrixSink + ?Sized>(
        &mut self,
        end: impl Into<MuscleEnd>,
        cj: f64,
        y: &[f64],
        jac: &mut S,
    ) {
        let end = end.into();
        let (phi_b, phi) = (y[0], &y[1..]);
        let slope = self.recorded_boundary_value(end, phi[0]).1;
        self.update_fluxes(phi_b, end, phi);
        jac.set(0, 0, 1.0);
        if let MuscleEnd::Inflow(_) = end {
            jac.set(0, 1, -slope);
        }
        self.cell_rows(phi_b, end, phi, 1, 1.0, cj, jac);
    }

    /// The entries [`Self::residual_jacobian`] writes under an applied stress, (N + 1) x (N + 1):
    /// tridiagonal but for (0, 1).
    pub fn dae_pattern(&self) -> Pattern {
        self.dae_pattern_for(false)
    }

    /// The entries [`Self::residual_jacobian`] writes, for runs with (`displacement`) or without
    /// phases under applied displacement: those add (0, 1).
    pub fn dae_pattern_for(&self, displacement: bool) -> Pattern {
        let mut entries = Entries(vec![(0, 0)]); // the algebraic row, as in `residual_jacobian`
        if displacement {
            entries.0.push((0, 1));
        }
        self.cell_rows(0.0, MuscleEnd::Stress(0.0), &vec![0.0; self.cells], 1, 1.0, 0.0, &mut entries);
        Pattern::from_entries(self.cells + 1, entries.0)
    }

    /// The entries [`Self::rhs_jacobian`] writes, N x N tridiagonal.
    pub fn ode_pattern(&self) -> Pattern {
        let mut entries = Entries(Vec::new());
        self.cell_rows(0.0, MuscleEnd::Stress(0.0), &vec![0.0; self.cells], 0, -1.0, 0.0, &mut entries);
        Pattern::from_entries(self.cells, entries.0)
    }

    /// Rows of the cell equations sign * (Q_{i+1} - Q_i)/h + diagonal, at row/column `offset + i`;
    /// with offset 1 the unknown left of cell 0 is phi_b (column 0), with offset 0 it is not an unknown.
    /// Generic in the sink, so that a sink of the crate's own (the sensitivities' tridiagonal
    /// matrix) is written inline.
    #[allow(clippy::too_many_arguments)]
    fn cell_rows<S: MatrixSink + ?Sized>(
        &self,
        phi_b: f64,
        end: MuscleEnd,
        phi: &[f64],
        offset: usize,
        sign: f64,
        diagonal: f64,
        jac: &mut S,
    ) {
        let inv_h = sign / self.h;
        let mut west = self.face_slopes(0, phi_b, end, phi);
        for i in 0..self.cells {
            let east = self.face_slopes(i + 1, phi_b, end, phi);
            let row = offset + i;
            // d/d(left neighbour): only face i touches it; d/d(self): both faces; d/d(right): face i+1.
            if i > 0 || offset == 1 {
                jac.set(row, row - 1, -west.left * inv_h);
            }
            jac.set(row, row, (east.left - west.right) * inv_h + diagonal);
            if i + 1 < self.cells {
                jac.set(row, row + 1, east.right * inv_h);
            }
            west = east;
        }
    }
}

/// A sink that records where a Jacobian writes: the structure does not depend on the state.
pub(super) struct Entries(pub(super) Vec<(usize, usize)>);

impl MatrixSink for Entries {
    fn set(&mut self, row: usize, col: usize, _value: f64) {
        self.0.push((row, col));
    }
}
