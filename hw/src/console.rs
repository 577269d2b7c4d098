//! Messages for the operator on stderr, written so that they cannot stop anything.
//!
//! `eprintln!` panics when stderr cannot be written (the reader of a pipe went away, the
//! terminal or ssh session closed): on the way to the rig's safe state that panic would leave
//! the bulb on. Every message of the live path goes through [`line()`] instead, which reports
//! whether the line went out and otherwise carries on.

use std::io::Write;

/// Write `text` and a newline to stderr in one write; `false` when stderr is gone (the
/// message is lost, nothing else happens). On a terminal the line starts by erasing the line
/// the cursor is on: a paced run's status line (rewritten in place, with no newline) would
/// otherwise run into the message; the status line is redrawn below it at its next update.
pub fn line(text: &str) -> bool {
    use std::io::IsTerminal as _;
    let mut bytes = Vec::with_capacity(text.len() + 5);
    if std::io::stderr().is_terminal() {
        bytes.extend_from_slice(CLEAR_LINE);
    }
    bytes.extend_from_slice(text.as_bytes());
    bytes.push(b'\n');
    std::io::stderr().lock().write_all(&bytes).is_ok()
}

/// Carriage return, then ANSI "erase to the end of the line".
const CLEAR_LINE: &[u8] = b"\r\x1b[K";
