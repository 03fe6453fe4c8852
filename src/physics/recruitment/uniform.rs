//! Critical stretch uniform on [1, lambda_max].

use super::{CriticalStretch, Given, Invalid};
use std::sync::Arc;

#[derive(Debug, Clone, Copy)]
pub struct Uniform {
    x_max: f64,
}

impl CriticalStretch for Uniform {
    fn cdf(&self, x: f64) -> f64 {
        (x / self.x_max).min(1.0)
    }
    fn density(&self, x: f64) -> f64 {
        if x < self.x_max {
            1.0 / self.x_max
        } else {
            0.0
        }
    }
    fn x_max(&self) -> f64 {
        self.x_max
    }
}

pub(super) fn build(given: &Given) -> Result<Arc<dyn CriticalStretch>, Invalid> {
    Ok(Arc::new(Uniform { x_max: given.need_x(given.variable.max_key)? }))
}
