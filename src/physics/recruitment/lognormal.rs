//! Critical stretch log-normal above 1: ln(lambda_c - 1) normal with median ln(scale - 1) and standard
//! deviation `shape`, on [1, inf) or renormalised on [1, lambda_max]. `scale` is the median
//! critical stretch.

use super::gamma::erfc;
use super::{CriticalStretch, Given, Invalid, Truncation};
use std::sync::Arc;

#[derive(Debug, Clone, Copy)]
pub struct LogNormal {
    sigma: f64,
    ln_median: f64,
    truncation: Truncation,
}

fn cdf(sigma: f64, ln_median: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    0.5 * erfc((ln_median - x.ln()) / (sigma * std::f64::consts::SQRT_2))
}

impl CriticalStretch for LogNormal {
    fn cdf(&self, x: f64) -> f64 {
        self.truncation.cdf(x, |x| cdf(self.sigma, self.ln_median, x))
    }
    fn density(&self, x: f64) -> f64 {
        let (sigma, mu) = (self.sigma, self.ln_median);
        let normal = |x: f64| {
            let z = (x.ln() - mu) / sigma;
            (-0.5 * z * z).exp() / (x * sigma * (2.0 * std::f64::consts::PI).sqrt())
        };
        self.truncation.density(x, normal)
    }
    fn x_max(&self) -> f64 {
        self.truncation.x_max
    }
    fn log_width(&self) -> f64 {
        self.sigma
    }
}

pub(super) fn build(given: &Given) -> Result<Arc<dyn CriticalStretch>, Invalid> {
    let sigma =
        given.need("shape", |v| (0.01..=10.0).contains(&v), "in [0.01, 10] (the deviation of ln(lambda_c - 1))")?;
    let ln_median = given.need_x("scale")?.ln();
    let x_max = given.truncation()?;
    Ok(Arc::new(LogNormal { sigma, ln_median, truncation: Truncation::new(|x| cdf(sigma, ln_median, x), x_max) }))
}
