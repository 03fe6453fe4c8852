//! What Rust callbacks return, the guard that keeps panics from unwinding into C, and the state C
//! reaches through `user_data`.

use std::ffi::{c_char, c_int};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr::{self, NonNull};

use super::error::{check, Error, Module, MESSAGE_LEN};

/// A callback's failure, mapped onto SUNDIALS' convention.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CallbackError {
    /// SUNDIALS may retry with a smaller step (e.g. a trial state left the law's domain).
    Recoverable,
    /// Stop the integration.
    Unrecoverable,
}

/// What a callback returns to SUNDIALS.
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

/// Event functions as the root finder is given them: cbrt(g), with g's sign and zeros. SUNDIALS
/// detects a sign change by glo * ghi < 0, which underflows to zero (and misses the crossing) once
/// |glo ghi| falls below the least subnormal, 5e-324, e.g. g = phi - eps_f from -1e-150 to 1e-175;
/// the cube roots' product stays above 1e-215. The roots are where g's are, and SUNDIALS places them
/// to its tolerance in t whatever the values' scale.
pub(crate) fn for_root_finder(g: &mut [f64]) {
    for v in g {
        *v = v.cbrt();
    }
}

/// What C reaches through one integrator's `user_data` and error handler: its callbacks, the panic
/// a trampoline caught, and the buffer the shim's error handler writes SUNDIALS' messages into.
pub(crate) struct UserData<C> {
    pub(crate) callbacks: C,
    pub(crate) panicked: Option<(&'static str, String)>,
    pub(crate) messages: [c_char; MESSAGE_LEN],
}

impl<C> UserData<C> {
    /// One callback, `what` naming it in the error: `body` runs its work under [`guard`] with the
    /// panic slot it is given, and a panic caught there is kept for the integrator to report.
    pub(crate) fn call(
        &mut self,
        what: &'static str,
        body: impl FnOnce(&mut C, &mut Option<String>) -> c_int,
    ) -> c_int {
        let mut panicked = None;
        let flag = body(&mut self.callbacks, &mut panicked);
        if let Some(message) = panicked {
            self.panicked = Some((what, message));
        }
        flag
    }
}

/// The heap allocation behind `user_data`, made by `Box::into_raw` and held only as this pointer:
/// SUNDIALS keeps a copy of it, and a `Box` (whose every use asserts unique access) would
/// invalidate that copy under Rust's aliasing rules the first time it was touched. Every access goes
/// through the raw pointer, the integrator's own only between SUNDIALS calls. Freed on drop, which
/// the integrators order after `IDAFree`/`CVodeFree`.
pub(crate) struct Shared<C>(NonNull<UserData<C>>);

impl<C> Shared<C> {
    pub(crate) fn new(callbacks: C) -> Self {
        let data = Box::into_raw(Box::new(UserData { callbacks, panicked: None, messages: [0; MESSAGE_LEN] }));
        // SAFETY: `Box::into_raw` never returns NULL.
        Self(unsafe { NonNull::new_unchecked(data) })
    }

    /// The pointer to hand to SUNDIALS as `user_data`.
    pub(crate) fn as_ptr(&self) -> *mut UserData<C> {
        self.0.as_ptr()
    }

    /// The message buffer, for the shim's error handler.
    pub(crate) fn messages_ptr(&self) -> *mut c_char {
        // SAFETY: in bounds of the live allocation; no reference is created.
        unsafe { ptr::addr_of_mut!((*self.0.as_ptr()).messages).cast() }
    }

    /// The data, for the owning integrator between SUNDIALS calls.
    pub(crate) fn get_mut(&mut self) -> &mut UserData<C> {
        // SAFETY: the allocation is live until `self` drops; `&mut self` means the owning integrator
        // is between SUNDIALS calls (its methods take `&mut self` for every call, and the reference
        // returned borrows it), so no trampoline or error handler is using the data meanwhile and
        // this is the only reference to it.
        unsafe { &mut *self.0.as_ptr() }
    }

    /// [`check`] a SUNDIALS return value with this integrator's caught panic and message.
    pub(crate) fn check(&mut self, module: Module, function: &'static str, flag: c_int) -> Result<c_int, Error> {
        let data = self.get_mut();
        check(module, function, flag, &mut data.panicked, &mut data.messages)
    }
}

impl<C> Drop for Shared<C> {
    fn drop(&mut self) {
        // SAFETY: made by `Box::into_raw` in `new` and freed once, here; the integrator freed the
        // SUNDIALS memory holding the pointer before its fields (this one included) drop.
        drop(unsafe { Box::from_raw(self.0.as_ptr()) });
    }
}

#[cfg(test)]
mod tests {
    //! Runs under Miri too (`cargo +nightly miri test --lib sundials::callback`): no C is called.
    use super::*;

    /// The access pattern of an integrator's life: SUNDIALS keeps the `user_data` pointer, the
    /// trampolines reach the data through it, and between SUNDIALS calls the integrator checks flags
    /// through its own handle. Under Stacked Borrows each of these must leave the other valid (with
    /// a `Box` the integrator's access would invalidate SUNDIALS' copy).
    #[test]
    fn user_data_stays_valid_for_sundials_across_the_integrators_own_accesses() {
        let mut shared = Shared::new(vec![1.0, 2.0]);
        let user_data = shared.as_ptr().cast::<std::ffi::c_void>();
        let messages = shared.messages_ptr();
        for step in 0..3 {
            // A trampoline: the callback runs and records a caught panic.
            // SAFETY: the live allocation, accessed as in the trampolines while nothing else is.
            let data = unsafe { &mut *(user_data as *mut UserData<Vec<f64>>) };
            data.callbacks[0] += 1.0;
            let flag = guard(&mut None, || Ok(()));
            // The error handler writes a message (as the shim does, through its pointer).
            // SAFETY: within the MESSAGE_LEN bytes of the live buffer; nothing else accesses it.
            unsafe { messages.write(b'w' as c_char) };
            // The integrator between calls: a successful flag clears the message.
            assert_eq!(shared.check(Module::Ida, "IDASolve", flag), Ok(0), "step {step}");
        }
        // SAFETY: as above.
        let data = unsafe { &*(user_data as *const UserData<Vec<f64>>) };
        assert_eq!((data.callbacks[0], data.messages[0]), (4.0, 0));
    }

    #[test]
    fn a_panic_becomes_a_failure_with_its_message() {
        let mut panicked = None;
        assert_eq!(guard(&mut panicked, || panic!("at t = {}", 1.5)), -1);
        assert_eq!(panicked.as_deref(), Some("at t = 1.5"));
        // Once a callback panicked, the next calls fail without running.
        assert_eq!(guard(&mut panicked, || unreachable!()), -1);
        assert_eq!(guard(&mut None, || Err(CallbackError::Recoverable)), 1);
    }
}
