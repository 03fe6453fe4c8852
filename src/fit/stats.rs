//! What the data say about the parameters at the optimum: the covariance sigma^2 (J^T J)^-1 of the
//! linearised model (J of the residuals over sigma, so sigma is inside it), from the singular value
//! decomposition of J in the internal variables; intervals, correlations and the directions the
//! data cannot determine.

use super::dense::svd;
use super::lm::Outcome;
use super::spec::{FitFile, Scale};

/// A direction is not determined when its singular value is below this fraction of the largest
/// (the model depends on it less than a hundredth as much as on the best-determined direction)...
pub const RELATIVE_SINGULAR_VALUE: f64 = 1e-2;
/// ...or below 1.96: its 95% half-width exceeds one unit of the internal variables (a factor e
/// either way for a log parameter, its whole start for a linear one).
pub const ABSOLUTE_SINGULAR_VALUE: f64 = Z95;
/// Two parameters this correlated are determined only in combination.
pub const CORRELATION: f64 = 0.99;
/// A parameter takes part in an undetermined direction when its component is at least this.
const COMPONENT: f64 = 0.3;
/// The normal quantile of a two-sided 95% interval.
const Z95: f64 = 1.959963984540054;

/// The uncertainty and identifiability of the parameters at an optimum.
#[derive(Debug, Clone)]
pub struct Statistics {
    /// The sum of the squared weighted residuals.
    pub chi2: f64,
    /// Data points minus parameters.
    pub dof: usize,
    /// In the parameters' own units.
    pub std_error: Vec<f64>,
    /// Symmetric in the internal variable: estimate +- 1.96 se for a linear parameter, a
    /// multiplicative interval for a log one.
    pub ci95: Vec<(f64, f64)>,
    /// The parameters' correlation matrix, in the file's order.
    pub correlation: Vec<Vec<f64>>,
    /// Of the Jacobian of the residuals over sigma in the internal variables, largest first.
    pub singular_values: Vec<f64>,
    /// Paths, or combinations of them, the data cannot determine.
    pub unidentifiable: Vec<String>,
    /// The standard errors in the internal variables.
    pub internal_std_error: Vec<f64>,
}

impl Statistics {
    /// The statistics of `file`'s fit at the method's outcome `o` (its Jacobian and residuals).
    pub fn at(file: &FitFile, o: &Outcome) -> Statistics {
        let n = file.parameters.len();
        let points: usize = file.experiments.iter().map(|e| e.t.len()).sum();
        let dof = points.saturating_sub(n);
        if o.jacobian.rows == 0 {
            return Statistics {
                chi2: o.sum_of_squares,
                dof,
                std_error: vec![f64::NAN; n],
                ci95: vec![(f64::NAN, f64::NAN); n],
                correlation: vec![vec![f64::NAN; n]; n],
                singular_values: Vec::new(),
                unidentifiable: Vec::new(),
                internal_std_error: vec![f64::NAN; n],
            };
        }
        let (s, v) = svd(&o.jacobian);
        // (J^T J)^-1 = V S^-2 V^T: infinite along a direction of zero singular value.
        let cov = |i: usize, j: usize| -> f64 { (0..n).map(|k| v.get(i, k) * v.get(j, k) / (s[k] * s[k])).sum() };
        let internal_std_error: Vec<f64> = (0..n).map(|i| cov(i, i).sqrt()).collect();
        let correlation = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| if i == j { 1.0 } else { cov(i, j) / (internal_std_error[i] * internal_std_error[j]) })
                    .collect()
            })
            .collect::<Vec<Vec<f64>>>();
        let p = &file.parameters;
        let std_error = (0..n).map(|i| internal_std_error[i] * p[i].derivative(o.x[i])).collect();
        let ci95 = (0..n)
            .map(|i| {
                let half = Z95 * internal_std_error[i];
                let (a, b) = (p[i].value(o.x[i] - half), p[i].value(o.x[i] + half));
                if p[i].scale == Scale::Log && !half.is_finite() {
                    (0.0, f64::INFINITY)
                } else {
                    (a, b)
                }
            })
            .collect();
        let largest = s.first().copied().unwrap_or(0.0);
        let mut unidentifiable = Vec::new();
        for (k, &value) in s.iter().enumerate() {
            if value >= RELATIVE_SINGULAR_VALUE * largest && value >= ABSOLUTE_SINGULAR_VALUE {
                continue;
            }
            let mut parts: Vec<(f64, &str)> =
                (0..n).map(|i| (v.get(i, k), p[i].path.as_str())).filter(|(c, _)| c.abs() >= COMPONENT).collect();
            parts.sort_by(|a, b| b.0.abs().total_cmp(&a.0.abs()));
            let name = match parts.as_slice() {
                [(_, path)] => path.to_string(),
                _ => {
                    let sign = parts[0].0.signum();
                    let terms: Vec<String> = parts.iter().map(|(c, path)| format!("{:+.2} {path}", sign * c)).collect();
                    format!("the combination {}", terms.join(" "))
                }
            };
            unidentifiable.push(name);
        }
        for i in 0..n {
            for j in i + 1..n {
                let c: f64 = correlation[i][j];
                if c.abs() > CORRELATION {
                    unidentifiable.push(format!("{} and {} (correlation {c:.4})", p[i].path, p[j].path));
                }
            }
        }
        Statistics {
            chi2: o.sum_of_squares,
            dof,
            std_error,
            ci95,
            correlation,
            singular_values: s,
            unidentifiable,
            internal_std_error,
        }
    }
}
