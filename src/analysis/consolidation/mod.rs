//! Classical consolidation series: the exact solution of linear diffusion
//! `phi_t = D phi_ZZ` on `0 < Z < 1` with `phi(0, t) = phi_star` (drained,
//! bathed end), `phi_Z(1, t) = 0` (sealed end) and `phi(Z, 0) = 0`.
//!
//! It is the linear limit of the poroelastic tendon model, so it verifies the
//! integrator to machine precision. Two exact forms are used, each where it
//! converges fast and keeps its accuracy:
//!
//! * the Fourier (eigenmode) series for late times, where `1 - phi/phi_star`
//!   is what matters and the modes decay quickly;
//! * the short-time image (erfc) series for early times, where the front has
//!   not reached `Z = 1` and `phi` can be tiny: the image sum keeps *relative*
//!   accuracy there, while `1 - sum of modes` would cancel.
//!
//! Bad input (`t < 0`, `diffusivity <= 0`, `Z` outside `[0, 1]`, NaN) gives NaN:
//! these are pointwise evaluators of a formula, used in tight loops.

use std::f64::consts::{FRAC_2_SQRT_PI, PI};

/// Dimensionless time `D t` below which the image series is used.
///
/// At `D t = 1/pi` both forms need the same few terms for a tail below
/// `TAIL_TOL`: the images decay like `exp(-k^2 / (D t))`, about 4 terms,
/// and the modes like `exp(-((2n+1) pi / 2)^2 D t)`, about 4 modes. There
/// `phi(1, t)/phi_star` is about 0.42, so neither form loses accuracy to
/// cancellation: `phi` is not small for the modes, and `1 - phi` is not small
/// for the images.
pub const IMAGE_SERIES_BELOW: f64 = 1.0 / PI;

/// Truncation target for either series, relative to `phi_star` (relative to
/// the sum for the flux, and for the image form of `phi`, which can be tiny).
const TAIL_TOL: f64 = 1e-17;

/// Safety caps on the number of terms; never reached for valid input
/// (about 4-20 terms are needed), they only guard against an endless loop.
const MAX_MODES: u32 = 10_000;
const MAX_IMAGES: u32 = 10_000;

/// `1/sqrt(pi)`.
const FRAC_1_SQRT_PI: f64 = FRAC_2_SQRT_PI / 2.0;

/// Porosity (or fluid content) `phi(Z, t)` of the classical consolidation
/// problem, accurate to a few ulps of `phi_star` for all `t >= 0` and
/// `Z` in `[0, 1]`. Ahead of the diffusion front, where `phi` is tiny, it is
/// also accurate relative to `phi` itself, up to the problem's own conditioning
/// (`~ Z^2 / (D t)` ulps, from rounding the inputs).
///
/// At `t = 0` the solution is the initial state `0`, except at `Z = 0` where
/// the boundary value `phi_star` is returned.
pub fn consolidation_phi(z: f64, t: f64, diffusivity: f64, phi_star: f64) -> f64 {
    let Some(tau) = dimensionless_time(t, diffusivity) else {
        return f64::NAN;
    };
    if !(0.0..=1.0).contains(&z) {
        return f64::NAN;
    }
    if tau == 0.0 {
        return if z == 0.0 { phi_star } else { 0.0 };
    }
    let u = if tau < IMAGE_SERIES_BELOW { phi_images(z, tau) } else { phi_modes(z, tau) };
    phi_star * u
}

/// Fluid volume flux into the tendon through the bathed end,
/// `-D phi_Z(0, t)`, positive while the tendon swells.
///
/// It is infinite at `t = 0` (the boundary jump), and decays like
/// `2 D phi_star exp(-pi^2 D t / 4)`; being relative, its accuracy at late
/// times is that exponential's conditioning, `~ pi^2 D t / 4` ulps.
pub fn consolidation_flux_in(t: f64, diffusivity: f64, phi_star: f64) -> f64 {
    let Some(tau) = dimensionless_time(t, diffusivity) else {
        return f64::NAN;
    };
    if tau == 0.0 {
        return phi_star * f64::INFINITY;
    }
    let g = if tau < IMAGE_SERIES_BELOW { flux_images(tau) } else { flux_modes(tau) };
    diffusivity * phi_star * g
}

/// Fluid volume taken up, `integral_0^1 phi dZ`; its time derivative is
/// [`consolidation_flux_in`] and it tends to `phi_star`.
pub fn consolidation_volume(t: f64, diffusivity: f64, phi_star: f64) -> f64 {
    let Some(tau) = dimensionless_time(t, diffusivity) else {
        return f64::NAN;
    };
    if tau == 0.0 {
        return 0.0;
    }
    let v = if tau < IMAGE_SERIES_BELOW { volume_images(tau) } else { volume_modes(tau) };
    phi_star * v
}

/// Porosity `phi(Z, t)` of linear diffusion `phi_t = D phi_ZZ` with a constant inflow `q` through
/// `Z = 0` (`-D phi_Z(0, t) = q`, an extension ramp u = q t under displacement control), a sealed
/// end `phi_Z(1, t) = 0` and `phi(Z, 0) = 0`:
///
/// `phi = q t + (q/D) [(1 - Z)^2/2 - 1/6 - 2 sum_{n >= 1} cos(n pi Z) exp(-n^2 pi^2 D t) / (n pi)^2]`
///
/// (the uniform rise, the steady parabola of mean zero that carries the flux, and its cosine series
/// decaying from the initial state). Its integral over Z is `q t` exactly. Accurate to a few ulps of
/// `q/D` for `D t >= 1e-6` (the terms fall like `exp(-n^2 pi^2 D t)`, a few thousand at most); NaN
/// for bad input.
pub fn constant_flux_phi(z: f64, t: f64, diffusivity: f64, q: f64) -> f64 {
    let Some(tau) = dimensionless_time(t, diffusivity) else {
        return f64::NAN;
    };
    if !(0.0..=1.0).contains(&z) {
        return f64::NAN;
    }
    if tau == 0.0 {
        return 0.0;
    }
    let mut sum = 0.0;
    for n in 1..=MAX_MODES {
        let lambda = f64::from(n) * PI;
        let decay = (-lambda * lambda * tau).exp();
        sum += (lambda * z).cos() * decay / (lambda * lambda);
        // The rest of the tail is below this term's envelope times the geometric factor.
        let tail = decay / (lambda * lambda) / (1.0 - (-2.0 * PI * PI * f64::from(n + 1) * tau).exp());
        if tail < TAIL_TOL {
            break;
        }
    }
    let shape = 0.5 * (1.0 - z) * (1.0 - z) - 1.0 / 6.0 - 2.0 * sum;
    q * t + q / diffusivity * shape
}

/// `D t`, or `None` when the input is outside the problem's domain.
fn dimensionless_time(t: f64, diffusivity: f64) -> Option<f64> {
    // Written so that NaN fails every test.
    let valid_time = t >= 0.0;
    let valid_diffusivity = diffusivity > 0.0 && diffusivity.is_finite();
    (valid_time && valid_diffusivity).then_some(diffusivity * t)
}

/// Sum over modes `n = 0, 1, ...` with `k = 2n+1`, `lambda = k pi / 2` of
/// `term(k, lambda) * exp(-lambda^2 tau)`, where `|term(k, .)| <= envelope(k)`
/// and the envelope does not increase with `k`.
///
/// Stops once the whole remaining tail is provably below
/// `TAIL_TOL * (floor + |sum|)`: since `lambda_{N+m}^2 - lambda_N^2 >= m * 2 pi^2 (N+1)`,
/// the tail from mode `N` is at most
/// `envelope(k_N) exp(-lambda_N^2 tau) / (1 - exp(-2 pi^2 (N+1) tau))`.
fn sum_modes(tau: f64, floor: f64, term: impl Fn(f64, f64) -> f64, envelope: impl Fn(f64) -> f64) -> f64 {
    let mut sum: f64 = 0.0;
    for n in 0..MAX_MODES {
        let k = f64::from(2 * n + 1);
        let lambda = k * PI / 2.0;
        sum += term(k, lambda) * (-lambda * lambda * tau).exp();
        let next = f64::from(n + 1);
        let next_k = k + 2.0;
        let next_lambda = next_k * PI / 2.0;
        let ratio = (-2.0 * PI * PI * (next + 1.0) * tau).exp();
        let tail = envelope(next_k) * (-next_lambda * next_lambda * tau).exp() / (1.0 - ratio);
        if tail <= TAIL_TOL * (floor + sum.abs()) {
            break;
        }
    }
    sum
}

/// `phi / phi_star` from the eigenmodes `sin(lambda Z) exp(-lambda^2 tau)`.
fn phi_modes(z: f64, tau: f64) -> f64 {
    let coefficient = |k: f64| 4.0 / (k * PI);
    1.0 - sum_modes(tau, 1.0, |k, lambda| coefficient(k) * (lambda * z).sin(), coefficient)
}

/// `-phi_Z(0) / phi_star`: each mode contributes `(4 / (k pi)) lambda = 2`.
fn flux_modes(tau: f64) -> f64 {
    2.0 * sum_modes(tau, 0.0, |_, _| 1.0, |_| 1.0)
}

/// `integral phi dZ / phi_star`: each mode integrates to `8 / (k pi)^2`.
fn volume_modes(tau: f64) -> f64 {
    let coefficient = |k: f64| 8.0 / (k * k * PI * PI);
    1.0 - sum_modes(tau, 1.0, |k, _| coefficient(k), coefficient)
}

/// `phi / phi_star` from the images of the half-space solution `erfc(Z / (2 sqrt(tau)))`
/// mirrored in the sealed end (even) and the bathed end (odd):
/// `sum_k (-1)^k [erfc((2k + Z)/s) + erfc((2k + 2 - Z)/s)]`, `s = 2 sqrt(tau)`.
///
/// The bracketed terms decrease with `k` and alternate in sign, so the
/// remainder is below the first omitted term; we stop once that is below
/// `TAIL_TOL` relative to the partial sum.
fn phi_images(z: f64, tau: f64) -> f64 {
    let s = 2.0 * tau.sqrt();
    let mut sum: f64 = 0.0;
    let mut sign = 1.0;
    for k in 0..MAX_IMAGES {
        let a = 2.0 * f64::from(k);
        let pair = erfc((a + z) / s) + erfc((a + 2.0 - z) / s);
        if pair <= TAIL_TOL * sum.abs() {
            break;
        }
        sum += sign * pair;
        sign = -sign;
    }
    sum
}

/// `-phi_Z(0) / phi_star` from the images:
/// `(1 / sqrt(pi tau)) [1 + 2 sum_{m>=1} (-1)^m exp(-m^2 / tau)]`
/// (alternating, decreasing: stop at the first negligible term).
fn flux_images(tau: f64) -> f64 {
    let mut sum = 1.0;
    let mut sign = -1.0;
    for m in 1..MAX_IMAGES {
        let m = f64::from(m);
        let term = 2.0 * (-m * m / tau).exp();
        if term <= TAIL_TOL * sum {
            break;
        }
        sum += sign * term;
        sign = -sign;
    }
    FRAC_1_SQRT_PI / tau.sqrt() * sum
}

/// `integral phi dZ / phi_star` from the images:
/// `2 sqrt(tau) [1/sqrt(pi) + 2 sum_{m>=1} (-1)^m ierfc(m / sqrt(tau))]`,
/// with `ierfc(x) = exp(-x^2)/sqrt(pi) - x erfc(x)` the integrated erfc.
fn volume_images(tau: f64) -> f64 {
    let root = tau.sqrt();
    let mut sum = FRAC_1_SQRT_PI;
    let mut sign = -1.0;
    for m in 1..MAX_IMAGES {
        let x = f64::from(m) / root;
        let term = 2.0 * (exp_minus_square(x) * FRAC_1_SQRT_PI - x * erfc(x));
        if term <= TAIL_TOL * sum {
            break;
        }
        sum += sign * term;
        sign = -sign;
    }
    2.0 * root * sum
}

mod erfc;
#[cfg(test)]
mod tests;

pub use erfc::erfc;
use erfc::exp_minus_square;
