//! Stopping a run cleanly on SIGINT or SIGTERM, and turning SIGXFSZ into a write error.
//!
//! [`install`] makes the first SIGINT or SIGTERM set a run's [`Cancel`] handle, which the driver
//! polls between steps: the run stops there and writes what it computed as a partial result. A second
//! one ends the process at once (status 128 + the signal), leaving the output folder as it was.
//! SIGXFSZ (a write past `ulimit -f`) no longer kills the process: the write fails with EFBIG and is
//! reported as an output error.

use crate::drive::Cancel;
use signal_hook::consts::{SIGINT, SIGTERM, SIGXFSZ};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Route SIGINT and SIGTERM to `cancel`, for this process (commands that do not install it keep
/// the default: they are killed).
pub fn install(cancel: &Cancel) -> std::io::Result<()> {
    let again = Arc::new(AtomicBool::new(false));
    for signal in [SIGINT, SIGTERM] {
        // Registered first, so it sees the flag as it was before this signal set it.
        signal_hook::flag::register_conditional_shutdown(signal, 128 + signal, Arc::clone(&again))?;
        signal_hook::flag::register(signal, Arc::clone(&again))?;
        signal_hook::flag::register_usize(signal, cancel.cell(), signal as usize)?;
    }
    Ok(())
}

/// Make a write past the file size limit (`ulimit -f`) fail with EFBIG, an output error, instead of
/// killing the process with SIGXFSZ: any handler replaces the default action.
pub fn catch_file_size_signal() -> std::io::Result<()> {
    signal_hook::flag::register(SIGXFSZ, Arc::new(AtomicBool::new(false))).map(|_| ())
}

/// The exit status of a process stopped by `signal`: 128 + its number (130 for SIGINT, 143 for
/// SIGTERM), as the shell reports a death by that signal.
pub fn exit_status(signal: i32) -> u8 {
    (128 + signal).clamp(0, 255) as u8
}
