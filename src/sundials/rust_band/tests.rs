//! The Rust band solver against `SUNLinSol_Band` on the same matrices and right-hand sides.

use super::super::context::Context;
use super::*;
use sundials_sys as s;

use crate::sundials::test_rng::Lcg;

/// How to draw a matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    /// Diagonally dominant by columns: no row exchanges.
    Dominant,
    /// Uniform entries: exchanges here and there.
    Random,
    /// Subdiagonal entries 4 times the rest: exchanges at most steps (larger factors shrink the
    /// pivots geometrically until they underflow to zero, for both solvers alike).
    Exchanges,
    /// Dominant but for a small a_00 over a large a_10, like IDA's algebraic boundary row:
    /// one exchange, at k = 0.
    BoundaryRow,
    /// Dominant but |a_10| = |a_00|: SUNDIALS keeps the first of equal candidates.
    Tie,
}

/// A dense copy of a band matrix, for residuals.
struct Dense {
    n: usize,
    a: Vec<f64>,
}

impl Dense {
    fn residual(&self, x: &[f64], b: &[f64]) -> f64 {
        (0..self.n)
            .map(|i| ((0..self.n).map(|j| self.a[i * self.n + j] * x[j]).sum::<f64>() - b[i]).abs())
            .fold(0.0, f64::max)
    }
}

/// Two identical band matrices (one for each solver: SUNLinSol_Band factors in place).
unsafe fn matrices(
    ctx: &Context,
    n: usize,
    mu: usize,
    ml: usize,
    kind: Kind,
    rng: &mut Lcg,
) -> (SUNMatrix, SUNMatrix, Dense) {
    let (a, b) =
        (s::SUNBandMatrix(n as _, mu as _, ml as _, ctx.raw()), s::SUNBandMatrix(n as _, mu as _, ml as _, ctx.raw()));
    assert!(!a.is_null() && !b.is_null());
    let mut dense = Dense { n, a: vec![0.0; n * n] };
    let ldim = s::SUNBandMatrix_LDim(a) as usize;
    let smu = s::SUNBandMatrix_StoredUpperBandwidth(a) as usize;
    let (da, db) = (s::SUNBandMatrix_Data(a), s::SUNBandMatrix_Data(b));
    for j in 0..n {
        let mut column = 0.0;
        for i in j.saturating_sub(mu)..=(n - 1).min(j + ml) {
            let mut v = rng.symmetric();
            if kind == Kind::Exchanges && i == j + 1 {
                v = 4.0 * v.signum();
            }
            if i != j {
                column += v.abs();
            }
            dense.a[i * n + j] = v;
        }
        if matches!(kind, Kind::Dominant | Kind::BoundaryRow | Kind::Tie) {
            dense.a[j * n + j] = (column + 0.5) * if rng.symmetric() < 0.0 { -1.0 } else { 1.0 };
        }
        if kind == Kind::BoundaryRow && j == 0 && n > 1 && ml > 0 {
            dense.a[0] = 1.0;
            dense.a[n] = 2.7e4;
        }
        if kind == Kind::Tie && j == 0 && n > 1 && ml > 0 {
            dense.a[n] = -dense.a[0];
        }
        for i in j.saturating_sub(mu)..=(n - 1).min(j + ml) {
            *da.add(j * ldim + smu + i - j) = dense.a[i * n + j];
            *db.add(j * ldim + smu + i - j) = dense.a[i * n + j];
        }
    }
    (a, b, dense)
}

unsafe fn serial(ctx: &Context, values: &[f64]) -> N_Vector {
    let v = s::N_VNew_Serial(values.len() as _, ctx.raw());
    if !values.is_empty() {
        std::slice::from_raw_parts_mut(s::N_VGetArrayPointer(v), values.len()).copy_from_slice(values);
    }
    v
}

unsafe fn values(v: N_Vector) -> Vec<f64> {
    let n = s::N_VGetLength(v) as usize;
    if n == 0 {
        return Vec::new();
    }
    std::slice::from_raw_parts(s::N_VGetArrayPointer(v), n).to_vec()
}

/// kappa_inf(A) = ||A||_inf ||A^-1||_inf, A^-1 column by column from SUNDIALS' band solver
/// (factored already).
unsafe fn condition(ctx: &Context, reference: SUNLinearSolver, am: SUNMatrix, dense: &Dense) -> f64 {
    let n = dense.n;
    let mut row_sums = vec![0.0; n];
    let (e, col) = (serial(ctx, &vec![0.0; n]), serial(ctx, &vec![0.0; n]));
    for j in 0..n {
        let mut unit = vec![0.0; n];
        unit[j] = 1.0;
        std::slice::from_raw_parts_mut(s::N_VGetArrayPointer(e), n).copy_from_slice(&unit);
        assert_eq!(s::SUNLinSolSolve(reference, am, col, e, 0.0), 0);
        row_sums.iter_mut().zip(values(col)).for_each(|(r, v)| *r += v.abs());
    }
    s::N_VDestroy(e);
    s::N_VDestroy(col);
    let inverse = row_sums.iter().fold(0.0, |m: f64, &v| m.max(v));
    let a = (0..n).map(|i| dense.a[i * n..(i + 1) * n].iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max);
    a * inverse
}

/// gamma_k = k u / (1 - k u), u = 2^-53.
fn gamma(k: usize) -> f64 {
    let ku = k as f64 * f64::EPSILON / 2.0;
    ku / (1.0 - ku)
}

/// How far two backward-stable solutions of A x = b may lie apart, relative to ||x||_inf: LU with
/// partial pivoting gives the exact solution of (A + dA) x = b with ||dA||_inf <= gamma_3n rho
/// ||A||_inf, rho <= 2 the growth factor of a tridiagonal matrix (Higham, *Accuracy and
/// Stability of Numerical Algorithms*, theorems 9.5 and 9.14), so each solution lies within
/// 2 gamma_3n kappa_inf(A) of x to first order, and the two within twice that. (The Rust solver
/// and `bandGBTRS` differ only in the back substitution: reciprocal pivots and scaled rows.)
fn tridiagonal_bound(n: usize, kappa: f64) -> f64 {
    4.0 * gamma(3 * n.max(1)) * kappa
}

/// Factor and solve with both solvers; the Rust solution's factors, the largest difference from
/// SUNDIALS' relative to the largest entry, and kappa_inf(A).
unsafe fn compare(n: usize, mu: usize, ml: usize, kind: Kind, rng: &mut Lcg) -> (Factors, f64, f64) {
    let ctx = Context::new().unwrap();
    let (am, bm, dense) = matrices(&ctx, n, mu, ml, kind, rng);
    let rhs: Vec<f64> = (0..n).map(|_| rng.symmetric()).collect();
    let (b, x_ref, x_rust) = (serial(&ctx, &rhs), serial(&ctx, &vec![0.0; n]), serial(&ctx, &vec![0.0; n]));
    let reference = s::SUNLinSol_Band(b, am, ctx.raw());
    let rust = new(ctx.raw(), n);
    assert_eq!(s::SUNLinSolGetType(rust), s::SUNLinSolGetType(reference));
    assert_eq!(s::SUNLinSolGetID(rust), s::SUNLinearSolver_ID_SUNLINEARSOLVER_CUSTOM);
    assert_eq!(s::SUNLinSolInitialize(reference), 0);
    assert_eq!(s::SUNLinSolInitialize(rust), 0);
    let flags = (s::SUNLinSolSetup(reference, am), s::SUNLinSolSetup(rust, bm));
    let what = format!("n={n} mu={mu} ml={ml} {kind:?}");
    assert_eq!(flags, (0, 0), "{what}: setup flags");
    assert_eq!(s::SUNLinSolSolve(reference, am, x_ref, b, 0.0), 0);
    assert_eq!(s::SUNLinSolSolve(rust, bm, x_rust, b, 0.0), 0);
    let (xr, xs) = (values(x_ref), values(x_rust));
    let scale = xr.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
    let diff = xr.iter().zip(&xs).fold(0.0, |m: f64, (a, b)| m.max((a - b).abs())) / scale.max(f64::MIN_POSITIVE);
    let kappa = condition(&ctx, reference, am, &dense);
    // Independently of SUNDIALS: the residual is at round-off.
    let residual = dense.residual(&xs, &rhs);
    let a_max = dense.a.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
    assert!(residual <= 1e-10 * a_max * scale.max(1.0), "{what}: residual {residual:e}");
    // Solving in place (x = b) gives the same.
    let inplace = serial(&ctx, &rhs);
    assert_eq!(s::SUNLinSolSolve(rust, bm, inplace, inplace, 0.0), 0);
    assert_eq!(values(inplace), xs, "{what}: in place");
    let factors = content(rust).unwrap().factors;
    for v in [b, x_ref, x_rust, inplace] {
        s::N_VDestroy(v);
    }
    s::SUNLinSolFree(reference);
    s::SUNLinSolFree(rust);
    s::SUNMatDestroy(am);
    s::SUNMatDestroy(bm);
    (factors, diff, kappa)
}

#[test]
fn tridiagonal_solutions_agree_with_sundials_band_solver_to_the_rounding_bound() {
    let mut rng = Lcg(1);
    let mut seen = Vec::new();
    for n in [1, 2, 3, 4, 7, 50, 401] {
        for kind in [Kind::Dominant, Kind::Random, Kind::Exchanges, Kind::BoundaryRow, Kind::Tie] {
            for _ in 0..5 {
                // SAFETY: the helpers create, use and free their SUNDIALS objects.
                let (factors, diff, kappa) = unsafe { compare(n, 1, 1, kind, &mut rng) };
                let bound = tridiagonal_bound(n, kappa);
                assert!(diff <= bound, "n={n} {kind:?}: relative difference {diff:e}, bound {bound:e}");
                if kind == Kind::Dominant {
                    assert_eq!(factors, Factors::Thomas, "n={n}: a dominant matrix needs no exchanges");
                }
                if (kind == Kind::Exchanges || kind == Kind::BoundaryRow) && n > 1 {
                    assert_eq!(factors, Factors::TridiagonalPivoting, "n={n} {kind:?}");
                }
                seen.push(factors);
            }
        }
    }
    assert!(seen.contains(&Factors::Thomas) && seen.contains(&Factors::TridiagonalPivoting));
}

#[test]
fn wider_bands_solve_as_sundials_band_solver_does() {
    let mut rng = Lcg(2);
    for n in [1, 2, 3, 6, 40, 200] {
        for (mu, ml) in [(0, 0), (0, 1), (1, 0), (2, 1), (1, 2), (3, 2), (2, 4)] {
            for kind in [Kind::Dominant, Kind::Random, Kind::Exchanges, Kind::BoundaryRow, Kind::Tie] {
                // SAFETY: as above.
                let (factors, diff, _) = unsafe { compare(n, mu, ml, kind, &mut rng) };
                assert_eq!(factors, Factors::Band);
                // The general LU evaluates `bandGBTRF`/`bandGBTRS`'s expressions: bitwise equal.
                assert_eq!(diff, 0.0, "n={n} mu={mu} ml={ml} {kind:?}");
            }
        }
    }
}

/// A zero pivot gives SUNLinSol_Band's recoverable failure and last flag.
#[test]
fn zero_pivots_are_recoverable_failures_with_sundials_flag() {
    // (n, mu, ml, entries (i, j, value)), each singular at a different column.
    type Entries = Vec<(usize, usize, f64)>;
    let cases: Vec<(usize, usize, usize, Entries)> = vec![
        // Column 0 all zero.
        (4, 1, 1, vec![(0, 1, 1.0), (1, 1, 2.0), (2, 2, 3.0), (3, 3, 4.0), (2, 1, 1.0)]),
        // [[1, 1], [1, 1]] block: the second pivot cancels to zero.
        (3, 1, 1, vec![(0, 0, 1.0), (0, 1, 1.0), (1, 0, 1.0), (1, 1, 1.0), (2, 2, 5.0)]),
        // The last diagonal zero.
        (3, 1, 1, vec![(0, 0, 2.0), (1, 1, 2.0), (0, 1, 0.5)]),
        // Wider band, zero pivot after an exchange.
        (5, 2, 2, vec![(0, 0, 1.0), (1, 0, 2.0), (0, 1, 2.0), (1, 1, 4.0), (2, 2, 1.0), (3, 3, 1.0), (4, 4, 1.0)]),
    ];
    let ctx = Context::new().unwrap();
    for (n, mu, ml, entries) in cases {
        // SAFETY: matrices of the stated shape, entries inside the band; objects freed below.
        unsafe {
            let (a, b) = (
                s::SUNBandMatrix(n as _, mu as _, ml as _, ctx.raw()),
                s::SUNBandMatrix(n as _, mu as _, ml as _, ctx.raw()),
            );
            for &(i, j, v) in &entries {
                *s::SUNBandMatrix_Column(a, j as _).offset(i as isize - j as isize) = v;
                *s::SUNBandMatrix_Column(b, j as _).offset(i as isize - j as isize) = v;
            }
            let template = serial(&ctx, &vec![0.0; n]);
            let reference = s::SUNLinSol_Band(template, a, ctx.raw());
            let rust = new(ctx.raw(), n);
            let flag = s::SUNLinSolSetup(reference, a);
            assert_eq!(flag, s::SUNLS_LUFACT_FAIL as c_int, "SUNDIALS on {entries:?}");
            assert_eq!(s::SUNLinSolSetup(rust, b), flag, "{entries:?}");
            assert!(s::SUNLinSolLastFlag(reference) > 0);
            assert_eq!(s::SUNLinSolLastFlag(rust), s::SUNLinSolLastFlag(reference), "{entries:?}");
            // No factors to solve with: an error, not a wrong answer.
            assert_eq!(s::SUNLinSolSolve(rust, b, template, template, 0.0), ILL_INPUT);
            s::N_VDestroy(template);
            s::SUNLinSolFree(reference);
            s::SUNLinSolFree(rust);
            s::SUNMatDestroy(a);
            s::SUNMatDestroy(b);
        }
    }
}

/// Solutions that decay from row to row into the subnormal range (as Newton corrections do ahead
/// of a loading front): SUNDIALS carries subnormals, the Rust substitutions flush them to zero of
/// the same sign. Every entry agrees with SUNDIALS' to the rounding bound plus the flushed amount
/// (less than the smallest normal number).
#[test]
fn subnormal_entries_are_flushed_and_the_rest_agrees_with_sundials() {
    let ctx = Context::new().unwrap();
    let n = 160;
    // Rows with IDA's boundary row (one exchange) and without: both tridiagonal paths.
    for (boundary_row, expected) in [(false, Factors::Thomas), (true, Factors::TridiagonalPivoting)] {
        // SAFETY: objects made here, used on this thread and freed at the end.
        unsafe {
            let (am, bm) = (s::SUNBandMatrix(n, 1, 1, ctx.raw()), s::SUNBandMatrix(n, 1, 1, ctx.raw()));
            for m in [am, bm] {
                for j in 0..n as usize {
                    let column = s::SUNBandMatrix_Column(m, j as _);
                    *column = if boundary_row && j == 0 { 1e-3 } else { 1.0 };
                    if j + 1 < n as usize {
                        *column.add(1) = if boundary_row && j == 0 { 1.0 } else { -1e-3 };
                        // (j + 1, j)
                    }
                    if j > 0 {
                        *column.sub(1) = -1e-3; // (j - 1, j)
                    }
                }
            }
            let mut rhs = vec![0.0; n as usize];
            rhs[0] = 1.0;
            rhs[1] = -0.5;
            let (b, x_ref, x_rust) = (serial(&ctx, &rhs), serial(&ctx, &rhs), serial(&ctx, &rhs));
            let (reference, rust) = (s::SUNLinSol_Band(b, am, ctx.raw()), new(ctx.raw(), n as usize));
            assert_eq!((s::SUNLinSolSetup(reference, am), s::SUNLinSolSetup(rust, bm)), (0, 0));
            assert_eq!(content(rust).unwrap().factors, expected);
            assert_eq!(s::SUNLinSolSolve(reference, am, x_ref, b, 0.0), 0);
            assert_eq!(s::SUNLinSolSolve(rust, bm, x_rust, b, 0.0), 0);
            let (xr, xs) = (values(x_ref), values(x_rust));
            assert!(xr.iter().any(|v| v.is_subnormal()), "the case reaches the subnormal range");
            assert!(!xs.iter().any(|v| v.is_subnormal()), "no subnormal survives");
            // The matrices are diagonally dominant (|a_jj| >= 1, off-diagonal 1e-3 but for the
            // boundary row), kappa_inf below 2.1e3 either way; the bound with kappa = 1e4.
            let scale = xr.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
            let bound = tridiagonal_bound(n as usize, 1e4) * scale + f64::MIN_POSITIVE;
            for (i, (a, b)) in xr.iter().zip(&xs).enumerate() {
                assert!((a - b).abs() <= bound, "row {i}: {a:e} vs {b:e}");
            }
            for v in [b, x_ref, x_rust] {
                s::N_VDestroy(v);
            }
            s::SUNLinSolFree(reference);
            s::SUNLinSolFree(rust);
            s::SUNMatDestroy(am);
            s::SUNMatDestroy(bm);
        }
    }
}

#[test]
fn solves_with_rust_vectors_too() {
    let ctx = Context::new().unwrap();
    let mut rng = Lcg(3);
    // SAFETY: a live matrix, solver and vectors of matching size, freed below.
    unsafe {
        let n = 30;
        let (a, b, dense) = matrices(&ctx, n, 1, 1, Kind::Exchanges, &mut rng);
        let rhs: Vec<f64> = (0..n).map(|_| rng.symmetric()).collect();
        let (x, r) = (super::super::rust_vector::new(ctx.raw(), n), super::super::rust_vector::new(ctx.raw(), n));
        std::slice::from_raw_parts_mut(s::N_VGetArrayPointer(r), n).copy_from_slice(&rhs);
        let solver = new(ctx.raw(), n);
        assert_eq!(s::SUNLinSolSetup(solver, a), 0);
        assert_eq!(s::SUNLinSolSolve(solver, a, x, r, 0.0), 0);
        let xs = values(x);
        let scale = xs.iter().fold(1.0, |m: f64, v| m.max(v.abs()));
        assert!(dense.residual(&xs, &rhs) < 1e-13 * scale, "residual {:e}", dense.residual(&xs, &rhs));
        // A matrix of another size is refused, not read out of bounds.
        let small = s::SUNBandMatrix(5, 1, 1, ctx.raw());
        assert_eq!(s::SUNLinSolSetup(solver, small), ILL_INPUT);
        s::N_VDestroy(x);
        s::N_VDestroy(r);
        s::SUNLinSolFree(solver);
        s::SUNMatDestroy(a);
        s::SUNMatDestroy(b);
        s::SUNMatDestroy(small);
    }
}
