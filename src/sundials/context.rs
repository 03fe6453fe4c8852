//! The SUNDIALS context every other object is created in.

use super::error::Error;
use super::ffi;

/// An owned `SUNContext`. Every vector, matrix, solver and integrator made from it must be freed
/// before it: the types of this module hold their context and drop it last.
pub struct Context {
    raw: sundials_sys::SUNContext,
}

impl Context {
    pub fn new() -> Result<Self, Error> {
        let mut raw: sundials_sys::SUNContext = std::ptr::null_mut();
        // SAFETY: the shim calls SUNContext_Create with a null communicator, which is the serial
        // case; `raw` is a valid place for the out-pointer.
        let flag = unsafe { ffi::tendon_context_create(&mut raw) };
        if flag != 0 || raw.is_null() {
            return Err(Error::Null { function: "SUNContext_Create" });
        }
        Ok(Self { raw })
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

/// The SUNDIALS version linked at run time and the one the headers declared at build time.
pub fn sundials_version() -> (String, &'static str) {
    // SAFETY: the shim returns a pointer to a static NUL-terminated buffer.
    let runtime = unsafe { std::ffi::CStr::from_ptr(ffi::tendon_sundials_version()) };
    (runtime.to_string_lossy().into_owned(), env!("TENDON_SUNDIALS_HEADERS_VERSION"))
}
