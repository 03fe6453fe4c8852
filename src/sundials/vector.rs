//! N_Vectors owned by Rust (SUNDIALS' serial vector or the Rust one of `rust_vector`), and borrowed
//! views of the vectors SUNDIALS hands to callbacks.

use std::rc::Rc;

use super::context::Context;
use super::error::{to_c, to_len, Error};
use super::{rust_vector, Kernels};
use sundials_sys::N_Vector;

/// An owned `N_Vector` with contiguous data: serial or Rust. It records its kind, length and
/// context, so that an integrator can refuse a vector it could not safely write into, and keeps the
/// context alive for as long as it lives.
pub struct NVector {
    raw: N_Vector,
    len: usize,
    kernels: Kernels,
    ctx: Rc<Context>,
}

impl NVector {
    /// A vector holding `values`, of the kind `kernels` selects. Empty vectors are refused: SUNDIALS'
    /// serial vector of length 0 has no data array, and no problem here has zero unknowns.
    pub(crate) fn new(ctx: &Rc<Context>, values: &[f64], kernels: Kernels) -> Result<Self, Error> {
        let function = match kernels {
            Kernels::Sundials => "N_VNew_Serial",
            Kernels::Rust => "N_VNewEmpty",
        };
        if values.is_empty() {
            return Err(Error::Argument { function, message: "a vector needs at least one element".into() });
        }
        let len: sundials_sys::sunindextype = to_c(function, "the vector length", values.len())?;
        // SAFETY: both constructors allocate a vector of the given (positive, representable) length
        // in a live context; a NULL return is checked before the vector is used.
        let raw = unsafe {
            match kernels {
                Kernels::Sundials => sundials_sys::N_VNew_Serial(len, ctx.raw()),
                Kernels::Rust => rust_vector::new(ctx.raw(), values.len()),
            }
        };
        if raw.is_null() {
            return Err(Error::Null { function });
        }
        let mut v = Self { raw, len: values.len(), kernels, ctx: ctx.clone() };
        v.as_mut_slice().copy_from_slice(values);
        Ok(v)
    }

    /// A copy of this vector, of the same kind, in the same context.
    pub fn duplicate(&self) -> Result<Self, Error> {
        // SAFETY: N_VClone makes a vector of the same kind and length; NULL is checked.
        let raw = unsafe { sundials_sys::N_VClone(self.raw) };
        if raw.is_null() {
            return Err(Error::Null { function: "N_VClone" });
        }
        let mut v = Self { raw, len: self.len, kernels: self.kernels, ctx: self.ctx.clone() };
        v.as_mut_slice().copy_from_slice(self.as_slice());
        Ok(v)
    }

    pub(crate) fn raw(&self) -> N_Vector {
        self.raw
    }

    /// Ok if `other` may be handed to SUNDIALS where `self` could be (`function` names the call): the
    /// same kind (SUNDIALS calls one vector's operations on the other's content), the same length
    /// (it writes `len` elements) and the same context.
    pub(crate) fn check_like(&self, function: &'static str, other: &NVector) -> Result<(), Error> {
        let same_context = Rc::ptr_eq(&self.ctx, &other.ctx);
        if other.kernels == self.kernels && other.len == self.len && same_context {
            return Ok(());
        }
        let describe = |v: &NVector| format!("a {:?} vector of length {}", v.kernels, v.len).to_lowercase();
        Err(Error::Argument {
            function,
            message: format!(
                "got {}{}, the integrator's are {} (make it with the integrator's new_vector)",
                describe(other),
                if same_context { "" } else { " from another integrator" },
                describe(self),
            ),
        })
    }

    /// Copy `values` in, or refuse them if their length is not the vector's.
    pub(crate) fn set(&mut self, function: &'static str, values: &[f64]) -> Result<(), Error> {
        if values.len() != self.len {
            return Err(Error::Argument {
                function,
                message: format!("{} values for a vector of length {}", values.len(), self.len),
            });
        }
        self.as_mut_slice().copy_from_slice(values);
        Ok(())
    }

    /// The values.
    pub fn as_slice(&self) -> &[f64] {
        // SAFETY: both kinds own `len` (> 0) contiguous doubles that live as long as `self`.
        unsafe { view(self.raw, self.len) }
    }

    /// The values, to change.
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        // SAFETY: as in `as_slice`; `&mut self` guarantees the borrow is unique.
        unsafe { view_mut(self.raw, self.len) }
    }
}

impl Drop for NVector {
    fn drop(&mut self) {
        // SAFETY: `raw` was created by `new` or `duplicate` and is destroyed once (by its own ops),
        // while its context, which `self.ctx` keeps alive, is still live.
        unsafe { sundials_sys::N_VDestroy(self.raw) }
    }
}

/// The data of a vector handed to a callback; empty if it has no data array (SUNDIALS' serial
/// vector of length 0), or if its length is not `len`, so that the slice never claims more than the
/// vector holds (a callback then fails on its own length checks instead of reading past the end).
///
/// # Safety
/// `v` must be a live serial or Rust N_Vector that nothing writes during the borrow.
pub(crate) unsafe fn view<'a>(v: N_Vector, len: usize) -> &'a [f64] {
    // SAFETY: the caller's contract: `v` is live; the pointer and checked length describe its data.
    unsafe {
        match checked_data(v, len) {
            Some(p) => std::slice::from_raw_parts(p, len),
            None => &[],
        }
    }
}

/// Mutable version of [`view`].
///
/// # Safety
/// As for [`view`], and no other reference to the data may exist during the borrow.
pub(crate) unsafe fn view_mut<'a>(v: N_Vector, len: usize) -> &'a mut [f64] {
    // SAFETY: as in `view`, and the borrow is unique by the caller's contract.
    unsafe {
        match checked_data(v, len) {
            Some(p) => std::slice::from_raw_parts_mut(p, len),
            None => &mut [],
        }
    }
}

/// The data pointer of `v` if it is non-null and the vector's own length (`N_VGetLength`) is `len`.
///
/// # Safety
/// `v` must be a live serial or Rust N_Vector.
unsafe fn checked_data(v: N_Vector, len: usize) -> Option<*mut f64> {
    // SAFETY: the caller's contract; both getters only read the vector.
    let (p, actual) = unsafe { (sundials_sys::N_VGetArrayPointer(v), sundials_sys::N_VGetLength(v)) };
    (len > 0 && !p.is_null() && to_len(actual) == Some(len)).then_some(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_vectors_are_refused_for_both_kinds() {
        let ctx = Context::new().unwrap();
        for kernels in [Kernels::Sundials, Kernels::Rust] {
            let e = NVector::new(&ctx, &[], kernels).err().expect("an empty vector is refused");
            assert!(matches!(e, Error::Argument { .. }), "{e}");
            assert!(e.to_string().contains("at least one element"), "{e}");
        }
    }

    #[test]
    fn vectors_of_another_kind_length_or_context_are_told_apart() {
        let (ctx, other_ctx) = (Context::new().unwrap(), Context::new().unwrap());
        let v = NVector::new(&ctx, &[1.0, 2.0], Kernels::Sundials).unwrap();
        assert_eq!(v.check_like("f", &v.duplicate().unwrap()), Ok(()));
        let rust = NVector::new(&ctx, &[1.0, 2.0], Kernels::Rust).unwrap();
        let e = v.check_like("f", &rust).unwrap_err().to_string();
        assert_eq!(e, "f: got a rust vector of length 2, the integrator's are a sundials vector of length 2 (make it with the integrator's new_vector)");
        let short = NVector::new(&ctx, &[1.0], Kernels::Sundials).unwrap();
        assert!(v.check_like("f", &short).unwrap_err().to_string().contains("length 1,"));
        let elsewhere = NVector::new(&other_ctx, &[1.0, 2.0], Kernels::Sundials).unwrap();
        assert!(v.check_like("f", &elsewhere).unwrap_err().to_string().contains("from another integrator"));
        // The vector keeps its context alive: dropping the last other owner first is fine.
        drop(other_ctx);
        assert_eq!(elsewhere.as_slice(), &[1.0, 2.0]);
    }

    #[test]
    fn views_never_claim_more_than_the_vector_holds() {
        let ctx = Context::new().unwrap();
        let mut v = NVector::new(&ctx, &[1.0, 2.0, 3.0], Kernels::Rust).unwrap();
        // SAFETY: a live vector, not otherwise borrowed during the calls.
        unsafe {
            assert_eq!(view(v.raw(), 3), &[1.0, 2.0, 3.0]);
            assert!(view(v.raw(), 4).is_empty() && view_mut(v.raw(), 2).is_empty());
        }
        assert!(v.set("f", &[1.0]).is_err());
        v.set("f", &[4.0, 5.0, 6.0]).unwrap();
        assert_eq!(v.as_slice(), &[4.0, 5.0, 6.0]);
    }
}
