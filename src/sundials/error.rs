//! SUNDIALS return flags as typed Rust errors.

use std::ffi::{c_char, c_int, CStr};

/// Which integrator a flag came from; flag values overlap between IDA and CVODE.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Module {
    Ida,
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
    /// The run took `[solver] max_steps` internal steps without reaching its end (counted by the
    /// driver: in one-step mode SUNDIALS' own limit applies per call, i.e. never).
    StepLimit { limit: u64 },
    /// The driver stopped between steps because the process received `signal` (SIGINT, SIGTERM).
    Interrupted { signal: i32 },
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
            Error::StepLimit { limit } => write!(f, "took the limit of {limit} internal steps ([solver] max_steps)"),
            Error::Interrupted { signal } => write!(f, "stopped by {}", crate::stop::signal_name(*signal)),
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
            Error::StepLimit { .. } => "MAX_STEPS",
            Error::Interrupted { .. } => "INTERRUPTED",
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

/// Where SUNDIALS writes its last error message for one integrator (see the C shim).
pub(crate) type MessageBuffer = Box<[c_char; super::ffi::TENDON_MESSAGE_LEN as usize]>;

pub(crate) fn message_buffer() -> MessageBuffer {
    Box::new([0; super::ffi::TENDON_MESSAGE_LEN as usize])
}

/// Turn a SUNDIALS return value into a Result: negative values are failures, reported as the panic
/// of a callback if one was caught, else as the flag with SUNDIALS' message.
pub(crate) fn check(
    module: Module,
    function: &'static str,
    flag: c_int,
    panicked: &mut Option<(&'static str, String)>,
    messages: &MessageBuffer,
) -> Result<c_int, Error> {
    if flag >= 0 {
        return Ok(flag);
    }
    if let Some((callback, message)) = panicked.take() {
        return Err(Error::Panic { callback, message });
    }
    // SAFETY: the buffer is NUL-terminated by the shim (snprintf) or still all zeros.
    let message = unsafe { CStr::from_ptr(messages.as_ptr()) }.to_string_lossy().into_owned();
    Err(Error::Flag { function, flag, name: flag_name(module, flag), message })
}
