//! Load histories s*(t) at the muscle boundary, split into phases at their discontinuities.

/// A load history, non-dimensional (stress over E_f).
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
}

/// The load within one phase: smooth, so the integrator can run through it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LoadPiece {
    Constant(f64),
    /// From (t0, s0) to (t1, s1).
    Linear {
        t0: f64,
        s0: f64,
        t1: f64,
        s1: f64,
    },
    Cosine {
        amplitude: f64,
        omega: f64,
    },
}

impl LoadPiece {
    /// d s*/dt within the piece.
    pub fn ds_star(&self, t: f64) -> f64 {
        match *self {
            LoadPiece::Constant(_) => 0.0,
            LoadPiece::Linear { t0, s0, t1, s1 } => (s1 - s0) / (t1 - t0),
            LoadPiece::Cosine { amplitude, omega } => 0.5 * amplitude * omega * (omega * t).sin(),
        }
    }

    /// The longest step that resolves the piece, if it has a time scale of its own: a tenth of a
    /// cosine's period. Without a bound, a step that happens to be a whole number of periods sees the
    /// same load at both ends, and so does every later one: the integrator steps over the load and
    /// reports the unloaded state. Ten steps a period sample every quarter of the cycle and let the
    /// error test see the load's curvature; accuracy within a period is then the error test's job.
    pub fn max_step(&self) -> Option<f64> {
        match *self {
            LoadPiece::Constant(_) | LoadPiece::Linear { .. } => None,
            LoadPiece::Cosine { omega, .. } => Some(std::f64::consts::TAU / omega.abs() / 10.0),
        }
    }

    pub fn s_star(&self, t: f64) -> f64 {
        match *self {
            LoadPiece::Constant(s) => s,
            LoadPiece::Linear { t0, s0, t1, s1 } => s0 + (s1 - s0) * (t - t0) / (t1 - t0),
            LoadPiece::Cosine { amplitude, omega } => 0.5 * amplitude * (1.0 - (omega * t).cos()),
        }
    }
}

/// [t_start, t_end] with the load that holds on it (including both ends: at a jump, the end of a
/// phase still sees its own load, the next phase the new one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phase {
    pub t_start: f64,
    pub t_end: f64,
    pub piece: LoadPiece,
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
            LoadHistory::Constant { s_star, t_end } => {
                vec![Phase { t_start: 0.0, t_end, piece: LoadPiece::Constant(s_star) }]
            }
            LoadHistory::LoadUnload { s_star, t1, t2 } => vec![
                Phase { t_start: 0.0, t_end: t1, piece: LoadPiece::Constant(s_star) },
                Phase { t_start: t1, t_end: t2, piece: LoadPiece::Constant(0.0) },
            ],
            LoadHistory::Cyclic { amplitude, omega, t_end } => {
                vec![Phase { t_start: 0.0, t_end, piece: LoadPiece::Cosine { amplitude, omega } }]
            }
            LoadHistory::Piecewise { ref points } => points
                .windows(2)
                .map(|w| {
                    let ((t0, s0), (t1, s1)) = (w[0], w[1]);
                    let piece = if s0 == s1 { LoadPiece::Constant(s0) } else { LoadPiece::Linear { t0, s0, t1, s1 } };
                    Phase { t_start: t0, t_end: t1, piece }
                })
                .collect(),
        }
    }

    pub fn t_end(&self) -> f64 {
        match *self {
            LoadHistory::Constant { t_end, .. } | LoadHistory::Cyclic { t_end, .. } => t_end,
            LoadHistory::LoadUnload { t2, .. } => t2,
            LoadHistory::Piecewise { ref points } => points.last().map_or(0.0, |p| p.0),
        }
    }

    /// The least and largest load applied (the extremes of a piecewise-linear or cosine history).
    pub fn range(&self) -> (f64, f64) {
        match *self {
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
        assert_eq!((p[0].piece.s_star(3.0), p[1].piece.s_star(3.0)), (0.02, 0.0));
        let pw = LoadHistory::Piecewise { points: vec![(0.0, 0.0), (1.0, 0.01), (2.0, 0.01), (4.0, 0.0)] };
        let p = pw.phases();
        assert_eq!(p.len(), 3);
        assert_eq!(p[0].piece.s_star(0.5), 0.005);
        assert_eq!(p[1].piece, LoadPiece::Constant(0.01));
        assert_eq!(p[2].piece.s_star(3.0), 0.005);
        assert_eq!(pw.range(), (0.0, 0.01));
        let c = LoadHistory::Cyclic { amplitude: 0.02, omega: 10.0, t_end: 5.0 };
        assert!((c.phases()[0].piece.s_star(std::f64::consts::PI / 10.0) - 0.02).abs() < 1e-15);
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
