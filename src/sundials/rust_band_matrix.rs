//! SUNDIALS' band matrix with its per-element operations in Rust: the storage stays a `SUNBandMatrix`
//! (so Jacobian callbacks, `rust_band` and SUNDIALS' own accessors see the usual layout), but the
//! operations the integrators call at every linear-solver setup (zero before a Jacobian, CVODE's
//! copy of the saved Jacobian and its scaling A = I - gamma J) replace Debian's unoptimised ones.
//! Clones get the same operations, so CVODE's saved Jacobian (a clone) copies back through Rust too.
//!
//! Each operation evaluates SUNDIALS' expressions in SUNDIALS' order (`SUNMatZero_Band`,
//! `SUNMatCopy_Band`, `SUNMatScaleAddI_Band`), so the matrices are bitwise the stock ones. Shapes
//! the fast paths do not cover (a copy between different bandwidths, which makes SUNDIALS grow the
//! target, or a 1 x 1 matrix, whose stored upper bandwidth is below mu) go to the stock operations.
//!
//! Panics: none can occur (every index is within the `ldim * columns` storage by the checks at the
//! top of each operation); the bodies still run under `catch_unwind`, returning
//! `SUNMAT_OPERATION_FAIL`, so that no panic could unwind into C.

use std::ffi::c_int;
use std::panic::{catch_unwind, AssertUnwindSafe};

use sundials_sys::{SUNContext, SUNMatrix};

use super::linear::BandStorage;

type Index = sundials_sys::sunindextype;

const SUCCESS: c_int = 0;
const OPERATION_FAIL: c_int = -703;

/// An n x n band matrix with bandwidths `upper`, `lower` (and room for LU fill-in, as
/// `SUNBandMatrix`), whose zero, copy, scale-add-identity and clone are Rust's; NULL if SUNDIALS
/// could not allocate it.
///
/// # Safety
/// `ctx` must be a live SUNDIALS context.
pub(crate) unsafe fn new(ctx: SUNContext, n: Index, upper: Index, lower: Index) -> SUNMatrix {
    let m = sundials_sys::SUNBandMatrix(n, upper, lower, ctx);
    install(m);
    m
}

/// Point the operations of band matrix `m` (or nothing, if NULL) at this module.
unsafe fn install(m: SUNMatrix) {
    if m.is_null() || (*m).ops.is_null() {
        return;
    }
    let ops = &mut *(*m).ops;
    ops.clone = Some(clone);
    ops.zero = Some(zero);
    ops.copy = Some(copy);
    ops.scaleaddi = Some(scale_add_identity);
}

/// A band matrix's storage: column j at data[j * ldim..], entry (i, j) at row smu + i - j.
struct Band<'a> {
    data: &'a mut [f64],
    columns: usize,
    ldim: usize,
    mu: usize,
    ml: usize,
    smu: usize,
}

impl Band<'_> {
    /// The stored rows of each column that hold the band -mu..=ml (the rows above are fill space).
    fn band_rows(&self) -> std::ops::Range<usize> {
        self.smu - self.mu..self.ldim
    }
}

/// The storage of `m` if it is a square band matrix with the layout the fast paths assume
/// (ldim = smu + ml + 1, smu >= mu).
///
/// # Safety
/// `m` must be NULL or a live SUNMatrix whose data no one else accesses during the borrow.
unsafe fn band<'a>(m: SUNMatrix) -> Option<Band<'a>> {
    // SAFETY: `m` is NULL or live (the caller's contract).
    let b = unsafe { BandStorage::of(m) }?;
    let (columns, ldim, mu, ml, smu) = (b.columns, b.ldim, b.upper, b.lower, b.stored_upper);
    if b.rows != columns || smu < mu || smu.checked_add(ml + 1) != Some(ldim) || b.data.is_null() {
        return None;
    }
    // SAFETY: the live matrix's storage, which no one else accesses during the borrow.
    Some(Band { data: unsafe { b.slice_mut() }, columns, ldim, mu, ml, smu })
}

fn guarded(body: impl FnOnce() -> c_int) -> c_int {
    catch_unwind(AssertUnwindSafe(body)).unwrap_or(OPERATION_FAIL)
}

unsafe extern "C" fn clone(a: SUNMatrix) -> SUNMatrix {
    // SAFETY: SUNDIALS passes a live band matrix; the clone is a new band matrix of the same shape.
    let b = sundials_sys::SUNMatClone_Band(a);
    install(b);
    b
}

/// `SUNMatZero_Band`: every stored entry, fill space included, to zero.
unsafe extern "C" fn zero(a: SUNMatrix) -> c_int {
    // SAFETY: SUNDIALS passes a live matrix that nothing else touches during the operation.
    let Some(band) = band(a) else { return sundials_sys::SUNMatZero_Band(a) };
    guarded(|| {
        band.data.fill(0.0);
        SUCCESS
    })
}

/// `SUNMatCopy_Band` (B = A) for equal shapes: B's fill space zeroed, the band copied.
unsafe extern "C" fn copy(a: SUNMatrix, b: SUNMatrix) -> c_int {
    // SAFETY: SUNDIALS passes two live, distinct matrices (the Jacobian and its saved copy).
    if a == b {
        return SUCCESS;
    }
    let (Some(from), Some(to)) = (band(a), band(b)) else {
        return sundials_sys::SUNMatCopy_Band(a, b);
    };
    if (from.columns, from.ldim, from.mu, from.ml, from.smu) != (to.columns, to.ldim, to.mu, to.ml, to.smu) {
        return sundials_sys::SUNMatCopy_Band(a, b);
    }
    let rows = to.band_rows();
    guarded(|| {
        for (source, target) in from.data.chunks_exact(from.ldim).zip(to.data.chunks_exact_mut(to.ldim)) {
            target[..rows.start].fill(0.0);
            target[rows.clone()].copy_from_slice(&source[rows.clone()]);
        }
        SUCCESS
    })
}

/// `SUNMatScaleAddI_Band`: A = c A + I, the band scaled, then one added on the diagonal.
unsafe extern "C" fn scale_add_identity(c: f64, a: SUNMatrix) -> c_int {
    // SAFETY: SUNDIALS passes a live matrix that nothing else touches during the operation.
    let Some(band) = band(a) else { return sundials_sys::SUNMatScaleAddI_Band(c, a) };
    let (rows, diagonal) = (band.band_rows(), band.smu);
    guarded(|| {
        for column in band.data.chunks_exact_mut(band.ldim) {
            for v in &mut column[rows.clone()] {
                *v *= c;
            }
            column[diagonal] += 1.0;
        }
        SUCCESS
    })
}

#[cfg(test)]
mod tests {
    //! Each operation against SUNDIALS' own on the same random matrices, bit for bit.

    use super::super::context::Context;
    use super::*;
    use crate::sundials::test_rng::Lcg;
    use sundials_sys as s;

    /// Every stored entry of band matrix `m`.
    unsafe fn storage<'a>(m: SUNMatrix) -> &'a mut [f64] {
        let len = s::SUNBandMatrix_LDim(m) * s::SUNBandMatrix_Columns(m);
        std::slice::from_raw_parts_mut(s::SUNBandMatrix_Data(m), len as usize)
    }

    unsafe fn stored(m: SUNMatrix) -> Vec<u64> {
        storage(m).iter().map(|v| v.to_bits()).collect()
    }

    /// Random values in every stored entry, fill space included (as a factorised matrix leaves it).
    unsafe fn fill_random(m: SUNMatrix, rng: &mut Lcg) {
        for v in storage(m).iter_mut() {
            *v = rng.symmetric() * 1e3;
        }
    }

    /// A Rust matrix and a stock one with the same random entries.
    unsafe fn pair(ctx: &Context, n: usize, mu: usize, ml: usize, seed: u64) -> (SUNMatrix, SUNMatrix) {
        let rust = new(ctx.raw(), n as _, mu as _, ml as _);
        let stock = s::SUNBandMatrix(n as _, mu as _, ml as _, ctx.raw());
        assert!(!rust.is_null() && !stock.is_null());
        fill_random(rust, &mut Lcg(seed));
        fill_random(stock, &mut Lcg(seed));
        (rust, stock)
    }

    /// Tridiagonal, wider and one-sided bands, and the 1 x 1 matrix that takes the stock paths.
    const SHAPES: [(usize, usize, usize); 5] = [(1, 1, 1), (7, 1, 1), (50, 1, 1), (30, 2, 3), (12, 4, 0)];

    #[test]
    fn operations_are_bitwise_sundials_band_operations() {
        let ctx = Context::new().unwrap();
        for (k, &(n, mu, ml)) in SHAPES.iter().enumerate() {
            // SAFETY: matrices made here, used on this thread and destroyed at the end.
            unsafe {
                let (rust, stock) = pair(&ctx, n, mu, ml, 10 + k as u64);
                assert_eq!(s::SUNMatScaleAddI(-0.37, rust), 0);
                assert_eq!(s::SUNMatScaleAddI(-0.37, stock), 0);
                assert_eq!(stored(rust), stored(stock), "scale-add-identity, n {n}, mu {mu}, ml {ml}");

                // Copies into targets full of other values, through each matrix's own operations.
                let (rust_target, stock_target) = (s::SUNMatClone(rust), s::SUNMatClone(stock));
                fill_random(rust_target, &mut Lcg(99));
                fill_random(stock_target, &mut Lcg(99));
                assert_eq!(s::SUNMatCopy(rust, rust_target), 0);
                assert_eq!(s::SUNMatCopy(stock, stock_target), 0);
                assert_eq!(stored(rust_target), stored(stock_target), "copy, n {n}, mu {mu}, ml {ml}");
                // The clone copies back with the Rust operations too (CVODE's saved Jacobian).
                let own_copy: unsafe extern "C" fn(SUNMatrix, SUNMatrix) -> c_int = copy;
                assert!((*(*rust_target).ops).copy.is_some_and(|f| std::ptr::fn_addr_eq(f, own_copy)));

                assert_eq!(s::SUNMatZero(rust), 0);
                assert_eq!(s::SUNMatZero(stock), 0);
                assert_eq!(stored(rust), stored(stock), "zero, n {n}");
                assert!(stored(rust).iter().all(|&v| v == 0));
                for m in [rust, stock, rust_target, stock_target] {
                    s::SUNMatDestroy(m);
                }
            }
        }
    }

    #[test]
    fn copies_between_different_bandwidths_grow_the_target_as_sundials_does() {
        let ctx = Context::new().unwrap();
        // SAFETY: as above.
        unsafe {
            let (wide, stock_wide) = pair(&ctx, 9, 2, 2, 5);
            let narrow_rust = new(ctx.raw(), 9, 1, 1);
            let narrow_stock = s::SUNBandMatrix(9, 1, 1, ctx.raw());
            assert_eq!(s::SUNMatCopy(wide, narrow_rust), 0);
            assert_eq!(s::SUNMatCopy_Band(wide, narrow_stock), 0);
            assert_eq!(s::SUNBandMatrix_UpperBandwidth(narrow_rust), 2);
            assert_eq!(stored(narrow_rust), stored(narrow_stock));
            for m in [wide, stock_wide, narrow_rust, narrow_stock] {
                s::SUNMatDestroy(m);
            }
        }
    }
}
