//! Progressive breaking's history on the grid (physics::recruitment::progressive): each cell's
//! mode and the muscle end's, the event functions that switch them, and the switches.
//!
//! The cells carry their own J_max (and, in a heterogeneous tendon, their own law: the parameters
//! at their centres; the muscle end has the law at Z = 0). The muscle end Z = 0 is a material point too: under an applied
//! stress its stress is s*(t), and the laws are increasing in J on both branches, so its J rises
//! exactly while s* does. Its events are therefore functions of the load alone: on the envelope it
//! freezes where ds*/dt falls through zero (J_max = phi_b there); frozen, it rejoins the envelope
//! where s*(t) regains the stress of its threshold. (Progressive breaking is refused under an
//! applied displacement, where the boundary value follows the face flux instead.)
//!
//! A frozen point that has broken fibrils rejoins the envelope at phi_max + delta, delta the
//! absolute tolerance of the integration: right after a freeze at a flat maximum, phi - phi_max
//! stays within round-off (or the integration error) of zero for a while, and an event function
//! that hovers at zero fires again and again. Porosities are not resolved closer than the absolute
//! tolerance anyway; the broken fraction it can miss is f(x_ell) delta/(1 + eps_f) (f the density of
//! critical stretch), and the stress jumps by as little when such a point does rejoin. The first
//! crossing of 1 + eps_f has no such plateau and is located exactly.
//!
//! Event functions, 2N + 2 of them, each changing sign at its event:
//! - 0..N, cell i: frozen, phi_i - (its threshold above); on the envelope, d phi_i/dt;
//! - N..2N, cell i on the envelope: its envelope slope (softening; 1 when frozen);
//! - 2N, the muscle end: frozen, s* - s'(its threshold); on the envelope, ds*/dt;
//! - 2N + 1, the muscle end on the envelope: s'(fold) - s*, the load reaching the envelope's first
//!   zero slope (1 when frozen or when the envelope never softens).

use super::{FiniteVolume, MuscleEnd};
use crate::physics::recruitment::{Mode, Progressive};
use std::sync::Arc;

/// The modes of the cells and the muscle end, and what the events found.
#[derive(Debug, Clone)]
pub struct History {
    /// The muscle end's law (the law at Z = 0).
    pub(super) law: Arc<Progressive>,
    /// Each cell's law (its parameters at its centre; all the same in a homogeneous tendon, and the
    /// same failure strain everywhere).
    pub(super) cell_laws: Vec<Arc<Progressive>>,
    pub(super) cells: Vec<Mode>,
    pub(super) boundary: Mode,
    /// The largest boundary value reached (J_max - 1 of the muscle end while on the envelope).
    boundary_max: f64,
    /// Where an envelope first reached a zero slope: (t, Z).
    ill_posed: Option<(f64, f64)>,
    /// Mode switches so far.
    switches: u64,
    /// Scratch for the scheme's d phi_i/dt in the event functions.
    rates: Vec<f64>,
    /// How far past its largest porosity a frozen point must go to rejoin the envelope once it has
    /// broken fibrils (module documentation).
    hysteresis: f64,
}

impl History {
    /// Every point at rest and intact; `law` the muscle end's, `cell_laws` the cells'.
    pub fn new(law: Arc<Progressive>, cell_laws: Vec<Arc<Progressive>>, hysteresis: f64) -> Self {
        let rest = law.frozen(0.0);
        let cells = cell_laws.len();
        Self {
            law,
            cell_laws,
            cells: vec![rest.clone(); cells],
            boundary: rest,
            boundary_max: 0.0,
            ill_posed: None,
            switches: 0,
            rates: vec![0.0; cells],
            hysteresis,
        }
    }

    /// The porosity at which a frozen point rejoins the envelope: 1 + eps_f at first, its largest
    /// porosity plus the hysteresis once past it.
    fn threshold(&self, mode: &Mode) -> Option<f64> {
        let eps = self.law.failure_strain();
        // (A distribution of failure strain from 0 starts breaking at once: its first threshold is
        // the margin too, so that no event function sits at zero at rest.)
        self.law.threshold(mode).map(|t| if t > eps || eps == 0.0 { t + self.hysteresis } else { t })
    }

    /// The progressive-breaking law the history follows.
    pub fn law(&self) -> &Progressive {
        &self.law
    }

    /// The mode of output point k: the muscle end (k = 0), cell k - 1, or the bone wall (the last cell's).
    pub fn point_mode(&self, k: usize) -> &Mode {
        match k {
            0 => &self.boundary,
            k => &self.cells[(k - 1).min(self.cells.len() - 1)],
        }
    }

    /// The law of output point k in its mode, as a stress law (k as in [`Self::point_mode`]).
    pub fn point_law(&self, k: usize) -> crate::physics::recruitment::InMode {
        let law = match k {
            0 => &self.law,
            k => &self.cell_laws[(k - 1).min(self.cells.len() - 1)],
        };
        law.in_mode(self.point_mode(k).clone())
    }

    /// Where the problem became ill-posed, if it did: (t, Z).
    pub fn ill_posed(&self) -> Option<(f64, f64)> {
        self.ill_posed
    }

    /// Mode switches so far.
    pub fn switches(&self) -> u64 {
        self.switches
    }

    fn soften(&mut self, t: f64, z: f64) {
        self.ill_posed.get_or_insert((t, z));
    }

    /// The stress at which the frozen muscle end rejoins the envelope.
    fn boundary_threshold(&self) -> Option<f64> {
        self.threshold(&self.boundary).map(|phi| self.law.stress_and_slope_in(phi, &self.boundary).0)
    }

    /// s'(fold): the largest stress the envelope reaches before it first softens.
    fn fold_stress(&self) -> Option<f64> {
        self.law.fold().map(|phi| self.law.envelope_stress(phi))
    }

    /// Put the muscle end in the mode its load gives at t (a phase start: the load may jump), and
    /// enter an envelope point whose slope is positive (else record the softening).
    fn settle_boundary(&mut self, t: f64, s_star: f64, rate: f64) {
        match self.boundary {
            Mode::Envelope => {
                // A load that jumped below the largest stress reached (not the rounding of a
                // continuous one), or that falls.
                let at_max = self.law.envelope_stress(self.boundary_max);
                if rate < 0.0 || s_star < at_max * (1.0 - 1e-12) {
                    self.boundary = self.law.frozen(self.boundary_max);
                    self.switches += 1;
                }
            }
            Mode::Frozen(_) => {
                let threshold = self.boundary_threshold().unwrap_or(f64::INFINITY);
                if s_star > threshold || (s_star == threshold && rate > 0.0) {
                    self.boundary = Mode::Envelope;
                    self.switches += 1;
                }
            }
        }
        if self.boundary == Mode::Envelope && self.fold_stress().is_some_and(|s| s_star >= s) {
            self.soften(t, 0.0);
        }
    }

    /// A cell that rises at or past its threshold enters the envelope; one on it that falls freezes.
    fn settle_cell(&mut self, i: usize, t: f64, z: f64, phi: f64, rate: f64) {
        match self.cells[i] {
            Mode::Envelope if rate < 0.0 => {
                self.cells[i] = self.cell_laws[i].frozen(phi);
                self.switches += 1;
            }
            Mode::Frozen(_) if phi >= self.threshold(&self.cells[i]).unwrap_or(f64::INFINITY) && rate > 0.0 => {
                self.enter(i, t, z, phi);
            }
            _ => {}
        }
    }

    fn enter(&mut self, i: usize, t: f64, z: f64, phi: f64) {
        self.cells[i] = Mode::Envelope;
        self.switches += 1;
        if self.cell_laws[i].stress_and_slope_in(phi, &Mode::Envelope).1 <= 0.0 {
            self.soften(t, z);
        }
    }
}

impl FiniteVolume {
    /// Progressive breaking with `law`, every point intact at rest; `hysteresis` as [`History`]'s.
    pub fn with_history(self, law: Arc<Progressive>, hysteresis: f64) -> Self {
        let cells = vec![law.clone(); self.cells];
        self.with_cell_histories(law, cells, hysteresis)
    }

    /// Progressive breaking in a heterogeneous tendon: `law` at the muscle end, `cell_laws` in the
    /// cells (they replace the medium's laws; its face factors stay).
    pub fn with_cell_histories(
        mut self,
        law: Arc<Progressive>,
        cell_laws: Vec<Arc<Progressive>>,
        hysteresis: f64,
    ) -> Self {
        assert_eq!(cell_laws.len(), self.cells, "a law per cell");
        self.history = Some(Box::new(History::new(law, cell_laws, hysteresis)));
        self
    }

    /// The breaking history, if the law breaks.
    pub fn history(&self) -> Option<&History> {
        self.history.as_deref()
    }

    /// Take over another grid's history (a sampler following the integrator's).
    pub fn set_history(&mut self, history: Option<&History>) {
        self.history = history.map(|h| Box::new(h.clone()));
        self.inverted = None;
    }

    /// The number of event functions (module documentation); 0 without breaking.
    pub fn root_count(&self) -> usize {
        self.history.as_ref().map_or(0, |_| 2 * self.cells + 2)
    }

    /// The event functions at (t, phi) under `end` with the load's rate `end_rate`. An envelope
    /// cell's rate is the scheme's d phi_i/dt at phi, a continuous function of the state, in both
    /// integrators: IDA's own y' jumps at a restart (its order-1 interpolant holds the step's mean
    /// rate), so near a steady state, where the rate is round-off about zero, it changed sign right
    /// after every restart and each step ended on a root that switched nothing.
    pub fn roots(&mut self, end: MuscleEnd, end_rate: f64, phi: &[f64], g: &mut [f64]) {
        let n = self.cells;
        let Some(h) = self.history.as_deref_mut() else { return };
        let mut rates = std::mem::take(&mut h.rates);
        let phi_b = self.boundary_value(end, phi[0]).map_or(f64::NAN, |b| b.0);
        self.rhs(phi_b, end, phi, &mut rates);
        let mut history = self.history.take().expect("checked above");
        for i in 0..n {
            (g[i], g[n + i]) = match history.threshold(&history.cells[i]) {
                Some(threshold) => (phi[i] - threshold, 1.0),
                None => (rates[i], history.cell_laws[i].stress_and_slope_in(phi[i], &Mode::Envelope).1),
            };
        }
        let s_star = match end {
            MuscleEnd::Stress(s) => s,
            MuscleEnd::Inflow(_) => unreachable!("progressive breaking is refused under an applied displacement"),
        };
        (g[2 * n], g[2 * n + 1]) = match history.boundary {
            Mode::Frozen(_) => (s_star - history.boundary_threshold().unwrap_or(f64::INFINITY), 1.0),
            Mode::Envelope => (end_rate, history.fold_stress().map_or(1.0, |s| s - s_star)),
        };
        history.rates = rates;
        self.history = Some(history);
    }

    /// Where event function k sits and what it watches in the current modes (module
    /// documentation): (Z, description), for messages.
    pub fn event(&self, k: usize) -> (f64, String) {
        let n = self.cells;
        let Some(history) = self.history.as_deref() else { return (f64::NAN, format!("event function {k}")) };
        let frozen = |mode: &Mode| matches!(mode, Mode::Frozen(_));
        match k {
            k if k < n => {
                let what = if frozen(&history.cells[k]) {
                    "frozen, its porosity reaching its threshold"
                } else {
                    "on the envelope, its rate d phi/dt falling through zero"
                };
                (self.centre(k), format!("cell {k}: {what}"))
            }
            k if k < 2 * n => (self.centre(k - n), format!("cell {}: its envelope slope reaching zero", k - n)),
            k if k == 2 * n && frozen(&history.boundary) => {
                (0.0, "the muscle end: frozen, the load regaining its threshold stress".into())
            }
            k if k == 2 * n => (0.0, "the muscle end: on the envelope, the load's rate falling through zero".into()),
            _ => (0.0, "the muscle end: the load reaching the envelope's fold".into()),
        }
    }

    /// Switch the modes whose event functions had a root at t (`found`, from the root info: +1
    /// rising, -1 falling). Only the crossing that defines each event counts: a frozen point's
    /// function rising, an envelope point's rate or slope falling (the other crossing is round-off
    /// about a flat maximum, just after a freeze).
    pub fn switch(&mut self, t: f64, end: MuscleEnd, phi: &[f64], found: &[i32]) {
        let phi_b = self.boundary_value(end, phi[0]).map_or(f64::NAN, |b| b.0);
        let centres: Vec<f64> = (0..self.cells).map(|i| self.centre(i)).collect();
        let Some(history) = self.history.as_deref_mut() else { return };
        let n = centres.len();
        for i in 0..n {
            match (&history.cells[i], found[i]) {
                (Mode::Frozen(_), 1) => history.enter(i, t, centres[i], phi[i]),
                (Mode::Envelope, -1) => {
                    history.cells[i] = history.cell_laws[i].frozen(phi[i]);
                    history.switches += 1;
                }
                _ => {}
            }
        }
        if let Some(i) = (0..n).find(|&i| found[n + i] == -1 && history.cells[i] == Mode::Envelope) {
            history.soften(t, centres[i]);
        }
        history.boundary_max = history.boundary_max.max(phi_b);
        match (&history.boundary, found[2 * n]) {
            (Mode::Frozen(_), 1) => {
                history.boundary = Mode::Envelope;
                history.switches += 1;
            }
            (Mode::Envelope, -1) => {
                history.boundary = history.law.frozen(phi_b);
                history.switches += 1;
            }
            _ => {}
        }
        if found[2 * n + 1] == -1 && history.boundary == Mode::Envelope {
            history.soften(t, 0.0);
        }
        self.inverted = None;
    }

    /// At a (re)start at t: the muscle end in the mode its load gives, then every cell in the mode
    /// its rate gives (the rates do not depend on the modes: the stress is continuous across them).
    pub fn settle(&mut self, t: f64, end: MuscleEnd, end_rate: f64, phi: &[f64]) {
        let s_star = match end {
            MuscleEnd::Stress(s) => s,
            MuscleEnd::Inflow(_) => return,
        };
        let Some(history) = self.history.as_deref_mut() else { return };
        history.settle_boundary(t, s_star, end_rate);
        self.inverted = None;
        let phi_b = self.boundary_value(end, phi[0]).map_or(f64::NAN, |b| b.0);
        let mut rates = vec![0.0; self.cells];
        self.rhs(phi_b, end, phi, &mut rates);
        let centres: Vec<f64> = (0..self.cells).map(|i| self.centre(i)).collect();
        let Some(history) = self.history.as_deref_mut() else { return };
        history.boundary_max = history.boundary_max.max(phi_b);
        for (i, (&p, &rate)) in phi.iter().zip(&rates).enumerate() {
            history.settle_cell(i, t, centres[i], p, rate);
        }
    }

    /// Note the boundary value an accepted step reached (the muscle end's J_max on the envelope).
    pub fn reached(&mut self, phi_b: f64) {
        if let Some(h) = self.history.as_deref_mut() {
            if h.boundary == Mode::Envelope {
                h.boundary_max = h.boundary_max.max(phi_b);
            }
        }
    }

    /// ds'/dphi at the muscle end, with its history.
    pub fn boundary_slope(&self, phi_b: f64) -> f64 {
        match &self.history {
            Some(h) => h.law.stress_and_slope_in(phi_b, &h.boundary).1,
            None => self.law.dstress(phi_b),
        }
    }

    /// s' and ds'/dphi of cell i at phi, with its history.
    pub fn cell_stress_and_slope(&self, i: usize, phi: f64) -> (f64, f64) {
        match &self.history {
            Some(h) => h.cell_laws[i].stress_and_slope_in(phi, &h.cells[i]),
            None => self.cell_law(i).stress_and_slope(phi),
        }
    }

    /// phi_b with s'(phi_b) = s* for the muscle end's mode: a frozen law is increasing; the envelope
    /// is inverted below its fold (at and past it, the fold itself: the event there stops the run).
    pub(super) fn boundary_inverse(&self, s_star: f64) -> Option<Result<f64, crate::physics::NoPreimage>> {
        let h = self.history.as_deref()?;
        let law = h.law.clone();
        Some(match (&h.boundary, law.fold()) {
            (Mode::Envelope, Some(fold)) if s_star > 0.0 => Ok(if s_star >= law.envelope_stress(fold) {
                fold
            } else {
                crate::physics::invert_stress_between(&law.in_mode(Mode::Envelope), s_star, 0.0, fold)
            }),
            (mode, _) => crate::physics::invert_stress(&law.in_mode(mode.clone()), s_star),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::recruitment::{FailureStrain, Fibrils, Recruitment};
    use crate::physics::Permeability;

    /// Four cells of uniform recruitment on [1, 1.06] breaking at eps_f = 0.02.
    fn grid() -> FiniteVolume {
        let recruitment =
            Recruitment { distribution: "uniform", values: vec![("lambda_max".into(), 1.06)], rows: None };
        let fibrils = Fibrils {
            recruitment: Some(recruitment),
            failure_strain: Some(FailureStrain::Value(0.02)),
            ..Fibrils::default()
        };
        let law = fibrils.progressive(0.64, 0.29, 0.01, 0.3).unwrap().unwrap();
        let envelope: Arc<dyn crate::physics::StressLaw> = Arc::new(law.in_mode(Mode::Envelope));
        FiniteVolume::new(envelope, Permeability::KozenyCarman { phi_0: 0.55 }, 4).with_history(law, 1e-9)
    }

    /// The uniform envelope's slope below lambda_max: c_f/(l - 1) [ln(1 + eps) - eps/(1 + eps)] plus
    /// the matrix's 2 (1 - c_f) [C_1 (1 + J^-2) + D_1].
    fn envelope_slope(phi: f64) -> f64 {
        let j: f64 = 1.0 + phi;
        let (c1, d1) = (0.01 / 5.2, 0.01 / 2.4);
        0.64 / 0.06 * (1.02f64.ln() - 0.02 / 1.02) + 0.72 * (c1 * (1.0 + 1.0 / (j * j)) + d1)
    }

    #[test]
    fn event_functions_and_switches_follow_the_modes() {
        let mut fv = grid();
        let phi = [0.05, 0.03, 0.01, 0.0];
        let s_star = 0.0024;
        let end = MuscleEnd::Stress(s_star);
        let mut g = vec![f64::NAN; fv.root_count()];
        assert_eq!(g.len(), 10);
        fv.roots(end, 1.0, &phi, &mut g);
        // At rest every point is frozen with its threshold at eps_f.
        let law = fv.history().unwrap().law().stress_and_slope_in(0.02, &Mode::Envelope).0;
        for i in 0..4 {
            assert!((g[i] - (phi[i] - 0.02)).abs() < 1e-17 && g[4 + i] == 1.0, "cell {i}: {g:?}");
        }
        assert!((g[8] - (s_star - law)).abs() < 1e-18 && g[9] == 1.0, "{g:?}");
        // Cell 0 crosses its threshold (rising): it enters the envelope; its functions become its
        // rate (the scheme's) and its envelope slope.
        fv.switch(0.5, end, &phi, &[1, 0, 0, 0, 0, 0, 0, 0, 0, 0]);
        assert_eq!(fv.history().unwrap().cells[0], Mode::Envelope);
        fv.roots(end, 1.0, &phi, &mut g);
        let phi_b = fv.boundary_value(end, phi[0]).unwrap().0;
        let mut rates = [0.0; 4];
        fv.rhs(phi_b, end, &phi, &mut rates);
        assert_eq!(g[0], rates[0]);
        assert!((g[4] - envelope_slope(0.05)).abs() < 1e-14, "{} vs {}", g[4], envelope_slope(0.05));
        // A crossing in the other direction switches nothing; its slope falling through zero is the
        // softening, at cell 0's centre.
        fv.switch(0.6, end, &phi, &[0, -1, 0, 0, 0, 0, 0, 0, 0, 0]);
        assert!(matches!(fv.history().unwrap().cells[1], Mode::Frozen(_)));
        assert_eq!(fv.history().unwrap().ill_posed(), None);
        fv.switch(0.7, end, &phi, &[0, 0, 0, 0, -1, 0, 0, 0, 0, 0]);
        assert_eq!(fv.history().unwrap().ill_posed(), Some((0.7, 0.125)));
        // Its rate falling through zero freezes it at its porosity: broken F((J - 1 - eps)/(1 + eps)).
        fv.switch(0.8, end, &phi, &[-1, 0, 0, 0, 0, 0, 0, 0, 0, 0]);
        let mode = fv.history().unwrap().cells[0].clone();
        let broken = fv.history().unwrap().law().components_in(0.04, &mode).broken;
        assert!((broken - 0.03 / 1.02 / 0.06).abs() < 1e-15, "{broken}");
        // Two switches so far (cell 0 in, then out); the muscle end's crossings count as theirs.
        assert_eq!(fv.history().unwrap().switches(), 2);
        fv.switch(0.9, end, &phi, &[0, 0, 0, 0, 0, 0, 0, 0, 1, 0]);
        assert_eq!((fv.history().unwrap().boundary.clone(), fv.history().unwrap().switches()), (Mode::Envelope, 3));
        fv.switch(1.0, end, &phi, &[0, 0, 0, 0, 0, 0, 0, 0, -1, 0]);
        assert!(matches!(fv.history().unwrap().boundary, Mode::Frozen(_)));
        assert_eq!(fv.history().unwrap().switches(), 4);
    }

    /// A frozen cell that has broken rejoins the envelope only past phi_max + delta (delta = 1e-9
    /// here), and only while it rises: at a (re)start, a rising cell below that stays frozen (on the
    /// envelope it would heal: fewer fibrils are broken there below phi_max), one above it enters,
    /// one above it that falls stays frozen. An intact point's threshold is eps_f itself.
    #[test]
    fn a_frozen_cell_rejoins_the_envelope_past_its_largest_porosity_and_the_hysteresis() {
        let mut fv = grid();
        let end = MuscleEnd::Stress(0.0024);
        let mut phi = [0.05, 0.03, 0.01, 0.0];
        fv.switch(0.5, end, &phi, &[1, 0, 0, 0, 0, 0, 0, 0, 0, 0]);
        fv.switch(0.8, end, &phi, &[-1, 0, 0, 0, 0, 0, 0, 0, 0, 0]);
        let mut g = vec![f64::NAN; fv.root_count()];
        fv.roots(end, 1.0, &phi, &mut g);
        assert!((g[0] + 1e-9).abs() < 1e-17, "{}", g[0]);
        assert!((g[1] - (0.03 - 0.02)).abs() < 1e-17, "{}", g[1]);
        // A load whose boundary value, 0.06, lies above cell 0: the cell fills.
        let law = fv.history().unwrap().law();
        let load = MuscleEnd::Stress(law.stress_and_slope_in(0.06, &Mode::Envelope).0);
        let frozen = |fv: &FiniteVolume| matches!(fv.history().unwrap().cells[0], Mode::Frozen(_));
        for (phi_0, enters) in [(0.04, false), (0.05 + 5e-10, false), (0.05 + 2e-9, true)] {
            let mut fv = fv.clone();
            phi[0] = phi_0;
            let mut rates = [0.0; 4];
            let phi_b = fv.boundary_value(load, phi_0).unwrap().0;
            fv.rhs(phi_b, load, &phi, &mut rates);
            assert!(rates[0] > 0.0, "{rates:?}");
            fv.settle(1.0, load, 0.0, &phi);
            assert_eq!(frozen(&fv), !enters, "phi_0 = {phi_0}");
        }
        // Past the threshold but falling (unloaded, its neighbours at rest): it stays frozen.
        let (unloaded, phi) = (MuscleEnd::Stress(0.0), [0.05 + 2e-9, 0.0, 0.0, 0.0]);
        let mut falling = fv.clone();
        let mut rates = [0.0; 4];
        falling.rhs(0.0, unloaded, &phi, &mut rates);
        assert!(rates[0] < 0.0, "{rates:?}");
        falling.settle(1.0, unloaded, 0.0, &phi);
        assert!(frozen(&falling));
    }

    /// On the envelope the muscle end is the envelope's inverse on its rising branch: in compression
    /// (slack fibrils, phi < 0) and below the fold's stress a porosity below the fold whose stress is
    /// the load; at or past the fold's stress, the fold itself (where the run stops as ill-posed),
    /// never a root beyond it, where the envelope softens or stiffens again; unloaded, 0.
    #[test]
    fn the_muscle_ends_inverse_on_the_envelope_keeps_to_its_rising_branch() {
        let mut fv = grid();
        let phi = [0.05, 0.03, 0.01, 0.0];
        fv.switch(0.9, MuscleEnd::Stress(0.0024), &phi, &[0, 0, 0, 0, 0, 0, 0, 0, 1, 0]);
        assert_eq!(fv.history().unwrap().boundary, Mode::Envelope);
        let law = fv.history().unwrap().law();
        let fold = law.fold().expect("a small matrix softens beyond lambda_max");
        let peak = law.envelope_stress(fold);
        for s_star in [-0.001, 0.2 * peak, 0.9 * peak, 0.999 * peak] {
            let phi_b = fv.boundary_inverse(s_star).unwrap().unwrap();
            assert!(phi_b < fold && (phi_b < 0.0) == (s_star < 0.0), "s* = {s_star}: {phi_b}");
            let stress = law.envelope_stress(phi_b);
            assert!((stress - s_star).abs() <= 1e-14 * s_star.abs(), "s* = {s_star}: {stress} at {phi_b}");
        }
        for s_star in [peak, 1.5 * peak] {
            assert_eq!(fv.boundary_inverse(s_star).unwrap().unwrap(), fold, "s* = {s_star}");
        }
        // No load, no strain: exactly the reference state.
        assert_eq!(fv.boundary_inverse(0.0).unwrap().unwrap(), 0.0);
    }

    /// The muscle end's slope ds'/dphi (CVODE's d phi_b/dt = (ds*/dt)/s'(phi_b)) is its mode's: at
    /// rest the intact law's, c_f/(l - 1) ln J plus the matrix's below lambda_max; on the envelope
    /// the envelope's.
    #[test]
    fn the_boundary_slope_is_the_muscle_ends_mode() {
        let mut fv = grid();
        let j: f64 = 1.01;
        let (c1, d1) = (0.01 / 5.2, 0.01 / 2.4);
        let intact = 0.64 / 0.06 * j.ln() + 0.72 * (c1 * (1.0 + 1.0 / (j * j)) + d1);
        assert!((fv.boundary_slope(0.01) - intact).abs() < 1e-14, "{} vs {intact}", fv.boundary_slope(0.01));
        let end = MuscleEnd::Stress(0.0024);
        fv.switch(0.5, end, &[0.05, 0.03, 0.01, 0.0], &[0, 0, 0, 0, 0, 0, 0, 0, 1, 0]);
        assert_eq!(fv.history().unwrap().boundary, Mode::Envelope);
        let slope = fv.boundary_slope(0.04);
        assert!((slope - envelope_slope(0.04)).abs() < 1e-14, "{slope} vs {}", envelope_slope(0.04));
    }
}
