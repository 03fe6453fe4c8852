//! The law with history against closed forms (critical stretch uniform on [1, lambda_max]), finite
//! differences, and the undamaged law.

use super::super::{paper, DISTRIBUTIONS};
use super::*;
use crate::physics::recruitment::Recruitment;
use crate::physics::tests::central_difference;

const C_F: f64 = 0.64;
const E_M: f64 = 0.01;
const NU: f64 = 0.3;

fn progressive(distribution: Arc<dyn super::super::CriticalStretch>, kappa: f64, eps: f64) -> Arc<Progressive> {
    Arc::new(Progressive::new(
        C_F,
        NeoHookeanCoefficients::new(E_M, NU),
        Population::new(distribution, None),
        kappa,
        eps,
    ))
}

fn uniform(lambda_max: f64) -> Arc<dyn super::super::CriticalStretch> {
    let name = DISTRIBUTIONS.iter().find(|d| d.name == "uniform").unwrap().name;
    let r = Recruitment { distribution: name, values: vec![("lambda_max".into(), lambda_max)], rows: None };
    r.distribution(0.29).unwrap()
}

/// The matrix part 2 (1 - c_f) [C_1 (J - 1/J) + D_1 (J - 1)] and its slope, from docs/model.md (*The FIB law*).
fn matrix(j: f64) -> (f64, f64) {
    let (c1, d1) = (E_M / (4.0 * (1.0 + NU)), E_M / (6.0 * (1.0 - 2.0 * NU)));
    let w = 2.0 * (1.0 - C_F);
    (w * (c1 * (j - 1.0 / j) + d1 * (j - 1.0)), w * (c1 * (1.0 + 1.0 / (j * j)) + d1))
}

/// Uniform on [1, l]: the intact taut fibrils are lo <= lambda_c <= min(J, l), each carrying
/// J/lambda_c - 1, so s_f = c_f/(l - 1) [J ln(b/lo) - (b - lo)] with b = min(J, l).
fn uniform_fibrils(j: f64, lo: f64, l: f64) -> f64 {
    let (lo, b) = (lo.max(1.0), j.min(l));
    if b <= lo {
        return 0.0;
    }
    C_F / (l - 1.0) * (j * (b / lo).ln() - (b - lo))
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn frozen_and_envelope_laws_match_the_uniform_closed_forms() {
    let (l, eps) = (1.06, 0.02);
    let law = progressive(uniform(l), 0.0, eps);
    for phi_max in [0.01, 0.03, 0.05, 0.07, 0.09] {
        let lo = (1.0 + phi_max) / (1.0 + eps);
        let frozen = law.frozen(phi_max);
        for phi in [-0.01, 0.0, 0.005, 0.02, 0.031, 0.05, 0.065, 0.1] {
            let j = 1.0 + phi;
            let expected = uniform_fibrils(j, lo, l) + matrix(j).0;
            let (s, _) = law.stress_and_slope_in(phi, &frozen);
            // Both forms subtract terms of c_f/(l - 1) J ln(b/lo) ~ 0.3: 30 of their ulps.
            assert!(close(s, expected, 2e-15), "phi_max={phi_max} phi={phi}: {s} vs {expected}");
            let broken = law.components_in(phi, &frozen).broken;
            let expected_broken = ((lo - 1.0) / (l - 1.0)).clamp(0.0, 1.0);
            // (lo - 1 from lo loses 4 bits.)
            assert!(close(broken, expected_broken, 1e-14), "{broken} vs {expected_broken}");
        }
    }
    for phi in [0.0, 0.01, 0.02, 0.03, 0.05, 0.06, 0.07, 0.08, 0.09, 0.1] {
        let j = 1.0 + phi;
        let (s, _) = law.stress_and_slope_in(phi, &Mode::Envelope);
        let expected = uniform_fibrils(j, j / (1.0 + eps), l) + matrix(j).0;
        assert!(close(s, expected, 2e-15), "envelope phi={phi}: {s} vs {expected}");
        // On [1 + eps, l] the fibril part is linear: c_f J/(l - 1) [ln(1 + eps) - eps/(1 + eps)].
        if j > 1.0 + eps && j < l {
            let linear = C_F * j / (l - 1.0) * ((1.0 + eps).ln() - eps / (1.0 + eps));
            assert!(close(s - matrix(j).0, linear, 2e-15), "{s} {linear}");
        }
    }
    // The parts, in a tendon of stiffness a = 0.5: s_f and s_m scale with a, the strains e_f = s_f/a
    // and e_m = (1 - c_f) phi do not.
    let a = 0.5;
    let scaled =
        Progressive::new(C_F, NeoHookeanCoefficients::new(E_M, NU), Population::new(uniform(l), None), 0.0, eps)
            .with_stiffness(a);
    let frozen = scaled.frozen(0.05);
    for phi in [-0.01, 0.02, 0.04, 0.07] {
        let j = 1.0 + phi;
        for (mode, lo) in [(&frozen, 1.05 / (1.0 + eps)), (&Mode::Envelope, j / (1.0 + eps))] {
            let c = scaled.components_in(phi, mode);
            let (s_f, s_m) = (uniform_fibrils(j, lo, l), matrix(j).0);
            assert!(close(c.s_f, a * s_f, 1e-15) && close(c.e_f, s_f, 2e-15), "phi={phi}: {c:?} vs {s_f}");
            assert!(close(c.s_m, a * s_m, 1e-17), "phi={phi}: {} vs {}", c.s_m, a * s_m);
            assert!(close(c.e_m, (1.0 - C_F) * phi, 1e-17), "phi={phi}: {}", c.e_m);
        }
    }
}

/// The envelope's slope for uniform recruitment beyond lambda_max, c_f/(l - 1) [ln(l (1 + eps)/J) -
/// eps/(1 + eps)] + the matrix slope, and the first J where it vanishes (bisection on the closed form).
fn uniform_fold(l: f64, eps: f64) -> f64 {
    let slope = |j: f64| C_F / (l - 1.0) * ((l * (1.0 + eps) / j).ln() - eps / (1.0 + eps)) + matrix(j).1;
    let (mut a, mut b) = (l, l * (1.0 + eps));
    assert!(slope(a) > 0.0 && slope(b) < 0.0);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if slope(m) > 0.0 {
            a = m;
        } else {
            b = m;
        }
    }
    b - 1.0
}

#[test]
fn the_envelope_slope_and_its_fold_match_the_closed_form() {
    let (l, eps) = (1.06, 0.02);
    let law = progressive(uniform(l), 0.0, eps);
    for phi in [0.061, 0.065, 0.07, 0.075] {
        let j = 1.0 + phi;
        let expected = C_F / (l - 1.0) * ((l * (1.0 + eps) / j).ln() - eps / (1.0 + eps)) + matrix(j).1;
        let slope = law.stress_and_slope_in(phi, &Mode::Envelope).1;
        assert!(close(slope, expected, 1e-13), "phi={phi}: {slope} vs {expected}");
    }
    let fold = law.fold().expect("uniform recruitment with a small matrix softens beyond lambda_max");
    let expected = uniform_fold(l, eps);
    assert!(close(fold, expected, 1e-13), "{fold} vs {expected}");
    // As a stress law (what the scheme and the outputs call): the envelope's stress and slope, named
    // as the FIB model, softening at the fold; frozen, it never softens.
    let envelope = law.in_mode(Mode::Envelope);
    for phi in [0.04, 0.07] {
        let j = 1.0 + phi;
        let stress = uniform_fibrils(j, j / (1.0 + eps), l) + matrix(j).0;
        assert!(close(envelope.stress(phi), stress, 2e-15) && close(law.envelope_stress(phi), stress, 2e-15));
        // Below lambda_max the fibrils' part is linear in J (above), beyond it the closed form above.
        let top = if j < l { 1.0 + eps } else { l * (1.0 + eps) / j };
        let slope = C_F / (l - 1.0) * (top.ln() - eps / (1.0 + eps)) + matrix(j).1;
        assert!(close(envelope.dstress(phi), slope, 1e-13), "phi={phi}: {} vs {slope}", envelope.dstress(phi));
    }
    assert_eq!((envelope.name(), envelope.softens_at()), ("FIB", Some(fold)));
    let parts = envelope.components(0.04).expect("fibril parts");
    assert!(close(parts.s_f, uniform_fibrils(1.04, 1.04 / (1.0 + eps), l), 2e-15), "{parts:?}");
    // The critical porosity is the recruitment's: sec theta_0 - 1 for the paper's fibrils.
    let paper = progressive(Arc::new(paper::Paper::new(0.29)), 0.0, eps).in_mode(Mode::Envelope);
    assert!(paper.phi_c().is_some_and(|p| close(p, 1.0 / 0.29f64.cos() - 1.0, 1e-15)), "{:?}", paper.phi_c());
    assert_eq!(law.in_mode(law.frozen(0.05)).softens_at(), None);
    // A stiff matrix keeps the envelope increasing: no fold.
    let stiff = Arc::new(Progressive::new(
        C_F,
        NeoHookeanCoefficients::new(2.0, NU),
        Population::new(uniform(l), None),
        0.0,
        eps,
    ));
    assert_eq!(stiff.fold(), None);
}

#[test]
fn slopes_are_the_derivatives_of_the_stresses_in_both_modes() {
    let rows: Arc<[(f64, f64)]> = vec![(1.0, 0.0), (1.01, 0.1), (1.03, 0.7), (1.05, 1.0)].into();
    let table = Recruitment { distribution: "table", values: Vec::new(), rows: Some(rows) };
    let weibull = Recruitment {
        distribution: "weibull",
        values: vec![("shape".into(), 2.0), ("scale".into(), 1.03)],
        rows: None,
    };
    let gamma =
        Recruitment { distribution: "gamma", values: vec![("shape".into(), 2.7), ("scale".into(), 1.008)], rows: None };
    let lognormal = Recruitment {
        distribution: "lognormal",
        values: vec![("shape".into(), 0.4), ("scale".into(), 1.025)],
        rows: None,
    };
    let mut cases: Vec<Arc<dyn super::super::CriticalStretch>> = vec![Arc::new(paper::Paper::new(0.29)), uniform(1.06)];
    cases.extend([table, weibull, gamma, lognormal].iter().map(|r| r.distribution(0.29).unwrap()));
    for (n, d) in cases.into_iter().enumerate() {
        for kappa in [0.0, 0.02] {
            let law = progressive(d.clone(), kappa, 0.015);
            // Points off the kinks (lambda_c = 1, the rows, lambda_max, the cut), and in compression,
            // where a broken point's crimped fibrils are those left intact.
            for phi in [-0.01, 0.004, 0.013, 0.022, 0.027, 0.036, 0.044, 0.057, 0.083] {
                let env = central_difference(|p| law.stress_and_slope_in(p, &Mode::Envelope).0, phi);
                let slope = law.stress_and_slope_in(phi, &Mode::Envelope).1;
                assert!(
                    close(slope, env, 1e-7 * env.abs().max(1e-3)),
                    "case {n} kappa {kappa} env phi={phi}: {slope} vs {env}"
                );
                let frozen = law.frozen(0.041);
                let fd = central_difference(|p| law.stress_and_slope_in(p, &frozen).0, phi);
                let slope = law.stress_and_slope_in(phi, &frozen).1;
                assert!(
                    close(slope, fd, 1e-7 * fd.abs().max(1e-3)),
                    "case {n} kappa {kappa} frozen phi={phi}: {slope} vs {fd}"
                );
            }
            // A point frozen at phi_max has the envelope's stress there: continuous at a freeze.
            for phi_max in [0.01, 0.03, 0.05] {
                let (a, b) = (
                    law.stress_and_slope_in(phi_max, &law.frozen(phi_max)),
                    law.stress_and_slope_in(phi_max, &Mode::Envelope),
                );
                assert!(close(a.0, b.0, 1e-17), "case {n}: {a:?} {b:?}");
                // Frozen, the law is stiffer than the envelope (nothing more breaks).
                assert!(a.1 >= b.1, "case {n}: {a:?} {b:?}");
            }
        }
    }
}

#[test]
fn a_failure_strain_never_reached_is_the_undamaged_law() {
    for kappa in [0.0, 0.02] {
        let undamaged = Recruited::new(
            C_F,
            NeoHookeanCoefficients::new(E_M, NU),
            Population::new(Arc::new(paper::Paper::new(0.29)), None),
            kappa,
        );
        let law = progressive(Arc::new(paper::Paper::new(0.29)), kappa, 1e6);
        for phi in [-0.1f64, 0.0, 1e-9, 0.01, 0.04, 0.2] {
            for mode in [Mode::Envelope, law.frozen(phi.max(0.0))] {
                let (a, b) = (law.stress_and_slope_in(phi, &mode), undamaged.stress_and_slope(phi));
                assert_eq!((a.0.to_bits(), a.1.to_bits()), (b.0.to_bits(), b.1.to_bits()), "phi={phi}");
                assert_eq!(law.components_in(phi, &mode).broken, 0.0);
            }
        }
        // It does soften at J = 1 + 10^6, where each fibril breaking drops a stress of 10^6 E_f.
        assert!(law.fold().is_some_and(|f| f >= 1e6));
    }
}

/// A distribution of failure strain (in the strain itself) from its parameters.
fn strain(name: &str, pairs: &[(&str, f64)], rows: Option<Vec<(f64, f64)>>) -> Arc<dyn super::super::CriticalStretch> {
    let values = pairs.iter().map(|&(k, v)| (k.to_string(), v)).collect();
    let name = DISTRIBUTIONS.iter().find(|d| d.name == name).unwrap().name;
    Recruitment { distribution: name, values, rows: rows.map(Into::into) }.failure_strain().unwrap()
}

fn distributed(
    f: Arc<dyn super::super::CriticalStretch>,
    g: Arc<dyn super::super::CriticalStretch>,
    kappa: f64,
) -> Arc<Progressive> {
    let matrix = NeoHookeanCoefficients::new(E_M, NU);
    Arc::new(Progressive::distributed(C_F, matrix, Population::new(f, None), kappa, g))
}

type Distribution = Arc<dyn super::super::CriticalStretch>;

/// Pairs (critical stretch, failure strain) of distributions, smooth and with kinks, bounded and not.
fn distributed_cases() -> Vec<(String, Distribution, Distribution)> {
    let stretch = |name: &'static str, pairs: &[(&str, f64)]| {
        let values = pairs.iter().map(|&(k, v)| (k.to_string(), v)).collect();
        Recruitment { distribution: name, values, rows: None }.distribution(0.29).unwrap()
    };
    let weibull = stretch("weibull", &[("shape", 2.0), ("scale", 1.03)]);
    let triangular = stretch("triangular", &[("lambda_max", 1.08), ("mode", 1.08)]);
    vec![
        ("uniform F, weibull G".into(), uniform(1.06), strain("weibull", &[("shape", 3.0), ("scale", 0.03)], None)),
        ("uniform F, uniform G".into(), uniform(1.06), strain("uniform", &[("max", 0.05)], None)),
        ("weibull F, gamma G".into(), weibull, strain("gamma", &[("shape", 4.0), ("scale", 0.008)], None)),
        (
            "triangular F, table G".into(),
            triangular.clone(),
            strain("table", &[], Some(vec![(0.01, 0.0), (0.02, 0.3), (0.04, 1.0)])),
        ),
        (
            "triangular F, lognormal G".into(),
            triangular,
            strain("lognormal", &[("shape", 0.3), ("scale", 0.03), ("max", 0.06)], None),
        ),
    ]
}

/// int_a^b h by composite Simpson on n (even) intervals: independent of the law's panels. The ends
/// are taken a hair inside (a density jumps at its support's end, and is one-sided there).
fn simpson(h: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    if b <= a {
        return 0.0;
    }
    let h = |x: f64| h(x.clamp(a + 1e-12 * (b - a), b - 1e-12 * (b - a)));
    let dx = (b - a) / n as f64;
    let inner: f64 = (1..n).map(|i| if i % 2 == 1 { 4.0 } else { 2.0 } * h(a + i as f64 * dx)).sum();
    (h(a) + h(b) + inner) * dx / 3.0
}

/// The frozen law from its definition: each fibril of critical stretch 1 + u intact with
/// probability 1 - G((phi_max - u)/(1 + u)), carrying J/(1 + u) - 1 when taut, kappa (J - 1) while
/// crimped and kappa u once taut; by Simpson over u on pieces split at `kinks` (the distributions').
/// Returns (s', intact fraction, intact taut fraction).
fn frozen_by_definition(
    f: &dyn super::super::CriticalStretch,
    g: &dyn super::super::CriticalStretch,
    kappa: f64,
    phi: f64,
    phi_max: f64,
    kinks: &[f64],
) -> (f64, f64, f64) {
    // (G is 0 at negative strains: the fibrils not stretched to their critical stretch.)
    let intact = |u: f64| 1.0 - g.cdf(((phi_max - u) / (1.0 + u)).max(0.0));
    let top = if f.x_max().is_finite() { f.x_max() } else { 0.5 };
    let y = phi.clamp(0.0, top);
    let mut ends: Vec<f64> = vec![0.0, y, top];
    ends.extend(kinks.iter().copied().filter(|&k| k > 0.0 && k < top));
    ends.sort_by(f64::total_cmp);
    let pieces = |h: &dyn Fn(f64) -> f64, lo: f64, hi: f64| -> f64 {
        ends.windows(2).map(|w| simpson(h, w[0].max(lo), w[1].min(hi), 20_000)).sum()
    };
    let taut = |u: f64| ((1.0 + phi) / (1.0 + u) - 1.0 + kappa * u) * intact(u) * f.density(u);
    let crimped = |u: f64| kappa * phi * intact(u) * f.density(u);
    let s_f = pieces(&taut, 0.0, y) + pieces(&crimped, y, top);
    let all = pieces(&|u| intact(u) * f.density(u), 0.0, top);
    let taut_fraction = pieces(&|u| intact(u) * f.density(u), 0.0, y);
    (C_F * s_f + matrix(1.0 + phi).0, all, taut_fraction)
}

#[test]
fn the_distributed_frozen_law_is_its_definition() {
    for (name, f, g) in distributed_cases() {
        let mut kinks = f.kinks();
        kinks.push(0.01 / 1.01);
        for kappa in [0.0, 0.02] {
            let law = distributed(f.clone(), g.clone(), kappa);
            for phi_max in [0.015, 0.035, 0.06, 0.09] {
                let frozen = law.frozen(phi_max);
                // G's kinks, mapped to critical stretch: (phi_max - e)/(1 + e).
                let mut kinks = kinks.clone();
                kinks.extend(g.kinks().iter().chain([g.x_max(), 0.0].iter()).map(|&e| (phi_max - e) / (1.0 + e)));
                for phi in [-0.01, 0.004, 0.012, phi_max * 0.7, phi_max, phi_max + 0.003] {
                    let (expected, intact, taut) =
                        frozen_by_definition(f.as_ref(), g.as_ref(), kappa, phi, phi_max, &kinks);
                    let (s, _) = law.stress_and_slope_in(phi, &frozen);
                    // Simpson's error on 20,000 intervals a piece (the densities' kinks are piece
                    // ends): below 1e-12 of the stress.
                    assert!(
                        close(s, expected, 1e-12 * expected.abs().max(1e-6)),
                        "{name} kappa {kappa} phi_max {phi_max} phi {phi}: {s} vs {expected}"
                    );
                    let c = law.components_in(phi, &frozen);
                    assert!(
                        close(c.broken, 1.0 - intact, 1e-12),
                        "{name} {phi_max}: broken {} vs {}",
                        c.broken,
                        1.0 - intact
                    );
                    assert!(close(c.taut_area, taut, 1e-12), "{name} {phi_max} {phi}: taut {} vs {taut}", c.taut_area);
                }
                // On the envelope at phi_max, the frozen law's value.
                let env = law.stress_and_slope_in(phi_max, &Mode::Envelope);
                let at = law.stress_and_slope_in(phi_max, &frozen);
                assert!(close(env.0, at.0, 1e-15), "{name}: {env:?} vs {at:?}");
                // Frozen, nothing more breaks: stiffer than the envelope.
                assert!(at.1 >= env.1, "{name}: {env:?} vs {at:?}");
            }
        }
    }
}

#[test]
fn distributed_slopes_are_the_derivatives_in_j_and_j_max() {
    for (name, f, g) in distributed_cases() {
        for kappa in [0.0, 0.02] {
            let law = distributed(f.clone(), g.clone(), kappa);
            for phi in [0.013, 0.027, 0.044, 0.057, 0.083] {
                let env = central_difference(|p| law.stress_and_slope_in(p, &Mode::Envelope).0, phi);
                let slope = law.stress_and_slope_in(phi, &Mode::Envelope).1;
                assert!(
                    close(slope, env, 1e-7 * env.abs().max(1e-3)),
                    "{name} kappa {kappa} env phi={phi}: {slope} vs {env}"
                );
                // ds_env/dJ = ds/dJ + ds/dJ_max at J = J_max: the frozen slope, and the difference
                // of frozen laws in J_max.
                let frozen = law.frozen(phi);
                let in_j = law.stress_and_slope_in(phi, &frozen).1;
                // Below J_max too, where broken fibrils are still crimped (u > phi) and their crimp
                // no longer counts.
                for below in [phi * 0.999, phi * 0.5] {
                    let fd_j = central_difference(|p| law.stress_and_slope_in(p, &frozen).0, below);
                    let at = law.stress_and_slope_in(below, &frozen).1;
                    assert!(close(at, fd_j, 1e-7 * fd_j.abs().max(1e-3)), "{name} frozen at {below}: {at} vs {fd_j}");
                }
                let in_j_max = central_difference(|m| law.stress_and_slope_in(phi, &law.frozen(m)).0, phi);
                assert!(
                    close(slope, in_j + in_j_max, 1e-7 * slope.abs().max(1e-3)),
                    "{name} kappa {kappa} phi={phi}: {slope} vs {in_j} + {in_j_max}"
                );
            }
        }
    }
}

#[test]
fn the_distributed_frozen_law_increases_and_breaking_only_grows_with_j_max() {
    for (name, f, g) in distributed_cases() {
        let law = distributed(f.clone(), g.clone(), 0.0);
        let mut broken_before = 0.0;
        for k in 1..=40 {
            let phi_max = 0.0025 * k as f64;
            let frozen = law.frozen(phi_max);
            let broken = law.components_in(0.0, &frozen).broken;
            assert!(broken >= broken_before, "{name}: {broken} < {broken_before} at phi_max {phi_max}");
            broken_before = broken;
            let mut last = f64::NEG_INFINITY;
            for i in 0..=200 {
                let phi = -0.01 + i as f64 * (phi_max + 0.02) / 200.0;
                let (s, ds) = law.stress_and_slope_in(phi, &frozen);
                assert!(s > last && ds > 0.0, "{name} phi_max {phi_max} phi {phi}: {s} <= {last} or slope {ds}");
                last = s;
            }
        }
    }
}

/// G uniform on [eps - w, eps + w] (a table) tends to the single failure strain eps. Only the
/// fibrils of critical stretch in [J_max/(1 + eps + w), J_max/(1 + eps - w)] can differ, a fraction
/// at most f_max J_max 2w/(1 + eps - w)^2, each carrying at most J (1 + eps + w)/J_max - 1 (+ kappa
/// times its x): the stresses differ by at most c_f times their product.
#[test]
fn a_narrow_distribution_of_failure_strain_tends_to_the_single_value() {
    let (l, eps, kappa) = (1.06, 0.02, 0.02);
    let single = Arc::new(Progressive::new(
        C_F,
        NeoHookeanCoefficients::new(E_M, NU),
        Population::new(uniform(l), None),
        kappa,
        eps,
    ));
    let mut slope_errors = Vec::new();
    for w in [4e-3, 1e-3, 2.5e-4] {
        let g = strain("table", &[], Some(vec![(eps - w, 0.0), (eps + w, 1.0)]));
        let law = distributed(uniform(l), g, kappa);
        for phi_max in [0.03, 0.05, 0.07] {
            let j_max = 1.0 + phi_max;
            let band = (1.0 / (l - 1.0)) * j_max * 2.0 * w / (1.0 + eps - w).powi(2);
            for phi in [0.0, 0.02, 0.04, phi_max] {
                let j = 1.0 + phi;
                let carried = (j * (1.0 + eps + w) / j_max - 1.0).max(0.0) + kappa * (l - 1.0);
                let bound = C_F * band * carried + 1e-15;
                let (a, b) = (
                    law.stress_and_slope_in(phi, &law.frozen(phi_max)).0,
                    single.stress_and_slope_in(phi, &single.frozen(phi_max)).0,
                );
                assert!((a - b).abs() <= bound, "w {w} phi_max {phi_max} phi {phi}: {a} vs {b}, bound {bound}");
            }
            let (a, b) = (
                law.stress_and_slope_in(phi_max, &Mode::Envelope),
                single.stress_and_slope_in(phi_max, &Mode::Envelope),
            );
            let bound = C_F * band * ((1.0 + eps + w) - 1.0 + kappa * (l - 1.0));
            assert!((a.0 - b.0).abs() <= bound, "w {w} envelope {phi_max}: {a:?} vs {b:?}");
            slope_errors.push((a.1 - b.1).abs() / b.1.abs());
        }
    }
    // The envelope slope's error falls with the width (at least threefold for each fourfold).
    for k in 0..3 {
        assert!(slope_errors[k + 3] < slope_errors[k] / 3.0 + 1e-12, "{slope_errors:?}");
        assert!(slope_errors[k + 6] < 1e-3, "{slope_errors:?}");
    }
    // The fold, too: the narrow law softens next to the single value's closed-form fold.
    let g = strain("table", &[], Some(vec![(eps - 2.5e-4, 0.0), (eps + 2.5e-4, 1.0)]));
    let fold = distributed(uniform(l), g, 0.0).fold().unwrap();
    let expected = uniform_fold(l, eps);
    assert!((fold - expected).abs() < 1e-3, "{fold} vs {expected}");
}

/// Critical stretch uniform on [1, l] and failure strain uniform on [0, a]: past J = l every fibril
/// is taut, and with e = J/lambda - 1 the envelope's fibrils carry
/// s_f = c_f J/(l - 1) int e (1 - e/a)/(1 + e)^2 de from e_lo = J/l - 1 to min(J - 1, a), so
/// ds_env/dJ = [s_f - c_f l e_lo (1 - e_lo/a)/(l - 1)]/J + ds_m/dJ (the fibrils at e_lo breaking).
/// Its first zero lies past the scan over the critical stretch: found by the scan over G.
#[test]
fn a_distributed_failure_strain_folds_past_the_population_where_the_closed_form_does() {
    let (l, a) = (1.06, 0.05);
    let law = distributed(uniform(l), strain("uniform", &[("max", a)], None), 0.0);
    let antiderivative = |e: f64| (1.0 + e).ln() + 1.0 / (1.0 + e) - (e - 2.0 * (1.0 + e).ln() - 1.0 / (1.0 + e)) / a;
    let slope = |j: f64| {
        let e_lo = j / l - 1.0;
        let s_f = C_F * j / (l - 1.0) * (antiderivative((j - 1.0).min(a)) - antiderivative(e_lo));
        (s_f - C_F * l * e_lo * (1.0 - e_lo / a) / (l - 1.0)) / j + matrix(j).1
    };
    let (mut lo, mut hi) = (l, l * (1.0 + a / 2.0));
    assert!(slope(lo) > 0.0 && slope(hi) < 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if slope(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    // Past the first scan's range: G starts at 0, so that range ends at x_top = l - 1.
    let fold = law.fold().expect("softens");
    assert!(fold > l - 1.0 && close(fold, hi - 1.0, 1e-13), "{fold} vs {}", hi - 1.0);
    for phi in [0.0601, 0.061, 0.065, 0.08] {
        let (ds, expected) = (law.stress_and_slope_in(phi, &Mode::Envelope).1, slope(1.0 + phi));
        assert!(close(ds, expected, 1e-12), "phi {phi}: {ds} vs {expected}");
    }
}

/// A narrow band holding 96% of the fibrils (critical stretch in [1.031, 1.0311]) softens the
/// envelope only while it breaks: there the loss c_f f eps_f/(1 + eps_f) ~ 120 outweighs every
/// stiffness, before and after it the slope is positive. The fold is where the band starts to break,
/// phi = eps_f + (1 + eps_f) 0.031, a window of 1e-4 in phi that the scan finds only through the
/// distribution's quantiles.
#[test]
fn a_narrow_softening_window_is_found_through_the_quantiles() {
    let rows: Arc<[(f64, f64)]> = vec![(1.0, 0.0), (1.031, 0.02), (1.0311, 0.98), (1.06, 1.0)].into();
    let table = Recruitment { distribution: "table", values: Vec::new(), rows: Some(rows) };
    let law = progressive(table.distribution(0.29).unwrap(), 0.0, 0.02);
    let expected = 0.02 + 1.02 * 0.031;
    let fold = law.fold().expect("the band softens the envelope");
    assert!(close(fold, expected, 1e-12), "{fold} vs {expected}");
    // Past the band the envelope stiffens again.
    assert!(law.stress_and_slope_in(0.02 + 1.02 * 0.0312, &Mode::Envelope).1 > 0.0);
}

/// The fold is bisected to round-off, not to a tolerance: across narrow and wide populations it lies
/// within 1e-15 of the closed form's root (both slopes round at some 2e-16 in phi), small folds
/// included, where a tolerance relative to 1/phi rather than phi would leave 1e-14 to 2e-13.
#[test]
fn the_fold_is_found_to_round_off_for_narrow_and_wide_populations() {
    for (l, eps) in [(1.003, 0.001), (1.01, 0.005), (1.02, 0.01), (1.04, 0.03), (1.06, 0.02), (1.1, 0.05)] {
        let fold = progressive(uniform(l), 0.0, eps).fold().expect("a small matrix softens beyond lambda_max");
        let expected = uniform_fold(l, eps);
        assert!((fold - expected).abs() <= 1e-15, "lambda_max {l}, eps_f {eps}: {fold} vs {expected}");
    }
}

/// A failure strain whose density is singular at 0 (Weibull of shape 1/2, g ~ e^-1/2) makes the
/// broken measure's integrand singular at u = phi_max, and early in the breaking the broken fraction
/// is small (down to 4e-7 here): the panels are refined until their error is 1e-13 *of the broken
/// fraction*, not of 1. The reference takes u = phi_max - t^2, which makes the integrand smooth in t,
/// by Simpson's rule (independent of the law's panels).
#[test]
fn a_small_broken_fraction_is_integrated_to_its_own_relative_accuracy() {
    let l = 1.06;
    for scale in [0.1, 1.0] {
        let g = strain("weibull", &[("shape", 0.5), ("scale", scale)], None);
        let law = distributed(uniform(l), g.clone(), 0.0);
        for phi_max in [1e-5f64, 1e-4, 1e-3, 1e-2] {
            // The broken fraction int_0^phi_max G((phi_max - u)/(1 + u)) du/(l - 1).
            let h = |t: f64| g.cdf(t * t / (1.0 + phi_max - t * t)) * 2.0 * t / (l - 1.0);
            let (n, top) = (4000, phi_max.sqrt());
            let dt = top / n as f64;
            let inner: f64 = (1..n).map(|i| if i % 2 == 1 { 4.0 } else { 2.0 } * h(i as f64 * dt)).sum();
            let expected = (h(0.0) + h(top) + inner) * dt / 3.0;
            for mode in [law.frozen(phi_max), Mode::Envelope] {
                let broken = law.components_in(phi_max, &mode).broken;
                assert!(
                    close(broken, expected, 1e-13 * expected),
                    "scale {scale}, phi_max {phi_max}, {mode:?}: {broken} vs {expected}"
                );
            }
        }
    }
}
