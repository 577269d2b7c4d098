//! A process-wide stop request raised by SIGINT or SIGTERM.
//!
//! The handler only stores to an atomic (async-signal-safe). The run loop, and the `tom1a`
//! block at every sample, poll [`stop_requested`]; the block then fails its update with
//! "stopped by signal", the engine calls `finish()` and the rig gets its safe state. A second
//! signal while a stop is already pending exits at once (status 130): a stuck run can still
//! be killed with a second Ctrl-C (the rig's own watchdog then makes it safe within 1 s).

use std::sync::atomic::{AtomicBool, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_sig: libc::c_int) {
    if STOP.swap(true, Ordering::SeqCst) {
        // Nothing unwinds after _exit: remove the temporary files first (async-signal-safe).
        crate::exit_cleanup::remove_registered();
        // SAFETY: _exit is async-signal-safe.
        unsafe { libc::_exit(130) };
    }
}

/// Install the SIGINT and SIGTERM handlers (idempotent). Returns an error message when
/// `sigaction` fails.
pub fn install_stop_signal_handler() -> Result<(), crate::HwError> {
    for sig in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: a zeroed sigaction with a valid handler and an empty mask is well formed.
        let rc = unsafe {
            let mut sa: libc::sigaction = std::mem::zeroed();
            sa.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
            libc::sigemptyset(&mut sa.sa_mask);
            sa.sa_flags = libc::SA_RESTART;
            libc::sigaction(sig, &sa, std::ptr::null_mut())
        };
        if rc != 0 {
            return Err(crate::HwError::io(
                "installing the SIGINT/SIGTERM handler",
                std::io::Error::last_os_error(),
            ));
        }
    }
    Ok(())
}

/// Has SIGINT or SIGTERM arrived since the start (or the last [`clear_stop_request`])?
pub fn stop_requested() -> bool {
    STOP.load(Ordering::SeqCst)
}

/// Raise the stop request from code (as a signal would).
pub fn request_stop() {
    STOP.store(true, Ordering::SeqCst);
}

/// Forget a stop request (for tests, or a CLI that runs several diagrams).
pub fn clear_stop_request() {
    STOP.store(false, Ordering::SeqCst);
}
