//! The fluid volume balance of a run.

/// The fluid volume balance: the volume gained (the integral of phi) against the time integral of the
/// inflow Q(0, t). The scheme conserves volume exactly, so their difference is the time integration
/// error.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct VolumeBalance {
    /// Integral of phi over Z at the end (the volume at t = 0 is zero).
    pub volume: f64,
    /// Integral of Q(0, t) over the run, by the cubic Hermite rule on each step (from Q_0 and dQ_0/dt
    /// at its ends, O(1) work a step).
    pub inflow: f64,
    /// volume - inflow.
    pub error: f64,
    /// Integral of |Q(0, t)|: the fluid that went in and out, the scale of the balance error.
    pub throughput: f64,
}
