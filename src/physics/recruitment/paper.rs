//! The paper's crimp profile theta(r) = asin(r sin theta_0) (eq. 2.10): lambda_c = sec theta at radius
//! fraction r, so the area fraction taut at J is r^2 = (1 - J^-2)/sin^2 theta_0 (eq. 2.14 squared).

use super::{CriticalStretch, Given, Invalid};
use std::sync::Arc;

#[derive(Debug, Clone, Copy)]
pub struct Paper {
    sin2: f64,
    x_max: f64,
}

impl Paper {
    pub fn new(theta_0: f64) -> Self {
        Self { sin2: theta_0.sin().powi(2), x_max: 1.0 / theta_0.cos() - 1.0 }
    }
}

impl CriticalStretch for Paper {
    /// 1 - lambda^-2 = x (2 + x)/(1 + x)^2, free of cancellation.
    fn cdf(&self, x: f64) -> f64 {
        if x >= self.x_max {
            return 1.0;
        }
        let lambda = 1.0 + x;
        (x * (2.0 + x) / (lambda * lambda * self.sin2)).min(1.0)
    }
    /// 2 lambda^-3 / sin^2 theta_0.
    fn density(&self, x: f64) -> f64 {
        if x >= self.x_max {
            return 0.0;
        }
        2.0 / ((1.0 + x).powi(3) * self.sin2)
    }
    fn x_max(&self) -> f64 {
        self.x_max
    }
}

pub(super) fn build(given: &Given) -> Result<Arc<dyn CriticalStretch>, Invalid> {
    Ok(Arc::new(Paper::new(given.theta_0)))
}
