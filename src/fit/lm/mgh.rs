//! The method on test problems of Moré, Garbow & Hillstrom, "Testing unconstrained optimization
//! software", ACM TOMS 7 (1981), from their standard starts, against the minima their paper
//! tabulates (f = sum of squares); and a bounded problem whose minimum on the bound is known in
//! closed form.

use super::*;
use std::f64::consts::PI;

/// Residuals and an analytic Jacobian (rows of partial derivatives).
struct Mgh {
    r: fn(&[f64]) -> Vec<f64>,
    j: fn(&[f64]) -> Vec<Vec<f64>>,
}

impl Problem for Mgh {
    fn residuals(&self, x: &[f64]) -> Option<Vec<f64>> {
        Some((self.r)(x))
    }
    fn jacobian(&self, x: &[f64], _: &[f64], _: Accuracy) -> Option<(Matrix, Accuracy)> {
        Some((matrix(&(self.j)(x)), Accuracy::Final))
    }
}

fn matrix(rows: &[Vec<f64>]) -> Matrix {
    let mut m = Matrix::zeros(rows.len(), rows[0].len());
    for (i, row) in rows.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            m.set(i, j, *v);
        }
    }
    m
}

fn solve(p: &Mgh, x0: &[f64]) -> Outcome {
    let inf = vec![f64::INFINITY; x0.len()];
    let lo: Vec<f64> = inf.iter().map(|v| -v).collect();
    let options = Options { max_iterations: 2000, ..Options::default() };
    minimise(p, x0, &lo, &inf, &options)
}

/// Converged, to the tabulated f (6 significant digits, so within 1e-5 relative; or below `zero`
/// for the problems whose minimum is 0).
fn reaches(name: &str, o: &Outcome, f: f64, zero: f64) {
    assert!(o.stop.converged(), "{name}: {:?} after {} iterations at {:?}", o.stop, o.iterations, o.x);
    if f == 0.0 {
        assert!(o.sum_of_squares <= zero, "{name}: f = {:e} at {:?}", o.sum_of_squares, o.x);
    } else {
        assert!(((o.sum_of_squares - f) / f).abs() < 1e-5, "{name}: f = {} against {f}", o.sum_of_squares);
    }
}

fn near(name: &str, x: &[f64], want: &[f64], rel: f64) {
    for (x, w) in x.iter().zip(want) {
        let tol = if *w == 0.0 { rel } else { rel * w.abs() };
        assert!((x - w).abs() <= tol, "{name}: {x} against {w}");
    }
}

#[test]
fn rosenbrock() {
    let p = Mgh {
        r: |x| vec![10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]],
        j: |x| vec![vec![-20.0 * x[0], 10.0], vec![-1.0, 0.0]],
    };
    let o = solve(&p, &[-1.2, 1.0]);
    reaches("Rosenbrock", &o, 0.0, 1e-20);
    near("Rosenbrock", &o.x, &[1.0, 1.0], 1e-9);
}

/// From the standard start the method may find the global minimum 0 at (5, 4) or the local one
/// f = 48.9842 at (11.41, -0.8968); both are tabulated.
#[test]
fn freudenstein_roth() {
    let p = Mgh {
        r: |x| {
            vec![-13.0 + x[0] + ((5.0 - x[1]) * x[1] - 2.0) * x[1], -29.0 + x[0] + ((x[1] + 1.0) * x[1] - 14.0) * x[1]]
        },
        j: |x| vec![vec![1.0, 10.0 * x[1] - 3.0 * x[1] * x[1] - 2.0], vec![1.0, 3.0 * x[1] * x[1] + 2.0 * x[1] - 14.0]],
    };
    let o = solve(&p, &[0.5, -2.0]);
    if o.sum_of_squares < 1.0 {
        reaches("Freudenstein-Roth", &o, 0.0, 1e-20);
        near("Freudenstein-Roth", &o.x, &[5.0, 4.0], 1e-9);
    } else {
        reaches("Freudenstein-Roth", &o, 48.9842, 0.0);
        near("Freudenstein-Roth", &o.x, &[11.41, -0.8968], 1e-3);
    }
}

#[test]
fn powell_badly_scaled() {
    let p = Mgh {
        r: |x| vec![1e4 * x[0] * x[1] - 1.0, (-x[0]).exp() + (-x[1]).exp() - 1.0001],
        j: |x| vec![vec![1e4 * x[1], 1e4 * x[0]], vec![-(-x[0]).exp(), -(-x[1]).exp()]],
    };
    let o = solve(&p, &[0.0, 1.0]);
    reaches("Powell badly scaled", &o, 0.0, 1e-20);
    near("Powell badly scaled", &o.x, &[1.098e-5, 9.106], 1e-3);
}

#[test]
fn brown_badly_scaled() {
    let p = Mgh {
        r: |x| vec![x[0] - 1e6, x[1] - 2e-6, x[0] * x[1] - 2.0],
        j: |x| vec![vec![1.0, 0.0], vec![0.0, 1.0], vec![x[1], x[0]]],
    };
    let o = solve(&p, &[1.0, 1.0]);
    // x1 = 1e6 carries round-off of 1e-10 into r1.
    reaches("Brown badly scaled", &o, 0.0, 1e-18);
    near("Brown badly scaled", &o.x, &[1e6, 2e-6], 1e-9);
}

#[test]
fn beale() {
    let p = Mgh {
        r: |x| (1..=3).map(|i| [1.5, 2.25, 2.625][i - 1] - x[0] * (1.0 - x[1].powi(i as i32))).collect(),
        j: |x| (1..=3).map(|i: i32| vec![-(1.0 - x[1].powi(i)), x[0] * i as f64 * x[1].powi(i - 1)]).collect(),
    };
    let o = solve(&p, &[1.0, 1.0]);
    reaches("Beale", &o, 0.0, 1e-20);
    near("Beale", &o.x, &[3.0, 0.5], 1e-8);
}

#[test]
fn jennrich_sampson() {
    let p = Mgh {
        r: |x| (1..=10).map(|i| i as f64).map(|i| 2.0 + 2.0 * i - ((i * x[0]).exp() + (i * x[1]).exp())).collect(),
        j: |x| (1..=10).map(|i| i as f64).map(|i| vec![-i * (i * x[0]).exp(), -i * (i * x[1]).exp()]).collect(),
    };
    let o = solve(&p, &[0.3, 0.4]);
    reaches("Jennrich-Sampson", &o, 124.362, 0.0);
    near("Jennrich-Sampson", &o.x, &[0.2578, 0.2578], 1e-3);
}

#[test]
fn helical_valley() {
    fn theta(x: &[f64]) -> f64 {
        let t = (x[1] / x[0]).atan() / (2.0 * PI);
        if x[0] < 0.0 {
            t + 0.5
        } else {
            t
        }
    }
    let p = Mgh {
        r: |x| vec![10.0 * (x[2] - 10.0 * theta(x)), 10.0 * (x[0].hypot(x[1]) - 1.0), x[2]],
        j: |x| {
            let q = x[0] * x[0] + x[1] * x[1];
            let rho = q.sqrt();
            vec![
                vec![100.0 * x[1] / (2.0 * PI * q), -100.0 * x[0] / (2.0 * PI * q), 10.0],
                vec![10.0 * x[0] / rho, 10.0 * x[1] / rho, 0.0],
                vec![0.0, 0.0, 1.0],
            ]
        },
    };
    let o = solve(&p, &[-1.0, 0.0, 0.0]);
    reaches("Helical valley", &o, 0.0, 1e-20);
    near("Helical valley", &o.x, &[1.0, 0.0, 0.0], 1e-9);
}

const BARD_Y: [f64; 15] = [0.14, 0.18, 0.22, 0.25, 0.29, 0.32, 0.35, 0.39, 0.37, 0.58, 0.73, 0.96, 1.34, 2.10, 4.39];

#[test]
fn bard() {
    fn uvw(i: usize) -> (f64, f64, f64) {
        let (u, v) = (i as f64, 16.0 - i as f64);
        (u, v, u.min(v))
    }
    let p = Mgh {
        r: |x| {
            (1..=15)
                .map(|i| {
                    let (u, v, w) = uvw(i);
                    BARD_Y[i - 1] - (x[0] + u / (v * x[1] + w * x[2]))
                })
                .collect()
        },
        j: |x| {
            (1..=15)
                .map(|i| {
                    let (u, v, w) = uvw(i);
                    let q = (v * x[1] + w * x[2]).powi(2);
                    vec![-1.0, u * v / q, u * w / q]
                })
                .collect()
        },
    };
    reaches("Bard", &solve(&p, &[1.0, 1.0, 1.0]), 8.21487e-3, 0.0);
}

const MEYER_Y: [f64; 16] = [
    34780.0, 28610.0, 23650.0, 19630.0, 16370.0, 13720.0, 11540.0, 9744.0, 8261.0, 7030.0, 6005.0, 5147.0, 4427.0,
    3820.0, 3307.0, 2872.0,
];

#[test]
fn meyer() {
    let t = |i: usize| 45.0 + 5.0 * i as f64;
    let p = Mgh {
        r: |x| (1..=16).map(|i| x[0] * (x[1] / (45.0 + 5.0 * i as f64 + x[2])).exp() - MEYER_Y[i - 1]).collect(),
        j: |x| {
            (1..=16)
                .map(|i| {
                    let d = 45.0 + 5.0 * i as f64 + x[2];
                    let e = (x[1] / d).exp();
                    vec![e, x[0] * e / d, -x[0] * x[1] * e / (d * d)]
                })
                .collect()
        },
    };
    assert_eq!(t(1), 50.0);
    reaches("Meyer", &solve(&p, &[0.02, 4000.0, 250.0]), 87.9458, 0.0);
}

#[test]
fn box_three_dimensional() {
    let p = Mgh {
        r: |x| {
            (1..=10)
                .map(|i| 0.1 * i as f64)
                .map(|t| (-t * x[0]).exp() - (-t * x[1]).exp() - x[2] * ((-t).exp() - (-10.0 * t).exp()))
                .collect()
        },
        j: |x| {
            (1..=10)
                .map(|i| 0.1 * i as f64)
                .map(|t| vec![-t * (-t * x[0]).exp(), t * (-t * x[1]).exp(), -((-t).exp() - (-10.0 * t).exp())])
                .collect()
        },
    };
    reaches("Box 3-D", &solve(&p, &[0.0, 10.0, 20.0]), 0.0, 1e-20);
}

const KO_Y: [f64; 11] = [0.1957, 0.1947, 0.1735, 0.1600, 0.0844, 0.0627, 0.0456, 0.0342, 0.0323, 0.0235, 0.0246];
const KO_U: [f64; 11] = [4.0, 2.0, 1.0, 0.5, 0.25, 0.167, 0.125, 0.1, 0.0833, 0.0714, 0.0625];

#[test]
fn kowalik_osborne() {
    let p = Mgh {
        r: |x| {
            (0..11)
                .map(|i| {
                    let u = KO_U[i];
                    KO_Y[i] - x[0] * (u * u + u * x[1]) / (u * u + u * x[2] + x[3])
                })
                .collect()
        },
        j: |x| {
            (0..11)
                .map(|i| {
                    let u = KO_U[i];
                    let (num, den) = (u * u + u * x[1], u * u + u * x[2] + x[3]);
                    vec![-num / den, -x[0] * u / den, x[0] * num * u / (den * den), x[0] * num / (den * den)]
                })
                .collect()
        },
    };
    reaches("Kowalik-Osborne", &solve(&p, &[0.25, 0.39, 0.415, 0.39]), 3.07505e-4, 0.0);
}

/// Rosenbrock with x1 <= 0.5: on the bound, f(0.5, x2) = 100 (x2 - 0.25)^2 + 0.25 is least at
/// x2 = 0.25, and the gradient there pushes x1 outward (the bound is active).
#[test]
fn a_bound_holds_the_minimum_on_it() {
    let p = Mgh {
        r: |x| vec![10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]],
        j: |x| vec![vec![-20.0 * x[0], 10.0], vec![-1.0, 0.0]],
    };
    let o = minimise(&p, &[-1.2, 1.0], &[-2.0, -2.0], &[0.5, 2.0], &Options::default());
    assert!(o.stop.converged(), "{:?}", o.stop);
    near("bounded Rosenbrock", &o.x, &[0.5, 0.25], 1e-9);
    assert!((o.sum_of_squares - 0.25).abs() < 1e-12, "{}", o.sum_of_squares);
    // A start outside the box is brought into it, and a fixed variable (lo = hi) stays fixed.
    let o = minimise(&p, &[3.0, 1.0], &[0.8, -2.0], &[0.8, 2.0], &Options::default());
    assert!(o.stop.converged(), "{:?}", o.stop);
    near("fixed x1", &o.x, &[0.8, 0.64], 1e-9);
}

/// r = A x - b, whose steering Jacobian is A off by 0.2 in two entries (so its gradient vanishes
/// elsewhere than A's) and whose final one is A; `finals` counts the final Jacobians asked for.
struct Skewed {
    trusted: bool,
    finals: std::cell::Cell<usize>,
}

const SKEWED_A: [[f64; 2]; 3] = [[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]];
const SKEWED_B: [f64; 3] = [1.0, 2.0, 0.0];

impl Problem for Skewed {
    fn residuals(&self, x: &[f64]) -> Option<Vec<f64>> {
        Some(SKEWED_A.iter().zip(SKEWED_B).map(|(a, b)| a[0] * x[0] + a[1] * x[1] - b).collect())
    }
    fn jacobian(&self, _: &[f64], _: &[f64], accuracy: Accuracy) -> Option<(Matrix, Accuracy)> {
        let mut rows: Vec<Vec<f64>> = SKEWED_A.iter().map(|a| a.to_vec()).collect();
        if accuracy == Accuracy::Final {
            self.finals.set(self.finals.get() + 1);
        } else {
            (rows[0][1], rows[1][0]) = (0.2, 0.2);
        }
        // An untrusted problem says its steering Jacobian is final.
        Some((matrix(&rows), if self.trusted { accuracy } else { Accuracy::Final }))
    }
}

/// Steered by a wrong Jacobian, the method still ends at the least-squares solution, which the
/// normal equations give in closed form: A^T A = [[2, 1], [1, 2]], A^T b = [1, 2], so x = (0, 1),
/// f = 3; and it reports the final Jacobian there. Taking the steering one as final stops elsewhere.
#[test]
fn a_final_jacobian_corrects_the_steered_optimum() {
    let inf = [f64::INFINITY; 2];
    let solve = |trusted| {
        let p = Skewed { trusted, finals: std::cell::Cell::new(0) };
        (minimise(&p, &[3.0, -2.0], &[-inf[0], -inf[1]], &inf, &Options::default()), p.finals.get())
    };
    let (o, finals) = solve(true);
    reaches("skewed", &o, 3.0, 0.0);
    near("skewed", &o.x, &[0.0, 1.0], 1e-9);
    assert!(finals >= 1);
    for (i, a) in SKEWED_A.iter().enumerate() {
        assert_eq!([o.jacobian.get(i, 0), o.jacobian.get(i, 1)], *a);
    }
    let (steered, _) = solve(false);
    assert!(steered.stop.converged());
    assert!((steered.x[0] - 0.0).abs() > 1e-2, "{:?}", steered.x);
}
