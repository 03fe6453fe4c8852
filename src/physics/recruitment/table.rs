//! A tabulated distribution: rows (critical stretch, F) from a CSV file, F interpolated linearly
//! (a piecewise constant density); the rows are kinks of F.

use super::{CriticalStretch, Given, Invalid};
use std::sync::Arc;

#[derive(Debug, Clone)]
pub struct Table {
    /// x = critical stretch - 1, strictly increasing, and F there.
    x: Vec<f64>,
    f: Vec<f64>,
}

impl CriticalStretch for Table {
    fn cdf(&self, x: f64) -> f64 {
        let n = self.x.len();
        if x >= self.x[n - 1] {
            return 1.0;
        }
        if x <= self.x[0] {
            return 0.0;
        }
        let k = self.x.partition_point(|&xk| xk <= x).clamp(1, n - 1);
        let (x0, x1, f0, f1) = (self.x[k - 1], self.x[k], self.f[k - 1], self.f[k]);
        f0 + (f1 - f0) * (x - x0) / (x1 - x0)
    }
    /// The slope of the row interval that x lies in (the right one at a row).
    fn density(&self, x: f64) -> f64 {
        let n = self.x.len();
        if x >= self.x[n - 1] || x < self.x[0] {
            return 0.0;
        }
        let k = self.x.partition_point(|&xk| xk <= x).clamp(1, n - 1);
        (self.f[k] - self.f[k - 1]) / (self.x[k] - self.x[k - 1])
    }
    fn x_max(&self) -> f64 {
        self.x[self.x.len() - 1]
    }
    fn kinks(&self) -> Vec<f64> {
        self.x.clone()
    }
    fn x_min(&self) -> f64 {
        self.x[self.f.iter().rposition(|&f| f == 0.0).unwrap_or(0)]
    }
}

/// Rows already read (the scene reads the file): at least two, stretches from 1 strictly
/// increasing, F from 0 non-decreasing to 1.
pub(super) fn build(given: &Given) -> Result<Arc<dyn CriticalStretch>, Invalid> {
    let bad = |message: String| Invalid { key: "file".into(), message };
    let rows = given.rows.ok_or_else(|| bad("missing: distribution \"table\" needs a CSV file".into()))?;
    if rows.len() < 2 {
        return Err(bad("needs at least two rows".into()));
    }
    for (i, pair) in rows.windows(2).enumerate() {
        let row = i + 3; // the header is line 1
        if pair[1].0 <= pair[0].0 {
            return Err(bad(format!("line {row}: {} must be strictly increasing", given.variable.many)));
        }
        if pair[1].1 < pair[0].1 {
            return Err(bad(format!("line {row}: fraction must not decrease")));
        }
    }
    let (first, last) = (rows[0], rows[rows.len() - 1]);
    let (column, offset) = (given.variable.column, given.variable.offset);
    if first.0 < offset || first.1 != 0.0 || last.1 != 1.0 {
        return Err(bad(format!(
            "the first row must have {column} >= {offset} and fraction 0, the last fraction 1 (found {},{} and {},{})",
            first.0, first.1, last.0, last.1
        )));
    }
    Ok(Arc::new(Table { x: rows.iter().map(|r| r.0 - offset).collect(), f: rows.iter().map(|r| r.1).collect() }))
}
