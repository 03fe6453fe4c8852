//! What Rust callbacks return, and the guard that keeps panics from unwinding into C.

use std::ffi::c_int;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// A callback's failure, mapped onto SUNDIALS' convention.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CallbackError {
    /// SUNDIALS may retry with a smaller step (e.g. a trial state left the law's domain).
    Recoverable,
    /// Stop the integration.
    Unrecoverable,
}

pub type CallbackResult = Result<(), CallbackError>;

/// Run a callback body, translating its result into a SUNDIALS return value (0, 1 or -1) and catching
/// any panic, whose message is kept in `panicked` for the integrator to report.
pub(crate) fn guard(panicked: &mut Option<String>, body: impl FnOnce() -> CallbackResult) -> c_int {
    if panicked.is_some() {
        return -1;
    }
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => 0,
        Ok(Err(CallbackError::Recoverable)) => 1,
        Ok(Err(CallbackError::Unrecoverable)) => -1,
        Err(payload) => {
            let message = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "non-string panic payload".into());
            *panicked = Some(message);
            -1
        }
    }
}
