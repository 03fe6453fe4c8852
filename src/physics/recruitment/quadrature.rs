//! Gauss-Legendre quadrature of the population integrals on panels graded geometrically toward
//! lambda_c = 1.
//!
//! In x = lambda_c - 1 the integrands F(x)/(1+x)^2 and F(x) are smooth but for x = 0, where F may
//! behave as x^k with k not an integer (Weibull, gamma) or vanish faster than any power
//! (log-normal). On a panel [q e, e] that point lies at the same relative distance whatever e is, so
//! a fixed Gauss rule converges geometrically on every panel (error about rho^-2n with rho = 3.4 for
//! q = 0.3, n = 20: below 1e-20). The panels go down until the part left below them is under 1e-300
//! (F <= 1 bounds it), the distribution's kinks are panel ends too, and the cumulative integrals at
//! the panel ends are summed once, from the bottom up; an evaluation at y adds one Gauss rule on the
//! partial panel below y. The integral is then a smooth function of y but for round-off, so the
//! law's slope is the derivative of its stress to round-off.

use std::sync::OnceLock;

/// Points of the Gauss rule on every panel.
const POINTS: usize = 20;

/// Nodes and weights of the POINTS-point Gauss-Legendre rule on [-1, 1] (Newton on P_n from the
/// Chebyshev guesses, to round-off).
pub(super) fn rule() -> &'static [(f64, f64); POINTS] {
    static RULE: OnceLock<[(f64, f64); POINTS]> = OnceLock::new();
    RULE.get_or_init(|| {
        let n = POINTS;
        let mut rule = [(0.0, 0.0); POINTS];
        for (i, slot) in rule.iter_mut().enumerate() {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                // P_n(x) and P_n'(x) by the three-term recurrence.
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let step = p1 / dp;
                x -= step;
                if step.abs() < 1e-17 {
                    break;
                }
            }
            *slot = (x, 2.0 / ((1.0 - x * x) * dp * dp));
        }
        rule
    })
}

/// int_a^b F(x)/(1+x)^2 dx and int_a^b F(x) dx by one Gauss rule.
fn panel(cdf: &dyn Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
    let (mut h, mut k) = (0.0, 0.0);
    for &(t, w) in rule() {
        let x = mid + half * t;
        let f = w * cdf(x);
        let lambda = 1.0 + x;
        h += f / (lambda * lambda);
        k += f;
    }
    (half * h, half * k)
}

/// The panel ends and the cumulative integrals H(e) = int_0^e F/(1+x)^2 and K(e) = int_0^e F there.
#[derive(Debug, Clone)]
pub(super) struct Panels {
    /// 0 = edges[0] < edges[1] < ... < edges[last] = x_top.
    edges: Vec<f64>,
    h: Vec<f64>,
    k: Vec<f64>,
}

impl Panels {
    /// Panels of ratio `ratio` in (0, 1) from x_top down, split at `kinks`.
    pub(super) fn new(cdf: &dyn Fn(f64) -> f64, x_top: f64, kinks: &[f64], ratio: f64) -> Self {
        let mut edges = vec![x_top];
        let mut e = x_top;
        // Below e the integrals are at most e F(e): stop once that is negligible in any sum.
        while e > 1e-300 && e * cdf(e) > 1e-300 {
            e *= ratio;
            edges.push(e);
        }
        edges.extend(kinks.iter().copied().filter(|&x| x > 0.0 && x < x_top));
        edges.push(0.0);
        edges.sort_by(f64::total_cmp);
        edges.dedup();
        let (mut h, mut k) = (vec![0.0], vec![0.0]);
        for pair in edges.windows(2) {
            let (dh, dk) = panel(cdf, pair[0], pair[1]);
            h.push(h[h.len() - 1] + dh);
            k.push(k[k.len() - 1] + dk);
        }
        Self { edges, h, k }
    }

    /// (H(y), K(y)) for 0 <= y <= x_top.
    pub(super) fn integrals(&self, cdf: &dyn Fn(f64) -> f64, y: f64) -> (f64, f64) {
        let i = self.edges.partition_point(|&e| e <= y).clamp(1, self.edges.len()) - 1;
        let (dh, dk) = panel(cdf, self.edges[i], y);
        (self.h[i] + dh, self.k[i] + dk)
    }

    pub(super) fn x_top(&self) -> f64 {
        self.edges[self.edges.len() - 1]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rule_integrates_polynomials_of_degree_2n_minus_1_exactly() {
        for d in 0..2 * POINTS {
            let q: f64 = rule().iter().map(|&(x, w)| w * x.powi(d as i32)).sum();
            let exact = if d % 2 == 0 { 2.0 / (d as f64 + 1.0) } else { 0.0 };
            assert!((q - exact).abs() < 2e-15, "degree {d}: {q} vs {exact}");
        }
    }

    /// F = (x/X)^k with k not an integer, singular at x = 0 like Weibull and gamma: K has the closed
    /// form y^(k+1)/((k+1) X^k) and H the series sum (-1)^n (n+1) y^(n+k+1)/((n+k+1) X^k) for y < 1.
    #[test]
    fn graded_panels_resolve_a_power_law_onset_to_round_off() {
        for k in [0.5, 1.0, 1.37, 2.5] {
            let x_top = 0.2;
            let cdf = move |x: f64| (x / x_top).powf(k);
            let panels = Panels::new(&cdf, x_top, &[], 0.3);
            for y in [1e-9, 1e-4, 0.013, 0.1, 0.2] {
                let (h, kk) = panels.integrals(&cdf, y);
                let exact_k = y.powf(k + 1.0) / ((k + 1.0) * x_top.powf(k));
                let mut exact_h = 0.0;
                for n in 0..200 {
                    let sign = if n % 2 == 0 { 1.0 } else { -1.0 };
                    exact_h += sign * (n as f64 + 1.0) * y.powf(n as f64 + k + 1.0) / (n as f64 + k + 1.0);
                }
                exact_h /= x_top.powf(k);
                assert!((kk - exact_k).abs() <= 1e-14 * exact_k, "k={k} y={y}: K {kk} vs {exact_k}");
                assert!((h - exact_h).abs() <= 1e-14 * exact_h, "k={k} y={y}: H {h} vs {exact_h}");
            }
        }
    }
}
