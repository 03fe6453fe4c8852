//! The broken population when the failure strain is distributed (G, independent of the critical
//! stretch): a point that has reached J_max = 1 + phi_max has lost, of the fibrils with critical
//! stretch 1 + u, the fraction G(e(u)) with e(u) = (phi_max - u)/(1 + u), their strain at J_max.
//!
//! The broken measure dB = G(e(u)) dF(u) lives on [0, U], U = (phi_max - e_0)/(1 + e_0) (e_0 where G
//! starts; at most the critical stretch's x_top), and the law needs its moments
//!
//!   m0 = int dB,  m1 = int dB/(1 + u),  mu = int u dB,  me = int e(u) dB,
//!
//! up to y (a frozen point compressed below U) or in full, and on the envelope the slope term
//! D = int (e + kappa u) g(e(u)) f(u)/(1 + u) du (g, f the densities; G has no atom, so the ends of
//! [0, U] add nothing): ds_env/dJ = ds/dJ + ds/dJ_max, the second term -c_f D.
//!
//! The moments are Kronrod sums on panels that start at F's kinks and G's (mapped to u), then
//! adaptively: the panel of largest error estimate (Kronrod 15 against its Gauss 7) is halved until
//! the estimates sum to 1e-13 of the totals. Unlike the fixed panels of the undamaged law
//! ([`super::super::quadrature`]) the panels depend on J_max (the integrand does), so the envelope is
//! a smooth function of J only to the quadrature's error, some (200 x 1e-13)^1.5 ~ 1e-16 of the
//! moments (the tests check the slopes against finite differences of the stresses). A singular density
//! at an end (F or G as x^k, k < 1) costs halvings toward it, bounded by `MAX_PANELS`. A frozen
//! point keeps the cumulative moments at its panel ends ([`Table`], built once when it freezes); an
//! evaluation adds one Kronrod rule on the partial panel.

use super::super::{CriticalStretch, Population};
use std::sync::Arc;

/// A bound on the panels of one evaluation (a density singular as x^-0.4 at an end costs some 100
/// halvings; only a density near x^-1 would reach it, and lose digits there).
const MAX_PANELS: usize = 1000;

/// The Gauss-Kronrod 7-15 pair on [-1, 1] (Piessens et al., QUADPACK): the nodes >= 0 from the
/// outside in, the odd ones the Gauss nodes.
const KRONROD_NODES: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
const KRONROD_WEIGHTS: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
const GAUSS_WEIGHTS: [f64; 4] =
    [0.129_484_966_168_869_7, 0.279_705_391_489_276_7, 0.381_830_050_505_118_9, 0.417_959_183_673_469_4];

/// The distribution of failure strain G, in e itself.
#[derive(Debug, Clone)]
pub(super) struct Distributed {
    law: Arc<dyn CriticalStretch>,
    /// Where G starts (e_0) and its kinks, with the end of a bounded support.
    pub(super) onset: f64,
    kinks: Vec<f64>,
}

/// The cumulative moments (m0, m1, mu, me) at a frozen point's panel ends.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    edges: Vec<f64>,
    moments: Vec<[f64; 4]>,
}

impl Distributed {
    pub(super) fn new(law: Arc<dyn CriticalStretch>) -> Self {
        let mut kinks = law.kinks();
        kinks.extend([law.x_max()].into_iter().filter(|x| x.is_finite()));
        Self { onset: law.x_min(), kinks, law }
    }

    pub(super) fn law(&self) -> &dyn CriticalStretch {
        self.law.as_ref()
    }

    /// The integrands at u for a point with J_max = 1 + phi_max: [dB, dB/(1 + u), u dB, e dB, the
    /// slope term], per du.
    fn integrand(&self, population: &Population, phi_max: f64, kappa: f64, u: f64) -> [f64; 5] {
        let e = (phi_max - u) / (1.0 + u);
        let f = population.distribution.density(u);
        let w = self.law.cdf(e) * f;
        let lambda = 1.0 + u;
        let slope = if e > self.onset { (e + kappa * u) * self.law.density(e) * f / lambda } else { 0.0 };
        [w, w / lambda, w * u, w * e, slope]
    }

    /// The sums on [a, b] by the 15-point Kronrod rule and by its embedded 7-point Gauss rule.
    fn panel(&self, population: &Population, phi_max: f64, kappa: f64, a: f64, b: f64) -> ([f64; 5], [f64; 5]) {
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        let (mut kronrod, mut gauss) = ([0.0; 5], [0.0; 5]);
        for (k, (&t, &w)) in KRONROD_NODES.iter().zip(&KRONROD_WEIGHTS).enumerate() {
            for sign in if t == 0.0 { [1.0].as_slice() } else { [1.0, -1.0].as_slice() } {
                let v = self.integrand(population, phi_max, kappa, mid + sign * half * t);
                for c in 0..5 {
                    kronrod[c] += w * v[c];
                    if k % 2 == 1 {
                        gauss[c] += GAUSS_WEIGHTS[k / 2] * v[c];
                    }
                }
            }
        }
        (kronrod.map(|s| half * s), gauss.map(|s| half * s))
    }

    /// The panels of [0, top] and their sums (module documentation): from the kinks, the panel of
    /// largest estimated error halved until the estimates sum to 1e-13 of the totals (the
    /// 15-point sums are then exact to round-off: their error is some (200 x 1e-13)^1.5) or there are `MAX_PANELS`.
    fn panels(&self, population: &Population, phi_max: f64, kappa: f64, top: f64) -> Vec<(f64, f64, [f64; 5])> {
        let u_of = |e: f64| (phi_max - e) / (1.0 + e);
        let mut ends = vec![0.0, top];
        ends.extend(population.kinks.iter().copied());
        ends.extend(self.kinks.iter().map(|&e| u_of(e)));
        ends.retain(|&u| (0.0..=top).contains(&u));
        ends.sort_by(f64::total_cmp);
        ends.dedup();
        let split = |a: f64, b: f64| {
            let (k, g) = self.panel(population, phi_max, kappa, a, b);
            (a, b, k, std::array::from_fn::<f64, 5, _>(|c| (k[c] - g[c]).abs()))
        };
        let mut panels: Vec<(f64, f64, [f64; 5], [f64; 5])> = ends.windows(2).map(|w| split(w[0], w[1])).collect();
        while panels.len() < MAX_PANELS {
            let total: [f64; 5] = std::array::from_fn(|c| panels.iter().map(|p| p.2[c]).sum::<f64>().abs());
            let error = |p: &(f64, f64, [f64; 5], [f64; 5])| {
                (0..5).filter(|&c| total[c] > 0.0).map(|c| p.3[c] / total[c]).fold(0.0, f64::max)
            };
            let errors: Vec<f64> = panels.iter().map(error).collect();
            if errors.iter().sum::<f64>() <= 1e-13 {
                break;
            }
            let worst = (0..panels.len()).max_by(|&i, &j| errors[i].total_cmp(&errors[j])).expect("a panel");
            let (a, b, ..) = panels[worst];
            let m = 0.5 * (a + b);
            if m <= a || m >= b {
                break;
            }
            panels[worst] = split(a, m);
            panels.push(split(m, b));
        }
        panels.sort_by(|p, q| p.0.total_cmp(&q.0));
        panels.into_iter().map(|(a, b, k, _)| (a, b, k)).collect()
    }

    /// (m0, m1, mu, me, D) of the whole broken band [0, top] of a point at phi_max.
    pub(super) fn totals(&self, population: &Population, phi_max: f64, kappa: f64, top: f64) -> [f64; 5] {
        let mut sum = [0.0; 5];
        for (_, _, p) in self.panels(population, phi_max, kappa, top) {
            for (s, p) in sum.iter_mut().zip(p) {
                *s += p;
            }
        }
        sum
    }

    /// A frozen point's table on [0, top].
    pub(super) fn table(&self, population: &Population, phi_max: f64, top: f64) -> Table {
        let panels = self.panels(population, phi_max, 0.0, top);
        let mut edges = vec![0.0];
        let mut moments = vec![[0.0; 4]];
        for (_, b, p) in panels {
            let last = moments[moments.len() - 1];
            edges.push(b);
            moments.push([last[0] + p[0], last[1] + p[1], last[2] + p[2], last[3] + p[3]]);
        }
        Table { edges, moments }
    }

    /// (m0, m1, mu, me) up to y of a frozen point at phi_max with `table`.
    pub(super) fn up_to(&self, population: &Population, phi_max: f64, table: &Table, y: f64) -> [f64; 4] {
        let last = table.edges.len() - 1;
        if y <= 0.0 {
            return [0.0; 4];
        }
        if y >= table.edges[last] {
            return table.moments[last];
        }
        let i = table.edges.partition_point(|&e| e <= y).clamp(1, last) - 1;
        let (p, _) = self.panel(population, phi_max, 0.0, table.edges[i], y);
        let m = table.moments[i];
        [m[0] + p[0], m[1] + p[1], m[2] + p[2], m[3] + p[3]]
    }

    /// The total broken fraction m0 of a frozen point's table.
    pub(super) fn broken(table: &Table) -> f64 {
        table.moments[table.moments.len() - 1][0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_kronrod_and_gauss_rules_integrate_their_degrees_exactly() {
        for d in 0..=29 {
            let exact = if d % 2 == 0 { 2.0 / (d as f64 + 1.0) } else { 0.0 };
            let (mut k, mut g) = (0.0, 0.0);
            for (i, (&t, &w)) in KRONROD_NODES.iter().zip(&KRONROD_WEIGHTS).enumerate() {
                let v = if t == 0.0 {
                    if d == 0 {
                        1.0
                    } else {
                        0.0
                    }
                } else {
                    t.powi(d) + (-t).powi(d)
                };
                k += w * v;
                if i % 2 == 1 {
                    g += GAUSS_WEIGHTS[i / 2] * v;
                }
            }
            // Kronrod 15: degree 22 (23 for odd powers by symmetry); Gauss 7: degree 13.
            if d <= 23 {
                assert!((k - exact).abs() < 1e-15, "Kronrod, degree {d}: {k} vs {exact}");
            } else if d % 2 == 0 {
                assert!((k - exact).abs() > 1e-12, "Kronrod, degree {d}: exact beyond its degree?");
            }
            if d <= 13 {
                assert!((g - exact).abs() < 1e-15, "Gauss, degree {d}: {g} vs {exact}");
            } else if d % 2 == 0 {
                assert!((g - exact).abs() > 1e-10, "Gauss, degree {d}");
            }
        }
    }
}
