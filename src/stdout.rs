//! Standard output that notices when its reader has gone away.
//!
//! Rust ignores SIGPIPE, so `blocksim run … | head` sees every write after `head` exits fail
//! with `BrokenPipe`; the command then stops (a simulation ends early, through the engine, with
//! every block's `finish`) and returns that error. A closed stdout is not a failure of ours:
//! like ripgrep, `main` then exits quietly with status 0. Every write to stdout goes through
//! [`Stdout`] so the flag is set wherever the error surfaces, whatever message wraps it.

use std::io::{self, Write};
use std::sync::atomic::{AtomicBool, Ordering};

static CLOSED: AtomicBool = AtomicBool::new(false);

/// Whether a write to standard output has failed because the reading end was closed.
pub fn closed() -> bool {
    CLOSED.load(Ordering::Relaxed)
}

/// A handle on standard output (locked per call) that records a broken pipe.
pub struct Stdout;

impl Stdout {
    fn note<T>(result: io::Result<T>) -> io::Result<T> {
        if let Err(e) = &result {
            if e.kind() == io::ErrorKind::BrokenPipe {
                CLOSED.store(true, Ordering::Relaxed);
            }
        }
        result
    }
}

impl Write for Stdout {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        Self::note(io::stdout().lock().write(buf))
    }
    fn flush(&mut self) -> io::Result<()> {
        Self::note(io::stdout().lock().flush())
    }
}

/// Write `bytes` to standard output and flush.
pub fn write_all(bytes: &[u8]) -> Result<(), String> {
    let mut out = Stdout;
    out.write_all(bytes)
        .and_then(|()| out.flush())
        .map_err(|e| format!("standard output: {e}"))
}
