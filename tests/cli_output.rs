//! `--out` (and `--plot`) through the command line: what is at the path decides how it is
//! written, and nothing that is not the declared output is ever destroyed (issue 13, items 7,
//! 8 and 10; issue 19, item 8).
//!
//! * `-` is stdout; a FIFO and a character device are written in place and stay what they
//!   were; a symlink stays a link and its target gets the result;
//! * an output that names the diagram, one of its subsystem files (also through a hard link,
//!   a symlink or another spelling of the path) is refused before anything is written;
//! * a run stopped by SIGINT, SIGTERM, SIGHUP or SIGQUIT, or by a second SIGINT while it is
//!   stuck, leaves no temporary file and no output.
//!
//! The device-node test needs root (mknod); it says so and skips otherwise. The node it makes
//! is its own, in a temporary directory, with /dev/null's numbers: the real /dev/null is never
//! touched.

use std::io::Read;
use std::os::unix::fs::{FileTypeExt, MetadataExt};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod rig_support;
use rig_support::{Proc, TempDir, BIN};

/// A fast diagram: 1 s of a first-order lag, 101 rows on the output grid.
const LAG: &str = "simulation: {stop: 1, output_step: 0.01}\nblocks:\n  w: {type: step, time: 0.5}\n  y: {type: transfer_fcn, tf: \"1/(1+s)\", in: [w]}\nrecord: [y]\n";

fn run(dir: &TempDir, args: &[&str]) -> (bool, String, String) {
    let out = Command::new(BIN)
        .args(args)
        .current_dir(&dir.0)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// The CSV of LAG written to a regular file: what every other kind of target must receive.
fn reference(dir: &TempDir) -> String {
    std::fs::write(dir.path("lag.yaml"), LAG).unwrap();
    let (ok, _, err) = run(dir, &["run", "lag.yaml", "--out", "ref.csv"]);
    assert!(ok, "{err}");
    let text = std::fs::read_to_string(dir.path("ref.csv")).unwrap();
    std::fs::remove_file(dir.path("ref.csv")).unwrap();
    // t, y at 101 grid points from 0 to 1.
    assert!(text.starts_with("t,y\n0.0,0.0\n"), "{text}");
    assert_eq!(text.lines().count(), 102);
    text
}

#[test]
fn dash_is_stdout() {
    let dir = TempDir::new("out-dash");
    let expected = reference(&dir);
    let (ok, stdout, err) = run(&dir, &["run", "lag.yaml", "--out", "-"]);
    assert!(ok, "{err}");
    assert_eq!(stdout, expected);
    assert_eq!(names(&dir.0), ["lag.yaml"], "`--out -` created a file");
}

#[test]
fn fifo_is_written_in_place_and_stays_a_fifo() {
    let dir = TempDir::new("out-fifo");
    let expected = reference(&dir);
    let fifo = dir.path("pipe");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            let mut s = String::new();
            std::fs::File::open(&fifo)
                .unwrap()
                .read_to_string(&mut s)
                .unwrap();
            s
        })
    };
    let (ok, _, err) = run(&dir, &["run", "lag.yaml", "--out", "pipe"]);
    assert!(ok, "{err}");
    let kind = std::fs::symlink_metadata(&fifo).unwrap().file_type();
    assert!(kind.is_fifo(), "the FIFO was replaced by {kind:?}");
    assert_eq!(reader.join().unwrap(), expected);
    assert_eq!(names(&dir.0), ["lag.yaml", "pipe"]);
}

#[test]
fn symlink_stays_a_link_and_its_target_is_replaced() {
    let dir = TempDir::new("out-link");
    let expected = reference(&dir);
    std::fs::create_dir(dir.path("results")).unwrap();
    std::fs::write(dir.path("results/old.csv"), "t,y\n0,42\n").unwrap();
    std::os::unix::fs::symlink("results/old.csv", dir.path("latest.csv")).unwrap();
    // A dangling link: its target is created.
    std::os::unix::fs::symlink("results/new.csv", dir.path("next.csv")).unwrap();
    for (link, target) in [
        ("latest.csv", "results/old.csv"),
        ("next.csv", "results/new.csv"),
    ] {
        let (ok, _, err) = run(&dir, &["run", "lag.yaml", "--out", link]);
        assert!(ok, "{err}");
        let meta = std::fs::symlink_metadata(dir.path(link)).unwrap();
        assert!(meta.file_type().is_symlink(), "{link} is no longer a link");
        assert_eq!(std::fs::read_to_string(dir.path(target)).unwrap(), expected);
    }
    // No temporary file left in either directory.
    assert_eq!(
        names(&dir.0),
        ["lag.yaml", "latest.csv", "next.csv", "results"]
    );
    assert_eq!(names(&dir.path("results")), ["new.csv", "old.csv"]);
}

#[test]
fn character_device_stays_a_device() {
    let dir = TempDir::new("out-chardev");
    reference(&dir);
    let null = std::fs::metadata("/dev/null").unwrap();
    let (major, minor) = (
        (null.rdev() >> 8) & 0xfff,
        (null.rdev() & 0xff) | ((null.rdev() >> 12) & 0xfff00),
    );
    // Our own node with /dev/null's numbers, in our own directory.
    let node = dir.path("null");
    let made = Command::new("mknod")
        .arg(&node)
        .arg("c")
        .arg(major.to_string())
        .arg(minor.to_string())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !made {
        eprintln!("skipped: cannot create a device node here (needs root and a filesystem that allows device nodes)");
        return;
    }
    let (ok, _, err) = run(&dir, &["run", "lag.yaml", "--out", "null"]);
    assert!(ok, "{err}");
    let meta = std::fs::symlink_metadata(&node).unwrap();
    assert!(
        meta.file_type().is_char_device(),
        "the device node was replaced by {:?}",
        meta.file_type()
    );
    assert_eq!(meta.rdev(), null.rdev());
    assert_eq!(names(&dir.0), ["lag.yaml", "null"]);
}

const TOP: &str = "simulation: {stop: 1}\nblocks:\n  w: {type: step, time: 0.5}\n  c: {type: subsystem, file: lib/gain.yaml, in: {u: w}}\nrecord: [c]\n";
const SUB: &str = "blocks:\n  u: {type: inport}\n  k: {type: gain, gain: 2, in: [u]}\n  y: {type: outport, in: [k]}\n";

#[test]
fn an_output_over_an_input_is_refused_and_the_input_kept() {
    let dir = TempDir::new("out-input");
    std::fs::create_dir(dir.path("lib")).unwrap();
    std::fs::write(dir.path("top.yaml"), TOP).unwrap();
    std::fs::write(dir.path("lib/gain.yaml"), SUB).unwrap();
    std::fs::hard_link(dir.path("top.yaml"), dir.path("alias.yaml")).unwrap();
    std::os::unix::fs::symlink("lib/gain.yaml", dir.path("sub-link.yaml")).unwrap();
    let abs_top = dir.path("top.yaml");
    let cases: &[(&[&str], &str)] = &[
        (&["--out", "top.yaml"], "top.yaml"),
        (&["--out", "./lib/../top.yaml"], "top.yaml"),
        (&["--out", abs_top.to_str().unwrap()], "top.yaml"),
        (&["--out", "alias.yaml"], "top.yaml"), // a hard link: the same inode
        (&["--out", "lib/gain.yaml"], "lib/gain.yaml"),
        (&["--out", "sub-link.yaml"], "lib/gain.yaml"), // through a symlink
        (&["--plot", "lib/gain.yaml"], "lib/gain.yaml"),
        (&["--family", "x=1,2", "--plot", "top.yaml"], "top.yaml"),
    ];
    for (extra, input) in cases {
        let mut args = vec!["run", "top.yaml"];
        args.extend_from_slice(extra);
        let (ok, _, err) = run(&dir, &args);
        assert!(!ok, "{args:?} succeeded");
        assert!(
            err.contains("is a file of the diagram") && err.contains("choose another output path"),
            "{args:?}: {err}"
        );
        assert!(
            err.contains(&format!("{input})")) || err.contains(input),
            "{args:?}: {err}"
        );
        assert_eq!(std::fs::read_to_string(dir.path("top.yaml")).unwrap(), TOP);
        assert_eq!(
            std::fs::read_to_string(dir.path("lib/gain.yaml")).unwrap(),
            SUB
        );
    }
    // The other commands that write results refuse it too. (`graph` is not among them: it
    // refuses any extension but a figure's or DOT's first, so it cannot reach a .yaml input.)
    let others: &[&[&str]] = &[
        &["linearize", "top.yaml", "--out", "top.yaml"],
        &[
            "sweep", "top.yaml", "--grid", "x=1:1:2", "--metric", "iae(c,c)", "--out", "top.yaml",
        ],
    ];
    for args in others {
        let (ok, _, err) = run(&dir, args);
        assert!(!ok, "{args:?} succeeded");
        assert!(
            err.contains("choose another output path"),
            "{args:?}: {err}"
        );
        assert_eq!(std::fs::read_to_string(dir.path("top.yaml")).unwrap(), TOP);
        assert_eq!(
            std::fs::read_to_string(dir.path("lib/gain.yaml")).unwrap(),
            SUB
        );
    }
    assert_eq!(
        names(&dir.0),
        ["alias.yaml", "lib", "sub-link.yaml", "top.yaml"]
    );
    assert_eq!(names(&dir.path("lib")), ["gain.yaml"]);
}

#[test]
fn merge_refuses_to_write_over_a_shard() {
    let dir = TempDir::new("out-merge");
    let shard = "run,runs,x,m,error\n0,1,1,2,\n";
    std::fs::write(dir.path("s0.csv"), shard).unwrap();
    let (ok, _, err) = run(&dir, &["merge", "s0.csv", "--out", "s0.csv"]);
    assert!(!ok);
    assert!(
        err.contains("s0.csv: is one of the tables to merge"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(dir.path("s0.csv")).unwrap(), shard);
}

/// A run paced to the wall clock for 60 s (it is stopped long before).
const LONG: &str = "simulation: {stop: 60, output_step: 0.01}\nblocks:\n  w: {type: sine}\n  d: {type: transport_delay, delay: 0.3, in: [w]}\n  y: {type: transfer_fcn, tf: \"1/(1+s)\", in: [d]}\nrecord: [y]\n";

#[test]
fn a_signal_mid_run_leaves_no_temporary_file_and_no_output() {
    use std::os::unix::process::ExitStatusExt;
    let dir = TempDir::new("out-signal");
    std::fs::write(dir.path("long.yaml"), LONG).unwrap();
    for (signal, number) in [("INT", 2), ("TERM", 15), ("HUP", 1), ("QUIT", 3)] {
        let proc = Proc::spawn(
            &["run", "long.yaml", "--out", "out.csv", "--realtime"],
            &dir.0,
        );
        // Signal once the temporary file is being written.
        let deadline = Instant::now() + Duration::from_secs(20);
        while !names(&dir.0).iter().any(|n| n.starts_with(".out.csv.tmp-")) {
            assert!(Instant::now() < deadline, "no temporary file appeared");
            std::thread::sleep(Duration::from_millis(5));
        }
        std::thread::sleep(Duration::from_millis(100));
        let pid = proc_pid(&dir);
        assert!(Command::new("kill")
            .arg(format!("-{signal}"))
            .arg(pid.to_string())
            .status()
            .unwrap()
            .success());
        let (status, stderr) = proc.wait(Duration::from_secs(20));
        assert!(!status.success(), "SIG{signal}: the run succeeded");
        if status.signal() == Some(number) {
            // A signal this build does not stop a run on (SIGHUP and SIGQUIT until
            // hw/src/signals.rs handles them): the process died by it, as by default, after
            // removing its temporary file (hw/src/exit_cleanup.rs).
            assert!(
                ["HUP", "QUIT"].contains(&signal),
                "SIG{signal} killed the run"
            );
        } else {
            assert!(stderr.contains("stopped by"), "SIG{signal}: {stderr}");
        }
        // (SIGQUIT's default action may dump a core file, which is not ours to judge.)
        let left: Vec<String> = names(&dir.0)
            .into_iter()
            .filter(|n| !n.starts_with("core"))
            .collect();
        // A run stopped by the signal keeps the rows recorded so far as `out.csv.partial`
        // (issue 15, item 6), and says so; no temporary file, nothing under `out.csv`.
        assert_eq!(
            left,
            ["long.yaml", "out.csv.partial"],
            "SIG{signal}: the files left"
        );
        assert!(
            stderr.contains("the rows recorded so far are kept in out.csv.partial"),
            "SIG{signal}: {stderr}"
        );
        let partial = std::fs::read_to_string(dir.path("out.csv.partial")).unwrap();
        assert!(partial.starts_with("t,"), "{partial:?}");
        assert!(partial.ends_with('\n'), "the last row is incomplete");
        assert!(partial.lines().count() >= 2, "no row kept: {partial:?}");
        std::fs::remove_file(dir.path("out.csv.partial")).unwrap();
    }
}

/// The pid of the one `blocksim run` whose temporary file is in `dir` (its name ends in the pid).
fn proc_pid(dir: &TempDir) -> u32 {
    names(&dir.0)
        .iter()
        .find_map(|n| n.strip_prefix(".out.csv.tmp-"))
        .and_then(|pid| pid.parse().ok())
        .expect("a temporary file named after its process")
}

/// A paced run whose steps are 20 s long: a stop request waits for the end of the step, so a
/// second Ctrl-C exits at once (status 130) from the signal handler.
const STUCK: &str = "simulation: {stop: 100, max_step: 20}\nblocks:\n  one: {type: constant, value: 1}\n  x: {type: integrator, in: [one]}\nrecord: [x]\n";

#[test]
fn a_second_ctrl_c_leaves_no_temporary_file_either() {
    let dir = TempDir::new("out-second-signal");
    std::fs::write(dir.path("stuck.yaml"), STUCK).unwrap();
    let proc = Proc::spawn(
        &["run", "stuck.yaml", "--out", "out.csv", "--realtime"],
        &dir.0,
    );
    let deadline = Instant::now() + Duration::from_secs(20);
    while !names(&dir.0).iter().any(|n| n.starts_with(".out.csv.tmp-")) {
        assert!(Instant::now() < deadline, "no temporary file appeared");
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(300));
    let pid = proc_pid(&dir);
    for _ in 0..2 {
        // The process is not reaped before `wait`: the pid stays ours.
        let _ = Command::new("kill")
            .arg("-INT")
            .arg(pid.to_string())
            .status();
        std::thread::sleep(Duration::from_millis(20));
    }
    let (status, stderr) = proc.wait(Duration::from_secs(30));
    assert!(!status.success(), "the run succeeded:\n{stderr}");
    // Either the first signal ended the run (the normal path, which keeps the rows so far as
    // `out.csv.partial`, issue 15 item 6) or the second exited at once (130, nothing kept);
    // neither leaves a temporary file or an `out.csv`.
    let left: Vec<String> = names(&dir.0)
        .into_iter()
        .filter(|n| n != "out.csv.partial")
        .collect();
    assert_eq!(left, ["stuck.yaml"], "files left ({status})");
}
