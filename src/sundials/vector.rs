//! N_Vectors owned by Rust (SUNDIALS' serial vector or the Rust one of `rust_vector`), and borrowed
//! views of the vectors SUNDIALS hands to callbacks.

use super::context::Context;
use super::error::Error;
use super::{rust_vector, Kernels};
use sundials_sys::N_Vector;

/// An owned `N_Vector` with contiguous data: serial or Rust.
pub struct NVector {
    raw: N_Vector,
    len: usize,
}

impl NVector {
    /// A vector holding `values`, of the kind `kernels` selects.
    pub fn new(ctx: &Context, values: &[f64], kernels: Kernels) -> Result<Self, Error> {
        // SAFETY: both constructors allocate a vector of the given length in a live context; a NULL
        // return is checked before the vector is used.
        let (raw, function) = unsafe {
            match kernels {
                Kernels::Sundials => (sundials_sys::N_VNew_Serial(values.len() as _, ctx.raw()), "N_VNew_Serial"),
                Kernels::Rust => (rust_vector::new(ctx.raw(), values.len()), "N_VNewEmpty"),
            }
        };
        if raw.is_null() {
            return Err(Error::Null { function });
        }
        let mut v = Self { raw, len: values.len() };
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
        let mut v = Self { raw, len: self.len };
        v.as_mut_slice().copy_from_slice(self.as_slice());
        Ok(v)
    }

    pub(crate) fn raw(&self) -> N_Vector {
        self.raw
    }

    pub fn as_slice(&self) -> &[f64] {
        // SAFETY: both kinds own `len` contiguous doubles that live as long as `self`.
        unsafe { view(self.raw, self.len) }
    }

    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        // SAFETY: as in `as_slice`; `&mut self` guarantees the borrow is unique.
        unsafe { view_mut(self.raw, self.len) }
    }
}

impl Drop for NVector {
    fn drop(&mut self) {
        // SAFETY: `raw` was created by `new` or `duplicate` and is destroyed once (by its own ops).
        unsafe { sundials_sys::N_VDestroy(self.raw) }
    }
}

/// The data of a vector handed to a callback.
///
/// # Safety
/// `v` must be a live serial or Rust N_Vector of length `len` that nothing writes during the borrow.
pub(crate) unsafe fn view<'a>(v: N_Vector, len: usize) -> &'a [f64] {
    std::slice::from_raw_parts(sundials_sys::N_VGetArrayPointer(v), len)
}

/// Mutable version of [`view`].
///
/// # Safety
/// As for [`view`], and no other reference to the data may exist during the borrow.
pub(crate) unsafe fn view_mut<'a>(v: N_Vector, len: usize) -> &'a mut [f64] {
    std::slice::from_raw_parts_mut(sundials_sys::N_VGetArrayPointer(v), len)
}
