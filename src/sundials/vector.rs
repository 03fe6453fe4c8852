//! Serial N_Vectors owned by Rust, and borrowed views of the vectors SUNDIALS hands to callbacks.

use super::context::Context;
use super::error::Error;
use sundials_sys::N_Vector;

/// An owned serial `N_Vector`.
pub struct NVector {
    raw: N_Vector,
    len: usize,
}

impl NVector {
    pub fn new(ctx: &Context, values: &[f64]) -> Result<Self, Error> {
        // SAFETY: N_VNew_Serial allocates a vector of the given length in a live context; a NULL
        // return is checked before the vector is used.
        let raw = unsafe { sundials_sys::N_VNew_Serial(values.len() as _, ctx.raw()) };
        if raw.is_null() {
            return Err(Error::Null { function: "N_VNew_Serial" });
        }
        let mut v = Self { raw, len: values.len() };
        v.as_mut_slice().copy_from_slice(values);
        Ok(v)
    }

    pub(crate) fn raw(&self) -> N_Vector {
        self.raw
    }

    pub fn as_slice(&self) -> &[f64] {
        // SAFETY: a serial vector owns `len` contiguous doubles that live as long as `self`.
        unsafe { view(self.raw, self.len) }
    }

    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        // SAFETY: as in `as_slice`; `&mut self` guarantees the borrow is unique.
        unsafe { view_mut(self.raw, self.len) }
    }
}

impl Drop for NVector {
    fn drop(&mut self) {
        // SAFETY: `raw` was created by N_VNew_Serial and is destroyed once.
        unsafe { sundials_sys::N_VDestroy(self.raw) }
    }
}

/// The data of a serial vector handed to a callback.
///
/// # Safety
/// `v` must be a live serial N_Vector of length `len` that nothing writes during the borrow.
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
