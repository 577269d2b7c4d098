//! The Fig. 10 experiment on the TOM1A rig, end to end through the command line
//! (`diagrams/fig10_tom1a.yaml`): offline with the default `sim` backend, and paced at x20
//! against `blocksim rig serve` as its own process, over TCP and over a pseudo-terminal (the
//! `serial:` backend). Fig. 15 (`diagrams/fig15_tom1a.yaml`) offline too.
//!
//! Checks of every run: the exit status; y settles within 37 ± 0.3 °C after the setpoint step
//! and stays there until the fan step; u stays in [0, 100]; the run log has one complete line
//! per sample (stop/Ts + 1 of them, t = k·Ts), the connection line and the safe-state line (an
//! offline run writes it only when `--log` asks, and otherwise writes nothing but its CSV); a
//! paced run prints the pacer report on stderr, an offline run does not.
//!
//! Durations: the TCP and the pty runs are each the whole 400 s experiment at x20 (about 20 s of
//! wall time each). The paced runs take a lock, so they never compete for the CPU with each other (the pacer spins
//! when the sample period is below 1.5 ms of wall time, as it is at x20). Jitter and overruns are
//! printed, not asserted: they measure the machine, not the code.
//!
//! Every process is started through a guard that kills it on drop, so a failing assertion
//! leaves nothing running; every address is 127.0.0.1.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

const TS: f64 = 0.02;
const SPEED: &str = "20";

/// Paced runs one at a time.
static LIVE: Mutex<()> = Mutex::new(());

fn diagram(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("diagrams/{name}_tom1a.yaml"))
}

mod rig_support;
mod support;
use rig_support::{Proc, RigProcess, TempDir};

/// The recorded CSV: header names and rows.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    support::parse_csv(&text)
}

fn column(header: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    rows.iter().map(|r| r[i]).collect()
}

struct Experiment {
    w_time: f64,
    fan_time: f64,
    stop: f64,
}

const FULL: Experiment = Experiment {
    w_time: 150.0,
    fan_time: 250.0,
    stop: 400.0,
};

impl Experiment {
    fn args(&self) -> Vec<String> {
        vec![
            "--set".into(),
            format!("w_time={}", self.w_time),
            "--set".into(),
            format!("fan_time={}", self.fan_time),
            "--stop".into(),
            format!("{}", self.stop),
        ]
    }

    fn samples(&self) -> usize {
        (self.stop / TS).round() as usize + 1
    }
}

/// Checks of the recorded signals; returns (settling time after the step, peak of y after the
/// step) for the report. y must be within 37 ± 0.3 °C at most `settle_max` s after the step.
fn check_response(csv: &Path, e: &Experiment, settle_max: f64) -> (f64, f64) {
    let (h, rows) = read_csv(csv);
    let (t, y, w, u, fan) = (
        column(&h, &rows, "t"),
        column(&h, &rows, "y"),
        column(&h, &rows, "w"),
        column(&h, &rows, "u"),
        column(&h, &rows, "fan"),
    );
    for name in ["u_s", "d_f", "y_w"] {
        let c = column(&h, &rows, name);
        assert!(c.iter().all(|v| v.is_finite()), "{name} not finite");
    }
    assert!(
        (t[t.len() - 1] - e.stop).abs() < 1e-6,
        "last t = {}",
        t[t.len() - 1]
    );
    for (i, &ti) in t.iter().enumerate() {
        // (Rows within a step of a switching time may fall either side: t is a sum of steps.)
        if (ti - e.w_time).abs() > TS {
            assert_eq!(
                w[i],
                if ti < e.w_time { 31.0 } else { 37.0 },
                "w at t = {ti}"
            );
        }
        if (ti - e.fan_time).abs() > TS {
            assert_eq!(
                fan[i],
                if ti < e.fan_time { 5.0 } else { 15.0 },
                "fan at t = {ti}"
            );
        }
        assert!(
            (-1e-9..=100.0 + 1e-9).contains(&u[i]),
            "u = {} at t = {ti}",
            u[i]
        );
    }
    // y within 37 ± 0.3 from some time before the fan step until the fan step, reached at
    // most `settle_max` after the setpoint step (Fig. 10: about 10 s on the virtual rig).
    let mut settled: Option<f64> = None;
    for (&ti, &yi) in t.iter().zip(&y) {
        if ti >= e.w_time && ti < e.fan_time {
            if (yi - 37.0).abs() <= 0.3 {
                settled.get_or_insert(ti);
            } else {
                settled = None;
            }
        }
    }
    let settled = settled.unwrap_or_else(|| {
        panic!(
            "y is not within 37 ± 0.3 °C just before the fan step at {} s",
            e.fan_time
        )
    });
    assert!(
        settled - e.w_time <= settle_max,
        "y settled within 37 ± 0.3 °C only {} s after the setpoint step",
        settled - e.w_time
    );
    let peak = t
        .iter()
        .zip(&y)
        .filter(|(&ti, _)| ti >= e.w_time && ti < e.fan_time)
        .map(|(_, &yi)| yi)
        .fold(f64::MIN, f64::max);
    (settled - e.w_time, peak)
}

/// Checks of the run log; returns the largest wall-clock gap between two samples, s.
fn check_log(log: &Path, e: &Experiment, backend: &str) -> f64 {
    let text =
        std::fs::read_to_string(log).unwrap_or_else(|err| panic!("{}: {err}", log.display()));
    assert!(text.ends_with('\n'), "the log's last line is incomplete");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        "t,wall,bulb,fan,led,temperature,light,fan_speed,latency_ms,jitter_ms"
    );
    assert!(
        lines[1].starts_with(&format!("# connected to {backend}")),
        "{}",
        lines[1]
    );
    assert_eq!(
        lines[lines.len() - 1],
        "# safe state sent: S 0.00 100.00 0.00"
    );
    let samples: Vec<Vec<f64>> = lines[2..lines.len() - 1]
        .iter()
        .map(|l| {
            assert!(!l.starts_with('#'), "event in the middle of the log: {l}");
            let v: Vec<f64> = l
                .split(',')
                .map(|x| {
                    x.parse()
                        .unwrap_or_else(|_| panic!("bad field {x:?} in {l:?}"))
                })
                .collect();
            assert_eq!(v.len(), 10, "{l}");
            v
        })
        .collect();
    assert_eq!(samples.len(), e.samples(), "one log line per sample");
    let mut gap: f64 = 0.0;
    for (k, s) in samples.iter().enumerate() {
        assert!(
            (s[0] - k as f64 * TS).abs() < 1e-6,
            "sample {k} at t = {}",
            s[0]
        );
        assert!((0.0..=100.0).contains(&s[2]), "bulb command {}", s[2]);
        if k > 0 {
            gap = gap.max(s[1] - samples[k - 1][1]);
        }
    }
    gap
}

/// Run `diagrams/NAME_tom1a.yaml` in `dir` (its log lands there, when written) into
/// `dir/NAME.csv`, with `extra` arguments.
fn run_diagram(
    dir: &Path,
    name: &str,
    e: &Experiment,
    live: Option<&str>,
    extra: &[&str],
) -> (String, Duration) {
    let csv = dir.join(format!("{name}.csv"));
    let d = diagram(name);
    let mut args: Vec<String> = vec![
        "run".into(),
        d.to_str().unwrap().into(),
        "--out".into(),
        csv.to_str().unwrap().into(),
    ];
    args.extend(e.args());
    args.extend(extra.iter().map(|a| a.to_string()));
    if let Some(backend) = live {
        args.extend([
            "--rig".into(),
            backend.into(),
            "--speed".into(),
            SPEED.into(),
        ]);
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let start = Instant::now();
    let limit = Duration::from_secs_f64(e.stop / 20.0 * 3.0 + 30.0);
    let (status, stderr) = Proc::spawn(&args, dir).wait(limit);
    let took = start.elapsed();
    assert!(status.success(), "run failed ({status}):\n{stderr}");
    (stderr, took)
}

fn live_run(serve_args: &[&str], e: &Experiment, name: &str) {
    let _lock = LIVE.lock().unwrap_or_else(|p| p.into_inner());
    let dir = TempDir::new(name);
    let mut serve: Vec<&str> = serve_args.to_vec();
    serve.extend(["--speed", SPEED]);
    let rig = RigProcess::start(&serve);
    let (stderr, took) = run_diagram(&dir.0, "fig10", e, Some(&rig.backend), &[]);
    let report = stderr
        .lines()
        .find(|l| l.starts_with("real time x20: "))
        .unwrap_or_else(|| panic!("no pacer report on stderr:\n{stderr}"));
    assert!(
        // Every sample but the first is paced: the clock starts once the block has connected.
        report.contains(&format!(
            "real time x20: {} samples, jitter mean ",
            e.samples() - 1
        )),
        "{report}"
    );
    assert!(report.contains(" overruns (at most "), "{report}");
    let (settle, peak) = check_response(&dir.0.join("fig10.csv"), e, 30.0);
    // The block names the backend it was given, a serial one with its baud rate.
    let gap = check_log(&dir.0.join("tom1a_fig10.log"), e, &rig.backend);
    eprintln!(
        "{name}: {} in {took:.1?}; y within 37 ± 0.3 °C {settle:.2} s after the step, peak {peak:.2} °C; largest wall gap between samples {:.1} ms; {report}",
        rig.backend,
        gap * 1e3
    );
    drop(rig);
}

#[test]
fn fig10_offline_with_the_sim_backend() {
    let dir = TempDir::new("offline");
    let (stderr, took) = run_diagram(&dir.0, "fig10", &FULL, None, &[]);
    assert!(
        !stderr.contains("real time x"),
        "an unpaced run prints no pacer report:\n{stderr}"
    );
    let (settle, peak) = check_response(&dir.0.join("fig10.csv"), &FULL, 30.0);
    // The diagram's `log: tom1a_fig10.log` is for runs against a rig: the offline run writes
    // nothing but the asked-for CSV into the directory it runs in (issue 19, item 14).
    let mut written: Vec<String> = std::fs::read_dir(&dir.0)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    written.sort();
    assert_eq!(written, ["fig10.csv"], "files written by an offline run");
    eprintln!(
        "fig10 offline: {took:.1?}; y within 37 ± 0.3 °C {settle:.2} s after the step, peak {peak:.2} °C"
    );
}

/// Fig. 15 offline, the same checks; it overshoots after the step (the limited integrator,
/// as the paper says), so it may take longer to settle.
#[test]
fn fig15_offline_with_the_sim_backend() {
    let dir = TempDir::new("offline15");
    // Asked for on the command line, the sim backend writes its log too.
    let (stderr, took) = run_diagram(&dir.0, "fig15", &FULL, None, &["--log", "tom1a_fig15.log"]);
    assert!(!stderr.contains("real time x"), "{stderr}");
    let (settle, peak) = check_response(&dir.0.join("fig15.csv"), &FULL, 60.0);
    check_log(&dir.0.join("tom1a_fig15.log"), &FULL, "sim");
    eprintln!(
        "fig15 offline: {took:.1?}; y within 37 ± 0.3 °C {settle:.2} s after the step, peak {peak:.2} °C"
    );
}

#[test]
fn fig10_against_rig_serve_over_tcp() {
    live_run(&["--tcp", "127.0.0.1:0"], &FULL, "tcp");
}

#[test]
fn fig10_against_rig_serve_over_a_pty() {
    live_run(&["--pty"], &FULL, "pty");
}
