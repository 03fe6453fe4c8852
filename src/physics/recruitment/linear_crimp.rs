//! The linear crimp profile theta(r) = theta_0 r: the fibrils at radius fraction r are taut beyond
//! lambda_c = sec(theta_0 r), so F(lambda) = (arcsec(lambda)/theta_0)^2, the taut core's area.

use super::{CriticalStretch, Given, Invalid};
use std::sync::Arc;

#[derive(Debug, Clone, Copy)]
pub struct LinearCrimp {
    theta_0: f64,
    x_max: f64,
}

impl CriticalStretch for LinearCrimp {
    /// arcsec(1 + x) = atan(sqrt(x (2 + x))), accurate as x -> 0 (acos(1/lambda) is not).
    fn cdf(&self, x: f64) -> f64 {
        if x >= self.x_max {
            return 1.0;
        }
        ((x * (2.0 + x)).sqrt().atan() / self.theta_0).powi(2).min(1.0)
    }
    /// 2 arcsec(lambda) / (theta_0^2 lambda sqrt(lambda^2 - 1)), with atan(s)/s -> 1 as x -> 0.
    fn density(&self, x: f64) -> f64 {
        if x >= self.x_max {
            return 0.0;
        }
        let s = (x * (2.0 + x)).sqrt();
        let ratio = if s == 0.0 { 1.0 } else { s.atan() / s };
        2.0 * ratio / (self.theta_0 * self.theta_0 * (1.0 + x))
    }
    fn x_max(&self) -> f64 {
        self.x_max
    }
}

pub(super) fn build(given: &Given) -> Result<Arc<dyn CriticalStretch>, Invalid> {
    let theta_0 = given.theta_0;
    Ok(Arc::new(LinearCrimp { theta_0, x_max: 1.0 / theta_0.cos() - 1.0 }))
}
