//! The SUNDIALS context every other object is created in.

use std::ffi::{c_char, c_int, CStr};
use std::rc::Rc;
use std::sync::OnceLock;

use super::error::Error;
use super::ffi;

/// An owned `SUNContext`. Every vector, matrix, solver and integrator made from it must be freed
/// before it: the integrators hold it and drop it last, and each [`super::NVector`] holds a
/// reference to it (an `Rc`), so a vector that outlives its integrator still outlives its context.
pub struct Context {
    raw: sundials_sys::SUNContext,
}

impl Context {
    /// A new context, shared by the integrator and every vector made in it (each keeps it alive).
    pub fn new() -> Result<Rc<Self>, Error> {
        let mut raw: sundials_sys::SUNContext = std::ptr::null_mut();
        // SAFETY: the shim calls SUNContext_Create with a null communicator, which is the serial
        // case; `raw` is a valid place for the out-pointer.
        let flag = unsafe { ffi::tendon_context_create(&mut raw) };
        if flag != 0 || raw.is_null() {
            return Err(Error::Null { function: "SUNContext_Create" });
        }
        Ok(Rc::new(Self { raw }))
    }

    pub(crate) fn raw(&self) -> sundials_sys::SUNContext {
        self.raw
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        // SAFETY: `raw` came from SUNContext_Create and is freed once; the owners of this context
        // free their SUNDIALS objects before dropping it (see the field order of `Ida` and `Cvode`).
        unsafe {
            sundials_sys::SUNContext_Free(&mut self.raw);
        }
    }
}

/// The SUNDIALS version linked at run time and the one the headers declared at build time. The
/// run-time one is read once, into an owned string (no C static buffer, so threads may ask at once).
pub fn sundials_version() -> (String, &'static str) {
    static RUNTIME: OnceLock<String> = OnceLock::new();
    let headers = env!("TENDON_SUNDIALS_HEADERS_VERSION");
    let runtime = RUNTIME.get_or_init(|| {
        let mut buffer: [c_char; 64] = [0; 64];
        // SAFETY: the shim writes at most `buffer.len()` bytes, NUL-terminated, into our own buffer,
        // and returns non-zero (writing nothing) if the version does not fit.
        let flag = unsafe { ffi::tendon_sundials_version(buffer.as_mut_ptr(), buffer.len() as c_int) };
        // Bounded read: a missing NUL gives an error here rather than a read past the buffer.
        let bytes: Vec<u8> = buffer.iter().map(|&c| c as u8).collect();
        match (flag, CStr::from_bytes_until_nul(&bytes)) {
            (0, Ok(version)) => version.to_string_lossy().into_owned(),
            _ => headers.to_string(),
        }
    });
    (runtime.clone(), headers)
}
