//! SUNDIALS return flags as typed Rust errors.

use std::ffi::{c_char, c_int, CStr};

/// Which integrator a flag came from; flag values overlap between IDA and CVODE.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Module {
    Ida,
    // Constructed by the CVODE wrapper, which this branch does not have yet.
    #[allow(dead_code)]
    Cvode,
}

/// A failed SUNDIALS call.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A SUNDIALS function returned a failure flag.
    Flag {
        /// The SUNDIALS function that failed.
        function: &'static str,
        /// Its return value and the flag's name (e.g. `IDA_CONV_FAIL`).
        flag: i32,
        name: String,
        /// SUNDIALS' own message, when it printed one.
        message: String,
    },
    /// A constructor returned NULL (out of memory or bad arguments).
    Null { function: &'static str },
    /// A Rust callback panicked; the panic was caught at the FFI boundary.
    Panic { callback: &'static str, message: String },
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::Flag { function, name, message, .. } if message.is_empty() => {
                write!(f, "{function} failed with {name}")
            }
            Error::Flag { function, name, message, .. } => write!(f, "{function} failed with {name}: {message}"),
            Error::Null { function } => write!(f, "{function} returned NULL"),
            Error::Panic { callback, message } => write!(f, "the {callback} callback panicked: {message}"),
        }
    }
}

impl std::error::Error for Error {}

impl Error {
    /// The flag's name, or a short label for the non-flag errors; recorded in run.json.
    pub fn flag_name(&self) -> &str {
        match self {
            Error::Flag { name, .. } => name,
            Error::Null { .. } => "NULL",
            Error::Panic { .. } => "PANIC",
        }
    }
}

extern "C" {
    // The flag-name functions return a malloc'd string that the caller frees.
    fn free(ptr: *mut std::ffi::c_void);
}

/// The name SUNDIALS gives to `flag` of `module`.
pub(crate) fn flag_name(module: Module, flag: c_int) -> String {
    // SAFETY: the GetReturnFlagName functions accept any integer and return a freshly malloc'd,
    // NUL-terminated string (or NULL on allocation failure), which we copy and free exactly once.
    unsafe {
        let ptr: *mut c_char = match module {
            Module::Ida => sundials_sys::IDAGetReturnFlagName(flag as _),
            Module::Cvode => sundials_sys::CVodeGetReturnFlagName(flag as _),
        };
        if ptr.is_null() {
            return format!("flag {flag}");
        }
        let name = CStr::from_ptr(ptr).to_string_lossy().into_owned();
        free(ptr.cast());
        name
    }
}

/// Turn a SUNDIALS return value into a Result: negative values are failures.
pub(crate) fn check(
    module: Module,
    function: &'static str,
    flag: c_int,
    message: impl FnOnce() -> String,
) -> Result<c_int, Error> {
    if flag < 0 {
        Err(Error::Flag { function, flag, name: flag_name(module, flag), message: message() })
    } else {
        Ok(flag)
    }
}
