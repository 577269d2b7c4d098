//! `blocksim rig serve` as a server that no client can wedge (issue 13, item 6), as its own
//! process, with plain TCP clients written here:
//!
//! * a second client is answered at once with the `E busy: ...` line and closed, while the
//!   first is still served (the old server did not accept it at all: its handshake hung), and
//!   a `blocksim run` against the busy rig fails with a message that says so;
//! * a client that sends nothing for `--idle-timeout` is told so and dropped, and the next
//!   client is served;
//! * a client that sends commands but never reads its replies cannot stop SIGTERM from ending
//!   the server (the old one blocked in a write forever).
//!
//! No test asserts a duration: "at once" is a read timeout of seconds, far above what a
//! working server needs and far below forever.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::Command;
use std::time::{Duration, Instant};

mod rig_support;
use rig_support::{Proc, RigProcess, TempDir};

fn connect(backend: &str) -> (TcpStream, BufReader<TcpStream>) {
    let addr = backend.strip_prefix("tcp:").expect("a tcp backend");
    let s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let r = BufReader::new(s.try_clone().unwrap());
    (s, r)
}

fn read_line(r: &mut BufReader<TcpStream>) -> String {
    let mut line = String::new();
    r.read_line(&mut line)
        .unwrap_or_else(|e| panic!("no line from the rig within 5 s: {e}"));
    line
}

fn at_end(r: &mut BufReader<TcpStream>) -> bool {
    let mut rest = Vec::new();
    matches!(r.read_to_end(&mut rest), Ok(0))
}

fn kill(pid: u32, signal: &str) {
    let ok = Command::new("kill")
        .args(["-s", signal, &pid.to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill -s {signal} {pid}");
}

#[test]
fn a_second_client_is_told_busy_at_once() {
    let rig = RigProcess::start(&["--tcp", "127.0.0.1:0"]);
    let (mut a, mut ra) = connect(&rig.backend);
    a.write_all(b"I\n").unwrap();
    assert!(read_line(&mut ra).starts_with("I TOM1A virtual rig"));
    let (mut b, mut rb) = connect(&rig.backend);
    b.write_all(b"I\n").unwrap();
    assert_eq!(
        read_line(&mut rb),
        "E busy: the virtual rig serves one client at a time and another one is connected; try again when its run has ended\n"
    );
    assert!(at_end(&mut rb), "the busy client's connection stays open");
    // The first client is still served.
    a.write_all(b"S 10.00 5.00 0.00\n").unwrap();
    assert!(read_line(&mut ra).starts_with("R "));
    // A run against the busy rig says why it could not connect.
    let dir = TempDir::new("busy");
    let diagram =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("diagrams/fig10_tom1a.yaml");
    let (status, stderr) = Proc::spawn(
        &[
            "run",
            diagram.to_str().unwrap(),
            "--rig",
            &rig.backend,
            "--stop",
            "1",
            "--out",
            "x.csv",
        ],
        &dir.0,
    )
    .wait(Duration::from_secs(30));
    assert!(!status.success());
    assert!(
        stderr.contains("connection to the rig closed (")
            && stderr.contains("; the rig said: busy: the virtual rig serves one client at a time"),
        "{stderr}"
    );
    drop(a);
}

#[test]
fn an_idle_client_is_dropped_and_the_next_one_served() {
    let rig = RigProcess::start(&["--tcp", "127.0.0.1:0", "--idle-timeout", "1"]);
    let (_a, mut ra) = connect(&rig.backend);
    // Silent: after 1 s the server says why and closes (the read timeout is 5 s).
    assert_eq!(
        read_line(&mut ra),
        "E idle for 1.0 s: the virtual rig closes this connection (its watchdog has made the rig safe)\n"
    );
    assert!(at_end(&mut ra));
    let (mut b, mut rb) = connect(&rig.backend);
    b.write_all(b"I\n").unwrap();
    assert!(read_line(&mut rb).starts_with("I TOM1A virtual rig"));
}

#[test]
fn sigterm_stops_the_server_with_a_client_that_never_reads() {
    let mut rig = RigProcess::start(&["--tcp", "127.0.0.1:0"]);
    let (mut a, _ra) = connect(&rig.backend);
    a.set_write_timeout(Some(Duration::from_secs(2))).unwrap();
    // Send commands and never read the replies, until our writes stall (the old server is
    // stuck writing a reply) or fail (the new one dropped us): the socket buffers are full.
    let chunk = b"S 10.00 5.00 0.00\n".repeat(1000);
    let (mut sent, started) = (0usize, Instant::now());
    let stalled = loop {
        match a.write(&chunk) {
            Ok(n) => sent += n,
            Err(e) => break e,
        }
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "the server kept reading {sent} bytes for 2 minutes without its replies being read"
        );
    };
    eprintln!("writes stopped after {sent} bytes: {stalled}");
    let signalled = Instant::now();
    kill(rig.id(), "TERM");
    let status = rig.wait(Duration::from_secs(10));
    assert!(status.success(), "{status:?}");
    // Printed, not asserted: it measures the machine.
    eprintln!("rig serve ended {:?} after SIGTERM", signalled.elapsed());
}

#[test]
fn a_client_right_after_the_last_one_is_not_busy() {
    // Runs started back to back (a script, --family): the first client's close and the next
    // one's connect may reach the server in either order within a few microseconds.
    let rig = RigProcess::start(&["--tcp", "127.0.0.1:0"]);
    for k in 0..20 {
        let (mut a, mut ra) = connect(&rig.backend);
        a.write_all(b"I\n").unwrap();
        let line = read_line(&mut ra);
        assert!(
            line.starts_with("I TOM1A virtual rig"),
            "client {k}: {line:?}"
        );
        drop(a);
        drop(ra);
    }
}

#[test]
fn a_bad_idle_timeout_is_a_clear_error() {
    let dir = TempDir::new("idle-arg");
    for bad in ["0", "-1", "soon"] {
        let (status, stderr) = Proc::spawn(
            &[
                "rig",
                "serve",
                "--tcp",
                "127.0.0.1:0",
                &format!("--idle-timeout={bad}"),
            ],
            &dir.0,
        )
        .wait(Duration::from_secs(10));
        assert!(!status.success());
        assert!(
            stderr.contains(&format!(
                "error: --idle-timeout {bad}: expected a positive number of seconds (at most 1e6), e.g. 10"
            )),
            "{stderr}"
        );
    }
}
