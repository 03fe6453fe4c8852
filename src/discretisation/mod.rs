//! The authors' cell-centred finite-volume scheme for d phi/dt = -dQ/dZ, Q = -(k/J) ds'/dZ, in flux
//! form, with its exact Jacobian. One source for both solver forms:
//!
//! - DAE (IDA): unknowns (phi_b, phi_0, ..., phi_{N-1}); the muscle boundary value phi_b is
//!   algebraic: phi_b = B(t, phi_0), the value the muscle-end condition gives (see [`MuscleEnd`]).
//! - ODE (CVODE): unknowns phi_0..phi_{N-1}; phi_b(t) is given (the same B).
//!
//! Faces f = 0..N: face 0 is the muscle (Z = 0), face N the bone (Z = 1, no flux), face f in between
//! separates cells f-1 and f. Both Jacobians are tridiagonal.
//!
//! # Heterogeneous tendons (the authors' scheme, Godard, Moulton & Waters 2025)
//!
//! With parameters along Z (a stiffness multiplier a(Z), a permeability multiplier kappa(Z), and for
//! FIB c_f(Z), theta_0(Z)), write s'(phi; Z) for the law with the parameters at Z and
//! m(phi) = k(phi)/J for the mobility. Then, with Z_i = (i + 1/2) h the cell centres and Z_f = f h
//! the faces,
//!
//! - the stress of cell i is s'_i = s'(phi_i; Z_i), the law with that cell's parameters;
//! - an interior face flux is Q_f = -kappa(Z_f) m((phi_{f-1} + phi_f)/2) (s'_f - s'_{f-1}) / h, the
//!   face's permeability factor at the mean porosity;
//! - the muscle face is Q_0 = -kappa(0) m(phi_b) (s'_0 - s*(t)) / (h/2), and the boundary value
//!   solves s'(phi_b; 0) = s*(t): the law inverted with the parameters at Z = 0;
//! - Q_N = 0 and d phi_i/dt = -(Q_{i+1} - Q_i)/h as before.
//!
//! The laws s'(.; Z_i) and the factors kappa(Z_f) are sampled once per scene into a [`Medium`]; the
//! Jacobian differentiates the same expressions (kappa and a are constants in each entry). Without
//! a medium (a homogeneous scene) every expression is the one above with a = kappa = 1, evaluated
//! as before, so such a scene takes the same steps and gives bitwise the same numbers.
//!
//! # Files
//!
//! `medium.rs` holds the heterogeneous medium, `boundary.rs` the muscle end (its condition, the
//! boundary value and the inflow), `residual.rs` the residual and the right-hand side, `jacobian.rs`
//! their Jacobians and sparsity patterns, `history.rs` progressive breaking's modes on the grid.

mod boundary;
mod history;
mod jacobian;
mod medium;
mod residual;

pub use boundary::{BoundaryError, MuscleEnd};
pub use history::History;
pub use medium::Medium;

use crate::physics::{Permeability, StressLaw};
use std::sync::Arc;

/// The grid and the constitutive laws, with scratch space so the residual never allocates.
#[derive(Clone)]
pub struct FiniteVolume {
    /// The law at Z = 0 (the boundary's); in a homogeneous scene the law everywhere.
    law: Arc<dyn StressLaw>,
    /// The parameters along Z; `None` for a homogeneous scene.
    medium: Option<Arc<Medium>>,
    permeability: Permeability,
    cells: usize,
    h: f64,
    /// s'(phi_i) and ds'/dphi at the cells, refreshed by every evaluation.
    stress: Vec<f64>,
    slope: Vec<f64>,
    /// Q at faces 0..=N.
    flux: Vec<f64>,
    /// The inputs of the last evaluation of the stresses and fluxes above (without a history).
    evaluated: Evaluated,
    /// The last applied stress inverted and its phi_b (a phase's load is often constant).
    inverted: Option<(f64, f64)>,
    /// Why the last residual or Jacobian found no boundary value (its r_0 is then NaN).
    boundary_failure: Option<BoundaryError>,
    /// Progressive breaking's modes ([`History`]); `None` without it (every other scene).
    history: Option<Box<History>>,
}

impl FiniteVolume {
    /// A uniform grid of `cells` cells of one law and permeability.
    pub fn new(law: Arc<dyn StressLaw>, permeability: Permeability, cells: usize) -> Self {
        assert!(cells >= 2, "the scheme needs at least two cells");
        Self {
            law,
            medium: None,
            permeability,
            cells,
            h: 1.0 / cells as f64,
            stress: vec![0.0; cells],
            slope: vec![0.0; cells],
            flux: vec![0.0; cells + 1],
            evaluated: Evaluated::default(),
            inverted: None,
            boundary_failure: None,
            history: None,
        }
    }

    /// A heterogeneous tendon: `boundary_law` is the law with the parameters at Z = 0.
    pub fn heterogeneous(boundary_law: Arc<dyn StressLaw>, permeability: Permeability, medium: Medium) -> Self {
        let cells = medium.cells.len();
        assert!(medium.faces.len() == cells + 1, "a medium has a factor at every face");
        Self { medium: Some(Arc::new(medium)), ..Self::new(boundary_law, permeability, cells) }
    }

    /// The number of cells N.
    pub fn cells(&self) -> usize {
        self.cells
    }

    /// The law of cell i, with its parameters.
    pub fn cell_law(&self, i: usize) -> &dyn StressLaw {
        match &self.medium {
            None => self.law.as_ref(),
            Some(m) => m.cells[i].as_ref(),
        }
    }

    /// (kappa m, kappa dm/dphi) at face f for the porosity `phi` there.
    fn face_mobility(&self, f: usize, phi: f64) -> (f64, f64) {
        let (m, dm) = self.permeability.mobility_and_slope(phi);
        match &self.medium {
            None => (m, dm),
            Some(medium) => (medium.faces[f] * m, medium.faces[f] * dm),
        }
    }

    /// The law (at Z = 0 on a heterogeneous grid).
    pub fn law(&self) -> &dyn StressLaw {
        self.law.as_ref()
    }

    /// A shared handle to the law (for callers that outlive this grid).
    pub fn law_arc(&self) -> Arc<dyn StressLaw> {
        self.law.clone()
    }

    /// The permeability law.
    pub fn permeability(&self) -> Permeability {
        self.permeability
    }

    /// Cell width h = 1/N.
    pub fn h(&self) -> f64 {
        self.h
    }

    /// Cell centre Z_i = (i + 1/2) h.
    pub fn centre(&self, i: usize) -> f64 {
        (i as f64 + 0.5) * self.h
    }

    /// The fluxes of the last evaluation, at faces 0..=N.
    pub fn fluxes(&self) -> &[f64] {
        &self.flux
    }
}

/// The inputs (phi_b, the muscle end, phi) of the last evaluation of a grid's stresses and fluxes,
/// bit for bit: a Jacobian is mostly asked at the state whose right-hand side was just evaluated
/// (CVODE's at its prediction, the sensitivities' at each step's solution), whose stresses and
/// fluxes it reuses.
#[derive(Clone, Default)]
struct Evaluated {
    /// phi_b and the muscle end's kind and value, as bits; `None` before the first evaluation.
    end: Option<(u64, bool, u64)>,
    phi: Vec<f64>,
}

impl Evaluated {
    fn key(phi_b: f64, end: MuscleEnd) -> (u64, bool, u64) {
        match end {
            MuscleEnd::Stress(s) => (phi_b.to_bits(), false, s.to_bits()),
            MuscleEnd::Inflow(q) => (phi_b.to_bits(), true, q.to_bits()),
        }
    }

    fn holds(&self, phi_b: f64, end: MuscleEnd, phi: &[f64]) -> bool {
        self.end == Some(Self::key(phi_b, end))
            && self.phi.len() == phi.len()
            && self.phi.iter().zip(phi).all(|(a, b)| a.to_bits() == b.to_bits())
    }

    fn forget(&mut self) {
        self.end = None;
    }

    fn set(&mut self, phi_b: f64, end: MuscleEnd, phi: &[f64]) {
        self.end = Some(Self::key(phi_b, end));
        self.phi.clear();
        self.phi.extend_from_slice(phi);
    }
}

#[cfg(test)]
mod tests;
