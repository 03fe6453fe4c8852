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

mod history;

pub use history::History;

use crate::physics::{invert_stress, root, NoPreimage, Permeability, StressLaw};
use crate::sundials::{MatrixSink, Pattern};
use std::sync::Arc;

/// Material parameters along Z, sampled once per scene (module docs).
pub struct Medium {
    /// s'(.; Z_i): the law at each cell centre, with that cell's parameters.
    cells: Vec<Arc<dyn StressLaw>>,
    /// kappa(Z_f) at the faces f = 0..=N.
    faces: Vec<f64>,
    /// When every cell's law is one law times the cell's stiffness a_i (no profile of the law's own
    /// parameters): that law and a_i. A residual then evaluates the law over the grid in one call
    /// and scales it, which gives the same numbers as the cell laws (a_i s', exactly) at the cost
    /// of a homogeneous evaluation.
    common: Option<(Arc<dyn StressLaw>, Vec<f64>)>,
}

impl Medium {
    /// Sample the law and the permeability factor of a tendon on `cells` uniform cells.
    pub fn new(cells: usize, law_at: impl Fn(f64) -> Arc<dyn StressLaw>, permeability_at: impl Fn(f64) -> f64) -> Self {
        let h = 1.0 / cells as f64;
        Self {
            cells: (0..cells).map(|i| law_at((i as f64 + 0.5) * h)).collect(),
            faces: (0..=cells).map(|f| permeability_at(f as f64 * h)).collect(),
            common: None,
        }
    }

    /// Declare that the law at Z is `stiffness_at(Z)` times `law` ([`crate::physics::Stiffened`]),
    /// as it is when only the stiffness and the permeability vary.
    pub fn with_common_law(self, law: Arc<dyn StressLaw>, stiffness_at: impl Fn(f64) -> f64) -> Self {
        let h = 1.0 / self.cells.len() as f64;
        let stiffness = (0..self.cells.len()).map(|i| stiffness_at((i as f64 + 0.5) * h)).collect();
        Self { common: Some((law, stiffness)), ..self }
    }
}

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
#[derive(Debug, Clone, PartialEq)]
pub enum BoundaryError {
    /// The law cannot reach the applied stress.
    Unreachable(NoPreimage),
    /// Fluid cannot cross the muscle face at the prescribed rate: the face flux from cell 0 is at most
    /// `limit` in that direction (the mobility vanishes with the porosity, or the flux turns over).
    /// `closest` is the boundary value that comes nearest (where the face flux turns over).
    Infeasible { inflow: f64, limit: f64, closest: f64 },
}

impl std::fmt::Display for BoundaryError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BoundaryError::Unreachable(e) => e.fmt(f),
            BoundaryError::Infeasible { inflow, limit, .. } => write!(
                f,
                "the prescribed {} rate du/dt = {inflow:e} is infeasible: the permeability lets at most {:e} through the muscle face",
                if *inflow < 0.0 { "shortening" } else { "extension" },
                limit.abs()
            ),
        }
    }
}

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
    /// The last applied stress inverted and its phi_b (a phase's load is often constant).
    inverted: Option<(f64, f64)>,
    /// Why the last residual or Jacobian found no boundary value (its r_0 is then NaN).
    boundary_failure: Option<BoundaryError>,
    /// Progressive breaking's modes ([`History`]); `None` without it (every other scene).
    history: Option<Box<History>>,
}

/// Q_f = -m((phi_{f-1} + phi_f)/2) (s_f - s_{f-1}) / h into `flux[f - 1]` for f = 1..N-1.
#[inline(always)]
fn interior_fluxes(flux: &mut [f64], phi: &[f64], stress: &[f64], h: f64, mobility: impl Fn(f64) -> f64) {
    let (left, right) = (phi.iter().zip(stress), phi.iter().zip(stress).skip(1));
    for (q, ((&p0, &s0), (&p1, &s1))) in flux.iter_mut().zip(left.zip(right)) {
        *q = -mobility(0.5 * (p0 + p1)) * (s1 - s0) / h;
    }
}

/// dQ_f / d(left unknown) and dQ_f / d(right unknown) for one face.
#[derive(Debug, Clone, Copy, Default)]
struct FaceSlopes {
    left: f64,
    right: f64,
}

impl FiniteVolume {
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

    pub fn law(&self) -> &dyn StressLaw {
        self.law.as_ref()
    }

    /// A shared handle to the law (for callers that outlive this grid).
    pub fn law_arc(&self) -> Arc<dyn StressLaw> {
        self.law.clone()
    }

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

    /// Evaluate s' at every cell and the fluxes at every face (Q_N = 0).
    fn update_fluxes(&mut self, phi_b: f64, end: MuscleEnd, phi: &[f64]) {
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

    /// Q_0 = -m(phi_b) (s'_0 - s*) / (h/2): the flux through the muscle face (the inflow), given the
    /// stress s'_0 of the first cell.
    fn muscle_flux(&self, phi_b: f64, s_star: f64, stress_0: f64) -> f64 {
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

    /// The fluxes of the last evaluation, at faces 0..=N.
    pub fn fluxes(&self) -> &[f64] {
        &self.flux
    }

    /// Slopes of face f's flux with respect to its two neighbours (for face 0, phi_b and phi_0).
    /// Needs `update_fluxes` at the same state first (for the cached stresses).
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

    /// The ODE right-hand side d phi_i/dt = -(Q_{i+1} - Q_i)/h with the boundary value given.
    pub fn rhs(&mut self, phi_b: f64, end: impl Into<MuscleEnd>, phi: &[f64], dphi: &mut [f64]) {
        self.update_fluxes(phi_b, end.into(), phi);
        let h = self.h;
        for (d, (&west, &east)) in dphi.iter_mut().zip(self.flux.iter().zip(self.flux.iter().skip(1))) {
            *d = -(east - west) / h;
        }
    }

    /// d rhs / d phi (tridiagonal, N x N) written into `jac`.
    pub fn rhs_jacobian(&mut self, phi_b: f64, end: impl Into<MuscleEnd>, phi: &[f64], jac: &mut dyn MatrixSink) {
        let end = end.into();
        self.update_fluxes(phi_b, end, phi);
        self.cell_rows(phi_b, end, phi, 0, -1.0, 0.0, jac);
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

    /// [`Self::boundary_value`] for the residual and its Jacobian. An infeasible inflow gives the
    /// closest boundary value (with a zero slope): the cells see the prescribed inflow either way, so
    /// the integrator goes on and the driver, checking each accepted state, stops at the first that is
    /// infeasible (rejecting trial steps instead made IDA creep towards the limit in ever smaller
    /// steps). An unreachable stress gives NaN, with the reason kept for
    /// [`Self::take_boundary_failure`].
    fn recorded_boundary_value(&mut self, end: MuscleEnd, phi_0: f64) -> (f64, f64) {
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

    /// dr/dy + c_j dr/dy' for the DAE residual, (N + 1) x (N + 1) tridiagonal: the algebraic row is
    /// (1, -dB/dphi_0), the second entry written only for a prescribed inflow (B does not depend on
    /// phi_0 under an applied stress).
    pub fn residual_jacobian(&mut self, end: impl Into<MuscleEnd>, cj: f64, y: &[f64], jac: &mut dyn MatrixSink) {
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
    #[allow(clippy::too_many_arguments)]
    fn cell_rows(
        &self,
        phi_b: f64,
        end: MuscleEnd,
        phi: &[f64],
        offset: usize,
        sign: f64,
        diagonal: f64,
        jac: &mut dyn MatrixSink,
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
struct Entries(Vec<(usize, usize)>);

impl MatrixSink for Entries {
    fn set(&mut self, row: usize, col: usize, _value: f64) {
        self.0.push((row, col));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::{invert_stress, Fib, NeoHookean, NeoHookeanCoefficients};

    /// A dense matrix for comparing Jacobians.
    struct Dense {
        n: usize,
        a: Vec<f64>,
    }

    impl MatrixSink for Dense {
        fn set(&mut self, row: usize, col: usize, value: f64) {
            self.a[row * self.n + col] = value;
        }
    }

    fn states(n: usize) -> Vec<Vec<f64>> {
        // Profiles crossing the slack, toe and taut branches of the FIB law.
        let ramp: Vec<f64> = (0..n).map(|i| 0.07 * (1.0 - i as f64 / n as f64) - 0.005).collect();
        let wave: Vec<f64> = (0..n).map(|i| 0.03 + 0.02 * (i as f64 * 1.7).sin()).collect();
        vec![ramp, wave]
    }

    fn laws() -> Vec<(Arc<dyn StressLaw>, Permeability)> {
        vec![
            (Arc::new(Fib::paper()), Permeability::KozenyCarman { phi_0: 0.55 }),
            (Arc::new(NeoHookean::new(NeoHookeanCoefficients::new(0.6436, 0.3))), Permeability::Constant),
        ]
    }

    /// Heterogeneous grids: FIB with c_f, theta_0 and the stiffness varying, neo with a damaged
    /// stiffness, NH with a permeability table; one profile shape each (gaussian, linear, table,
    /// constant), for the stiffness and for the permeability.
    fn heterogeneous(cells: usize) -> Vec<FiniteVolume> {
        use crate::physics::{Neo, Stiffened};
        // The profile shapes a scene can give (gaussian dip, linear, piecewise-linear table, constant).
        let gaussian = |z: f64| 1.0 - 0.6 * (-(z - 0.4f64).powi(2) / (2.0 * 0.15 * 0.15)).exp();
        let linear = |z: f64| 0.5 + z;
        let table = |z: f64| {
            let (zs, vs) = ([0.0, 0.3, 0.7, 1.0], [1.0, 0.4, 2.0, 0.8]);
            let k = zs.windows(2).position(|w| z <= w[1]).unwrap_or(2);
            vs[k] + (vs[k + 1] - vs[k]) * (z - zs[k]) / (zs[k + 1] - zs[k])
        };
        let constant = |_: f64| 0.7;
        let kc = Permeability::KozenyCarman { phi_0: 0.55 };
        let fib = |z: f64| -> Arc<dyn StressLaw> {
            let law = Arc::new(Fib::new(0.64 - 0.2 * z, 0.23 + 0.13 * z, 0.01, 0.3));
            Arc::new(Stiffened::new(law, gaussian(z)))
        };
        let neo = |z: f64| -> Arc<dyn StressLaw> { Arc::new(Stiffened::new(Arc::new(Neo::new(1.0, 0.3)), table(z))) };
        let nh = |z: f64| -> Arc<dyn StressLaw> {
            Arc::new(Stiffened::new(Arc::new(NeoHookean::new(NeoHookeanCoefficients::new(0.6436, 0.3))), linear(z)))
        };
        vec![
            FiniteVolume::heterogeneous(fib(0.0), kc, Medium::new(cells, fib, linear)),
            FiniteVolume::heterogeneous(neo(0.0), kc, Medium::new(cells, neo, gaussian)),
            // Only the stiffness varies: the common law's path (one evaluation over the grid).
            FiniteVolume::heterogeneous(
                neo(0.0),
                kc,
                Medium::new(cells, neo, gaussian).with_common_law(Arc::new(Neo::new(1.0, 0.3)), table),
            ),
            FiniteVolume::heterogeneous(nh(0.0), Permeability::Constant, Medium::new(cells, nh, table)),
            FiniteVolume::heterogeneous(
                nh(0.0),
                Permeability::Constant,
                Medium::new(cells, nh, table)
                    .with_common_law(Arc::new(NeoHookean::new(NeoHookeanCoefficients::new(0.6436, 0.3))), |z| {
                        linear(z)
                    }),
            ),
            FiniteVolume::heterogeneous(fib(0.0), kc, Medium::new(cells, fib, constant)),
        ]
    }

    /// Every grid of the Jacobian tests: homogeneous and heterogeneous, with the boundary law.
    fn grids(cells: usize) -> Vec<FiniteVolume> {
        let homogeneous = laws().into_iter().map(|(law, perm)| FiniteVolume::new(law, perm, cells));
        homogeneous.chain(heterogeneous(cells)).collect()
    }

    /// Relative difference of two Jacobians, entry by entry, against the largest entry of the row.
    fn assert_close(analytic: &Dense, fd: &Dense, what: &str) {
        let n = analytic.n;
        for r in 0..n {
            let scale = (0..n).map(|c| fd.a[r * n + c].abs()).fold(1e-300, f64::max);
            for c in 0..n {
                let (a, f) = (analytic.a[r * n + c], fd.a[r * n + c]);
                assert!((a - f).abs() <= 2e-6 * scale, "{what}: entry ({r},{c}) analytic {a} fd {f}");
            }
        }
    }

    /// Central differences of the DAE residual: dr/dy + cj dr/dy', perturbing y by e and y' by cj e
    /// together.
    fn dae_finite_differences(fv: &mut FiniteVolume, end: MuscleEnd, cj: f64, y: &[f64], yp: &[f64]) -> Dense {
        let n = y.len();
        let mut fd = Dense { n, a: vec![0.0; n * n] };
        let (mut plus, mut minus) = (vec![0.0; n], vec![0.0; n]);
        for c in 0..n {
            let e = 1e-8;
            let (mut yy, mut yyp) = (y.to_vec(), yp.to_vec());
            yy[c] += e;
            yyp[c] += cj * e;
            fv.residual(end, &yy, &yyp, &mut plus);
            yy[c] -= 2.0 * e;
            yyp[c] -= 2.0 * cj * e;
            fv.residual(end, &yy, &yyp, &mut minus);
            for r in 0..n {
                fd.a[r * n + c] = (plus[r] - minus[r]) / (2.0 * e);
            }
        }
        fd
    }

    /// Central differences of the ODE right-hand side. Steps of 1e-8 do not straddle the kinks of the
    /// FIB law at the test states.
    fn ode_finite_differences(fv: &mut FiniteVolume, phi_b: f64, end: MuscleEnd, phi: &[f64]) -> Dense {
        let n = phi.len();
        let mut fd = Dense { n, a: vec![0.0; n * n] };
        let (mut plus, mut minus) = (vec![0.0; n], vec![0.0; n]);
        for c in 0..n {
            let e = 1e-8;
            let mut p = phi.to_vec();
            p[c] += e;
            fv.rhs(phi_b, end, &p, &mut plus);
            p[c] -= 2.0 * e;
            fv.rhs(phi_b, end, &p, &mut minus);
            for r in 0..n {
                fd.a[r * n + c] = (plus[r] - minus[r]) / (2.0 * e);
            }
        }
        fd
    }

    #[test]
    fn ode_jacobian_matches_finite_differences() {
        let n = 12;
        for mut fv in grids(n) {
            let s_star = 0.024642857142857144;
            let phi_b = invert_stress(fv.law(), s_star).unwrap();
            for phi in states(n) {
                let mut analytic = Dense { n, a: vec![0.0; n * n] };
                fv.rhs_jacobian(phi_b, s_star, &phi, &mut analytic);
                let fd = ode_finite_differences(&mut fv, phi_b, s_star.into(), &phi);
                assert_close(&analytic, &fd, fv.law().name());
            }
        }
    }

    #[test]
    fn dae_jacobian_matches_finite_differences() {
        let cells = 10;
        let n = cells + 1;
        for mut fv in grids(cells) {
            let s_star = 0.02;
            let cj = 37.0;
            for phi in states(cells) {
                let mut y = vec![0.065];
                y.extend(&phi);
                let yp: Vec<f64> = (0..n).map(|i| 0.1 * i as f64).collect();
                let mut analytic = Dense { n, a: vec![0.0; n * n] };
                fv.residual_jacobian(s_star, cj, &y, &mut analytic);
                let fd = dae_finite_differences(&mut fv, s_star.into(), cj, &y, &yp);
                assert_close(&analytic, &fd, fv.law().name());
            }
        }
    }

    /// Under a prescribed inflow both Jacobians match finite differences too, with the algebraic row
    /// (1, -dB/dphi_0) of the face-flux condition; shortening and extension, every law.
    #[test]
    fn jacobians_under_a_prescribed_inflow_match_finite_differences() {
        let cells = 10;
        let n = cells + 1;
        // Homogeneous and heterogeneous grids: cell 0's law and the muscle face's permeability factor
        // enter the face-flux condition.
        for mut fv in grids(cells) {
            let name = fv.law().name();
            let cj = 37.0;
            for q in [0.05, -0.02] {
                for phi in states(cells) {
                    let end = MuscleEnd::Inflow(q);
                    let mut y = vec![fv.boundary_value(end, phi[0]).unwrap().0];
                    y.extend(&phi);
                    let yp: Vec<f64> = (0..n).map(|i| 0.1 * i as f64).collect();
                    let mut analytic = Dense { n, a: vec![0.0; n * n] };
                    fv.residual_jacobian(end, cj, &y, &mut analytic);
                    let fd = dae_finite_differences(&mut fv, end, cj, &y, &yp);
                    assert!(fv.take_boundary_failure().is_none());
                    assert!(analytic.a[1] != 0.0, "{}: dB/dphi_0 is written", name);
                    assert_close(&analytic, &fd, name);
                    let mut ode = Dense { n: cells, a: vec![0.0; cells * cells] };
                    fv.rhs_jacobian(f64::NAN, end, &phi, &mut ode);
                    assert_close(&ode, &ode_finite_differences(&mut fv, f64::NAN, end, &phi), name);
                }
            }
        }
    }

    /// The boundary value satisfies the face-flux condition as written (not as solved), and the
    /// prescribed inflow is the flux the cells see.
    #[test]
    fn the_boundary_value_satisfies_the_face_flux_condition() {
        for (law, perm) in laws() {
            let mut fv = FiniteVolume::new(law.clone(), perm, 40);
            for &phi_0 in &[-0.005, 0.0, 0.02, 0.07] {
                for &q in &[1.0, 0.01, 1e-6, 0.0, -1e-6, -0.01] {
                    let (phi_b, _) = fv.boundary_value(MuscleEnd::Inflow(q), phi_0).unwrap();
                    let scale = perm.mobility(phi_b) / (0.5 * fv.h());
                    let flux = -scale * (law.stress(phi_0) - law.stress(phi_b));
                    // Round-off of the stress difference as written, at the stresses' own size.
                    let cancellation =
                        16.0 * f64::EPSILON * law.stress(phi_0).abs().max(law.stress(phi_b).abs()) * scale;
                    assert!(
                        (flux - q).abs() <= 1e-12 * q.abs() + cancellation,
                        "{} phi_0={phi_0} q={q}: flux {flux} at phi_b={phi_b}",
                        law.name()
                    );
                }
            }
            let mut dphi = vec![0.0; 40];
            fv.rhs(f64::NAN, MuscleEnd::Inflow(0.3), &states(40)[1], &mut dphi);
            assert_eq!(fv.fluxes()[0], 0.3);
        }
    }

    /// Fluid cannot leave faster than the face lets it: the largest outflow m(p) (s'_0 - s'(p))/(h/2)
    /// over a fine scan of p bounds what is feasible, and a rate beyond it is refused with that limit.
    #[test]
    fn an_infeasible_shortening_rate_is_refused_with_the_limit() {
        let (law, perm): (Arc<dyn StressLaw>, _) = (Arc::new(Fib::paper()), Permeability::KozenyCarman { phi_0: 0.55 });
        let mut fv = FiniteVolume::new(law.clone(), perm, 40);
        let phi_0 = 0.02;
        let outflow = |p: f64| perm.mobility(p) * (law.stress(phi_0) - law.stress(p)) / (0.5 * fv.h());
        let most = (1..100_000).map(|i| outflow(phi_0 - 0.55 * i as f64 / 100_000.0)).fold(0.0, f64::max);
        let q = -1.01 * most;
        match fv.boundary_value(MuscleEnd::Inflow(q), phi_0) {
            Err(e @ BoundaryError::Infeasible { limit, .. }) => {
                // The turnover is found to round-off, the scan to its spacing: they agree to 1e-4.
                assert!(limit < 0.0 && (-limit - most).abs() <= 1e-4 * most, "limit {limit} vs scanned {most}");
                // The message names the direction, the rate asked for and the limit.
                let message = e.to_string();
                let (rate, at_most) = (format!("du/dt = {q:e}"), format!("at most {:e}", limit.abs()));
                assert!(message.contains("shortening") && message.contains(&rate), "{message}");
                assert!(message.contains(&at_most), "{message}");
            }
            other => panic!("expected an infeasible rate, got {other:?}"),
        }
        assert!(fv.boundary_value(MuscleEnd::Inflow(-0.99 * most), phi_0).is_ok());
    }

    /// A face flux that never turns over: the linear law with a mobility of 1 has G(p) = E (p - phi_0),
    /// increasing down to J = 0, so the boundary value is phi_0 + q h / (2E) in closed form for every
    /// outflow up to E (1 + phi_0) / (h/2), the flux at J = 0, and a faster one is refused with about
    /// that flux as the limit and J = 0 as the closest boundary value.
    #[test]
    fn the_outflow_is_limited_at_j_zero_when_the_face_flux_never_turns_over() {
        use crate::physics::Linear;
        let (e, phi_0) = (0.6, 0.02);
        let mut fv = FiniteVolume::new(Arc::new(Linear::new(e)), Permeability::ConstantMobility, 40);
        let most = e * (1.0 + phi_0) / (0.5 * fv.h());
        for fraction in [1e-3, 0.5, 0.99, 0.999999] {
            let q = -fraction * most;
            let (phi_b, _) = fv.boundary_value(MuscleEnd::Inflow(q), phi_0).unwrap();
            let exact = phi_0 + q * 0.5 * fv.h() / e;
            assert!((phi_b - exact).abs() < 1e-14, "q = {q}: phi_b {phi_b} vs {exact}");
        }
        match fv.boundary_value(MuscleEnd::Inflow(-1.01 * most), phi_0) {
            // The bracket stops within 2^-22 of J = 0 (after 30 doublings of its step): the limit is
            // the flux there, an outflow just short of the closed form.
            Err(BoundaryError::Infeasible { limit, closest, .. }) => {
                assert!(limit < 0.0 && -limit <= most && -limit > (1.0 - 1e-6) * most, "limit {limit} vs -{most}");
                assert!(closest > -1.0 && closest < -1.0 + 1e-6, "closest {closest}");
            }
            other => panic!("expected an infeasible rate, got {other:?}"),
        }
        // A first cell already at J = 1e-12: the bracket halves its way to J = 0 itself, and the
        // limit is the flux there, E (1 + phi_0) / (h/2) (to the digits 1 + phi_0 keeps, 1e-4).
        let phi_0 = -1.0 + 1e-12;
        let most = e * (1.0 + phi_0) / (0.5 * fv.h());
        match fv.boundary_value(MuscleEnd::Inflow(-2.0 * most), phi_0) {
            Err(BoundaryError::Infeasible { limit, closest, .. }) => {
                assert!((limit + most).abs() < 1e-3 * most, "limit {limit} vs -{most}");
                assert!(closest >= -1.0 && closest < phi_0, "closest {closest}");
            }
            other => panic!("expected an infeasible rate, got {other:?}"),
        }
    }

    /// s'(phi) = tanh(phi - c) + tanh(c): increasing everywhere, with its inflection at phi = c.
    struct ShiftedSaturating(f64);

    impl StressLaw for ShiftedSaturating {
        fn name(&self) -> &'static str {
            "shifted-saturating"
        }
        fn stress_and_slope(&self, phi: f64) -> (f64, f64) {
            ((phi - self.0).tanh() + self.0.tanh(), 1.0 / (phi - self.0).cosh().powi(2))
        }
    }

    /// With a mobility of 1, G(p) = s'(p) - s'(phi_0) - q h/2, so the boundary value is the closed
    /// form c + atanh(q h/2 + s'(phi_0) - tanh c). Its root sits near the inflection c, far from
    /// phi_0 = 0: the bracket's doubling steps end with a bracket some c/2 wide, whose middle is well
    /// beyond |p - c| = 1.09, where Newton alone on tanh overshoots further each step. The safeguard's
    /// bisections bring it in, and the root is found to round-off.
    #[test]
    fn the_face_flux_solve_is_safeguarded_where_newton_alone_diverges() {
        for (c, offset) in [(20.0, 0.1), (20.0, -0.3), (45.0, 0.02), (7.0, 0.25)] {
            let law = ShiftedSaturating(c);
            let mut fv = FiniteVolume::new(Arc::new(ShiftedSaturating(c)), Permeability::ConstantMobility, 10);
            let root: f64 = c + offset;
            let q = (law.stress(root) - law.stress(0.0)) / (0.5 * fv.h());
            let (phi_b, _) = fv.boundary_value(MuscleEnd::Inflow(q), 0.0).unwrap();
            let exact = c + (0.5 * q * fv.h() + law.stress(0.0) - c.tanh()).atanh();
            // atanh near 0 loses nothing; the bound is the round-off of a porosity of size c.
            assert!((phi_b - exact).abs() <= 8.0 * f64::EPSILON * c, "c = {c}: phi_b {phi_b} vs {exact}");
            assert!((phi_b - root).abs() <= 1e-13 * c, "c = {c}: phi_b {phi_b} vs {root}");
        }
    }

    /// A stress beyond a bounded law (here s' < 1 + tanh c) has no boundary value: the residual's
    /// algebraic row is NaN, and the reason is kept, once, for the integrator to ask (IDA then retries
    /// a smaller step rather than taking the NaN). The cells' rows are still those of the state.
    #[test]
    fn an_unreachable_stress_is_kept_as_the_boundary_failure() {
        let c = 0.5;
        let mut fv = FiniteVolume::new(Arc::new(ShiftedSaturating(c)), Permeability::ConstantMobility, 4);
        let (y, yp) = (vec![0.1, 0.1, 0.05, 0.02, 0.0], vec![0.0; 5]);
        let mut r = vec![0.0; 5];
        fv.residual(MuscleEnd::Stress(0.3), &y, &yp, &mut r);
        assert!(r.iter().all(|v| v.is_finite()) && fv.take_boundary_failure().is_none());
        fv.residual(MuscleEnd::Stress(1.0 + c.tanh() + 0.5), &y, &yp, &mut r);
        assert!(r[0].is_nan() && r[1..].iter().all(|v| v.is_finite()), "{r:?}");
        match fv.take_boundary_failure() {
            Some(BoundaryError::Unreachable(NoPreimage {
                bound: crate::physics::StressBound::Above { stress, .. },
                ..
            })) => {
                assert!((stress - (1.0 + c.tanh())).abs() < 1e-12, "{stress}")
            }
            other => panic!("expected an unreachable stress, got {other:?}"),
        }
        assert!(fv.take_boundary_failure().is_none(), "the failure is taken once");
    }

    /// The inflow's rate is its derivative along the ODE: Q_0 at (phi + e phi', phi_b(t + e), s*(t + e)).
    #[test]
    fn inflow_rate_is_the_time_derivative_along_the_ode() {
        let n = 20;
        for mut fv in grids(n) {
            let law = fv.law_arc();
            let s_at = |t: f64| 0.02 * (1.0 - (3.0 * t).cos()) + 0.001;
            let ds_at = |t: f64| 0.06 * (3.0 * t).sin();
            let t = 0.4;
            let phi = &states(n)[1];
            let phi_b = invert_stress(law.as_ref(), s_at(t)).unwrap();
            let mut dphi = vec![0.0; n];
            fv.rhs(phi_b, s_at(t), phi, &mut dphi);
            let dphi_b = ds_at(t) / law.dstress(phi_b);
            let (q, rate) = fv.inflow_and_rate(phi_b, dphi_b, s_at(t), ds_at(t), phi[0], dphi[0]);
            assert!((q - fv.fluxes()[0]).abs() < 1e-15 * q.abs().max(1.0));
            let e = 1e-7;
            let q_at = |sign: f64| {
                let p: Vec<f64> = phi.iter().zip(&dphi).map(|(p, d)| p + sign * e * d).collect();
                let tt = t + sign * e;
                fv.inflow_and_rate(invert_stress(law.as_ref(), s_at(tt)).unwrap(), 0.0, s_at(tt), 0.0, p[0], 0.0).0
            };
            let fd = (q_at(1.0) - q_at(-1.0)) / (2.0 * e);
            assert!((rate - fd).abs() < 1e-6 * fd.abs().max(1.0), "{}: rate {rate} vs {fd}", law.name());
        }
    }

    #[test]
    fn patterns_are_the_tridiagonal_structure_the_jacobians_write() {
        let cells = 9;
        let fv = FiniteVolume::new(Arc::new(Fib::paper()), Permeability::KozenyCarman { phi_0: 0.55 }, cells);
        assert_eq!(fv.ode_pattern(), Pattern::banded(cells, 1, 1));
        let tridiagonal = Pattern::banded(cells + 1, 1, 1).entries().filter(|&e| e != (0, 1)).collect::<Vec<_>>();
        assert_eq!(fv.dae_pattern(), Pattern::from_entries(cells + 1, tridiagonal));
        // And the Jacobians at a real state write nothing else.
        let mut fv = fv;
        let (mut dae, mut ode) = (Entries(Vec::new()), Entries(Vec::new()));
        let phi = &states(cells)[1];
        let mut y = vec![0.06];
        y.extend(phi);
        fv.residual_jacobian(0.02, 37.0, &y, &mut dae);
        fv.rhs_jacobian(0.06, 0.02, phi, &mut ode);
        assert_eq!(Pattern::from_entries(cells + 1, dae.0), fv.dae_pattern());
        assert_eq!(Pattern::from_entries(cells, ode.0), fv.ode_pattern());
    }

    /// The scheme is conservative: sum_i h d phi_i/dt = Q_0 (inflow at the muscle), Q_N = 0.
    #[test]
    fn fluxes_telescope_to_the_inflow() {
        let n = 50;
        for mut fv in grids(n) {
            let phi = &states(n)[1];
            let mut dphi = vec![0.0; n];
            fv.rhs(0.06, 0.0246, phi, &mut dphi);
            let volume_rate: f64 = dphi.iter().sum::<f64>() * fv.h();
            assert!((volume_rate - fv.fluxes()[0]).abs() < 1e-12 * fv.fluxes()[0].abs());
        }
    }

    /// The heterogeneous right-hand side is the module docs' formula: cell laws at the centres, the
    /// permeability factor at the face positions (Z = 0 for the muscle face), written out here.
    #[test]
    fn heterogeneous_fluxes_are_the_documented_scheme() {
        use crate::physics::Stiffened;
        let n = 16;
        let h = 1.0 / n as f64;
        let kc = Permeability::KozenyCarman { phi_0: 0.55 };
        let stiffness = |z: f64| 1.0 - 0.5 * (-(z - 0.3f64).powi(2) / 0.02).exp();
        let kappa = |z: f64| 0.4 + z * z;
        let law_at = |z: f64| -> Arc<dyn StressLaw> { Arc::new(Stiffened::new(Arc::new(Fib::paper()), stiffness(z))) };
        let mut fv = FiniteVolume::heterogeneous(law_at(0.0), kc, Medium::new(n, law_at, kappa));
        let phi = &states(n)[1];
        let (phi_b, s_star) = (0.05, 0.012);
        let mut dphi = vec![0.0; n];
        fv.rhs(phi_b, s_star, phi, &mut dphi);
        let s: Vec<f64> = (0..n).map(|i| Fib::paper().stress(phi[i]) * stiffness((i as f64 + 0.5) * h)).collect();
        let mut q = vec![0.0; n + 1];
        q[0] = -kappa(0.0) * kc.mobility(phi_b) * (s[0] - s_star) / (h / 2.0);
        for f in 1..n {
            q[f] = -kappa(f as f64 * h) * kc.mobility(0.5 * (phi[f - 1] + phi[f])) * (s[f] - s[f - 1]) / h;
        }
        for i in 0..n {
            let expected = -(q[i + 1] - q[i]) / h;
            assert!(
                (dphi[i] - expected).abs() < 1e-12 * expected.abs().max(1e-3),
                "cell {i}: {} vs {expected}",
                dphi[i]
            );
        }
        // The boundary equation is the law at Z = 0.
        assert_eq!(fv.law().stress(phi_b), Fib::paper().stress(phi_b) * stiffness(0.0));
    }

    /// A medium whose laws are one law times the stiffness gives, through its common law, the
    /// numbers the cell laws give, to the last bit (a_i s' either way).
    #[test]
    fn the_common_law_path_equals_the_cell_laws() {
        let grids = heterogeneous(40);
        // (cell laws, common law): neo, then NH.
        for (a, b) in [(&grids[1], &grids[2]), (&grids[3], &grids[4])] {
            let (mut a, mut b) = (a.clone(), b.clone());
            let y: Vec<f64> = (0..41).map(|i| 0.02 + 0.001 * (i as f64).sin()).collect();
            let yp = vec![0.01; 41];
            let (mut ra, mut rb) = (vec![0.0; 41], vec![0.0; 41]);
            a.residual(MuscleEnd::Stress(0.01), &y, &yp, &mut ra);
            b.residual(MuscleEnd::Stress(0.01), &y, &yp, &mut rb);
            assert!(ra.iter().zip(&rb).all(|(x, y)| x.to_bits() == y.to_bits()), "{ra:?} vs {rb:?}");
        }
    }
}
