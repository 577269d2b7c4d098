//! The one-line status of a paced run: rewritten in place on a terminal (`\r`, the time, `y`,
//! `u` and the overruns), and absent when stderr is not a terminal (a log gets only the pacer's
//! report at the end).

use std::io::Read;
use std::os::fd::FromRawFd;
use std::process::{Command, Stdio};

mod scratch;
use scratch::Scratch;

const BIN: &str = env!("CARGO_BIN_EXE_blocksim");

/// A fresh directory for one test, removed when it ends.
fn scratch(name: &str) -> Scratch {
    Scratch::new(&format!("status-{name}"))
}

/// Fig. 10 on the in-process rig model, `stop` seconds of it at `speed` times real time.
fn paced_run(dir: &std::path::Path, speed: &str, stop: &str) -> Command {
    let mut c = Command::new(BIN);
    c.args([
        "run",
        concat!(env!("CARGO_MANIFEST_DIR"), "/diagrams/fig10_tom1a.yaml"),
    ])
    .args(["--speed", speed, "--stop", stop, "--out"])
    .arg(dir.join("out.csv"))
    .current_dir(dir)
    .stdin(Stdio::null())
    .stdout(Stdio::null());
    c
}

/// Run `command` with its stderr on a new pseudo-terminal; its exit status and what it wrote.
fn on_a_terminal(mut command: Command) -> (std::process::ExitStatus, String) {
    let (mut master, mut slave) = (0, 0);
    let rc = unsafe {
        libc::openpty(
            &mut master,
            &mut slave,
            std::ptr::null_mut(),
            std::ptr::null(),
            std::ptr::null(),
        )
    };
    assert_eq!(rc, 0, "openpty");
    let stderr = unsafe { Stdio::from_raw_fd(slave) };
    let mut child = command.stderr(stderr).spawn().unwrap();
    let status = child.wait().unwrap();
    // The child has ended: what it wrote is in the master's buffer (read without blocking).
    unsafe {
        libc::fcntl(master, libc::F_SETFL, libc::O_NONBLOCK);
    }
    let mut terminal = unsafe { std::fs::File::from_raw_fd(master) };
    let mut bytes = Vec::new();
    let _ = terminal.read_to_end(&mut bytes);
    (status, String::from_utf8_lossy(&bytes).into_owned())
}

#[test]
fn a_paced_run_shows_its_status_line_on_a_terminal() {
    let dir = scratch("tty");
    let (status, text) = on_a_terminal(paced_run(&dir, "10", "3")); // 0.3 s of wall clock
    assert!(status.success(), "{text}");
    // The first one comes before any row (the time only), the later ones with the values.
    assert!(text.contains("\rt = 0.00 s  "), "{text:?}");
    assert!(
        text.split('\r').any(|line| line.starts_with("t = ")
            && line.contains(" s  y = ")
            && line.contains("  u = ")
            && line.contains("  overruns ")),
        "a status line `t = ... y = ... u = ... overruns N` rewritten in place: {text:?}"
    );
    // Cleared before the pacer's report, which gets a line of its own.
    assert!(text.contains("\r\x1b[Kreal time x10: "), "{text:?}");
}

#[test]
fn a_paced_run_prints_no_status_line_when_stderr_is_not_a_terminal() {
    let dir = scratch("pipe");
    let out = paced_run(&dir, "10", "3")
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        !err.contains('\r') && !err.contains("\x1b[K") && !err.contains("  overruns "),
        "no status line in a pipe: {err:?}"
    );
    assert!(
        err.contains("real time x10: "),
        "the pacer's report stays: {err:?}"
    );
}

#[test]
fn a_missed_deadline_warning_gets_a_line_of_its_own_beside_the_status_line() {
    // 30 s of the experiment at 100000 times real time: 0.3 ms of wall clock, which no machine
    // keeps to at 0.02 s per sample; the default `--overrun warn` warns once and goes on.
    let dir = scratch("overrun");
    let (status, text) = on_a_terminal(paced_run(&dir, "100000", "30"));
    assert!(status.success(), "{text}");
    let warning = text
        .find("warning: real-time deadline missed by ")
        .unwrap_or_else(|| panic!("an overrun warning: {text:?}"));
    // The status line is erased first (carriage return, erase to the end of the line), so
    // the warning starts a clean line instead of running on after `overruns N`.
    assert!(
        text[..warning].ends_with("\r\x1b[K"),
        "the warning starts its own line: {:?}",
        &text[warning.saturating_sub(80)..(warning + 40).min(text.len())]
    );
}
