//! Files to remove if the process must exit from a signal handler.
//!
//! Normally a stop signal only raises the flag of [`crate::signals`]: the run ends, and the
//! owner of a temporary file removes it on the normal path. The exception is the second signal
//! of a stuck run, which exits at once (`_exit(130)`): nothing unwinds then, so the signal
//! handler removes the files registered here first. `unlink` is async-signal-safe; the handler
//! only loads pointers and calls it.
//!
//! Commands that do not poll the stop flag get [`remove_on_fatal_signals`]: a signal then
//! removes the registered files and ends the process as its default action would.
//!
//! Without the `unix` feature (or off Unix) there is no handler: registering does nothing
//! and a signal ends the process as by default, which may leave a temporary file (never a
//! half-written output under its own name).
//!
//! The registered names are never freed (a handler may be reading one while the owner
//! unregisters it): a few bytes per temporary file, for the life of the process.

use std::ffi::c_char;
use std::path::Path;
use std::ptr;
use std::sync::atomic::{AtomicPtr, Ordering};

/// Temporary files alive at once (outputs being written); more are simply not registered.
const SLOTS: usize = 16;

static PATHS: [AtomicPtr<c_char>; SLOTS] = [const { AtomicPtr::new(ptr::null_mut()) }; SLOTS];

/// A registered path; unregisters on drop.
#[derive(Debug)]
pub struct Registered(Option<usize>);

/// Register `path` to be removed if the process exits from a signal handler.
#[cfg(all(unix, feature = "unix"))]
pub fn register(path: &Path) -> Registered {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let Ok(name) = CString::new(path.as_os_str().as_bytes()) else {
        return Registered(None);
    };
    let raw = name.into_raw();
    for (i, slot) in PATHS.iter().enumerate() {
        if slot
            .compare_exchange(ptr::null_mut(), raw, Ordering::SeqCst, Ordering::SeqCst)
            .is_ok()
        {
            return Registered(Some(i));
        }
    }
    // SAFETY: `raw` came from `into_raw` above and was published nowhere.
    drop(unsafe { CString::from_raw(raw) });
    Registered(None)
}

/// Register `path` (nothing to do: no handler can remove it, see the module doc).
#[cfg(not(all(unix, feature = "unix")))]
pub fn register(_path: &Path) -> Registered {
    Registered(None)
}

impl Drop for Registered {
    fn drop(&mut self) {
        if let Some(i) = self.0 {
            // Leaked on purpose (module doc).
            PATHS[i].store(ptr::null_mut(), Ordering::SeqCst);
        }
    }
}

/// Remove every registered file. Async-signal-safe: for the signal handler, just before it
/// exits.
pub fn remove_registered() {
    #[cfg(all(unix, feature = "unix"))]
    for slot in &PATHS {
        let p = slot.load(Ordering::SeqCst);
        if !p.is_null() {
            // SAFETY: a NUL-terminated name that is never freed.
            unsafe { libc::unlink(p) };
        }
    }
}

/// The signals that end a process by default and that a terminal or a supervisor sends.
#[cfg(all(unix, feature = "unix"))]
const FATAL: [libc::c_int; 4] = [libc::SIGINT, libc::SIGTERM, libc::SIGHUP, libc::SIGQUIT];

#[cfg(all(unix, feature = "unix"))]
extern "C" fn remove_and_die(sig: libc::c_int) {
    remove_registered();
    // SAFETY: signal and raise are async-signal-safe; with the default action restored, the
    // signal raised again ends the process as it would have without this handler (the same
    // status for the parent) once the handler returns.
    unsafe {
        libc::signal(sig, libc::SIG_DFL);
        libc::raise(sig);
    }
}

/// For commands that do not stop on [`crate::signals`]' flag (everything but `run` and `rig
/// serve`, which install that handler over this one): SIGINT, SIGTERM, SIGHUP and SIGQUIT still
/// end the process as by default, after removing the registered temporary files.
pub fn remove_on_fatal_signals() -> Result<(), crate::HwError> {
    #[cfg(all(unix, feature = "unix"))]
    for sig in FATAL {
        // SAFETY: a zeroed sigaction with a valid handler and an empty mask is well formed.
        let rc = unsafe {
            let mut sa: libc::sigaction = std::mem::zeroed();
            sa.sa_sigaction = remove_and_die as extern "C" fn(libc::c_int) as libc::sighandler_t;
            libc::sigemptyset(&mut sa.sa_mask);
            libc::sigaction(sig, &sa, std::ptr::null_mut())
        };
        if rc != 0 {
            return Err(crate::HwError::io(
                "installing the signal handler that removes temporary files",
                std::io::Error::last_os_error(),
            ));
        }
    }
    Ok(())
}

#[cfg(all(test, unix, feature = "unix"))]
mod tests {
    use super::*;

    #[test]
    fn registered_files_are_removed_and_unregistered_ones_kept() {
        let scratch = tempfile::Builder::new()
            .prefix("blocksim-exit-cleanup-")
            .tempdir()
            .unwrap();
        let dir = scratch.path();
        let (a, b) = (dir.join("a.tmp"), dir.join("b.tmp"));
        std::fs::write(&a, "a").unwrap();
        std::fs::write(&b, "b").unwrap();
        let _ra = register(&a);
        drop(register(&b));
        remove_registered();
        assert!(!a.exists());
        assert!(b.exists(), "unregistered, so kept");
    }
}
