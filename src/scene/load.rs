//! Load histories at the muscle boundary, an applied stress s*(t) or an applied extension u(t), split
//! into phases at their discontinuities.

use crate::discretisation::MuscleEnd;

/// A load history, non-dimensional (stress over E_f; extension u = -U(0, t) = the integral of phi).
#[derive(Debug, Clone, PartialEq)]
pub enum LoadHistory {
    /// s* on [0, t_end].
    Constant { s_star: f64, t_end: f64 },
    /// s* on [0, t1], 0 on (t1, t2].
    LoadUnload { s_star: f64, t1: f64, t2: f64 },
    /// s*(t) = A/2 (1 - cos(omega t)) on [0, t_end] (Godard 2025).
    Cyclic { amplitude: f64, omega: f64, t_end: f64 },
    /// Linear interpolation of (t, s*) points, the first at t = 0, times strictly increasing.
    Piecewise { points: Vec<(f64, f64)> },
    /// Applied extension u(t) = A/2 (1 - cos(omega t)) on [0, t_end] (the authors' a(t) = -u(t)).
    CyclicDisplacement { amplitude: f64, omega: f64, t_end: f64 },
    /// u rises linearly to `extension` over `ramp_time`, then holds until `t_end` (stress relaxation).
    RampHoldDisplacement { extension: f64, ramp_time: f64, t_end: f64 },
    /// Linear interpolation of (t, u) points from (0, 0), times strictly increasing.
    PiecewiseDisplacement { points: Vec<(f64, f64)> },
    /// Phases of either control one after another (creep-recovery, relaxation-recovery, ...).
    Protocol { phases: Vec<Phase> },
}

/// What the muscle end prescribes during a phase.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Control {
    /// The stress s*(t) (the piece's value).
    Stress,
    /// The extension u(t) (the piece's value), i.e. the inflow du/dt.
    Displacement,
}

/// The load within one phase: smooth, so the integrator can run through it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum LoadPiece {
    Constant(f64),
    /// From (t0, s0) to (t1, s1).
    Linear {
        t0: f64,
        s0: f64,
        t1: f64,
        s1: f64,
    },
    /// A/2 (1 - cos(omega (t - t0))).
    Cosine {
        amplitude: f64,
        omega: f64,
        t0: f64,
    },
    /// From the extension reached when the phase starts to `to` at t1 (a protocol's displacement
    /// ramp): [`Phase::from_extension`] makes it a `Linear` piece.
    RampFromCurrent {
        t0: f64,
        t1: f64,
        to: f64,
    },
}

impl LoadPiece {
    /// The rate (d s*/dt or du/dt) within the piece.
    pub fn rate(&self, t: f64) -> f64 {
        match *self {
            LoadPiece::Constant(_) => 0.0,
            LoadPiece::Linear { t0, s0, t1, s1 } => (s1 - s0) / (t1 - t0),
            LoadPiece::Cosine { amplitude, omega, t0 } => 0.5 * amplitude * omega * (omega * (t - t0)).sin(),
            LoadPiece::RampFromCurrent { .. } => f64::NAN,
        }
    }

    /// The longest step that resolves the piece, if it has a time scale of its own: a tenth of a
    /// cosine's period. Without a bound, a step that happens to be a whole number of periods sees the
    /// same load at both ends, and so does every later one: the integrator steps over the load and
    /// reports the unloaded state. Ten steps a period sample every quarter of the cycle and let the
    /// error test see the load's curvature; accuracy within a period is then the error test's job.
    pub fn max_step(&self) -> Option<f64> {
        match *self {
            LoadPiece::Constant(_) | LoadPiece::Linear { .. } | LoadPiece::RampFromCurrent { .. } => None,
            LoadPiece::Cosine { omega, .. } => Some(std::f64::consts::TAU / omega.abs() / 10.0),
        }
    }

    /// The second derivative within the piece (the rate of the inflow du/dt).
    pub fn curvature(&self, t: f64) -> f64 {
        match *self {
            LoadPiece::Constant(_) | LoadPiece::Linear { .. } => 0.0,
            LoadPiece::Cosine { amplitude, omega, t0 } => 0.5 * amplitude * omega * omega * (omega * (t - t0)).cos(),
            LoadPiece::RampFromCurrent { .. } => f64::NAN,
        }
    }

    /// The value (s* or u) at t.
    pub fn value(&self, t: f64) -> f64 {
        match *self {
            LoadPiece::Constant(s) => s,
            LoadPiece::Linear { t0, s0, t1, s1 } => s0 + (s1 - s0) * (t - t0) / (t1 - t0),
            LoadPiece::Cosine { amplitude, omega, t0 } => 0.5 * amplitude * (1.0 - (omega * (t - t0)).cos()),
            LoadPiece::RampFromCurrent { .. } => f64::NAN,
        }
    }
}

/// [t_start, t_end] with the load that holds on it (including both ends: at a jump, the end of a
/// phase still sees its own load, the next phase the new one).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Phase {
    pub t_start: f64,
    pub t_end: f64,
    pub piece: LoadPiece,
    pub control: Control,
}

impl Phase {
    pub(crate) fn stress(t_start: f64, t_end: f64, piece: LoadPiece) -> Self {
        Phase { t_start, t_end, piece, control: Control::Stress }
    }

    /// The phase as it runs from the extension reached at its start (only a ramp from the current
    /// extension depends on it).
    pub fn from_extension(&self, extension: f64) -> Phase {
        match self.piece {
            LoadPiece::RampFromCurrent { t0, t1, to } => {
                Phase { piece: LoadPiece::Linear { t0, s0: extension, t1, s1: to }, ..*self }
            }
            _ => *self,
        }
    }

    /// The muscle-end condition at t.
    pub fn muscle_end(&self, t: f64) -> MuscleEnd {
        match self.control {
            Control::Stress => MuscleEnd::Stress(self.piece.value(t)),
            Control::Displacement => MuscleEnd::Inflow(self.piece.rate(t)),
        }
    }

    /// The rate of the condition at t: ds*/dt, or d^2u/dt^2.
    pub fn muscle_end_rate(&self, t: f64) -> f64 {
        match self.control {
            Control::Stress => self.piece.rate(t),
            Control::Displacement => self.piece.curvature(t),
        }
    }
}

/// Phases of linear interpolation between (t, value) points, constant where two values are equal.
pub(crate) fn piecewise_phases(points: &[(f64, f64)], control: Control) -> Vec<Phase> {
    points
        .windows(2)
        .map(|w| {
            let ((t0, s0), (t1, s1)) = (w[0], w[1]);
            let piece = if s0 == s1 { LoadPiece::Constant(s0) } else { LoadPiece::Linear { t0, s0, t1, s1 } };
            Phase { t_start: t0, t_end: t1, piece, control }
        })
        .collect()
}

impl Phase {
    /// The step bound within the phase: the load's own ([`LoadPiece::max_step`]) or the scene's
    /// `[solver] max_step`, whichever is smaller.
    pub fn max_step(&self, scene_max_step: Option<f64>) -> Option<f64> {
        match (self.piece.max_step(), scene_max_step) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }
}

impl LoadHistory {
    /// The phases between discontinuities of the load or of its slope.
    pub fn phases(&self) -> Vec<Phase> {
        match *self {
            LoadHistory::Constant { s_star, t_end } => vec![Phase::stress(0.0, t_end, LoadPiece::Constant(s_star))],
            LoadHistory::LoadUnload { s_star, t1, t2 } => vec![
                Phase::stress(0.0, t1, LoadPiece::Constant(s_star)),
                Phase::stress(t1, t2, LoadPiece::Constant(0.0)),
            ],
            LoadHistory::Cyclic { amplitude, omega, t_end } => {
                vec![Phase::stress(0.0, t_end, LoadPiece::Cosine { amplitude, omega, t0: 0.0 })]
            }
            LoadHistory::Piecewise { ref points } => piecewise_phases(points, Control::Stress),
            LoadHistory::CyclicDisplacement { amplitude, omega, t_end } => vec![Phase {
                t_start: 0.0,
                t_end,
                piece: LoadPiece::Cosine { amplitude, omega, t0: 0.0 },
                control: Control::Displacement,
            }],
            LoadHistory::RampHoldDisplacement { extension, ramp_time, t_end } => {
                let mut points = vec![(0.0, 0.0), (ramp_time, extension)];
                if t_end > ramp_time {
                    points.push((t_end, extension));
                }
                piecewise_phases(&points, Control::Displacement)
            }
            LoadHistory::PiecewiseDisplacement { ref points } => piecewise_phases(points, Control::Displacement),
            LoadHistory::Protocol { ref phases } => phases.clone(),
        }
    }

    /// The prescribed extension u(t) of a displacement-controlled kind (`None` for other kinds, and
    /// for protocols, whose ramps start from the extension reached).
    pub fn extension_at(&self, t: f64) -> Option<f64> {
        match self {
            LoadHistory::CyclicDisplacement { .. }
            | LoadHistory::RampHoldDisplacement { .. }
            | LoadHistory::PiecewiseDisplacement { .. } => {
                self.phases().iter().find(|p| t <= p.t_end).map(|p| p.piece.value(t))
            }
            _ => None,
        }
    }

    /// Whether any phase prescribes the extension.
    pub fn has_displacement(&self) -> bool {
        self.phases().iter().any(|p| p.control == Control::Displacement)
    }

    /// Whether the tendon is never shortened: every applied stress >= 0 and every applied extension
    /// non-decreasing. Then the exact porosity stays >= 0 (a maximum principle).
    pub fn tension_only(&self) -> bool {
        self.phases().iter().all(|p| match (p.control, p.piece) {
            (Control::Stress, _) => self.range().0 >= 0.0,
            (Control::Displacement, LoadPiece::Constant(_)) => true,
            (Control::Displacement, LoadPiece::Linear { s0, s1, .. }) => s1 >= s0,
            (Control::Displacement, LoadPiece::Cosine { .. } | LoadPiece::RampFromCurrent { .. }) => false,
        })
    }

    pub fn t_end(&self) -> f64 {
        match *self {
            LoadHistory::Constant { t_end, .. }
            | LoadHistory::Cyclic { t_end, .. }
            | LoadHistory::CyclicDisplacement { t_end, .. }
            | LoadHistory::RampHoldDisplacement { t_end, .. } => t_end,
            LoadHistory::LoadUnload { t2, .. } => t2,
            LoadHistory::Piecewise { ref points } | LoadHistory::PiecewiseDisplacement { ref points } => {
                points.last().map_or(0.0, |p| p.0)
            }
            LoadHistory::Protocol { ref phases } => phases.last().map_or(0.0, |p| p.t_end),
        }
    }

    /// The least and largest stress applied (the extremes of a piecewise-linear or cosine history);
    /// (0, 0) when only the extension is prescribed.
    pub fn range(&self) -> (f64, f64) {
        match *self {
            LoadHistory::CyclicDisplacement { .. }
            | LoadHistory::RampHoldDisplacement { .. }
            | LoadHistory::PiecewiseDisplacement { .. } => (0.0, 0.0),
            LoadHistory::Protocol { ref phases } => {
                phases.iter().filter(|p| p.control == Control::Stress).fold((0.0, 0.0), |(lo, hi), p| {
                    let (a, b) = match p.piece {
                        LoadPiece::Constant(s) => (s, s),
                        LoadPiece::Linear { s0, s1, .. } => (s0.min(s1), s0.max(s1)),
                        LoadPiece::Cosine { amplitude, .. } => (amplitude.min(0.0), amplitude.max(0.0)),
                        LoadPiece::RampFromCurrent { .. } => (lo, hi),
                    };
                    (lo.min(a), hi.max(b))
                })
            }
            LoadHistory::Constant { s_star, .. } => (s_star, s_star),
            LoadHistory::LoadUnload { s_star, .. } => (s_star.min(0.0), s_star.max(0.0)),
            LoadHistory::Cyclic { amplitude, .. } => (amplitude.min(0.0), amplitude.max(0.0)),
            LoadHistory::Piecewise { ref points } => {
                points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p.1), hi.max(p.1)))
            }
        }
    }

    /// The load of largest magnitude, whose steady state normalises porosity in the paper's figures.
    pub fn s_star_max(&self) -> f64 {
        let (lo, hi) = self.range();
        if hi.abs() >= lo.abs() {
            hi
        } else {
            lo
        }
    }

    /// The kind's name as in scenario files.
    pub fn kind(&self) -> &'static str {
        match self {
            LoadHistory::Constant { .. } => "constant",
            LoadHistory::LoadUnload { .. } => "load-unload",
            LoadHistory::Cyclic { .. } => "cyclic",
            LoadHistory::Piecewise { .. } => "piecewise",
            LoadHistory::CyclicDisplacement { .. } => "cyclic-displacement",
            LoadHistory::RampHoldDisplacement { .. } => "ramp-hold-displacement",
            LoadHistory::PiecewiseDisplacement { .. } => "piecewise-displacement",
            LoadHistory::Protocol { .. } => "protocol",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phases_split_at_discontinuities_and_see_their_own_load() {
        let h = LoadHistory::LoadUnload { s_star: 0.02, t1: 3.0, t2: 21.0 };
        let p = h.phases();
        assert_eq!(p.len(), 2);
        assert_eq!((p[0].piece.value(3.0), p[1].piece.value(3.0)), (0.02, 0.0));
        let pw = LoadHistory::Piecewise { points: vec![(0.0, 0.0), (1.0, 0.01), (2.0, 0.01), (4.0, 0.0)] };
        let p = pw.phases();
        assert_eq!(p.len(), 3);
        assert_eq!(p[0].piece.value(0.5), 0.005);
        assert_eq!(p[1].piece, LoadPiece::Constant(0.01));
        assert_eq!(p[2].piece.value(3.0), 0.005);
        assert_eq!(pw.range(), (0.0, 0.01));
        let c = LoadHistory::Cyclic { amplitude: 0.02, omega: 10.0, t_end: 5.0 };
        assert!((c.phases()[0].piece.value(std::f64::consts::PI / 10.0) - 0.02).abs() < 1e-15);
    }

    #[test]
    fn cyclic_phases_bound_the_step_to_a_tenth_of_the_period_and_others_keep_the_scene_bound() {
        let c = LoadHistory::Cyclic { amplitude: 0.02, omega: 1e4, t_end: 5.0 }.phases()[0];
        let period = 2.0 * std::f64::consts::PI / 1e4;
        assert!((c.max_step(None).unwrap() - period / 10.0).abs() < 1e-18);
        assert_eq!(c.max_step(Some(1e-9)), Some(1e-9));
        let l = LoadHistory::LoadUnload { s_star: 0.02, t1: 3.0, t2: 21.0 }.phases()[1];
        assert_eq!((l.max_step(None), l.max_step(Some(0.5))), (None, Some(0.5)));
    }
}
