//! SUNDIALS return flags as typed Rust errors.

use std::ffi::{c_char, c_int, CStr};

/// Which integrator a flag came from; flag values overlap between IDA and CVODE.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Module {
    /// IDA.
    Ida,
    /// CVODE.
    Cvode,
    /// SUNDIALS' matrix and linear solver routines, whose flags have no names.
    Matrix,
}

/// A failed SUNDIALS call.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A SUNDIALS function returned a failure flag.
    #[error("{function} failed with {name}{}", if message.is_empty() { String::new() } else { format!(": {message}") })]
    Flag {
        /// The integrator whose function failed (flag values overlap between them).
        module: Module,
        /// The SUNDIALS function that failed.
        function: &'static str,
        /// Its return value and the flag's name (e.g. `IDA_CONV_FAIL`).
        flag: i32,
        /// The flag's name.
        name: String,
        /// SUNDIALS' own message, when it printed one.
        message: String,
    },
    /// A constructor returned NULL (out of memory or bad arguments).
    #[error("{function} returned NULL")]
    Null {
        /// The constructor.
        function: &'static str,
    },
    /// An argument SUNDIALS must not be handed, refused before the call: a vector of another kind,
    /// length or context than the integrator's, an empty problem, a length that does not fit
    /// SUNDIALS' index type.
    #[error("{function}: {message}")]
    Argument {
        /// The function.
        function: &'static str,
        /// Why the argument is refused.
        message: String,
    },
    /// A Rust callback panicked; the panic was caught at the FFI boundary.
    #[error("the {callback} callback panicked: {message}")]
    Panic {
        /// The callback.
        callback: &'static str,
        /// The panic's message.
        message: String,
    },
}

/// What a failure flag says about the integration, mapped once from IDA's and CVODE's flags.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlagKind {
    /// The integrator took its own limit of steps within one call (`*_TOO_MUCH_WORK`).
    TooMuchWork,
    /// The tolerances ask for more than double precision can deliver (`*_TOO_MUCH_ACC`).
    TooMuchAccuracy,
    /// Repeated local error test failures (`IDA_ERR_FAIL`, `CV_ERR_FAILURE`).
    ErrorTest,
    /// Repeated nonlinear convergence failures (`IDA_CONV_FAIL`, `CV_CONV_FAILURE`).
    Convergence,
    /// Any other failure: bad input, a failed setup or callback, memory.
    Other,
}

impl crate::exit::Classified for Error {
    fn class(&self) -> crate::exit::ErrorClass {
        crate::exit::ErrorClass::Solver
    }
}

impl Error {
    /// The flag's name, or a short label for the non-flag errors; recorded in run.json.
    pub fn flag_name(&self) -> &str {
        match self {
            Error::Flag { name, .. } => name,
            Error::Null { .. } => "NULL",
            Error::Argument { .. } => "BAD_ARGUMENT",
            Error::Panic { .. } => "PANIC",
        }
    }

    /// What the failure says about the integration.
    pub fn kind(&self) -> FlagKind {
        use sundials_sys as s;
        let Error::Flag { module, flag, .. } = self else { return FlagKind::Other };
        match (module, *flag) {
            (Module::Ida, s::IDA_TOO_MUCH_WORK) | (Module::Cvode, s::CV_TOO_MUCH_WORK) => FlagKind::TooMuchWork,
            (Module::Ida, s::IDA_TOO_MUCH_ACC) | (Module::Cvode, s::CV_TOO_MUCH_ACC) => FlagKind::TooMuchAccuracy,
            (Module::Ida, s::IDA_ERR_FAIL) | (Module::Cvode, s::CV_ERR_FAILURE) => FlagKind::ErrorTest,
            (Module::Ida, s::IDA_CONV_FAIL) | (Module::Cvode, s::CV_CONV_FAILURE) => FlagKind::Convergence,
            _ => FlagKind::Other,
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
            Module::Matrix => return format!("flag {flag}"),
        };
        if ptr.is_null() {
            return format!("flag {flag}");
        }
        let name = CStr::from_ptr(ptr).to_string_lossy().into_owned();
        free(ptr.cast());
        name
    }
}

/// A length or index as SUNDIALS' `sunindextype` (or any other C integer), or an
/// [`Error::Argument`] naming `function` if it does not fit.
pub(crate) fn to_c<T, U>(function: &'static str, what: &str, value: U) -> Result<T, Error>
where
    T: TryFrom<U>,
    U: Copy + std::fmt::Display,
{
    T::try_from(value).map_err(|_| Error::Argument {
        function,
        message: format!("{what} = {value} does not fit SUNDIALS' integer type"),
    })
}

/// A length SUNDIALS reports (`sunindextype`, `c_int`, ...) as a `usize`, None if negative or too
/// large: every length that becomes a slice goes through here.
pub(crate) fn to_len<T: TryInto<usize>>(value: T) -> Option<usize> {
    value.try_into().ok()
}

/// Length of the buffer that receives SUNDIALS' last error message (see the C shim).
pub(crate) const MESSAGE_LEN: usize = super::ffi::TENDON_MESSAGE_LEN as usize;

/// Read and clear the message SUNDIALS left in `buffer`, so that each call reports only its own.
/// The read stops at the first NUL or at the end of the buffer, whichever comes first.
pub(crate) fn take_message(buffer: &mut [c_char; MESSAGE_LEN]) -> String {
    let bytes: Vec<u8> = buffer.iter().take_while(|&&c| c != 0).map(|&c| c as u8).collect();
    buffer.fill(0);
    String::from_utf8_lossy(&bytes).into_owned()
}

/// Turn a SUNDIALS return value into a Result: negative values are failures, reported as the panic
/// of a callback if one was caught, else as the flag with SUNDIALS' message. The message buffer is
/// cleared either way (warnings of a successful call must not be reported with a later failure).
pub(crate) fn check(
    module: Module,
    function: &'static str,
    flag: c_int,
    panicked: &mut Option<(&'static str, String)>,
    messages: &mut [c_char; MESSAGE_LEN],
) -> Result<c_int, Error> {
    let message = take_message(messages);
    if flag >= 0 {
        return Ok(flag);
    }
    if let Some((callback, message)) = panicked.take() {
        return Err(Error::Panic { callback, message });
    }
    Err(Error::Flag { module, function, flag, name: flag_name(module, flag), message })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_are_read_once_and_bounded() {
        let mut buffer = [0 as c_char; MESSAGE_LEN];
        for (b, c) in buffer.iter_mut().zip(b"IDA/IDASolve: bad") {
            *b = *c as c_char;
        }
        let mut panicked = None;
        let e = check(Module::Ida, "IDASolve", -4, &mut panicked, &mut buffer).unwrap_err();
        assert!(e.to_string().ends_with("IDA_CONV_FAIL: IDA/IDASolve: bad"), "{e}");
        // The next failure does not repeat the old message.
        let e = check(Module::Ida, "IDAGetDky", -26, &mut panicked, &mut buffer).unwrap_err();
        assert_eq!(e.to_string(), "IDAGetDky failed with IDA_BAD_T");
        // A warning left by a successful call is dropped too.
        buffer[0] = b'w' as c_char;
        assert_eq!(check(Module::Ida, "IDASolve", 0, &mut panicked, &mut buffer), Ok(0));
        assert!(buffer.iter().all(|&c| c == 0));
        // A buffer without any NUL is read up to its end, not beyond.
        buffer.fill(b'x' as c_char);
        assert_eq!(take_message(&mut buffer).len(), MESSAGE_LEN);
    }

    /// The flags the kinds are mapped from are the ones SUNDIALS names so, with the values of ida.h
    /// and cvode.h; the same values of the other module, and any other flag, are kinds of their own.
    #[test]
    fn flags_map_to_their_kinds_as_sundials_names_them() {
        for (module, flag, name, kind) in [
            (Module::Ida, -1, "IDA_TOO_MUCH_WORK", FlagKind::TooMuchWork),
            (Module::Ida, -2, "IDA_TOO_MUCH_ACC", FlagKind::TooMuchAccuracy),
            (Module::Ida, -3, "IDA_ERR_FAIL", FlagKind::ErrorTest),
            (Module::Ida, -4, "IDA_CONV_FAIL", FlagKind::Convergence),
            (Module::Ida, -6, "IDA_LSETUP_FAIL", FlagKind::Other),
            (Module::Cvode, -1, "CV_TOO_MUCH_WORK", FlagKind::TooMuchWork),
            (Module::Cvode, -2, "CV_TOO_MUCH_ACC", FlagKind::TooMuchAccuracy),
            (Module::Cvode, -3, "CV_ERR_FAILURE", FlagKind::ErrorTest),
            (Module::Cvode, -4, "CV_CONV_FAILURE", FlagKind::Convergence),
            (Module::Cvode, -6, "CV_LSETUP_FAIL", FlagKind::Other),
        ] {
            assert_eq!(flag_name(module, flag), name);
            let mut panicked = None;
            let e = check(module, "f", flag, &mut panicked, &mut [0; MESSAGE_LEN]).unwrap_err();
            assert_eq!(e.kind(), kind, "{name}");
        }
        assert_eq!(Error::Null { function: "f" }.kind(), FlagKind::Other);
    }

    #[test]
    fn conversions_refuse_what_does_not_fit() {
        assert_eq!(to_c::<c_int, usize>("f", "n", 7), Ok(7));
        assert!(matches!(to_c::<c_int, u64>("f", "n", 1 << 40), Err(Error::Argument { function: "f", .. })));
        assert_eq!(to_len(-1i64), None);
        assert_eq!(to_len(5i64), Some(5));
    }
}
