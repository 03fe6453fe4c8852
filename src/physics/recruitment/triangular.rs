//! Critical stretch triangular on [1, lambda_max] with its mode (the most frequent critical stretch)
//! in [1, lambda_max].

use super::{CriticalStretch, Given, Invalid};
use std::sync::Arc;

#[derive(Debug, Clone, Copy)]
pub struct Triangular {
    x_max: f64,
    /// The mode, minus 1.
    mode: f64,
}

impl CriticalStretch for Triangular {
    fn cdf(&self, x: f64) -> f64 {
        let (b, c) = (self.x_max, self.mode);
        if x >= b {
            1.0
        } else if x <= c {
            x * x / (b * c)
        } else {
            1.0 - (b - x) * (b - x) / (b * (b - c))
        }
    }
    fn density(&self, x: f64) -> f64 {
        let (b, c) = (self.x_max, self.mode);
        if x >= b {
            0.0
        } else if x < c {
            2.0 * x / (b * c)
        } else {
            2.0 * (b - x) / (b * (b - c))
        }
    }
    fn x_max(&self) -> f64 {
        self.x_max
    }
    fn kinks(&self) -> Vec<f64> {
        vec![self.mode]
    }
}

pub(super) fn build(given: &Given) -> Result<Arc<dyn CriticalStretch>, Invalid> {
    let (key, offset) = (given.variable.max_key, given.variable.offset);
    let top = given.need(key, |v| v > offset, given.variable.one)?;
    let mode = given.need("mode", |v| (offset..=top).contains(&v), &format!("in [{offset}, {key} = {top}]"))?;
    Ok(Arc::new(Triangular { x_max: top - offset, mode: mode - offset }))
}
