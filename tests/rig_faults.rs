//! A misbehaving rig, through the command line: every fault ends the run with a clear error on
//! stderr and a non-zero exit status, leaves the run log intact (every line complete) and no
//! output CSV under the requested name, and the rig ends in its safe state (sent by the block,
//! or, when the connection is gone, by the rig's own watchdog).
//!
//! * the `blocksim rig serve` process killed mid-run (TCP and pty);
//! * garbage, truncated and over-long reply lines, a late and a silent rig, a rig that closes
//!   the connection: `rig serve` has no fault-injection flags, so these use an in-process
//!   virtual rig (`blocksim_hw::serve_tcp` with `RigOptions { fault, .. }`) and point the CLI
//!   at it with `--rig tcp:127.0.0.1:PORT`;
//! * a slow rig against the pacer: `--overrun abort:3` aborts with the overrun error,
//!   `--overrun warn` counts the overruns and finishes;
//! * commands out of range: clamped, counted and reported.
//!
//! The protocol parser's property test lives in hw/tests/protocol_props.rs. Every process is
//! started through a guard that kills it on drop; every address is 127.0.0.1.

use std::path::{Path, PathBuf};
use std::process::ExitStatus;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use blocksim_hw::rig::Fault;
use blocksim_hw::{serve_tcp, RigOptions, RigServer};

const SAFE: (f64, f64, f64) = (0.0, 100.0, 0.0);

/// Runs whose timing matters (paced, or killed after a while), one at a time.
static TIMED: Mutex<()> = Mutex::new(());

fn timed() -> std::sync::MutexGuard<'static, ()> {
    TIMED.lock().unwrap_or_else(|p| p.into_inner())
}

fn diagram() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("diagrams/fig10_tom1a.yaml")
}

mod rig_support;
use rig_support::{Proc, RigProcess, TempDir};

/// An in-process virtual rig on an ephemeral 127.0.0.1 port, misbehaving as told after
/// `fault_after` good replies. Stopped when dropped.
fn faulty_rig(fault: Fault, fault_after: u64) -> (RigServer, String) {
    let server = serve_tcp(
        "127.0.0.1:0",
        RigOptions {
            fault,
            fault_after,
            ..RigOptions::default()
        },
    )
    .expect("starting the in-process rig");
    let backend = server.backend();
    assert!(backend.starts_with("tcp:127.0.0.1:"), "{backend}");
    (server, backend)
}

fn args(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

/// `run fig10_tom1a.yaml --out DIR/fig10.csv EXTRA...` in DIR (the log lands there too).
fn run_fig10(dir: &TempDir, extra: &[&str], limit: Duration) -> (ExitStatus, String) {
    let d = diagram();
    let csv = dir.path("fig10.csv");
    let mut a = args(&["run", d.to_str().unwrap(), "--out", csv.to_str().unwrap()]);
    a.extend(args(extra));
    Proc::spawn(&a, &dir.0).wait(limit)
}

/// The run log: every line complete, the header, one event line after the connection line
/// at most; returns the sample rows and the event lines.
fn read_log(path: &Path) -> (Vec<Vec<f64>>, Vec<String>) {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("reading the run log {}: {e}", path.display()));
    assert!(
        text.ends_with('\n'),
        "the log's last line is incomplete: {:?}",
        text.lines().last()
    );
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("t,wall,bulb,fan,led,temperature,light,fan_speed,latency_ms,jitter_ms")
    );
    let (mut rows, mut events) = (Vec::new(), Vec::new());
    for l in lines {
        if l.starts_with('#') {
            events.push(l.to_string());
        } else {
            let v: Vec<f64> = l
                .split(',')
                .map(|x| {
                    x.parse()
                        .unwrap_or_else(|_| panic!("bad field {x:?} in log line {l:?}"))
                })
                .collect();
            assert_eq!(v.len(), 10, "incomplete log line {l:?}");
            assert!(events.len() == 1, "sample line after an event: {l:?}");
            rows.push(v);
        }
    }
    (rows, events)
}

/// No result under the requested name, and no temporary file left beside it.
fn assert_no_csv(dir: &TempDir) {
    assert!(
        !dir.path("fig10.csv").exists(),
        "a failed run left an output CSV"
    );
    let leftovers: Vec<String> = std::fs::read_dir(&dir.0)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("fig10.csv"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

/// The one `error:` line of stderr.
fn error_line(stderr: &str) -> &str {
    let errors: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("error: "))
        .collect();
    assert_eq!(errors.len(), 1, "expected one error line:\n{stderr}");
    errors[0]
}

fn wait_for(what: &str, limit: Duration, mut ok: impl FnMut() -> bool) {
    let deadline = Instant::now() + limit;
    while !ok() {
        assert!(Instant::now() < deadline, "{what} within {limit:?}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn rig_process_killed_mid_run() {
    let _timed = timed();
    for serve in [&["--tcp", "127.0.0.1:0"][..], &["--pty"][..]] {
        let dir = TempDir::new("killed");
        let mut a = vec!["--speed", "20"];
        a.extend_from_slice(serve);
        let mut rig = RigProcess::start(&a);
        let backend = rig.backend.clone();
        let d = diagram();
        let csv = dir.path("fig10.csv");
        let run = Proc::spawn(
            &args(&[
                "run",
                d.to_str().unwrap(),
                "--out",
                csv.to_str().unwrap(),
                "--rig",
                &backend,
                "--speed",
                "20",
            ]),
            &dir.0,
        );
        // Kill the rig once 500 samples (10 s of the experiment) are in the log.
        let log = dir.path("tom1a_fig10.log");
        wait_for("500 samples logged", Duration::from_secs(20), || {
            std::fs::read_to_string(&log).is_ok_and(|t| t.lines().count() > 502)
        });
        rig.kill();
        let (status, stderr) = run.wait(Duration::from_secs(20));
        assert!(!status.success(), "{backend}: the run succeeded:\n{stderr}");
        let e = error_line(&stderr);
        assert!(e.contains(&format!("tom1a ({backend}")), "{e}");
        assert!(e.contains(" s: connection to the rig closed"), "{e}");
        let (rows, events) = read_log(&log);
        assert!(rows.len() >= 500, "{} samples", rows.len());
        assert!(events[0].starts_with("# connected to "), "{events:?}");
        assert!(events[1].starts_with("# error: tom1a ("), "{events:?}");
        assert!(
            events[2].starts_with("# safe state NOT acknowledged (S 0.00 100.00 0.00)"),
            "{events:?}"
        );
        assert_eq!(events.len(), 3, "{events:?}");
        assert_no_csv(&dir);
        eprintln!("{backend}: killed after {} samples: {e}", rows.len());
    }
}

/// A fault after 100 good samples (t = 2 s): the run fails with `message`, the log has the
/// 100 samples and the error, the rig ends in its safe state.
fn fault_case(fault: Fault, message: &str) -> String {
    let dir = TempDir::new("fault");
    let (server, backend) = faulty_rig(fault.clone(), 100);
    let (status, stderr) = run_fig10(
        &dir,
        &["--rig", &backend, "--stop", "10"],
        Duration::from_secs(30),
    );
    assert!(!status.success(), "{fault:?}: the run succeeded:\n{stderr}");
    let e = error_line(&stderr).to_string();
    assert!(
        e.contains(&format!("tom1a ({backend}) at t = 2")),
        "{fault:?}: {e}"
    );
    assert!(
        e.contains(message),
        "{fault:?}: expected {message:?} in\n{e}"
    );
    let (rows, events) = read_log(&dir.path("tom1a_fig10.log"));
    assert_eq!(rows.len(), 100, "{fault:?}: one line per good sample");
    assert!(
        events[1].starts_with("# error: ") && events[1].contains(message),
        "{events:?}"
    );
    assert!(events[2].starts_with("# safe state "), "{events:?}");
    assert_no_csv(&dir);
    // The safe state reaches the rig: sent by the block, or by the watchdog after 1 s.
    wait_for(
        &format!("{fault:?}: the rig in its safe state"),
        Duration::from_secs(5),
        || {
            let s = server.status();
            s.inputs == SAFE
        },
    );
    e
}

#[test]
fn garbage_reply() {
    fault_case(
        Fault::Garbage,
        "bad line from the rig: expected `R` at column 1",
    );
}

#[test]
fn truncated_reply() {
    fault_case(Fault::Truncated, "bad line from the rig: expected a");
}

#[test]
fn over_long_reply() {
    fault_case(Fault::OverLong, "line from the rig longer than 256 bytes");
}

#[test]
fn late_reply_is_a_timeout() {
    // 0.9 s late against the block's 0.5 s timeout.
    fault_case(
        Fault::Delay(Duration::from_millis(900)),
        "no reply from the rig (",
    );
}

#[test]
fn silent_rig_is_a_timeout() {
    let e = fault_case(Fault::Silent, "no reply from the rig (");
    assert!(e.contains("within 0.500 s"), "{e}");
}

#[test]
fn rig_closing_the_connection() {
    // The block cannot send the safe state: the rig's watchdog switches the bulb off.
    fault_case(Fault::Close, "connection to the rig closed");
}

#[test]
fn overrun_abort_against_a_slow_rig() {
    let _timed = timed();
    let dir = TempDir::new("abort");
    // Every reply 30 ms late, samples every 20 ms at real time: 10 ms more late each time.
    let (server, backend) = faulty_rig(Fault::Delay(Duration::from_millis(30)), 0);
    let (status, stderr) = run_fig10(
        &dir,
        &[
            "--rig",
            &backend,
            "--speed",
            "1",
            "--overrun",
            "abort:3",
            "--stop",
            "5",
        ],
        Duration::from_secs(30),
    );
    assert!(!status.success(), "the run succeeded:\n{stderr}");
    let e = error_line(&stderr);
    assert!(
        e.contains("real-time pacing aborted: 3 deadline overruns in a row"),
        "{e}"
    );
    let report = stderr
        .lines()
        .find(|l| l.starts_with("real time x1: "))
        .unwrap_or_else(|| panic!("no pacer report:\n{stderr}"));
    assert!(report.contains("overruns (at most 3 in a row)"), "{report}");
    let (rows, events) = read_log(&dir.path("tom1a_fig10.log"));
    assert!(
        (2..=20).contains(&rows.len()),
        "aborted after {} samples",
        rows.len()
    );
    assert_eq!(
        events.last().map(String::as_str),
        Some("# safe state sent: S 0.00 100.00 0.00"),
        "{events:?}"
    );
    assert_no_csv(&dir);
    wait_for("the safe state", Duration::from_secs(5), || {
        server.status().inputs == SAFE
    });
    eprintln!("abort:3 after {} samples: {e}", rows.len());
}

#[test]
fn overrun_warn_counts_and_goes_on() {
    let _timed = timed();
    let dir = TempDir::new("warn");
    let (_server, backend) = faulty_rig(Fault::Delay(Duration::from_millis(30)), 0);
    let (status, stderr) = run_fig10(
        &dir,
        &[
            "--rig",
            &backend,
            "--speed",
            "1",
            "--overrun",
            "warn",
            "--stop",
            "1",
        ],
        Duration::from_secs(30),
    );
    assert!(status.success(), "the run failed:\n{stderr}");
    assert!(
        stderr.contains("warning: real-time deadline missed by "),
        "{stderr}"
    );
    let report = stderr
        .lines()
        // 51 samples, all paced but the first (the clock starts after the connection).
        .find(|l| l.starts_with("real time x1: 50 samples, "))
        .unwrap_or_else(|| panic!("no pacer report for 50 paced samples:\n{stderr}"));
    // From the second sample on, every one is later than the last (by about 10 ms each).
    let overruns: u64 = report
        .split(" ms, ")
        .nth(2)
        .and_then(|s| s.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("cannot read the overrun count in {report:?}"));
    assert!(overruns >= 45, "{report}");
    let (rows, _) = read_log(&dir.path("tom1a_fig10.log"));
    assert_eq!(rows.len(), 51);
    assert!(dir.path("fig10.csv").exists());
    eprintln!("{report}");
}

#[test]
fn out_of_range_commands_are_clamped_counted_and_reported() {
    let dir = TempDir::new("clamp");
    let yaml = "\
simulation: {stop: 1, solver: rk4, step: 0.02}
blocks:
  bulb: {type: constant, value: 150}
  fan:  {type: step, time: 0.5, initial: -20, final: 50}
  led:  {type: constant, value: 0}
  rig:  {type: tom1a, log: clamp.log, sim_log: true, in: {bulb: bulb, fan: fan, led: led}}
record: [rig.temperature]
";
    std::fs::write(dir.path("clamp.yaml"), yaml).unwrap();
    let (status, stderr) = Proc::spawn(
        &args(&[
            "run",
            dir.path("clamp.yaml").to_str().unwrap(),
            "--out",
            dir.path("clamp.csv").to_str().unwrap(),
        ]),
        &dir.0,
    )
    .wait(Duration::from_secs(30));
    assert!(status.success(), "{stderr}");
    assert!(
        stderr.contains(
            "warning: tom1a: `bulb` command 150 clamped to [0, 100] at t = 0 s (further clamps are counted)"
        ),
        "{stderr}"
    );
    assert!(
        stderr.contains("warning: tom1a: 51 of 51 samples had commands clamped to [0, 100]"),
        "{stderr}"
    );
    let (rows, events) = read_log(&dir.path("clamp.log"));
    assert_eq!(rows.len(), 51);
    for r in &rows {
        // (t, wall, bulb, fan, led, ...): what was sent, after clamping.
        let fan = if r[0] < 0.5 - 1e-9 { 0.0 } else { 50.0 };
        assert_eq!((r[2], r[3], r[4]), (100.0, fan, 0.0), "t = {}", r[0]);
    }
    assert_eq!(
        events.last().map(String::as_str),
        Some("# safe state sent: S 0.00 100.00 0.00")
    );
}
