//! Every operation against SUNDIALS' serial vector on the same random data, through SUNDIALS'
//! generic `N_V*` entry points (as the integrators call them), including aliased arguments.

use super::super::context::Context;
use super::*;
use sundials_sys as s;

const LENGTHS: [usize; 7] = [0, 1, 7, 8, 9, 17, 1000];

use crate::sundials::test_rng::Lcg;

/// Mostly uniform in (-2, 2), with exact 0, +-1, +-0.5 and +-2 mixed in for the special cases.
fn value(rng: &mut Lcg) -> f64 {
    let special = [0.0, 1.0, -1.0, 0.5, -0.5, 2.0, -2.0];
    if rng.next() < 0.15 {
        special[rng.below(special.len())]
    } else {
        4.0 * rng.next() - 2.0
    }
}

/// The same data in a serial and a Rust vector.
struct Pair {
    serial: N_Vector,
    rust: N_Vector,
}

/// Run `op` on the serial vectors, then on the Rust ones: `op` gets the accessor of one kind.
fn on_both(mut op: impl FnMut(&dyn Fn(&Pair) -> N_Vector)) {
    op(&|p| p.serial);
    op(&|p| p.rust);
}

impl Pair {
    fn new(ctx: &Context, values: &[f64]) -> Self {
        // SAFETY: live context; the data is written through the array pointers, of this length.
        unsafe {
            let serial = s::N_VNew_Serial(values.len() as _, ctx.raw());
            let rust = new(ctx.raw(), values.len());
            assert!(!serial.is_null() && !rust.is_null());
            let p = Self { serial, rust };
            if !values.is_empty() {
                std::slice::from_raw_parts_mut(s::N_VGetArrayPointer(serial), values.len()).copy_from_slice(values);
                std::slice::from_raw_parts_mut(s::N_VGetArrayPointer(rust), values.len()).copy_from_slice(values);
            }
            p
        }
    }

    fn random(ctx: &Context, rng: &mut Lcg, n: usize) -> Self {
        Self::new(ctx, &(0..n).map(|_| value(rng)).collect::<Vec<_>>())
    }

    fn values(v: N_Vector) -> Vec<f64> {
        // SAFETY: a live vector of either kind; the serial vector of length 0 has no array.
        unsafe {
            let n = s::N_VGetLength(v) as usize;
            let p = s::N_VGetArrayPointer(v);
            if n == 0 || p.is_null() {
                Vec::new()
            } else {
                std::slice::from_raw_parts(p, n).to_vec()
            }
        }
    }

    /// Both vectors hold bitwise the same values.
    fn assert_same(&self, what: &str) {
        let (a, b) = (Self::values(self.serial), Self::values(self.rust));
        assert_eq!(a.len(), b.len(), "{what}: lengths");
        for (i, (x, y)) in a.iter().zip(&b).enumerate() {
            assert!(x.to_bits() == y.to_bits(), "{what}: element {i} of {}: serial {x:e}, rust {y:e}", a.len());
        }
    }
}

impl Drop for Pair {
    fn drop(&mut self) {
        // SAFETY: both were created in `new` and are destroyed once.
        unsafe {
            s::N_VDestroy(self.serial);
            s::N_VDestroy(self.rust);
        }
    }
}

/// Equal to round-off: relative 1e-14 of the scale.
fn assert_close(serial: f64, rust: f64, scale: f64, what: &str) {
    let ok = (serial.is_nan() && rust.is_nan()) || (serial - rust).abs() <= 1e-14 * scale.abs().max(f64::MIN_POSITIVE);
    assert!(ok, "{what}: serial {serial:e}, rust {rust:e}");
}

fn exact(serial: f64, rust: f64, what: &str) {
    assert!(serial.to_bits() == rust.to_bits(), "{what}: serial {serial:e}, rust {rust:e}");
}

pub(super) const COEFFICIENTS: [(f64, f64); 14] = [
    (1.0, 1.0),
    (1.0, -1.0),
    (-1.0, 1.0),
    (-1.0, -1.0),
    (1.0, 0.3),
    (0.3, 1.0),
    (-1.0, 0.3),
    (0.3, -1.0),
    (0.7, 0.7),
    (0.7, -0.7),
    (0.3, 2.5),
    (0.0, 2.5),
    (2.5, 0.0),
    (0.0, 0.0),
];

#[test]
#[cfg_attr(miri, ignore = "calls SUNDIALS (C), which Miri cannot run; see the miri module")]
fn the_vector_is_custom_and_clones_keep_its_kind() {
    let ctx = Context::new().unwrap();
    // SAFETY: live context and vectors, destroyed once.
    unsafe {
        let v = new(ctx.raw(), 5);
        assert_eq!(s::N_VGetVectorID(v), s::N_Vector_ID_SUNDIALS_NVEC_CUSTOM);
        assert_eq!(s::N_VGetLength(v), 5);
        let (mut lrw, mut liw) = (0, 0);
        s::N_VSpace(v, &mut lrw, &mut liw);
        assert_eq!((lrw, liw), (5, 1));
        let w = s::N_VClone(v);
        assert_eq!(s::N_VGetVectorID(w), s::N_Vector_ID_SUNDIALS_NVEC_CUSTOM);
        assert_eq!(Pair::values(w), vec![0.0; 5]);
        assert_ne!(s::N_VGetArrayPointer(w), s::N_VGetArrayPointer(v));
        let e = s::N_VCloneEmpty(v);
        assert!(s::N_VGetArrayPointer(e).is_null());
        assert_eq!(s::N_VGetLength(e), 5);
        // Operations on it see no data (rather than reading a null array)...
        s::N_VConst(1.0, e);
        assert_eq!(s::N_VMaxNorm(e), 0.0);
        // ...and a clone of it has data of its length.
        let f = s::N_VClone(e);
        assert_eq!(Pair::values(f), vec![0.0; 5]);
        s::N_VDestroy(f);
        // An empty clone given an array reads and writes it, and does not free it.
        let mut borrowed = [1.0, -2.0, 3.0, -4.0, 5.0];
        s::N_VSetArrayPointer(borrowed.as_mut_ptr(), e);
        assert_eq!(s::N_VMaxNorm(e), 5.0);
        s::N_VScale(2.0, e, e);
        s::N_VDestroy(e);
        assert_eq!(borrowed, [2.0, -4.0, 6.0, -8.0, 10.0]);
        // Zero-length vectors work too.
        let z = new(ctx.raw(), 0);
        let z2 = s::N_VClone(z);
        s::N_VConst(1.0, z2);
        assert_eq!(s::N_VMaxNorm(z2), 0.0);
        assert_eq!(s::N_VMin(z2), BIG_REAL);
        for x in [v, w, z, z2] {
            s::N_VDestroy(x);
        }
    }
}

#[test]
#[cfg_attr(miri, ignore = "calls SUNDIALS (C), which Miri cannot run; see the miri module")]
fn element_wise_operations_match_the_serial_vector_exactly() {
    let ctx = Context::new().unwrap();
    let mut rng = Lcg(20240607);
    for n in LENGTHS {
        // SAFETY: live vectors of equal length, of one kind per call.
        unsafe {
            for (a, b) in COEFFICIENTS {
                let (x, y, z) =
                    (Pair::random(&ctx, &mut rng, n), Pair::random(&ctx, &mut rng, n), Pair::new(&ctx, &vec![9.0; n]));
                on_both(|v| s::N_VLinearSum(a, v(&x), b, v(&y), v(&z)));
                z.assert_same(&format!("linear sum a={a} b={b} n={n}"));
                // Aliased: z = x, z = y, and x = y = z.
                on_both(|v| s::N_VLinearSum(a, v(&x), b, v(&y), v(&x)));
                x.assert_same(&format!("linear sum into x a={a} b={b} n={n}"));
                on_both(|v| s::N_VLinearSum(a, v(&x), b, v(&y), v(&y)));
                y.assert_same(&format!("linear sum into y a={a} b={b} n={n}"));
                on_both(|v| s::N_VLinearSum(a, v(&y), b, v(&y), v(&y)));
                y.assert_same(&format!("linear sum y, y into y a={a} b={b} n={n}"));
                on_both(|v| s::N_VLinearSum(a, v(&x), b, v(&x), v(&z)));
                z.assert_same(&format!("linear sum x, x into z a={a} b={b} n={n}"));
            }
            for c in [1.0, -1.0, 0.0, 0.3, -2.5] {
                let (x, z) = (Pair::random(&ctx, &mut rng, n), Pair::new(&ctx, &vec![9.0; n]));
                on_both(|v| s::N_VScale(c, v(&x), v(&z)));
                z.assert_same(&format!("scale c={c} n={n}"));
                on_both(|v| s::N_VScale(c, v(&x), v(&x)));
                x.assert_same(&format!("scale in place c={c} n={n}"));
                on_both(|v| s::N_VConst(c, v(&z)));
                z.assert_same(&format!("const c={c} n={n}"));
                let x = Pair::random(&ctx, &mut rng, n);
                on_both(|v| s::N_VAddConst(v(&x), c, v(&z)));
                z.assert_same(&format!("add const c={c} n={n}"));
                on_both(|v| s::N_VAddConst(v(&x), c, v(&x)));
                x.assert_same(&format!("add const in place c={c} n={n}"));
                let x = Pair::random(&ctx, &mut rng, n);
                on_both(|v| s::N_VCompare(c.abs(), v(&x), v(&z)));
                z.assert_same(&format!("compare c={c} n={n}"));
                on_both(|v| s::N_VCompare(c.abs(), v(&x), v(&x)));
                x.assert_same(&format!("compare in place c={c} n={n}"));
            }
            type Binary = unsafe extern "C" fn(N_Vector, N_Vector, N_Vector);
            for (name, op) in [("prod", s::N_VProd as Binary), ("div", s::N_VDiv as Binary)] {
                let (x, y, z) =
                    (Pair::random(&ctx, &mut rng, n), Pair::random(&ctx, &mut rng, n), Pair::new(&ctx, &vec![9.0; n]));
                // No zero divisors: Inf and NaN patterns are not what is being compared here.
                on_both(|v| s::N_VAbs(v(&y), v(&y)));
                on_both(|v| s::N_VAddConst(v(&y), 0.25, v(&y)));
                on_both(|v| op(v(&x), v(&y), v(&z)));
                z.assert_same(&format!("{name} n={n}"));
                on_both(|v| op(v(&x), v(&y), v(&x)));
                x.assert_same(&format!("{name} into x n={n}"));
                on_both(|v| op(v(&x), v(&y), v(&y)));
                y.assert_same(&format!("{name} into y n={n}"));
                on_both(|v| op(v(&y), v(&y), v(&y)));
                y.assert_same(&format!("{name} y, y into y n={n}"));
            }
            type Unary = unsafe extern "C" fn(N_Vector, N_Vector);
            for (name, op) in [("abs", s::N_VAbs as Unary), ("inv", s::N_VInv as Unary)] {
                let (x, z) = (Pair::random(&ctx, &mut rng, n), Pair::new(&ctx, &vec![9.0; n]));
                on_both(|v| op(v(&x), v(&z)));
                z.assert_same(&format!("{name} n={n}"));
                on_both(|v| op(v(&x), v(&x)));
                x.assert_same(&format!("{name} in place n={n}"));
            }
            // InvTest leaves z untouched where x = 0 (the data has exact zeros).
            let (x, z) = (Pair::random(&ctx, &mut rng, n), Pair::new(&ctx, &vec![9.0; n]));
            assert_eq!(s::N_VInvTest(x.serial, z.serial), s::N_VInvTest(x.rust, z.rust), "inv test n={n}");
            z.assert_same(&format!("inv test n={n}"));
            assert_eq!(s::N_VInvTest(x.serial, x.serial), s::N_VInvTest(x.rust, x.rust), "inv test in place n={n}");
            x.assert_same(&format!("inv test in place n={n}"));
            let ones = Pair::new(&ctx, &vec![1.0; n]);
            assert_eq!(s::N_VInvTest(ones.serial, z.serial), s::N_VInvTest(ones.rust, z.rust));
            // Constraints c in {0, +-0.5 -> none, +-1, +-2} against x of both signs and zeros.
            let c: Vec<f64> = (0..n).map(|i| [0.0, 1.0, -1.0, 2.0, -2.0][i % 5]).collect();
            let (c, x, m) = (Pair::new(&ctx, &c), Pair::random(&ctx, &mut rng, n), Pair::new(&ctx, &vec![9.0; n]));
            assert_eq!(s::N_VConstrMask(c.serial, x.serial, m.serial), s::N_VConstrMask(c.rust, x.rust, m.rust));
            m.assert_same(&format!("constraint mask n={n}"));
            let positive = Pair::new(&ctx, &vec![1.0; n]);
            assert_eq!(
                s::N_VConstrMask(c.serial, positive.serial, m.serial),
                s::N_VConstrMask(c.rust, positive.rust, m.rust)
            );
            m.assert_same(&format!("constraint mask, satisfied, n={n}"));
        }
    }
}

/// gamma_k = k u / (1 - k u), u = 2^-53 (Higham, *Accuracy and Stability of Numerical
/// Algorithms*, section 3.1).
fn gamma(k: usize) -> f64 {
    let ku = k as f64 * f64::EPSILON / 2.0;
    ku / (1.0 - ku)
}

/// Two sums of the same n computed terms t_i in different orders: each lies within
/// gamma_{n-1} sum |t_i| of the exact sum of the t_i (recursive summation, Higham (4.4); the
/// lane sum's own bound, gamma_{n/8 + 6}, is smaller), so they differ by at most
/// 2 gamma_{n-1} sum |t_i|, i.e. relatively by 2 gamma_{n-1} kappa with kappa = sum |t_i| / |sum t_i|
/// the sum's condition number.
fn sums_agree(serial: f64, rust: f64, terms: impl Iterator<Item = f64>, what: &str) {
    let (n, abs_sum) = terms.fold((0, 0.0), |(n, s), t: f64| (n + 1, s + t.abs()));
    let bound = 2.0 * gamma(n.max(1)) * abs_sum * (1.0 + gamma(n.max(1)));
    assert!((serial - rust).abs() <= bound, "{what}: serial {serial:e}, rust {rust:e}, bound {bound:e}");
}

/// Norms sqrt(S / n) (or sqrt S) of sums S of n non-negative terms: the sums agree relatively to
/// 2 gamma_{n-1} (condition 1), which the square root halves, plus a rounding each of the
/// division and the root in either: relatively (gamma_n + 4u).
fn norms_agree(serial: f64, rust: f64, n: usize, what: &str) {
    let bound = (gamma(n.max(1)) + 2.0 * f64::EPSILON) * serial.max(rust);
    // (An empty vector's norm is 0 / 0 in both.)
    let ok = (serial - rust).abs() <= bound || (n == 0 && serial.is_nan() && rust.is_nan());
    assert!(ok, "{what}: serial {serial:e}, rust {rust:e}, bound {bound:e}");
}

#[test]
#[cfg_attr(miri, ignore = "calls SUNDIALS (C), which Miri cannot run; see the miri module")]
fn reductions_agree_with_the_serial_vector_to_their_rounding_bound() {
    let ctx = Context::new().unwrap();
    let mut rng = Lcg(7);
    for n in LENGTHS {
        // SAFETY: live vectors of equal length, of one kind per call.
        unsafe {
            let (x, y, w) =
                (Pair::random(&ctx, &mut rng, n), Pair::random(&ctx, &mut rng, n), Pair::random(&ctx, &mut rng, n));
            let id = Pair::new(&ctx, &(0..n).map(|i| [1.0, 0.0, -1.0, 1.0][i % 4]).collect::<Vec<_>>());
            let (xv, yv, wv, idv) =
                (Pair::values(x.serial), Pair::values(y.serial), Pair::values(w.serial), Pair::values(id.serial));
            let products = || xv.iter().zip(&yv).map(|(a, b)| a * b);
            let squares = || xv.iter().zip(&wv).map(|(a, b)| (a * b) * (a * b));
            let masked = || squares().zip(&idv).map(|(t, &m)| if m > 0.0 { t } else { 0.0 });
            let what = |op: &str| format!("{op} n={n}");
            sums_agree(s::N_VDotProd(x.serial, y.serial), s::N_VDotProd(x.rust, y.rust), products(), &what("dot"));
            let sq = s::N_VWSqrSumLocal(x.serial, w.serial);
            sums_agree(sq, s::N_VWSqrSumLocal(x.rust, w.rust), squares(), &what("weighted square sum"));
            let sqm = s::N_VWSqrSumMaskLocal(x.serial, w.serial, id.serial);
            sums_agree(sqm, s::N_VWSqrSumMaskLocal(x.rust, w.rust, id.rust), masked(), &what("masked square sum"));
            let norm = s::N_VWrmsNorm(x.serial, w.serial);
            norms_agree(norm, s::N_VWrmsNorm(x.rust, w.rust), n, &what("wrms norm"));
            let masked_norm = s::N_VWrmsNormMask(x.serial, w.serial, id.serial);
            norms_agree(masked_norm, s::N_VWrmsNormMask(x.rust, w.rust, id.rust), n, &what("masked wrms norm"));
            let l2 = s::N_VWL2Norm(x.serial, w.serial);
            norms_agree(l2, s::N_VWL2Norm(x.rust, w.rust), n, &what("wl2 norm"));
            let l1 = s::N_VL1Norm(x.serial);
            sums_agree(l1, s::N_VL1Norm(x.rust), xv.iter().copied(), &what("l1 norm"));
            // Extremes are exact.
            exact(s::N_VMaxNorm(x.serial), s::N_VMaxNorm(x.rust), &what("max norm"));
            if n > 0 {
                // (The serial vector reads x[0] even when empty.)
                exact(s::N_VMin(x.serial), s::N_VMin(x.rust), &what("min"));
                exact(s::N_VMinLocal(x.serial), s::N_VMinLocal(x.rust), &what("min local"));
            }
            exact(s::N_VMinQuotient(x.serial, y.serial), s::N_VMinQuotient(x.rust, y.rust), &what("min quotient"));
            let zeros = Pair::new(&ctx, &vec![0.0; n]);
            exact(
                s::N_VMinQuotient(x.serial, zeros.serial),
                s::N_VMinQuotient(x.rust, zeros.rust),
                &what("min quotient, no denominator"),
            );
            // Aliased reductions.
            let xx = s::N_VDotProd(x.serial, x.serial);
            sums_agree(xx, s::N_VDotProd(x.rust, x.rust), xv.iter().map(|a| a * a), &what("dot x x"));
            let nx = s::N_VWrmsNorm(x.serial, x.serial);
            norms_agree(nx, s::N_VWrmsNorm(x.rust, x.rust), n, &what("wrms norm x x"));
            // The local versions are the global ones.
            exact(s::N_VDotProdLocal(x.rust, y.rust), s::N_VDotProd(x.rust, y.rust), &what("dot local"));
            exact(s::N_VMaxNormLocal(x.serial), s::N_VMaxNormLocal(x.rust), &what("max norm local"));
            exact(s::N_VL1NormLocal(x.rust), s::N_VL1Norm(x.rust), &what("l1 local"));
        }
    }
}

/// The serial vector's fused operations enabled (otherwise SUNDIALS' generic fallback runs).
fn fused(p: &Pair) -> &Pair {
    // SAFETY: a live serial vector.
    assert_eq!(unsafe { s::N_VEnableFusedOps_Serial(p.serial, 1) }, 0);
    p
}

#[test]
#[cfg_attr(miri, ignore = "calls SUNDIALS (C), which Miri cannot run; see the miri module")]
fn fused_and_array_operations_match_the_serial_vector() {
    let ctx = Context::new().unwrap();
    let mut rng = Lcg(99);
    for n in LENGTHS {
        for nvec in 1..=6 {
            for fused_serial in [false, true] {
                // SAFETY: live vectors of equal length; arrays of nvec handles and coefficients.
                unsafe {
                    let mk = |rng: &mut Lcg| {
                        let p = Pair::random(&ctx, rng, n);
                        if fused_serial {
                            fused(&p);
                        }
                        p
                    };
                    let xs: Vec<Pair> = (0..nvec).map(|_| mk(&mut rng)).collect();
                    let ys: Vec<Pair> = (0..nvec).map(|_| mk(&mut rng)).collect();
                    let zs: Vec<Pair> = (0..nvec).map(|_| mk(&mut rng)).collect();
                    let handles = |v: &[Pair], serial: bool| -> Vec<N_Vector> {
                        v.iter().map(|p| if serial { p.serial } else { p.rust }).collect()
                    };
                    let mut c: Vec<f64> = (0..nvec).map(|i| [1.0, -1.0, 0.3, 0.7, 0.7, -2.5][i]).collect();
                    let z = mk(&mut rng);
                    let what = |op: &str| format!("{op} nvec={nvec} n={n} serial fused={fused_serial}");
                    // With fused ops the serial vector computes a (x + y) for two equal
                    // coefficients where the fallback (and we) compute a x + a y.
                    let same_as_fallback = !fused_serial || nvec != 2;
                    let check = |p: &Pair, op: &str| {
                        if same_as_fallback {
                            p.assert_same(&what(op));
                        } else {
                            for (a, b) in Pair::values(p.serial).iter().zip(Pair::values(p.rust)) {
                                assert_close(*a, b, a.abs().max(1.0) * 4.0, &what(op));
                            }
                        }
                    };
                    let (mut xs_s, mut xs_r) = (handles(&xs, true), handles(&xs, false));
                    assert_eq!(s::N_VLinearCombination(nvec as c_int, c.as_mut_ptr(), xs_s.as_mut_ptr(), z.serial), 0);
                    assert_eq!(s::N_VLinearCombination(nvec as c_int, c.as_mut_ptr(), xs_r.as_mut_ptr(), z.rust), 0);
                    check(&z, "linear combination");
                    // z = X[0] (and z = X[1]) aliased. With X[1] = z the fallback's second
                    // term reads z = c0 X0 (it overwrote z first), the serial vector's fused
                    // nvec = 2 case (N_VLinearSum) the original z: not comparable.
                    for alias in [0, 1].into_iter().filter(|&k| k < nvec && (k == 0 || same_as_fallback)) {
                        let (mut a_s, mut a_r) = (xs_s.clone(), xs_r.clone());
                        a_s[alias] = z.serial;
                        a_r[alias] = z.rust;
                        s::N_VLinearCombination(nvec as c_int, c.as_mut_ptr(), a_s.as_mut_ptr(), z.serial);
                        s::N_VLinearCombination(nvec as c_int, c.as_mut_ptr(), a_r.as_mut_ptr(), z.rust);
                        check(&z, &format!("linear combination with X[{alias}] = z"));
                    }
                    // Z_i = c_i x + Y_i, and Y_i += c_i x (Z = Y).
                    let (mut ys_s, mut ys_r, mut zs_s, mut zs_r) =
                        (handles(&ys, true), handles(&ys, false), handles(&zs, true), handles(&zs, false));
                    let x = &xs[0];
                    s::N_VScaleAddMulti(nvec as c_int, c.as_mut_ptr(), x.serial, ys_s.as_mut_ptr(), zs_s.as_mut_ptr());
                    s::N_VScaleAddMulti(nvec as c_int, c.as_mut_ptr(), x.rust, ys_r.as_mut_ptr(), zs_r.as_mut_ptr());
                    zs.iter().for_each(|p| p.assert_same(&what("scale add multi")));
                    s::N_VScaleAddMulti(nvec as c_int, c.as_mut_ptr(), x.serial, ys_s.as_mut_ptr(), ys_s.as_mut_ptr());
                    s::N_VScaleAddMulti(nvec as c_int, c.as_mut_ptr(), x.rust, ys_r.as_mut_ptr(), ys_r.as_mut_ptr());
                    ys.iter().for_each(|p| p.assert_same(&what("scale add multi, Z = Y")));
                    // Dot products and norms of many vectors.
                    let (mut d_s, mut d_r) = (vec![0.0; nvec], vec![0.0; nvec]);
                    s::N_VDotProdMulti(nvec as c_int, x.serial, ys_s.as_mut_ptr(), d_s.as_mut_ptr());
                    s::N_VDotProdMulti(nvec as c_int, x.rust, ys_r.as_mut_ptr(), d_r.as_mut_ptr());
                    let xv = Pair::values(x.serial);
                    for (i, (a, b)) in d_s.iter().zip(&d_r).enumerate() {
                        let terms = xv.iter().zip(Pair::values(ys_s[i])).map(|(a, b)| a * b).collect::<Vec<_>>();
                        sums_agree(*a, *b, terms.into_iter(), &what(&format!("dot prod multi {i}")));
                    }
                    let id = Pair::new(&ctx, &(0..n).map(|i| [1.0, 0.0][i % 2]).collect::<Vec<_>>());
                    s::N_VWrmsNormVectorArray(nvec as c_int, xs_s.as_mut_ptr(), ys_s.as_mut_ptr(), d_s.as_mut_ptr());
                    s::N_VWrmsNormVectorArray(nvec as c_int, xs_r.as_mut_ptr(), ys_r.as_mut_ptr(), d_r.as_mut_ptr());
                    d_s.iter().zip(&d_r).for_each(|(a, b)| norms_agree(*a, *b, n, &what("wrms norm array")));
                    s::N_VWrmsNormMaskVectorArray(
                        nvec as c_int,
                        xs_s.as_mut_ptr(),
                        ys_s.as_mut_ptr(),
                        id.serial,
                        d_s.as_mut_ptr(),
                    );
                    s::N_VWrmsNormMaskVectorArray(
                        nvec as c_int,
                        xs_r.as_mut_ptr(),
                        ys_r.as_mut_ptr(),
                        id.rust,
                        d_r.as_mut_ptr(),
                    );
                    d_s.iter().zip(&d_r).for_each(|(a, b)| norms_agree(*a, *b, n, &what("masked wrms norm array")));
                    // Array versions of linear sum, scale and const, with Z = Y and Z = X.
                    for (a, b) in COEFFICIENTS {
                        s::N_VLinearSumVectorArray(
                            nvec as c_int,
                            a,
                            xs_s.as_mut_ptr(),
                            b,
                            ys_s.as_mut_ptr(),
                            zs_s.as_mut_ptr(),
                        );
                        s::N_VLinearSumVectorArray(
                            nvec as c_int,
                            a,
                            xs_r.as_mut_ptr(),
                            b,
                            ys_r.as_mut_ptr(),
                            zs_r.as_mut_ptr(),
                        );
                        zs.iter().for_each(|p| p.assert_same(&what(&format!("linear sum array a={a} b={b}"))));
                        s::N_VLinearSumVectorArray(
                            nvec as c_int,
                            a,
                            xs_s.as_mut_ptr(),
                            b,
                            zs_s.as_mut_ptr(),
                            zs_s.as_mut_ptr(),
                        );
                        s::N_VLinearSumVectorArray(
                            nvec as c_int,
                            a,
                            xs_r.as_mut_ptr(),
                            b,
                            zs_r.as_mut_ptr(),
                            zs_r.as_mut_ptr(),
                        );
                        zs.iter().for_each(|p| p.assert_same(&what(&format!("linear sum array, Z = Y, a={a} b={b}"))));
                    }
                    s::N_VScaleVectorArray(nvec as c_int, c.as_mut_ptr(), xs_s.as_mut_ptr(), zs_s.as_mut_ptr());
                    s::N_VScaleVectorArray(nvec as c_int, c.as_mut_ptr(), xs_r.as_mut_ptr(), zs_r.as_mut_ptr());
                    zs.iter().for_each(|p| p.assert_same(&what("scale array")));
                    s::N_VScaleVectorArray(nvec as c_int, c.as_mut_ptr(), zs_s.as_mut_ptr(), zs_s.as_mut_ptr());
                    s::N_VScaleVectorArray(nvec as c_int, c.as_mut_ptr(), zs_r.as_mut_ptr(), zs_r.as_mut_ptr());
                    zs.iter().for_each(|p| p.assert_same(&what("scale array in place")));
                    s::N_VConstVectorArray(nvec as c_int, 0.3, zs_s.as_mut_ptr());
                    s::N_VConstVectorArray(nvec as c_int, 0.3, zs_r.as_mut_ptr());
                    zs.iter().for_each(|p| p.assert_same(&what("const array")));
                }
            }
        }
    }
}

#[test]
#[cfg_attr(miri, ignore = "calls SUNDIALS (C), which Miri cannot run; see the miri module")]
fn array_operations_reject_an_empty_array() {
    // SAFETY: null arrays with nvec = 0 are never dereferenced.
    unsafe {
        assert_eq!(linear_combination(0, ptr::null_mut(), ptr::null_mut(), ptr::null_mut()), -1);
        assert_eq!(const_vector_array(0, 1.0, ptr::null_mut()), -1);
        assert_eq!(dot_prod_multi(0, ptr::null_mut(), ptr::null_mut(), ptr::null_mut()), -1);
    }
}
