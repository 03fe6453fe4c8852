//! Stopping a run cleanly on SIGINT or SIGTERM, and turning SIGXFSZ into a write error.
//!
//! [`install`] makes the first SIGINT or SIGTERM set a flag that the driver polls between steps
//! ([`requested`]): the run stops there and writes what it computed as a partial result. A second
//! one ends the process at once (status 128 + the signal), leaving the output folder as it was.
//! SIGXFSZ (a write past `ulimit -f`) no longer kills the process: the write fails with EFBIG and is
//! reported as an output error.

use signal_hook::consts::{SIGINT, SIGTERM, SIGXFSZ};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

/// The signal that asked the run to stop (0: none).
fn received() -> &'static Arc<AtomicUsize> {
    static RECEIVED: OnceLock<Arc<AtomicUsize>> = OnceLock::new();
    RECEIVED.get_or_init(|| Arc::new(AtomicUsize::new(0)))
}

/// Route SIGINT and SIGTERM to the stop flag, for this process (commands that do not poll it keep
/// the default: they are killed).
pub fn install() -> std::io::Result<()> {
    let again = Arc::new(AtomicBool::new(false));
    for signal in [SIGINT, SIGTERM] {
        // Registered first, so it sees the flag as it was before this signal set it.
        signal_hook::flag::register_conditional_shutdown(signal, 128 + signal, Arc::clone(&again))?;
        signal_hook::flag::register(signal, Arc::clone(&again))?;
        signal_hook::flag::register_usize(signal, Arc::clone(received()), signal as usize)?;
    }
    Ok(())
}

/// Make a write past the file size limit (`ulimit -f`) fail with EFBIG, an output error, instead of
/// killing the process with SIGXFSZ: any handler replaces the default action.
pub fn catch_file_size_signal() -> std::io::Result<()> {
    signal_hook::flag::register(SIGXFSZ, Arc::new(AtomicBool::new(false))).map(|_| ())
}

/// The signal a run was asked to stop by, if any.
pub fn requested() -> Option<i32> {
    match received().load(Ordering::Relaxed) {
        0 => None,
        signal => Some(signal as i32),
    }
}

/// The exit status of a process stopped by `signal`: 128 + its number (130 for SIGINT, 143 for
/// SIGTERM), as the shell reports a death by that signal.
pub fn exit_status(signal: i32) -> u8 {
    (128 + signal).clamp(0, 255) as u8
}

/// "SIGINT", "SIGTERM", or the number.
pub fn signal_name(signal: i32) -> String {
    match signal {
        SIGINT => "SIGINT".into(),
        SIGTERM => "SIGTERM".into(),
        _ => format!("signal {signal}"),
    }
}
