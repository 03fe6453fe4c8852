//! Progressive, irreversible fibril breaking (docs/model.md, *Progressive breaking*): a fibril of
//! critical stretch lambda_c breaks when its own strain J/lambda_c - 1 first exceeds the failure
//! strain eps_f.
//!
//! A material point that has reached the largest stretch J_max has lost exactly the fibrils with
//! lambda_c < ell = J_max/(1 + eps_f): static damage of the first-recruited kind with the broken
//! fraction F(ell). With x_ell = ell - 1 the intact population is F clipped below at F_ell, and its
//! integrals follow from the undamaged ones at two points, for y > x_ell,
//!
//!   H_P(y) = H(y) - H(x_ell) - F_ell (y - x_ell)/(ell b),   K_P(y) = K(y) - K(x_ell) - F_ell (y - x_ell),
//!
//! F_P(y) = F(y) - F_ell, intact fraction 1 - F_ell (0 for y <= x_ell): the general law of the
//! parent module with them. Nothing breaks before J_max = 1 + eps_f.
//!
//! With a distributed failure strain (G, independent of lambda_c) the point keeps, of the fibrils
//! of critical stretch lambda, the fraction 1 - G(J_max/lambda - 1): the law is the undamaged one
//! less the broken population's part, from its moments ([`distributed`]); eps_f below is then G's
//! least value (0 for the unbounded laws: breaking starts at once), and the envelope's slope loses
//! c_f int (e + kappa x) g(e) dF/lambda (e = J/lambda - 1, g the density of G) instead of the one
//! term above. A single value is exactly the code path above (its outputs unchanged).
//!
//! # Formulation: modes and events, exact to the root-finder's tolerance
//!
//! A point is in one of two modes ([`Mode`]):
//! - *frozen*: J_max is a constant between events, the law is s(J; J_max), a static-damage law
//!   (increasing in J); its integrals at x_ell are computed once, when it freezes ([`Cut`]);
//! - *on the envelope*: J = J_max, the law is s_env(J) = s(J; J), whose slope adds the fibrils lost
//!   as ell grows: ds_env/dJ = ds/dJ + ds/dJ_max = ds/dJ - c_f f(x_ell) (eps_f + kappa x_ell)/(1 +
//!   eps_f) (f the density of critical stretch; each fibril breaking carries eps_f, and kappa x_ell
//!   from its crimp).
//!
//! The switches are events located by SUNDIALS' root-finding: a frozen point whose J rises back to
//! max(J_max, 1 + eps_f) enters the envelope; an envelope point whose dJ/dt falls through zero
//! freezes with J_max = J. Within each interval between events every law is smooth, the integrator
//! keeps its order, and the history is carried exactly but for the event times, which the root
//! finder places within 100 ulps of t: the stress is continuous at a switch (exactly at a freeze,
//! to that tolerance at an entry), only its slope jumps.
//!
//! The envelope can soften: ds_env/dJ <= 0 makes the diffusion problem ill-posed. The first
//! porosity where that happens above 1 + eps_f ([`Progressive::fold`]) is found once, by a scan of
//! the envelope slope at 4,096 points spaced by the distribution's quantiles (for a distributed
//! failure strain, then 4,096 more beyond, by G's quantiles), refined by bisection
//! (a softening confined to less than 1/4,096 of the population could pass between the scan's
//! points; the cells' own root functions are the exact slope and would still catch it).
//!
//! As a stress law ([`crate::physics::StressLaw`]) the law is [`InMode`], in one mode; the FIB
//! model's law is the envelope's, the law of monotone loading from rest (what `tendon laws`
//! tabulates and the steady state under a constant load uses).

mod distributed;

use super::{Components, CriticalStretch, NeoHookeanCoefficients, Population, Recruited, Sums};
use crate::physics::StressLaw;
use distributed::Distributed;
use std::sync::{Arc, OnceLock};

/// Where the breaking has got to at a frozen point: J_max - 1 and, at x_ell = (J_max - 1 - eps_f) /
/// (1 + eps_f) (the largest broken critical stretch, minus 1), F, H and K of the undamaged law; for a
/// distributed failure strain (eps_f its least value), the broken moments instead.
#[derive(Debug, Clone, PartialEq)]
pub struct Cut {
    pub phi_max: f64,
    x: f64,
    f: f64,
    h: f64,
    k: f64,
    broken: Option<Arc<distributed::Table>>,
}

/// A material point's history (module documentation).
#[derive(Debug, Clone, PartialEq)]
pub enum Mode {
    /// Off the loading envelope: the fibrils broken so far (up to the cut) stay broken.
    Frozen(Cut),
    /// On the loading envelope: fibrils break as the stretch grows.
    Envelope,
}

/// The FIB law of a general recruitment whose fibrils break at the failure strain eps_f, or at a
/// failure strain of distribution G (`distributed`).
#[derive(Debug)]
pub struct Progressive {
    recruited: Recruited,
    /// eps_f, or G's least value.
    failure_strain: f64,
    distributed: Option<Distributed>,
    /// A stiffness multiplier along Z ([`crate::physics::Stiffened`]'s), 1 in a homogeneous tendon.
    stiffness: f64,
    fold: OnceLock<Option<f64>>,
}

/// The scan's points (module documentation).
const SCAN: usize = 4096;

impl Progressive {
    /// The law of `Recruited`'s parameters, its fibrils breaking at the failure strain eps_f.
    pub fn new(c_f: f64, matrix: NeoHookeanCoefficients, population: Population, kappa: f64, eps_f: f64) -> Self {
        let recruited = Recruited::new(c_f, matrix, population, kappa);
        Self { recruited, failure_strain: eps_f, distributed: None, stiffness: 1.0, fold: OnceLock::new() }
    }

    /// The law whose failure strain has the distribution `g` (in the strain itself).
    pub fn distributed(
        c_f: f64,
        matrix: NeoHookeanCoefficients,
        population: Population,
        kappa: f64,
        g: Arc<dyn CriticalStretch>,
    ) -> Self {
        let distributed = Distributed::new(g);
        let recruited = Recruited::new(c_f, matrix, population, kappa);
        let failure_strain = distributed.onset;
        Self { recruited, failure_strain, distributed: Some(distributed), stiffness: 1.0, fold: OnceLock::new() }
    }

    /// The law with every modulus times `a` (stresses times a; strains, fractions and the fold
    /// unchanged).
    pub fn with_stiffness(self, a: f64) -> Self {
        Self { stiffness: a, ..self }
    }

    /// The least failure strain: nothing breaks below J = 1 + it.
    pub fn failure_strain(&self) -> f64 {
        self.failure_strain
    }

    /// The frozen mode of a point whose largest porosity was `phi_max`.
    pub fn frozen(&self, phi_max: f64) -> Mode {
        let x = (phi_max - self.failure_strain) / (1.0 + self.failure_strain);
        if x <= 0.0 {
            return Mode::Frozen(Cut { phi_max, x, f: 0.0, h: 0.0, k: 0.0, broken: None });
        }
        let r = &self.recruited;
        let xc = x.min(r.panels.x_top());
        if let Some(d) = &self.distributed {
            let table = Arc::new(d.table(&r.population, phi_max, xc));
            return Mode::Frozen(Cut { phi_max, x, f: 0.0, h: 0.0, k: 0.0, broken: Some(table) });
        }
        let cdf = |x: f64| r.population.cdf(x);
        let (h, k) = r.panels.integrals(&cdf, xc);
        Mode::Frozen(Cut { phi_max, x, f: cdf(xc), h, k, broken: None })
    }

    /// The porosity at which a point in `mode` reaches the envelope (for an envelope point, its own).
    pub fn threshold(&self, mode: &Mode) -> Option<f64> {
        match mode {
            Mode::Frozen(cut) => Some(cut.phi_max.max(self.failure_strain)),
            Mode::Envelope => None,
        }
    }

    /// (s', ds'/dphi, taut area fraction, broken fraction) at phi in `mode`.
    fn evaluate(&self, phi: f64, mode: &Mode) -> (f64, f64, f64, f64) {
        if let Some(d) = &self.distributed {
            return self.evaluate_distributed(d, phi, mode);
        }
        let r = &self.recruited;
        let cut = match mode {
            Mode::Frozen(cut) => cut.clone(),
            Mode::Envelope => match self.frozen(phi) {
                Mode::Frozen(cut) => cut,
                Mode::Envelope => unreachable!("`frozen` is frozen"),
            },
        };
        let (sm, dsm) = r.matrix.stress_and_slope_with(phi, 1.0 / (1.0 + phi));
        let w = 1.0 - r.c_f;
        if cut.x <= 0.0 {
            let (sf, dsf, taut) = r.fibrils(phi);
            return (sf + w * sm, dsf + w * dsm, taut, 0.0);
        }
        let intact = 1.0 - cut.f;
        let (sf, mut dsf, taut) = if phi <= 0.0 {
            (r.c_f * r.kappa * intact * phi, r.c_f * r.kappa * intact, 0.0)
        } else {
            let y = phi.min(r.panels.x_top());
            let sums = if y <= cut.x {
                Sums { h: 0.0, k: 0.0, f: 0.0, intact }
            } else {
                let cdf = |x: f64| r.population.cdf(x);
                let (h, k) = r.panels.integrals(&cdf, y);
                let (ell, b) = (1.0 + cut.x, 1.0 + y);
                let f = cdf(y) - cut.f;
                Sums { h: h - cut.h - cut.f * (y - cut.x) / (ell * b), k: k - cut.k - cut.f * (y - cut.x), f, intact }
            };
            let (s, ds) = r.sums(phi, y, sums);
            (s, ds, sums.f)
        };
        if *mode == Mode::Envelope && cut.x < r.panels.x_top() {
            let density = r.population.distribution.density(cut.x);
            dsf -= r.c_f * density * (self.failure_strain + r.kappa * cut.x) / (1.0 + self.failure_strain);
        }
        (sf + w * sm, dsf + w * dsm, taut, cut.f)
    }

    /// (s', ds'/dphi) at phi in `mode`.
    pub fn stress_and_slope_in(&self, phi: f64, mode: &Mode) -> (f64, f64) {
        let (s, ds, _, _) = self.evaluate(phi, mode);
        (self.stiffness * s, self.stiffness * ds)
    }

    /// The fibril and matrix parts, taut and broken fractions at phi in `mode`.
    pub fn components_in(&self, phi: f64, mode: &Mode) -> Components {
        let (s, _, taut, broken) = self.evaluate(phi, mode);
        let s_m = (1.0 - self.recruited.c_f) * self.recruited.matrix.stress(phi);
        Components {
            s_f: self.stiffness * (s - s_m),
            s_m: self.stiffness * s_m,
            e_f: s - s_m,
            e_m: (1.0 - self.recruited.c_f) * phi,
            r_c: taut.sqrt(),
            taut_area: taut,
            broken,
        }
    }

    /// The first porosity above eps_f where the envelope's slope is zero or below (`None`: it
    /// never softens), found once (module documentation).
    pub fn fold(&self) -> Option<f64> {
        *self.fold.get_or_init(|| self.scan_fold())
    }

    /// s_env(phi).
    pub fn envelope_stress(&self, phi: f64) -> f64 {
        self.stress_and_slope_in(phi, &Mode::Envelope).0
    }

    /// The fold over the critical stretch's quantiles x (phi = eps_f + (1 + eps_f) x, the least
    /// failure strain's cut at x), then, for a distributed failure strain, over its quantiles e
    /// beyond (phi = (1 + x_top)(1 + e) - 1: the cut of strain e at the top of the population).
    fn scan_fold(&self) -> Option<f64> {
        let eps = self.failure_strain;
        let slope = |phi: f64| self.stress_and_slope_in(phi, &Mode::Envelope).1;
        let d = self.recruited.population.distribution.as_ref();
        let top = self.recruited.panels.x_top();
        let x = first_nonpositive(d, top, |x| slope(eps + (1.0 + eps) * x));
        if let Some(x) = x {
            return Some(eps + (1.0 + eps) * x);
        }
        let g = self.distributed.as_ref()?.law();
        let e = first_nonpositive(g, super::saturation(g), |e| slope((1.0 + top) * (1.0 + e) - 1.0))?;
        Some((1.0 + top) * (1.0 + e) - 1.0)
    }

    /// The law of a point held in `mode` (for inversion at the muscle end).
    pub fn in_mode(self: &Arc<Self>, mode: Mode) -> InMode {
        InMode { law: self.clone(), mode }
    }

    /// [`Self::evaluate`] with a distributed failure strain: the undamaged law less the broken
    /// population's part, c_f [(J - J_max) m1 + me + kappa ((J - 1)(m0_total - m0) + mu)] with the
    /// moments up to y = min(phi, x_top) ([`distributed`]); on the envelope J_max = J, every broken
    /// fibril is taut, and the slope also loses c_f D (the fibrils breaking as J_max rises).
    fn evaluate_distributed(&self, d: &Distributed, phi: f64, mode: &Mode) -> (f64, f64, f64, f64) {
        let r = &self.recruited;
        let (sf, dsf, taut) = r.fibrils(phi);
        let (sm, dsm) = r.matrix.stress_and_slope_with(phi, 1.0 / (1.0 + phi));
        let w = 1.0 - r.c_f;
        let eps = self.failure_strain;
        let (sb, dsb, taut_b, broken) = match mode {
            Mode::Frozen(Cut { phi_max, broken: Some(table), .. }) => {
                let [m0, m1, mu, me] = d.up_to(&r.population, *phi_max, table, phi.min(r.panels.x_top()));
                let total = Distributed::broken(table);
                let kappa = r.kappa * (phi * (total - m0) + mu);
                ((phi - phi_max) * m1 + me + kappa, m1 + r.kappa * (total - m0), m0, total)
            }
            Mode::Frozen(_) => (0.0, 0.0, 0.0, 0.0),
            Mode::Envelope if phi <= eps => (0.0, 0.0, 0.0, 0.0),
            Mode::Envelope => {
                let top = ((phi - eps) / (1.0 + eps)).min(r.panels.x_top());
                let [m0, m1, mu, me, slope] = d.totals(&r.population, phi, r.kappa, top);
                (me + r.kappa * mu, m1 + slope, m0, m0)
            }
        };
        (sf - r.c_f * sb + w * sm, dsf - r.c_f * dsb + w * dsm, taut - taut_b, broken)
    }
}

/// The first x in (0, top] where `slope` is zero or below, by a scan over the quantiles of `d` and
/// bisection to round-off (module documentation).
fn first_nonpositive(d: &dyn CriticalStretch, top: f64, slope: impl Fn(f64) -> f64) -> Option<f64> {
    let levels = SCAN / 4;
    let (mut previous, mut q_previous) = (0.0, 0.0);
    for level in 1..=levels {
        let q = if level == levels { top } else { super::quantile(d, level as f64 / levels as f64).min(top) };
        for m in 1..=4 {
            let x = q_previous + (q - q_previous) * m as f64 / 4.0;
            if x > previous && slope(x) <= 0.0 {
                // Bisection to round-off between the last positive slope and this one: the least
                // point with -slope >= 0.
                return Some(crate::physics::root::bisection(|x| -slope(x), previous, x).hi);
            }
            previous = previous.max(x);
        }
        q_previous = q;
    }
    None
}

/// [`Progressive`] in one mode, as a stress law.
pub struct InMode {
    law: Arc<Progressive>,
    mode: Mode,
}

impl StressLaw for InMode {
    fn name(&self) -> &'static str {
        "FIB"
    }
    fn stress(&self, phi: f64) -> f64 {
        self.stress_and_slope(phi).0
    }
    fn dstress(&self, phi: f64) -> f64 {
        self.stress_and_slope(phi).1
    }
    fn stress_and_slope(&self, phi: f64) -> (f64, f64) {
        self.law.stress_and_slope_in(phi, &self.mode)
    }
    fn components(&self, phi: f64) -> Option<Components> {
        Some(self.law.components_in(phi, &self.mode))
    }
    fn phi_c(&self) -> Option<f64> {
        self.law.recruited.phi_c()
    }
    fn softens_at(&self) -> Option<f64> {
        match self.mode {
            Mode::Envelope => self.law.fold(),
            Mode::Frozen(_) => None,
        }
    }
}

#[cfg(test)]
mod tests;
