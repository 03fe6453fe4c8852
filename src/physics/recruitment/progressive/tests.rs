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

/// The matrix part 2 (1 - c_f) [C_1 (J - 1/J) + D_1 (J - 1)] and its slope, from NOTES.md.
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
            let (s, _) = law.stress_and_slope_in(phi, frozen);
            // Both forms subtract terms of c_f/(l - 1) J ln(b/lo) ~ 0.3: 30 of their ulps.
            assert!(close(s, expected, 2e-15), "phi_max={phi_max} phi={phi}: {s} vs {expected}");
            let broken = law.components_in(phi, frozen).broken;
            let expected_broken = ((lo - 1.0) / (l - 1.0)).clamp(0.0, 1.0);
            // (lo - 1 from lo loses 4 bits.)
            assert!(close(broken, expected_broken, 1e-14), "{broken} vs {expected_broken}");
        }
    }
    for phi in [0.0, 0.01, 0.02, 0.03, 0.05, 0.06, 0.07, 0.08, 0.09, 0.1] {
        let j = 1.0 + phi;
        let (s, _) = law.stress_and_slope_in(phi, Mode::Envelope);
        let expected = uniform_fibrils(j, j / (1.0 + eps), l) + matrix(j).0;
        assert!(close(s, expected, 2e-15), "envelope phi={phi}: {s} vs {expected}");
        // On [1 + eps, l] the fibril part is linear: c_f J/(l - 1) [ln(1 + eps) - eps/(1 + eps)].
        if j > 1.0 + eps && j < l {
            let linear = C_F * j / (l - 1.0) * ((1.0 + eps).ln() - eps / (1.0 + eps));
            assert!(close(s - matrix(j).0, linear, 2e-15), "{s} {linear}");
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
        let slope = law.stress_and_slope_in(phi, Mode::Envelope).1;
        assert!(close(slope, expected, 1e-13), "phi={phi}: {slope} vs {expected}");
    }
    let fold = law.fold().expect("uniform recruitment with a small matrix softens beyond lambda_max");
    let expected = uniform_fold(l, eps);
    assert!(close(fold, expected, 1e-13), "{fold} vs {expected}");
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
            // Points off the kinks (lambda_c = 1, the rows, lambda_max, the cut).
            for phi in [0.004, 0.013, 0.022, 0.027, 0.036, 0.044, 0.057, 0.083] {
                let env = central_difference(|p| law.stress_and_slope_in(p, Mode::Envelope).0, phi);
                let slope = law.stress_and_slope_in(phi, Mode::Envelope).1;
                assert!(
                    close(slope, env, 1e-7 * env.abs().max(1e-3)),
                    "case {n} kappa {kappa} env phi={phi}: {slope} vs {env}"
                );
                let frozen = law.frozen(0.041);
                let fd = central_difference(|p| law.stress_and_slope_in(p, frozen).0, phi);
                let slope = law.stress_and_slope_in(phi, frozen).1;
                assert!(
                    close(slope, fd, 1e-7 * fd.abs().max(1e-3)),
                    "case {n} kappa {kappa} frozen phi={phi}: {slope} vs {fd}"
                );
            }
            // A point frozen at phi_max has the envelope's stress there: continuous at a freeze.
            for phi_max in [0.01, 0.03, 0.05] {
                let (a, b) = (
                    law.stress_and_slope_in(phi_max, law.frozen(phi_max)),
                    law.stress_and_slope_in(phi_max, Mode::Envelope),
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
                let (a, b) = (law.stress_and_slope_in(phi, mode), undamaged.stress_and_slope(phi));
                assert_eq!((a.0.to_bits(), a.1.to_bits()), (b.0.to_bits(), b.1.to_bits()), "phi={phi}");
                assert_eq!(law.components_in(phi, mode).broken, 0.0);
            }
        }
        // It does soften at J = 1 + 10^6, where each fibril breaking drops a stress of 10^6 E_f.
        assert!(law.fold().is_some_and(|f| f >= 1e6));
    }
}
