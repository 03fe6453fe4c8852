//! The complementary error function to full relative accuracy, for the image series.

use super::*;

/// Complementary error function with relative error below about `1e-15`
/// wherever the result is a normal number (std has none).
///
/// Regions, all without borrowed coefficient tables:
/// * `|x| < 0.5`: `1 - erf(x)` with the Maclaurin series of `erf`
///   (`erfc >= 0.47` there, so the subtraction costs nothing);
/// * `0.5 <= x < 4`: the trapezoidal rule with step `h = 1/2` applied to
///   `erfc(x) = (2x/pi) exp(-x^2) integral_0^inf exp(-u^2)/(x^2+u^2) du`, plus
///   the correction for the integrand's pole at `u = i x`,
///   `2 / (1 - exp(2 pi x / h))` (Chiarella & Reichel 1968); the rule's
///   error is of order `exp(-pi^2 / h^2) ~ 7e-18`;
/// * `x >= 4`: the Laplace continued fraction, 30 levels (converged to
///   rounding from `x = 4` on);
/// * `x < 0`: `2 - erfc(-x)`.
pub fn erfc(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x < 0.0 {
        return 2.0 - erfc(-x);
    }
    if x < 0.5 {
        1.0 - erf_maclaurin(x)
    } else if x < 4.0 {
        erfc_trapezoidal(x)
    } else {
        erfc_continued_fraction(x)
    }
}

/// `erf(x) = (2/sqrt(pi)) sum_n (-1)^n x^(2n+1) / (n! (2n+1))`, for `|x| < 0.5`
/// (terms fall by at least `x^2 < 1/4` each, with no damaging cancellation).
fn erf_maclaurin(x: f64) -> f64 {
    let x2 = x * x;
    let mut power = x;
    let mut sum = x;
    for n in 1..60 {
        let n = f64::from(n);
        power *= -x2 / n;
        let term = power / (2.0 * n + 1.0);
        sum += term;
        if term.abs() <= 1e-17 * sum.abs() {
            break;
        }
    }
    FRAC_2_SQRT_PI * sum
}

/// Step of the trapezoidal rule in [`erfc`]; its error is `~exp(-pi^2/h^2)`.
const TRAPEZOID_STEP: f64 = 0.5;

fn erfc_trapezoidal(x: f64) -> f64 {
    let h = TRAPEZOID_STEP;
    let x2 = x * x;
    let mut sum = 0.5 / x2;
    for n in 1..40 {
        let u = f64::from(n) * h;
        let weight = (-u * u).exp();
        sum += weight / (x2 + u * u);
        if weight < 1e-20 {
            break;
        }
    }
    let rule = exp_minus_square(x) * 2.0 * h * x / PI * sum;
    // Pole of exp(-u^2)/(x^2+u^2) at u = i x; the term is negative.
    let pole = 2.0 / (1.0 - (2.0 * PI * x / h).exp());
    rule + pole
}

/// `erfc(x) = exp(-x^2)/sqrt(pi) / (x + (1/2)/(x + 1/(x + (3/2)/(x + ...))))`,
/// evaluated bottom-up with a fixed depth.
fn erfc_continued_fraction(x: f64) -> f64 {
    if x > 27.0 {
        // erfc(27) < 1e-318, a subnormal with almost no significant bits.
        return 0.0;
    }
    let mut f = x;
    for k in (1..=30).rev() {
        f = x + 0.5 * f64::from(k) / f;
    }
    exp_minus_square(x) * FRAC_1_SQRT_PI / f
}

/// `exp(-x^2)` without the error of rounding `x^2` first (which would cost
/// `x^2` ulps, 600 at `x = 25`): `x = hi + lo` with `hi` on a 1/16 grid, so
/// `hi^2` is exact and `x^2 - hi^2 = lo (x + hi)` is small and accurate.
pub(super) fn exp_minus_square(x: f64) -> f64 {
    let hi = (x * 16.0).trunc() / 16.0;
    let rest = (x - hi) * (x + hi);
    (-hi * hi).exp() * (-rest).exp()
}
