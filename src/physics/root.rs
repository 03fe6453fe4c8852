//! The crate's one scalar root finder: a bracketed Newton iteration safeguarded by bisection.
//!
//! Given a bracket [lo, hi] across which f rises through zero (f(lo) < 0 <= f(hi)), each step
//! evaluates f at the current point x, which becomes the new lo (f(x) < 0) or hi (otherwise), so the
//! bracket always holds the root. The next point is the Newton step x - f(x)/f'(x) if the slope is
//! positive and the step lands strictly inside the new bracket, and the bracket's midpoint otherwise:
//! across a kink (the FIB toe/taut switch, J = 1) or where Newton alone would overshoot (tanh from
//! beyond |x| = 1.09) the bisections take over, and near the root Newton converges quadratically.
//!
//! It stops at round-off:
//! - at an exact zero f(x) = 0 (that x);
//! - when the bracket is at most [`TOLERANCE`] times its larger end in width;
//! - after a Newton solve, when the step just taken is at most [`TOLERANCE`] times |x| (one-sided
//!   convergence leaves the far end of the bracket where it was, so the bracket alone would not
//!   say that Newton has converged).
//!
//! Without a derivative ([`bisection`]) every step is a bisection and only the bracket's width stops
//! it: it finds the least x with f(x) >= 0, to round-off (a zero of f does not stop it, so a flat
//! stretch of f = 0 yields its left end).
//!
//! The users: [`super::invert_stress_between`] (the stress inverse, the steady state and the muscle
//! end's boundary value under breaking), the face-flux condition of a prescribed inflow at the
//! muscle end (`discretisation`), and the fold of progressive breaking's envelope
//! ([`super::recruitment::Progressive::fold`]).

/// A relative width of 4 ulps: the stopping tolerance of the bracket and of the Newton step.
pub const TOLERANCE: f64 = 4.0 * f64::EPSILON;

/// Enough iterations for Newton with its safeguard; a bisection from any bracket of doubles
/// reaches round-off (or a bracket end at 0 reaches 0 itself) in fewer than 2,200 halvings.
const NEWTON_ITERATIONS: usize = 200;
const BISECTIONS: usize = 2200;

/// Where a search ended: the last point `x` and the final bracket [lo, hi], with f(lo) < 0 <= f(hi)
/// for the points evaluated (an end never evaluated is the caller's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Root {
    /// The root.
    pub x: f64,
    /// The bracket's lower end.
    pub lo: f64,
    /// The bracket's upper end.
    pub hi: f64,
}

/// The root in [lo, hi] of `f`, which returns (f(x), f'(x)), given f(lo) <= 0 <= f(hi) and f
/// increasing through zero there: Newton safeguarded by bisection, to round-off (module docs).
pub fn newton_bisection(f: impl FnMut(f64) -> (f64, f64), lo: f64, hi: f64) -> Root {
    search(f, lo, hi, true)
}

/// The least x in (lo, hi] with f(x) >= 0, given f(lo) < 0 <= f(hi), by bisection to round-off:
/// the returned `hi` (module docs).
pub fn bisection(mut f: impl FnMut(f64) -> f64, lo: f64, hi: f64) -> Root {
    search(|x| (f(x), f64::NAN), lo, hi, false)
}

fn search(mut f: impl FnMut(f64) -> (f64, f64), mut lo: f64, mut hi: f64, newton: bool) -> Root {
    // A bisection's bracket may already be round-off wide: nothing to do.
    if !newton && narrow(lo, hi) {
        return Root { x: hi, lo, hi };
    }
    let mut x = 0.5 * (lo + hi);
    for _ in 0..if newton { NEWTON_ITERATIONS } else { BISECTIONS } {
        let (value, slope) = f(x);
        if newton && value == 0.0 {
            return Root { x, lo, hi };
        }
        if value < 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let step = x - value / slope;
        let next = if newton && slope > 0.0 && step > lo && step < hi { step } else { 0.5 * (lo + hi) };
        let converged = newton && (next - x).abs() <= TOLERANCE * x.abs().max(f64::MIN_POSITIVE);
        if converged || narrow(lo, hi) {
            return Root { x: next, lo, hi };
        }
        x = next;
    }
    Root { x, lo, hi }
}

/// The bracket is at most [`TOLERANCE`] of its larger end wide.
fn narrow(lo: f64, hi: f64) -> bool {
    hi - lo <= TOLERANCE * hi.abs().max(lo.abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Within `ulps` units of round-off of `exact` (relative, or absolute near 0).
    fn within(x: f64, exact: f64, ulps: f64) -> bool {
        (x - exact).abs() <= ulps * f64::EPSILON * exact.abs().max(f64::MIN_POSITIVE)
    }

    /// Square roots: x^2 - a on [0, max(1, a)], for a across forty decades.
    #[test]
    fn square_roots_are_found_to_round_off() {
        for a in [1e-20f64, 2e-3, 0.5, 2.0, 3.0, 10.0, 12345.678, 1e20] {
            let root = newton_bisection(|x| (x * x - a, 2.0 * x), 0.0, a.max(1.0));
            assert!(within(root.x, a.sqrt(), 4.0), "sqrt({a}): {} vs {}", root.x, a.sqrt());
            assert!(root.lo <= root.x && root.x <= root.hi, "{root:?}");
        }
    }

    /// Cube roots of either sign: x^3 - a on a bracket of negative, mixed or positive ends.
    #[test]
    fn cube_roots_of_either_sign_are_found_to_round_off() {
        for a in [-1e9, -27.0, -0.001, 0.001, 8.0, 1e9] {
            let exact = f64::cbrt(a);
            for (lo, hi) in [(-2e3, 2e3), (exact - 1.0, exact + 0.5), (exact * 0.5 - 1e-3, exact * 1.5 + 1e-3)] {
                let (lo, hi) = (lo.min(hi), lo.max(hi));
                let root = newton_bisection(|x| (x * x * x - a, 3.0 * x * x), lo, hi);
                assert!(within(root.x, exact, 8.0), "cbrt({a}) in [{lo}, {hi}]: {} vs {exact}", root.x);
            }
        }
    }

    /// Newton alone diverges on tanh(x - c) from beyond |x - c| = 1.09; from the middle of wide
    /// brackets the bisections bring it in, and the root c is found to round-off.
    #[test]
    fn the_safeguard_holds_where_newton_alone_diverges() {
        for (c, lo, hi) in [(0.3, -8.0, 20.0), (-0.45, -30.0, 6.0), (1.5, 0.0, 40.0), (7.0, -100.0, 9.0)] {
            let root = newton_bisection(|x: f64| ((x - c).tanh(), 1.0 / (x - c).cosh().powi(2)), lo, hi);
            assert!((root.x - c).abs() <= 4.0 * f64::EPSILON * c.abs().max(1.0), "{} vs {c} in [{lo}, {hi}]", root.x);
        }
    }

    /// Across a kink (the slope jumps from 1 to 100 at x = 1) the root of the piecewise-linear
    /// f - target is found on either branch: 1 + target below the kink, 1 + target/100 above it.
    #[test]
    fn a_kinked_function_is_solved_on_either_branch() {
        let f = |x: f64| if x < 1.0 { (x - 1.0, 1.0) } else { (100.0 * (x - 1.0), 100.0) };
        for target in [-0.5, -1e-9, 0.0, 1e-9, 3.0] {
            let root = newton_bisection(|x| (f(x).0 - target, f(x).1), -5.0, 10.0);
            let exact = if target < 0.0 { 1.0 + target } else { 1.0 + target / 100.0 };
            assert!(within(root.x, exact, 4.0), "target {target}: {} vs {exact}", root.x);
        }
    }

    /// An exact zero ends a Newton solve at once.
    #[test]
    fn an_exact_zero_is_returned() {
        let mut calls = 0;
        let root = newton_bisection(
            |x| {
                calls += 1;
                (x - 0.5, 1.0)
            },
            0.0,
            1.0,
        );
        assert_eq!((root.x, calls), (0.5, 1));
    }

    /// Bisection finds the boundary of a predicate to round-off: the least x with x^2 >= 2 is
    /// sqrt(2) within the bracket's 4 ulps, and a flat stretch of zeros yields its left end.
    #[test]
    fn bisection_finds_the_least_nonnegative_point() {
        let root = bisection(|x| x * x - 2.0, 0.0, 4.0);
        let sqrt2 = std::f64::consts::SQRT_2;
        assert!(root.hi >= sqrt2 && root.hi * root.hi >= 2.0 && root.hi - root.lo <= TOLERANCE * root.hi);
        assert!(within(root.hi, sqrt2, 4.0), "{root:?}");
        // f = 0 on [0.25, 0.75]: the least point is 0.25, whatever the midpoints hit.
        let flat = bisection(|x: f64| if x < 0.25 { x - 0.25 } else { (x - 0.75).max(0.0) }, 0.0, 1.0);
        assert!(within(flat.hi, 0.25, 4.0) && flat.lo < 0.25, "{flat:?}");
        // A bracket already round-off wide is returned as it is, without an evaluation.
        let tight = bisection(|_| panic!("evaluated"), 1.0, 1.0 + f64::EPSILON);
        assert_eq!((tight.lo, tight.hi), (1.0, 1.0 + f64::EPSILON));
    }

    /// A root at 0 with a bracket end there: bisection halves its way down to 0 itself, past any
    /// relative tolerance (the bracket [0, hi] is never narrow relative to hi).
    #[test]
    fn bisection_reaches_a_root_at_zero() {
        let root = bisection(|x| x, -0.0, 1.0);
        assert_eq!(root.hi, 0.0);
        let root = bisection(|x| if x > 0.0 { 1.0 } else { -1.0 }, 0.0, 1.0);
        assert!(root.hi > 0.0 && root.hi < 1e-300, "{root:?}");
    }
}
