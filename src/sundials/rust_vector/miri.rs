//! The operations on vectors whose shell and ops table are Rust allocations too, so that Miri
//! (which cannot call C) runs them and checks every raw access and aliased argument for
//! undefined behaviour: `cargo +nightly miri test --lib sundials::rust_vector::miri`. Results are
//! checked against plain loops over `Vec`s (the serial-vector comparison is in `tests`).

use super::*;
use sundials_sys::{_generic_N_Vector, _generic_N_Vector_Ops};

/// Lengths around the 8 lanes of the max/min reductions.
const LENGTHS: [usize; 4] = [0, 1, 9, 17];

/// A Rust vector made without SUNDIALS: shell and ops table from `Box::into_raw`.
struct Shell(N_Vector);

impl Shell {
    fn new(values: &[f64]) -> Self {
        // SAFETY: both structs are plain C data for which all-zero is valid (NULL pointers, None
        // function pointers); the shell points at the leaked ops table and a fresh content.
        unsafe {
            let ops: *mut _generic_N_Vector_Ops = Box::into_raw(Box::new(std::mem::zeroed()));
            install_ops(&mut *ops);
            let v: *mut _generic_N_Vector = Box::into_raw(Box::new(std::mem::zeroed()));
            (*v).ops = ops;
            (*v).content = Box::into_raw(Box::new(owned_content(values.len()))).cast();
            data_mut(v).copy_from_slice(values);
            Self(v)
        }
    }

    /// A shell without data (as `N_VCloneEmpty` makes) of length `len`.
    fn empty(len: usize) -> Self {
        let s = Self::new(&[]);
        // SAFETY: the shell's own content, replaced by one without data.
        unsafe {
            free_content(s.0);
            (*s.0).content = Box::into_raw(Box::new(Content { data: ptr::null_mut(), len, owned: false })).cast();
        }
        s
    }

    fn values(&self) -> Vec<f64> {
        // SAFETY: a live Rust vector, not written during the copy.
        unsafe { data(self.0).to_vec() }
    }
}

impl Drop for Shell {
    fn drop(&mut self) {
        // SAFETY: made in `new`, freed once: content, then the two boxes.
        unsafe {
            free_content(self.0);
            drop(Box::from_raw((*self.0).ops));
            drop(Box::from_raw(self.0));
        }
    }
}

fn random(rng: &mut crate::sundials::test_rng::Lcg, n: usize) -> Vec<f64> {
    (0..n).map(|i| if i % 5 == 3 { 0.0 } else { 4.0 * rng.next() - 2.0 }).collect()
}

fn close(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!((x - y).abs() <= 1e-14 * (1.0 + y.abs()), "{what}: element {i}: {x} vs {y}");
    }
}

#[test]
fn element_wise_operations_with_every_aliasing() {
    let mut rng = crate::sundials::test_rng::Lcg(5);
    for n in LENGTHS {
        let (xv, yv) = (random(&mut rng, n), random(&mut rng, n));
        for (a, b) in super::tests::COEFFICIENTS {
            let expected: Vec<f64> = xv.iter().zip(&yv).map(|(x, y)| a * x + b * y).collect();
            let (x, y, z) = (Shell::new(&xv), Shell::new(&yv), Shell::new(&vec![9.0; n]));
            // SAFETY: live Rust vectors of length n, aliased as SUNDIALS may alias them.
            unsafe {
                linear_sum(a, x.0, b, y.0, z.0);
                close(&z.values(), &expected, "z = a x + b y");
                linear_sum(a, x.0, b, y.0, x.0);
                close(&x.values(), &expected, "x = a x + b y");
                let x = Shell::new(&xv);
                linear_sum(a, x.0, b, y.0, y.0);
                close(&y.values(), &expected, "y = a x + b y");
                let doubled: Vec<f64> = xv.iter().map(|x| (a + b) * x).collect();
                linear_sum(a, x.0, b, x.0, x.0);
                close(&x.values(), &doubled, "x = a x + b x");
            }
        }
        let (x, y, z) = (Shell::new(&xv), Shell::new(&yv), Shell::new(&vec![0.0; n]));
        let map = |f: fn(f64, f64) -> f64| xv.iter().zip(&yv).map(|(&x, &y)| f(x, y)).collect::<Vec<_>>();
        // SAFETY: as above.
        unsafe {
            prod(x.0, y.0, z.0);
            close(&z.values(), &map(|x, y| x * y), "prod");
            div(x.0, x.0, z.0);
            let ratio: Vec<f64> = z.values();
            assert!(ratio.iter().zip(&xv).all(|(r, x)| if *x == 0.0 { r.is_nan() } else { *r == 1.0 }), "x / x");
            for c in [1.0, -1.0, 2.5] {
                scale(c, x.0, z.0);
                close(&z.values(), &map(|x, _| x).iter().map(|x| c * x).collect::<Vec<_>>(), "scale");
            }
            scale(1.0, z.0, z.0);
            abs(x.0, z.0);
            close(&z.values(), &map(|x, _| x.abs()), "abs");
            add_const(z.0, 1.0, z.0);
            inv(z.0, z.0);
            close(&z.values(), &map(|x, _| 1.0 / (x.abs() + 1.0)), "inv in place");
            compare(0.5, x.0, z.0);
            close(&z.values(), &map(|x, _| (x.abs() >= 0.5) as u8 as f64), "compare");
            constant(3.0, z.0);
            assert_eq!(inv_test(x.0, z.0) != 0, !xv.contains(&0.0));
            let copy = Shell::new(&xv);
            inv_test(copy.0, copy.0);
            close(&copy.values(), &map(|x, _| if x == 0.0 { 0.0 } else { 1.0 / x }), "inv test in place");
            let c = Shell::new(&(0..n).map(|i| [0.0, 1.0, -1.0, 2.0, -2.0][i % 5]).collect::<Vec<_>>());
            constr_mask(c.0, x.0, x.0);
            let m = x.values();
            assert!(m.iter().all(|&v| v == 0.0 || v == 1.0), "mask {m:?}");
        }
    }
}

#[test]
fn reductions() {
    let mut rng = crate::sundials::test_rng::Lcg(6);
    for n in LENGTHS {
        let (xv, wv) = (random(&mut rng, n), random(&mut rng, n));
        let (x, w) = (Shell::new(&xv), Shell::new(&wv));
        let id = Shell::new(&(0..n).map(|i| (i % 2) as f64).collect::<Vec<_>>());
        let sum_sq: f64 = xv.iter().zip(&wv).map(|(x, w)| (x * w) * (x * w)).sum();
        let masked: f64 =
            xv.iter().zip(&wv).enumerate().filter(|(i, _)| i % 2 == 1).map(|(_, (x, w))| (x * w) * (x * w)).sum();
        let within =
            |a: f64, b: f64, what: &str| assert!((a - b).abs() <= 1e-14 * (1.0 + b.abs()), "{what} n={n}: {a} vs {b}");
        // SAFETY: live Rust vectors of length n.
        unsafe {
            within(dot_prod(x.0, w.0), xv.iter().zip(&wv).map(|(x, w)| x * w).sum(), "dot");
            within(dot_prod(x.0, x.0), xv.iter().map(|x| x * x).sum(), "dot x x");
            within(max_norm(x.0), xv.iter().fold(0.0, |m: f64, x| m.max(x.abs())), "max norm");
            within(wl2_norm(x.0, w.0), sum_sq.sqrt(), "wl2");
            within(l1_norm(x.0), xv.iter().map(|x| x.abs()).sum(), "l1");
            within(wsqr_sum_mask(x.0, w.0, id.0), masked, "masked square sum");
            if n > 0 {
                within(wrms_norm(x.0, w.0), (sum_sq / n as f64).sqrt(), "wrms");
                within(wrms_norm_mask(x.0, w.0, id.0), (masked / n as f64).sqrt(), "masked wrms");
                within(min(x.0), xv.iter().fold(f64::INFINITY, |m, &x| m.min(x)), "min");
            } else {
                assert_eq!(min(x.0), BIG_REAL);
            }
            let q = xv.iter().zip(&wv).filter(|(_, &d)| d != 0.0).map(|(n, d)| n / d).fold(BIG_REAL, f64::min);
            within(min_quotient(x.0, w.0), q, "min quotient");
        }
    }
}

#[test]
fn fused_and_array_operations_with_aliasing() {
    let mut rng = crate::sundials::test_rng::Lcg(7);
    for n in [1, 9] {
        for nvec in 1..=3 {
            let xs: Vec<Vec<f64>> = (0..nvec).map(|_| random(&mut rng, n)).collect();
            let ys: Vec<Vec<f64>> = (0..nvec).map(|_| random(&mut rng, n)).collect();
            let mut c: Vec<f64> = [0.5, -1.0, 2.0][..nvec].to_vec();
            let combination: Vec<f64> = (0..n).map(|i| (0..nvec).map(|k| c[k] * xs[k][i]).sum()).collect();
            let x_shells: Vec<Shell> = xs.iter().map(|v| Shell::new(v)).collect();
            let y_shells: Vec<Shell> = ys.iter().map(|v| Shell::new(v)).collect();
            let z_shells: Vec<Shell> = (0..nvec).map(|_| Shell::new(&vec![0.0; n])).collect();
            let mut xh: Vec<N_Vector> = x_shells.iter().map(|s| s.0).collect();
            let mut yh: Vec<N_Vector> = y_shells.iter().map(|s| s.0).collect();
            let mut zh: Vec<N_Vector> = z_shells.iter().map(|s| s.0).collect();
            let z = Shell::new(&vec![0.0; n]);
            let k = nvec as c_int;
            // SAFETY: arrays of nvec live Rust vectors of length n and nvec coefficients.
            unsafe {
                assert_eq!(linear_combination(k, c.as_mut_ptr(), xh.as_mut_ptr(), z.0), 0);
                close(&z.values(), &combination, "linear combination");
                // z among the terms: X[0] = z, and X[1] = z, which must see z = c0 X0 first.
                let zv = z.values();
                let mut aliased = xh.clone();
                aliased[0] = z.0;
                linear_combination(k, c.as_mut_ptr(), aliased.as_mut_ptr(), z.0);
                let expected: Vec<f64> =
                    (0..n).map(|i| c[0] * zv[i] + (1..nvec).map(|k| c[k] * xs[k][i]).sum::<f64>()).collect();
                close(&z.values(), &expected, "linear combination, X[0] = z");
                if nvec > 1 {
                    let mut aliased = xh.clone();
                    aliased[1] = z.0;
                    linear_combination(k, c.as_mut_ptr(), aliased.as_mut_ptr(), z.0);
                    let expected: Vec<f64> = (0..n)
                        .map(|i| c[0] * xs[0][i] * (1.0 + c[1]) + (2..nvec).map(|k| c[k] * xs[k][i]).sum::<f64>())
                        .collect();
                    close(&z.values(), &expected, "linear combination, X[1] = z");
                }
                assert_eq!(scale_add_multi(k, c.as_mut_ptr(), xh[0], yh.as_mut_ptr(), zh.as_mut_ptr()), 0);
                for (j, s) in z_shells.iter().enumerate() {
                    let expected: Vec<f64> = (0..n).map(|i| c[j] * xs[0][i] + ys[j][i]).collect();
                    close(&s.values(), &expected, "scale add multi");
                }
                // Z = Y, with x = Y[0] (later terms see it updated, as SUNDIALS' fallback does).
                scale_add_multi(k, c.as_mut_ptr(), yh[0], yh.as_mut_ptr(), yh.as_mut_ptr());
                let mut dots = vec![0.0; nvec];
                assert_eq!(dot_prod_multi(k, xh[0], xh.as_mut_ptr(), dots.as_mut_ptr()), 0);
                for (j, d) in dots.iter().enumerate() {
                    let expected: f64 = (0..n).map(|i| xs[0][i] * xs[j][i]).sum();
                    assert!((d - expected).abs() <= 1e-14 * (1.0 + expected.abs()), "dot multi {j}");
                }
                linear_sum_vector_array(k, 0.3, xh.as_mut_ptr(), -1.0, zh.as_mut_ptr(), zh.as_mut_ptr());
                scale_vector_array(k, c.as_mut_ptr(), zh.as_mut_ptr(), zh.as_mut_ptr());
                wrms_norm_vector_array(k, xh.as_mut_ptr(), xh.as_mut_ptr(), dots.as_mut_ptr());
                for (j, d) in dots.iter().enumerate() {
                    let expected = (xs[j].iter().map(|x| (x * x) * (x * x)).sum::<f64>() / n as f64).sqrt();
                    assert!((d - expected).abs() <= 1e-14 * (1.0 + expected), "wrms array {j}");
                }
                wrms_norm_mask_vector_array(k, xh.as_mut_ptr(), yh.as_mut_ptr(), x_shells[0].0, dots.as_mut_ptr());
                assert_eq!(const_vector_array(k, 0.25, zh.as_mut_ptr()), 0);
                z_shells.iter().for_each(|s| assert!(s.values().iter().all(|&v| v == 0.25)));
            }
        }
    }
}

#[test]
fn empty_shells_read_as_empty_and_borrow_arrays_they_do_not_free() {
    let e = Shell::empty(4);
    let mut borrowed = vec![1.0, -2.0, 3.0, -4.0];
    // SAFETY: a live Rust vector without data, then pointing at `borrowed` (4 doubles, alive and
    // not otherwise used until the shell is dropped).
    unsafe {
        assert_eq!(get_length(e.0), 4);
        assert!(get_array_pointer(e.0).is_null());
        constant(1.0, e.0);
        assert_eq!(max_norm(e.0), 0.0);
        let (mut lrw, mut liw) = (0, 0);
        space(e.0, &mut lrw, &mut liw);
        assert_eq!((lrw, liw), (4, 1));
        set_array_pointer(borrowed.as_mut_ptr(), e.0);
        assert_eq!(max_norm(e.0), 4.0);
        scale(2.0, e.0, e.0);
    }
    drop(e);
    assert_eq!(borrowed, [2.0, -4.0, 6.0, -8.0]);
    // An owned vector given an array frees its own data first (Miri reports a leak otherwise).
    let owned = Shell::new(&[1.0, 2.0]);
    let mut other = [5.0, 6.0];
    // SAFETY: as above.
    unsafe { set_array_pointer(other.as_mut_ptr(), owned.0) };
    assert_eq!(owned.values(), [5.0, 6.0]);
}
