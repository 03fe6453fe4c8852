//! Critical stretch gamma-distributed above 1: lambda_c - 1 ~ Gamma(shape, scale - 1), on [1, inf) or
//! renormalised on [1, lambda_max]; F is the regularised incomplete gamma function P(shape, x/theta).
//! Also erfc (for the log-normal law) as Q(1/2, z^2).

use super::{CriticalStretch, Given, Invalid, Truncation};
use std::sync::Arc;

#[derive(Debug, Clone, Copy)]
pub struct Gamma {
    shape: f64,
    theta: f64,
    truncation: Truncation,
}

impl CriticalStretch for Gamma {
    fn cdf(&self, x: f64) -> f64 {
        self.truncation.cdf(x, |x| lower(self.shape, x / self.theta))
    }
    /// u^shape e^-u / (Gamma(shape) x) with u = x/theta.
    fn density(&self, x: f64) -> f64 {
        self.truncation.density(x, |x| prefactor(self.shape, x / self.theta) / x)
    }
    fn x_max(&self) -> f64 {
        self.truncation.x_max
    }
    fn log_width(&self) -> f64 {
        1.0 / self.shape.sqrt()
    }
}

pub(super) fn build(given: &Given) -> Result<Arc<dyn CriticalStretch>, Invalid> {
    let shape = given.need("shape", |v| (super::MIN_SHAPE..=super::MAX_SHAPE).contains(&v), super::SHAPE_RANGE)?;
    let theta = given.need_x("scale")?;
    let x_max = given.truncation()?;
    Ok(Arc::new(Gamma { shape, theta, truncation: Truncation::new(|x| lower(shape, x / theta), x_max) }))
}

/// ln Gamma(a) for a > 0 (Lanczos, g = 7, nine terms: about 1e-15 relative; reflection below 1/2).
fn ln_gamma(a: f64) -> f64 {
    const P: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if a < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * a).sin()).ln() - ln_gamma(1.0 - a);
    }
    let x = a - 1.0;
    let sum = P[1..].iter().enumerate().fold(P[0], |s, (i, &p)| s + p / (x + i as f64 + 1.0));
    let t = x + 7.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + sum.ln()
}

/// exp(-x) x^a / Gamma(a), the prefactor of both expansions.
fn prefactor(a: f64, x: f64) -> f64 {
    (a * x.ln() - x - ln_gamma(a)).exp()
}

/// P(a, x) by its series (x < a + 1), Q(a, x) by its continued fraction (modified Lentz) beyond:
/// each where it converges fast and without cancellation.
fn series(a: f64, x: f64) -> f64 {
    let (mut term, mut sum, mut ap) = (1.0 / a, 1.0 / a, a);
    for _ in 0..10_000 {
        ap += 1.0;
        term *= x / ap;
        sum += term;
        if term.abs() < sum.abs() * 1e-17 {
            break;
        }
    }
    sum * prefactor(a, x)
}

fn continued_fraction(a: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let mut b = x + 1.0 - a;
    let mut c = 1.0 / TINY;
    let mut d = 1.0 / b;
    let mut h = d;
    for i in 1..10_000 {
        let an = -(i as f64) * (i as f64 - a);
        b += 2.0;
        d = an * d + b;
        if d.abs() < TINY {
            d = TINY;
        }
        c = b + an / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let delta = d * c;
        h *= delta;
        if (delta - 1.0).abs() < 1e-17 {
            break;
        }
    }
    prefactor(a, x) * h
}

/// The regularised lower incomplete gamma function P(a, x).
fn lower(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        0.0
    } else if x < a + 1.0 {
        series(a, x)
    } else {
        1.0 - continued_fraction(a, x)
    }
}

/// erfc(z) = Q(1/2, z^2) for z >= 0, 1 + P(1/2, z^2) below.
pub(super) fn erfc(z: f64) -> f64 {
    let x = z * z;
    if z < 0.0 {
        1.0 + lower(0.5, x)
    } else if x == 0.0 {
        1.0
    } else if x < 1.5 {
        1.0 - series(0.5, x)
    } else {
        continued_fraction(0.5, x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn special_functions_match_closed_forms_and_tables() {
        for x in [1e-8f64, 0.01, 0.7, 1.9, 2.0, 5.0, 30.0] {
            let e: f64 = (-x).exp();
            // A few ulps: the prefactor exp(a ln x - x - ln Gamma(a)) carries ln Gamma's 3e-15.
            assert!((lower(1.0, x) + (-x).exp_m1()).abs() < 4e-15 * lower(1.0, x), "{x}");
            assert!((lower(2.0, x) - (1.0 - (1.0 + x) * e)).abs() < 1e-15, "{x}");
        }
        // P(2, x) for small x: x^2/2 - x^3/3 + x^4/8 - x^5/30 + ..., relative.
        let x = 1e-4;
        assert!(
            (lower(2.0, x) / (x * x / 2.0 - x * x * x / 3.0 + x.powi(4) / 8.0 - x.powi(5) / 30.0) - 1.0).abs() < 1e-14
        );
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-15);
        assert!((ln_gamma(10.0) - 362_880f64.ln()).abs() < 1e-14);
        assert!((ln_gamma(0.1) - 2.252_712_651_734_206).abs() < 1e-14);
        // erfc (Abramowitz & Stegun, table 7.1 and its asymptotic range, from mpmath).
        for (z, v) in [
            (0.0, 1.0),
            (0.5, 0.479_500_122_186_953_5),
            (1.0, 0.157_299_207_050_285_13),
            (3.0, 2.209_049_699_858_544e-5),
            (6.0, 2.151_973_671_249_891_3e-17),
            (-1.0, 1.842_700_792_949_715),
        ] {
            assert!((erfc(z) - v).abs() <= 4e-15 * v, "erfc({z}) = {} vs {v}", erfc(z));
        }
    }
}
