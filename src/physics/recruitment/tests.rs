//! The general recruitment law against independent truths: the paper's closed form, closed forms of
//! the uniform, triangular and linear-crimp laws, the density form of the integral for the others,
//! finite differences and monotonicity.

use super::*;
use crate::physics::tests::central_difference;

const C_F: f64 = 0.64;

fn values(pairs: &[(&str, f64)]) -> Vec<(String, f64)> {
    pairs.iter().map(|&(k, v)| (k.to_string(), v)).collect()
}

fn distribution(name: &str, pairs: &[(&str, f64)]) -> Arc<dyn CriticalStretch> {
    let r = Recruitment {
        distribution: DISTRIBUTIONS.iter().find(|d| d.name == name).unwrap().name,
        values: values(pairs),
        rows: None,
    };
    r.distribution(0.29).unwrap()
}

fn law(d: Arc<dyn CriticalStretch>, broken: Option<Broken>, kappa: f64) -> Recruited {
    Recruited::new(C_F, NeoHookeanCoefficients::new(0.01, 0.3), Population::new(d, broken), kappa)
}

/// Every distribution of the registry with representative parameters (Weibull and gamma with shapes
/// below 1, between 1 and 2 and large, and at both ends of the allowed range, as log-normal's
/// deviation; truncated and not).
fn every_distribution() -> Vec<(String, Arc<dyn CriticalStretch>)> {
    let rows: Arc<[(f64, f64)]> = vec![(1.0, 0.0), (1.01, 0.1), (1.03, 0.7), (1.05, 1.0)].into();
    let table = Recruitment { distribution: "table", values: Vec::new(), rows: Some(rows) }.distribution(0.29).unwrap();
    let cases: &[(&str, &[(&str, f64)])] = &[
        ("paper", &[]),
        ("linear-crimp", &[]),
        ("uniform", &[("lambda_max", 1.06)]),
        ("triangular", &[("lambda_max", 1.06), ("mode", 1.02)]),
        ("weibull", &[("shape", 2.0), ("scale", 1.03)]),
        ("weibull", &[("shape", 0.6), ("scale", 1.02), ("lambda_max", 1.08)]),
        ("weibull", &[("shape", 8.0), ("scale", 1.04)]),
        ("lognormal", &[("shape", 0.4), ("scale", 1.025)]),
        ("lognormal", &[("shape", 0.05), ("scale", 1.03), ("lambda_max", 1.05)]),
        ("gamma", &[("shape", 2.7), ("scale", 1.008)]),
        ("gamma", &[("shape", 0.5), ("scale", 1.02), ("lambda_max", 1.1)]),
        ("weibull", &[("shape", 50.0), ("scale", 1.001)]),
        ("weibull", &[("shape", 0.1), ("scale", 1.05)]),
        ("lognormal", &[("shape", 0.01), ("scale", 1.03)]),
        ("lognormal", &[("shape", 10.0), ("scale", 1.03)]),
        ("gamma", &[("shape", 0.1), ("scale", 1.5), ("lambda_max", 1.2)]),
        ("gamma", &[("shape", 50.0), ("scale", 1.001)]),
    ];
    let mut all: Vec<(String, Arc<dyn CriticalStretch>)> =
        cases.iter().map(|(n, p)| (format!("{n} {p:?}"), distribution(n, p))).collect();
    all.push(("table".into(), table));
    all
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

#[test]
fn the_papers_law_comes_out_of_the_general_code_to_round_off() {
    for kappa in [0.0, 0.02] {
        let fib = Fib::paper().with_crimped_stiffness(kappa);
        let general = law(Arc::new(paper::Paper::new(0.29)), None, kappa);
        let phi_c = fib.phi_c();
        for phi in [-0.2, -1e-6, 0.0, 1e-12, 1e-7, 1e-4, 0.003, 0.02, 0.04, phi_c * (1.0 - 1e-9), phi_c, 0.05, 0.3] {
            let (a, b) = (general.stress_and_slope(phi), fib.stress_and_slope(phi));
            // The closed form's all-taut branch takes 1 - cos^3 theta_0 and its offset taut_slope - 1,
            // which lose 3 and 6 bits: a few 1e-15 there, 1e-16 elsewhere.
            assert!(close(a.0, b.0, 3e-14) && close(a.1, b.1, 3e-14), "kappa={kappa} phi={phi}: {a:?} vs {b:?}");
            let (ca, cb) = (general.components(phi).unwrap(), fib.components(phi).unwrap());
            assert!(close(ca.s_f, cb.s_f, 3e-14), "phi={phi}: s_f {} vs {}", ca.s_f, cb.s_f);
            // (Fib's R_c takes sqrt(1 - J^-2), which loses digits as J -> 1: against its own taut area.)
            assert!(close(ca.taut_area, cb.taut_area, 1e-15) && close(ca.r_c, cb.taut_area.sqrt(), 1e-15), "phi={phi}");
            assert_eq!((ca.broken, cb.broken), (0.0, 0.0));
        }
        assert!(close(general.phi_c().unwrap(), phi_c, 1e-15));
    }
}

#[test]
fn slopes_match_finite_differences_on_every_branch() {
    for (name, d) in every_distribution() {
        for (broken, kappa) in
            [(None, 0.0), (None, 0.03), (Some(Broken { fraction: 0.3, which: Which::FirstRecruited }), 0.01)]
        {
            let law = law(d.clone(), broken, kappa);
            let mut kinks = d.kinks();
            kinks.extend(law.population.kinks.iter().copied());
            kinks.extend([0.0, law.panels.x_top()]);
            for i in 0..80 {
                let phi = -0.02 + 0.0021 * i as f64;
                // FD across a kink measures neither side.
                if kinks.iter().any(|&k| (phi - k).abs() < 1e-4) {
                    continue;
                }
                let fd = central_difference(|x| law.stress(x), phi);
                let ds = law.dstress(phi);
                assert!(
                    (ds - fd).abs() < 1e-7 * ds.abs().max(1e-3),
                    "{name} {broken:?} kappa={kappa} phi={phi}: {ds} vs {fd}"
                );
            }
        }
    }
}

#[test]
fn every_law_is_strictly_increasing_with_a_positive_slope() {
    for (name, d) in every_distribution() {
        for broken in [None, Some(Broken { fraction: 0.4, which: Which::LastRecruited })] {
            for kappa in [0.0, 0.05] {
                let law = law(d.clone(), broken, kappa);
                let mut last = f64::NEG_INFINITY;
                for i in 0..4000 {
                    let phi = -0.05 + 1e-4 * i as f64;
                    let (s, ds) = law.stress_and_slope(phi);
                    assert!(
                        s > last && ds > 0.0,
                        "{name} {broken:?} kappa={kappa} phi={phi}: {s} after {last}, slope {ds}"
                    );
                    last = s;
                }
            }
        }
    }
}

/// The fibril stress over c_f from closed forms of int (J/lambda - 1) dF.
#[test]
fn closed_forms_of_the_uniform_triangular_and_linear_crimp_laws() {
    let fibrils = |d: Arc<dyn CriticalStretch>, phi: f64| law(d, None, 0.0).fibrils(phi);
    let x_max: f64 = 0.06;
    for phi in [0.003f64, 0.02, 0.045, 0.06, 0.1] {
        let j = 1.0 + phi;
        let y = phi.min(x_max);
        // Uniform: (1/X) [J ln b - (b - 1)], b = 1 + y.
        let (s, ds, taut) = fibrils(distribution("uniform", &[("lambda_max", 1.06)]), phi);
        let exact = (j * y.ln_1p() - y) / x_max;
        assert!(close(s, C_F * exact, 1e-12) && close(ds, C_F * y.ln_1p() / x_max, 1e-14), "uniform phi={phi}: {s}");
        assert!(close(taut, (phi / x_max).min(1.0), 1e-15));
        // Triangular, mode c: density a x + beta on each side, antiderivative of (J/(1+x) - 1)(a x + beta)
        // J [a x + (beta - a) ln(1 + x)] - a x^2/2 - beta x.
        let c = 0.02;
        let piece = |a: f64, beta: f64, x0: f64, x1: f64| {
            let g = |x: f64| j * (a * x + (beta - a) * x.ln_1p()) - a * x * x / 2.0 - beta * x;
            g(x1) - g(x0)
        };
        let exact = piece(2.0 / (x_max * c), 0.0, 0.0, y.min(c))
            + if y > c { piece(-2.0 / (x_max * (x_max - c)), 2.0 / (x_max - c), c, y) } else { 0.0 };
        // (The antiderivative cancels about (2/x)^2 digits: from phi = 0.02 on it is good to 1e-12.)
        let (s, _, _) = fibrils(distribution("triangular", &[("lambda_max", 1.06), ("mode", 1.02)]), phi);
        assert!(phi < 0.02 || close(s, C_F * exact, 1e-11), "triangular phi={phi}: {s} vs {}", C_F * exact);
        // Linear crimp theta = theta_0 r: s_f = c_f (J B - r_c^2), slope c_f B with
        // B = 2 [a r_c sin(a r_c) + cos(a r_c) - 1]/a^2, a = theta_0, r_c = min(1, arcsec(J)/theta_0).
        let a: f64 = 0.29;
        let r_c = ((1.0 / j).acos() / a).min(1.0);
        let big_b = 2.0 * (a * r_c * (a * r_c).sin() + (a * r_c).cos() - 1.0) / (a * a);
        let (s, ds, taut) = fibrils(distribution("linear-crimp", &[]), phi);
        let (exact_s, exact_ds) = (C_F * (j * big_b - r_c * r_c), C_F * big_b);
        assert!(close(s, exact_s, 1e-9) && close(ds, exact_ds, 1e-9), "linear-crimp phi={phi}: {s} vs {exact_s}");
        assert!(close(taut, r_c * r_c, 1e-12));
    }
}

/// Weibull, log-normal and gamma against the definition int (J/lambda - 1) f dlambda with their
/// densities (no CDF, no integration by parts), by Simpson's rule in t = ln x.
#[test]
fn the_unbounded_laws_match_the_density_form_of_the_integral() {
    let gamma_2_5 = 1.329_340_388_179_137; // Gamma(2.5) = 3 sqrt(pi)/4
    type Density = Box<dyn Fn(f64) -> f64>;
    type Case<'a> = (&'a str, &'a [(&'a str, f64)], Density);
    // x f(x), the density in t = ln x.
    let cases: Vec<Case> = vec![
        (
            "weibull",
            &[("shape", 1.7), ("scale", 1.03)],
            Box::new(|x: f64| 1.7 * (x / 0.03).powf(1.7) * (-(x / 0.03).powf(1.7)).exp()),
        ),
        (
            "weibull",
            &[("shape", 0.6), ("scale", 1.02)],
            Box::new(|x: f64| 0.6 * (x / 0.02).powf(0.6) * (-(x / 0.02).powf(0.6)).exp()),
        ),
        (
            "lognormal",
            &[("shape", 0.4), ("scale", 1.025)],
            Box::new(|x: f64| {
                let z = (x.ln() - 0.025f64.ln()) / 0.4;
                (-0.5 * z * z).exp() / (0.4 * (2.0 * std::f64::consts::PI).sqrt())
            }),
        ),
        (
            "gamma",
            &[("shape", 2.5), ("scale", 1.008)],
            Box::new(move |x: f64| (x / 0.008).powf(2.5) * (-x / 0.008).exp() / gamma_2_5),
        ),
    ];
    for (name, p, density) in &cases {
        let law = law(distribution(name, p), None, 0.0);
        for phi in [0.002f64, 0.015, 0.05, 0.2] {
            let j = 1.0 + phi;
            let (t0, t1, n) = (phi.ln() - 80.0, phi.ln(), 400_000);
            let h = (t1 - t0) / n as f64;
            let mut exact = 0.0;
            for i in 0..=n {
                let x = (t0 + h * i as f64).exp();
                let w = if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                exact += w * (j / (1.0 + x) - 1.0) * density(x);
            }
            exact *= C_F * h / 3.0;
            let (s, _, _) = law.fibrils(phi);
            assert!(close(s, exact, 1e-11), "{name} {p:?} phi={phi}: {s} vs {exact}");
        }
    }
    // Weibull with shape 1 and gamma with shape 1 are the same exponential law (two CDF codes).
    let (w, g) = (
        law(distribution("weibull", &[("shape", 1.0), ("scale", 1.02)]), None, 0.0),
        law(distribution("gamma", &[("shape", 1.0), ("scale", 1.02)]), None, 0.0),
    );
    for phi in [1e-6, 0.01, 0.1, 1.0] {
        assert!(close(w.fibrils(phi).0, g.fibrils(phi).0, 1e-14), "phi={phi}");
    }
}

#[test]
fn static_damage_breaks_the_fibrils_it_names() {
    let uniform = || distribution("uniform", &[("lambda_max", 1.06)]);
    let whole = law(uniform(), None, 0.0);
    let beta = 0.25;
    let broken = |which| law(uniform(), Some(Broken { fraction: beta, which }), 0.0);
    let (first, last, spread) = (broken(Which::FirstRecruited), broken(Which::LastRecruited), broken(Which::Uniform));
    let x_max: f64 = 0.06;
    for phi in [0.005, 0.014, 0.02, 0.04, 0.05, 0.08] {
        let (s, _, taut) = whole.fibrils(phi);
        // Uniformly: every fibril's share times 1 - beta.
        let (su, _, tu) = spread.fibrils(phi);
        assert!(close(su, (1.0 - beta) * s, 1e-14) && close(tu, (1.0 - beta) * taut, 1e-15));
        // First recruited broken: uniform on [1 + beta X, 1 + X] with mass 1 - beta,
        // (1/X) [J ln(b/a) - (b - a)] with a = 1 + beta X.
        let (a, b) = (1.0 + beta * x_max, 1.0 + phi.min(x_max));
        let exact = if b > a { C_F * ((1.0 + phi) * (b / a).ln() - (b - a)) / x_max } else { 0.0 };
        let (sf, _, tf) = first.fibrils(phi);
        assert!(close(sf, exact, 1e-12), "first phi={phi}: {sf} vs {exact}");
        assert!(close(tf, ((phi / x_max).min(1.0) - beta).max(0.0), 1e-14));
        // Last recruited broken: the whole law until 1 - beta are taut, then no more recruits.
        let (sl, dl, tl) = last.fibrils(phi);
        let c = (1.0 - beta) * x_max;
        if phi <= c {
            assert!(close(sl, s, 1e-14) && close(tl, taut, 1e-15), "last phi={phi}");
        } else {
            let at_c = whole.fibrils(c);
            let slope = C_F * ((1.0 + c).ln() / x_max);
            assert!(close(sl, at_c.0 + slope * (phi - c), 1e-12) && close(dl, slope, 1e-13), "last phi={phi}");
        }
        let parts = first.components(phi).unwrap();
        assert_eq!(parts.broken, beta);
    }
}

#[test]
fn crimped_fibrils_carry_kappa_times_the_strain_until_taut() {
    let kappa = 0.04;
    let d = || distribution("uniform", &[("lambda_max", 1.06)]);
    let (plain, stiff) = (law(d(), None, 0.0), law(d(), None, kappa));
    // Compression and J = 1: all crimped, c_f kappa phi.
    for phi in [-0.1, -1e-5, 0.0] {
        let (s, ds, _) = stiff.fibrils(phi);
        assert!(close(s, C_F * kappa * phi, 1e-15) && close(ds, C_F * kappa, 1e-15));
    }
    // Toe, uniform F = x/X: the crimped part kappa [phi - phi^2/(2X)]; all taut: kappa X/2.
    for phi in [0.01f64, 0.05, 0.06, 0.09] {
        let y = phi.min(0.06f64);
        let extra = kappa * (phi - y * y / (2.0 * 0.06) - (phi - y) * (y / 0.06));
        let (a, b) = (stiff.fibrils(phi), plain.fibrils(phi));
        assert!(close(a.0 - b.0, C_F * extra, 1e-11), "phi={phi}: {} vs {}", a.0 - b.0, C_F * extra);
    }
}

/// The density (progressive breaking's envelope slope needs it) is the derivative of F: a central
/// difference at the population's quartiles and median, away from the kinks.
#[test]
fn every_density_is_the_derivative_of_its_distribution() {
    for (name, d) in every_distribution() {
        for u in [0.25, 0.5, 0.75] {
            let x = quantile(d.as_ref(), u);
            let kinks = d.kinks();
            let h = 1e-6 * x;
            if kinks.iter().any(|&k| (k - x).abs() < 2.0 * h) {
                continue;
            }
            let fd = (d.cdf(x + h) - d.cdf(x - h)) / (2.0 * h);
            assert!(close(d.density(x), fd, 1e-6), "{name} u={u} x={x}: {} vs {fd}", d.density(x));
        }
        // No density beyond the support, nor at its end (one-sided from the right).
        if d.x_max().is_finite() {
            assert_eq!(d.density(d.x_max() * (1.0 + 1e-12)), 0.0, "{name}");
            assert_eq!(d.density(d.x_max()), 0.0, "{name}");
        }
    }
}

/// `lambda_max` truncates an unbounded distribution: F reaches 1 there and not before, and without
/// it the support has no end.
#[test]
fn lambda_max_ends_an_unbounded_distribution() {
    for (name, pairs) in [
        ("weibull", &[("shape", 0.6), ("scale", 1.02)][..]),
        ("lognormal", &[("shape", 0.4), ("scale", 1.03)][..]),
        ("gamma", &[("shape", 0.5), ("scale", 1.02)][..]),
    ] {
        assert_eq!(distribution(name, pairs).x_max(), f64::INFINITY, "{name}");
        let lambda_max = 1.08;
        let truncated = distribution(name, &[pairs, &[("lambda_max", lambda_max)]].concat());
        let x_max = truncated.x_max();
        assert!((x_max - (lambda_max - 1.0)).abs() < 1e-15, "{name}: x_max {x_max}");
        assert_eq!(truncated.cdf(x_max), 1.0, "{name}");
        assert!(truncated.cdf(0.99 * x_max) < 1.0, "{name}");
    }
}

/// The scene's fibrils give the law they describe: the paper's closed form (eq. 2.31) when nothing
/// differs from the paper, named or not, and the general law of the distribution otherwise (here
/// the uniform one's closed form).
#[test]
fn the_scenes_fibrils_give_the_law_they_describe() {
    let uniform = Recruitment { distribution: "uniform", values: values(&[("lambda_max", 1.06)]), rows: None };
    let paper = Recruitment { distribution: "paper", values: Vec::new(), rows: None };
    let closed_form = Fib::new(C_F, 0.29, 0.01, 0.3);
    for fibrils in [Fibrils::default(), Fibrils { recruitment: Some(paper), ..Fibrils::default() }] {
        let law = fibrils.law(C_F, 0.29, 0.01, 0.3).unwrap();
        for phi in [-0.01, 0.02, 0.05] {
            assert_eq!(law.stress(phi).to_bits(), closed_form.stress(phi).to_bits(), "{fibrils:?} phi={phi}");
        }
    }
    assert!(Fibrils::default().is_paper());
    let general = Fibrils { recruitment: Some(uniform), ..Fibrils::default() };
    assert!(!general.is_paper() && !Fibrils { crimped_stiffness: 0.01, ..Fibrils::default() }.is_paper());
    let law = general.law(C_F, 0.29, 0.01, 0.3).unwrap();
    assert_eq!(law.name(), "FIB", "the general law is still the FIB model");
    for phi in [0.003f64, 0.02, 0.045] {
        let s_f = law.components(phi).unwrap().s_f;
        let exact = C_F * ((1.0 + phi) * phi.ln_1p() - phi) / 0.06;
        assert!(close(s_f, exact, 1e-12), "phi={phi}: {s_f} vs {exact}");
    }
}

/// A parameter outside its range, or not finite, is refused with its key and the range allowed.
#[test]
fn a_parameter_out_of_range_is_refused_with_the_range() {
    for shape in [0.05, 51.0, f64::NAN, f64::INFINITY] {
        let r =
            Recruitment { distribution: "weibull", values: values(&[("shape", shape), ("scale", 1.03)]), rows: None };
        let e = r.distribution(0.29).unwrap_err();
        assert!(e.key == "shape" && e.message.contains("must be in [0.1, 50]"), "{shape}: {e:?}");
    }
    // A critical stretch must exceed 1: as the end of a bounded support and as a truncation.
    for (name, pairs) in [
        ("uniform", &[][..]),
        ("triangular", &[("mode", 1.0)][..]),
        ("weibull", &[("shape", 2.0), ("scale", 1.03)][..]),
    ] {
        let r =
            Recruitment { distribution: name, values: values(&[pairs, &[("lambda_max", 1.0)]].concat()), rows: None };
        assert_eq!(r.distribution(0.29).unwrap_err().key, "lambda_max", "{name}");
    }
}

/// The quantile is the inverse of F, to the last bits: against Weibull's closed form
/// x = X (-ln(1 - u))^(1/k), with quantiles both below and far beyond x = 1 (where the search's
/// first bracket ends).
#[test]
fn the_quantile_inverts_the_distribution() {
    let (k, scale) = (2.0f64, 1.5);
    let d = distribution("weibull", &[("shape", k), ("scale", 1.0 + scale)]);
    for u in [1e-6f64, 0.1, 0.5, 0.9, 0.999] {
        let exact = scale * (-(-u).ln_1p()).powf(1.0 / k);
        let x = quantile(d.as_ref(), u);
        assert!(close(x, exact, 1e-14), "u={u}: {x} vs {exact}");
    }
}

/// The parts of the general law: the matrix's share (1 - c_f) of the stress and the strain is that
/// of the paper's law (the fibrils' distribution does not enter it), and the parts add up to s'.
#[test]
fn the_general_laws_parts_add_up_and_its_matrix_is_the_papers() {
    let paper = Fib::new(C_F, 0.29, 0.01, 0.3);
    for (name, d) in every_distribution() {
        let law = law(d, None, 0.0);
        for phi in [-0.02, 0.01, 0.04, 0.1] {
            let (c, p) = (law.components(phi).unwrap(), paper.components(phi).unwrap());
            assert!(close(c.s_m, p.s_m, 1e-15) && c.e_m == p.e_m, "{name} phi={phi}: {c:?} vs {p:?}");
            assert!(close(c.s_f + c.s_m, law.stress(phi), 1e-15), "{name} phi={phi}");
        }
    }
}

fn table(rows: &[(f64, f64)]) -> Result<Arc<dyn CriticalStretch>, Invalid> {
    Recruitment { distribution: "table", values: Vec::new(), rows: Some(rows.to_vec().into()) }.distribution(0.29)
}

/// A table is its rows: F interpolated linearly between them (0 before the first, 1 after the last),
/// the density each interval's slope (the right one at a row, 0 outside the rows), x_max the last
/// row's stretch - 1 and x_min the last stretch - 1 where F is still 0; a bad row is named by its
/// line in the file (the header is line 1).
#[test]
fn a_table_is_its_rows() {
    let d = table(&[(1.0, 0.0), (1.02, 0.5), (1.05, 1.0)]).unwrap();
    for (x, f) in [(-0.01, 0.0), (0.0, 0.0), (0.01, 0.25), (0.02, 0.5), (0.035, 0.75), (0.05, 1.0), (0.07, 1.0)] {
        assert!((d.cdf(x) - f).abs() < 1e-15, "F({x}) = {} vs {f}", d.cdf(x));
    }
    // The rows as the table holds them (1.02 - 1 is not 0.02 in floating point).
    let rows = d.kinks();
    for (x, density) in
        [(-1e-9, 0.0), (rows[0], 25.0), (0.01, 25.0), (rows[1], 50.0 / 3.0), (0.0499, 50.0 / 3.0), (rows[2], 0.0)]
    {
        assert!((d.density(x) - density).abs() < 1e-12, "f({x}) = {} vs {density}", d.density(x));
    }
    assert!((d.x_max() - 0.05).abs() < 1e-15 && d.x_min() == 0.0, "{} {}", d.x_max(), d.x_min());
    let late = table(&[(1.0, 0.0), (1.01, 0.0), (1.03, 0.6), (1.05, 1.0)]).unwrap();
    assert!((late.x_min() - 0.01).abs() < 1e-15, "x_min {}", late.x_min());
    let error = table(&[(1.0, 0.0), (1.02, 0.5), (1.01, 0.7), (1.05, 1.0)]).unwrap_err();
    assert!(error.message.starts_with("line 4: "), "{}", error.message);
    let error = table(&[(1.0, 0.0), (1.02, 0.5), (1.03, 0.4), (1.05, 1.0)]).unwrap_err();
    assert!(error.message.starts_with("line 4: fraction must not decrease"), "{}", error.message);
    // Each end condition on its own: a stretch below 1, a first fraction above 0, a last below 1.
    for rows in [
        [(0.99, 0.0), (1.02, 0.5), (1.05, 1.0)],
        [(1.0, 0.1), (1.02, 0.5), (1.05, 1.0)],
        [(1.0, 0.0), (1.02, 0.5), (1.05, 0.9)],
    ] {
        let error = table(&rows).unwrap_err();
        assert!(error.message.starts_with("the first row must have"), "{rows:?}: {}", error.message);
    }
}
