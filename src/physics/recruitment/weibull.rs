//! Critical stretch Weibull above 1: F = 1 - exp(-((lambda_c - 1)/(scale - 1))^shape), on [1, inf) or
//! renormalised on [1, lambda_max]. `scale` is the critical stretch where F = 1 - 1/e.

use super::{CriticalStretch, Given, Invalid, Truncation};
use std::sync::Arc;

#[derive(Debug, Clone, Copy)]
pub struct Weibull {
    shape: f64,
    scale: f64,
    truncation: Truncation,
}

fn cdf(shape: f64, scale: f64, x: f64) -> f64 {
    -(-(x / scale).powf(shape)).exp_m1()
}

impl CriticalStretch for Weibull {
    fn cdf(&self, x: f64) -> f64 {
        self.truncation.cdf(x, |x| cdf(self.shape, self.scale, x))
    }
    fn density(&self, x: f64) -> f64 {
        let (k, s) = (self.shape, self.scale);
        self.truncation.density(x, |x| k / x * (x / s).powf(k) * (-(x / s).powf(k)).exp())
    }
    fn x_max(&self) -> f64 {
        self.truncation.x_max
    }
    fn log_width(&self) -> f64 {
        1.0 / self.shape
    }
}

pub(super) fn build(given: &Given) -> Result<Arc<dyn CriticalStretch>, Invalid> {
    let shape = given.need("shape", |v| (super::MIN_SHAPE..=super::MAX_SHAPE).contains(&v), super::SHAPE_RANGE)?;
    let scale = given.need_x("scale")?;
    let x_max = given.truncation()?;
    Ok(Arc::new(Weibull { shape, scale, truncation: Truncation::new(|x| cdf(shape, scale, x), x_max) }))
}
