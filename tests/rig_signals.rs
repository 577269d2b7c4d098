//! Every ending of a live run that the process can catch sends the rig's safe state, through
//! the command line, with real signals sent to a real `blocksim run` (issue 13, items 1-3):
//!
//! * stderr that stops being writable mid-run (its reader goes away) does not stop the safe
//!   state, and the run still completes;
//! * SIGHUP and SIGQUIT stop a live run like SIGINT and SIGTERM: safe state, exit 128 + signal;
//!   SIGPIPE is ignored;
//! * Ctrl-C is honoured at once during the hello handshake (not after `connect_timeout`) and
//!   during a real-time sleep (not after the solver step).
//!
//! "The last command on the wire" is read from the in-process virtual rig the run talks to
//! (`blocksim_hw::serve_tcp`): its applied inputs are those of the last set command it
//! handled, `safe == false` says that was a set command (not the `X` line nor its watchdog),
//! and `watchdog_trips == 0` that the watchdog never had to step in. No test asserts a
//! duration: a process that must react "at once" is given a generous limit that is still far
//! below what the old code took (the 20 s `connect_timeout`, the 20 s solver step).

use std::io::{BufRead, BufReader};
use std::net::TcpListener;
use std::process::{Command, ExitStatus, Stdio};
use std::sync::mpsc;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use blocksim_hw::model::ModelParams;
use blocksim_hw::{serve_tcp, RigOptions, RigServer};

mod rig_support;
use rig_support::{Proc, TempDir, BIN};

/// Bulb 0, fan at the default `safe_fan` 100 %, LED 0.
const SAFE: (f64, f64, f64) = (0.0, 100.0, 0.0);

/// Paced runs, one at a time (they measure nothing, but a loaded machine makes them slow).
static PACED: Mutex<()> = Mutex::new(());

fn paced() -> std::sync::MutexGuard<'static, ()> {
    PACED.lock().unwrap_or_else(|p| p.into_inner())
}

/// A noiseless in-process virtual rig on an ephemeral port; stopped when dropped.
fn rig() -> (RigServer, String) {
    let server = serve_tcp(
        "127.0.0.1:0",
        RigOptions {
            model: ModelParams {
                noise: false,
                ..ModelParams::default()
            },
            ..RigOptions::default()
        },
    )
    .expect("starting the in-process rig");
    let backend = server.backend();
    (server, backend)
}

/// A live diagram: bulb 150 % (clamped to 100, so there are clamp warnings to print), fan
/// 5 %, sampled every 20 ms for `stop` seconds.
fn write_diagram(dir: &TempDir, stop: f64) -> String {
    let yaml = format!(
        "\
simulation: {{stop: {stop}, solver: rk4, step: 0.02}}
blocks:
  bulb: {{type: constant, value: 150}}
  fan:  {{type: constant, value: 5}}
  led:  {{type: constant, value: 0}}
  rig:  {{type: tom1a, in: {{bulb: bulb, fan: fan, led: led}}}}
record: [rig.temperature]
"
    );
    let path = dir.path("live.yaml");
    std::fs::write(&path, yaml).unwrap();
    path.to_str().unwrap().to_string()
}

fn kill(pid: u32, signal: &str) {
    let ok = Command::new("kill")
        .args(["-s", signal, &pid.to_string()])
        .status()
        .expect("running kill")
        .success();
    assert!(ok, "kill -s {signal} {pid} failed");
}

fn wait_for(what: &str, limit: Duration, mut ok: impl FnMut() -> bool) {
    let deadline = Instant::now() + limit;
    while !ok() {
        assert!(Instant::now() < deadline, "{what} within {limit:?}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The rig's last set command was the safe state, and its watchdog never tripped.
fn assert_safe_state_on_the_wire(server: &RigServer, what: &str) {
    let s = server.status();
    assert_eq!(
        (s.inputs, s.safe, s.watchdog_trips),
        (SAFE, false, 0),
        "{what}: the last command on the wire was not the safe state {SAFE:?} ({s:?})"
    );
}

#[test]
fn closed_stderr_does_not_stop_the_safe_state() {
    let _paced = paced();
    let dir = TempDir::new("stderr");
    let (server, backend) = rig();
    let diagram = write_diagram(&dir, 2.0);
    let csv = dir.path("live.csv");
    let mut child = Killed(
        Command::new(BIN)
            .args(["run", &diagram, "--rig", &backend, "--speed", "1", "--out"])
            .arg(&csv)
            .current_dir(&dir.0)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    // Read stderr up to the first clamp warning (t = 0), then close it: every later message
    // (the pacer report, the clamp count, any error) meets a pipe without a reader.
    let mut stderr = BufReader::new(child.0.stderr.take().unwrap());
    let mut line = String::new();
    loop {
        line.clear();
        let n = stderr.read_line(&mut line).unwrap();
        assert!(n > 0, "stderr ended before the first clamp warning");
        if line.contains("command 150 clamped to [0, 100] at t = 0 s") {
            break;
        }
    }
    drop(stderr);
    let status = wait_child(&mut child.0, Duration::from_secs(30));
    // The run completed (the old code panicked in `finish` before the safe state: exit 101).
    assert_eq!(status.code(), Some(0), "{status:?}");
    assert!(csv.exists(), "the run left no result");
    assert_safe_state_on_the_wire(&server, "stderr closed");
}

/// A child killed and reaped when dropped, whatever happened.
struct Killed(std::process::Child);

impl Drop for Killed {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            let _ = self.0.kill();
        }
        let _ = self.0.wait();
    }
}

fn wait_child(child: &mut std::process::Child, limit: Duration) -> ExitStatus {
    let deadline = Instant::now() + limit;
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("blocksim did not finish within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Start a 60 s live run against a fresh rig, send `signal` once 10 commands are in, and
/// return the exit status, stderr and the rig.
fn signalled_run(signal: &str) -> (ExitStatus, String, RigServer) {
    let dir = TempDir::new("signal");
    let (server, backend) = rig();
    let diagram = write_diagram(&dir, 60.0);
    let csv = dir.path("live.csv");
    let run = Proc::spawn(
        &[
            "run",
            &diagram,
            "--rig",
            &backend,
            "--speed",
            "1",
            "--out",
            csv.to_str().unwrap(),
        ],
        &dir.0,
    );
    wait_for("10 commands at the rig", Duration::from_secs(20), || {
        server.status().commands >= 10
    });
    kill(run.id(), signal);
    let (status, stderr) = run.wait(Duration::from_secs(20));
    assert!(!csv.exists(), "{signal}: a stopped run left a result");
    // The rows recorded so far are kept beside it, and the error says where (issue 15,
    // item 6): the header and at least the 10 samples the rig saw (the sample time is 0.02 s
    // and the diagram records at its samples).
    let partial = dir.path("live.csv.partial");
    let kept = std::fs::read_to_string(&partial)
        .unwrap_or_else(|e| panic!("{signal}: no {}: {e}\n{stderr}", partial.display()));
    assert!(
        kept.ends_with('\n') && kept.lines().count() >= 2,
        "{signal}: {kept:?}"
    );
    assert!(
        stderr.contains(&format!(
            "the rows recorded so far are kept in {}",
            partial.display()
        )),
        "{signal}: {stderr}"
    );
    (status, stderr, server)
}

#[test]
fn stop_signals_send_the_safe_state_and_exit_128_plus_signal() {
    let _paced = paced();
    // SIGHUP (terminal or ssh closed) and SIGQUIT (Ctrl-\) killed the old code with the bulb
    // on; SIGINT and SIGTERM are checked alongside, for their exit status.
    for (signal, number) in [("HUP", 1), ("QUIT", 3), ("INT", 2), ("TERM", 15)] {
        let (status, stderr, server) = signalled_run(signal);
        assert_eq!(
            status.code(),
            Some(128 + number),
            "SIG{signal}: {status:?}\n{stderr}"
        );
        assert!(
            stderr.contains(&format!("stopped by SIG{signal}")),
            "SIG{signal}:\n{stderr}"
        );
        assert_safe_state_on_the_wire(&server, &format!("SIG{signal}"));
    }
}

#[test]
fn sigpipe_is_ignored() {
    let _paced = paced();
    let dir = TempDir::new("sigpipe");
    let (server, backend) = rig();
    let diagram = write_diagram(&dir, 1.0);
    let csv = dir.path("live.csv");
    let run = Proc::spawn(
        &[
            "run",
            &diagram,
            "--rig",
            &backend,
            "--speed",
            "1",
            "--out",
            csv.to_str().unwrap(),
        ],
        &dir.0,
    );
    wait_for("10 commands at the rig", Duration::from_secs(20), || {
        server.status().commands >= 10
    });
    kill(run.id(), "PIPE");
    let (status, stderr) = run.wait(Duration::from_secs(20));
    assert!(status.success(), "{status:?}\n{stderr}");
    assert!(csv.exists());
    assert_safe_state_on_the_wire(&server, "SIGPIPE");
}

#[test]
fn ctrl_c_during_the_handshake_is_honoured_at_once() {
    // A rig that takes the connection and never answers the hello; connect_timeout 20 s.
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let (hello_tx, hello_rx) = mpsc::channel();
    let rig = std::thread::spawn(move || {
        let (stream, _) = listener.accept().unwrap();
        stream
            .set_read_timeout(Some(Duration::from_secs(60)))
            .unwrap();
        let mut lines = Vec::new();
        for line in BufReader::new(stream).lines() {
            let Ok(line) = line else { break };
            if lines.is_empty() {
                let _ = hello_tx.send(());
            }
            lines.push(line);
        }
        lines
    });
    let dir = TempDir::new("handshake");
    let yaml = format!(
        "\
simulation: {{stop: 10, solver: rk4, step: 0.02}}
blocks:
  bulb: {{type: constant, value: 50}}
  rig:  {{type: tom1a, backend: \"tcp:{addr}\", connect_timeout: 20, in: {{bulb: bulb, fan: bulb, led: bulb}}}}
record: [rig.temperature]
"
    );
    std::fs::write(dir.path("hs.yaml"), yaml).unwrap();
    let run = Proc::spawn(&["run", "hs.yaml", "--out", "hs.csv"], &dir.0);
    hello_rx
        .recv_timeout(Duration::from_secs(20))
        .expect("the hello line at the rig");
    kill(run.id(), "INT");
    // The old code sat out the whole 20 s connect_timeout.
    let (status, stderr) = run.wait(Duration::from_secs(10));
    assert_eq!(status.code(), Some(130), "{status:?}\n{stderr}");
    assert!(stderr.contains("stopped by SIGINT"), "{stderr}");
    let lines = rig.join().unwrap();
    assert!(
        lines.iter().all(|l| l == "I"),
        "only hello lines may reach a rig that never answered: {lines:?}"
    );
}

#[test]
fn ctrl_c_during_a_real_time_sleep_is_honoured_at_once() {
    let _paced = paced();
    let dir = TempDir::new("sleep");
    // No sample time: the run is paced at every solver step, and every step is 20 s long.
    std::fs::write(
        dir.path("slow.yaml"),
        "simulation: {stop: 100, solver: euler, step: 20}\nblocks:\n  c: {type: constant, value: 1}\n  x: {type: integrator, in: [c]}\nrecord: [x]\n",
    )
    .unwrap();
    let run = Proc::spawn(
        &["run", "slow.yaml", "--realtime", "--out", "slow.csv"],
        &dir.0,
    );
    // Into the first paced step's sleep (the run is there within milliseconds; 3 s leave a
    // loaded machine time to start the process and install the handler).
    std::thread::sleep(Duration::from_secs(3));
    kill(run.id(), "INT");
    // The old code slept out the 20 s step before looking at the stop request.
    let (status, stderr) = run.wait(Duration::from_secs(10));
    assert_eq!(status.code(), Some(130), "{status:?}\n{stderr}");
    assert!(stderr.contains("stopped by SIGINT"), "{stderr}");
    assert!(!dir.path("slow.csv").exists());
}
