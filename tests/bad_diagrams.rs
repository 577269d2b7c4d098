//! The catalogue of bad diagrams (`tests/bad_diagrams/*.yaml`, one failure mode per file) run
//! through the CLI. Each file starts with three comment lines:
//!
//! ```text
//! # expect: <a fragment of the message>
//! # expect-at: <file:line of the fault, as a suffix of what is printed> | none
//! # args: <extra arguments of `blocksim run`> | none
//! ```
//!
//! For every file: `blocksim run FILE --out DIR/out.csv ARGS` exits non-zero within a minute,
//! stderr starts with `error: `, contains the fragment and the `file:line`, and DIR is left
//! empty (no output file, no temporary file). Subsystem files the cases include live in
//! `tests/bad_diagrams/lib/`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod scratch;
use scratch::Scratch;

struct Case {
    path: PathBuf,
    expect: String,
    at: Option<String>,
    args: Vec<String>,
}

fn header_value<'a>(line: Option<&'a str>, key: &str, path: &Path) -> &'a str {
    let prefix = format!("# {key}: ");
    line.and_then(|l| l.strip_prefix(prefix.as_str()))
        .unwrap_or_else(|| panic!("{}: the header lacks `{prefix}`", path.display()))
        .trim()
}

fn cases() -> Vec<Case> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_diagrams");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .collect();
    paths.sort();
    paths
        .into_iter()
        .map(|path| {
            let bytes = std::fs::read(&path).unwrap();
            let text = String::from_utf8_lossy(&bytes).into_owned();
            let mut lines = text.lines();
            let expect = header_value(lines.next(), "expect", &path).to_string();
            let at = header_value(lines.next(), "expect-at", &path);
            let args = header_value(lines.next(), "args", &path);
            Case {
                expect,
                at: (at != "none").then(|| at.to_string()),
                args: if args == "none" {
                    Vec::new()
                } else {
                    args.split_whitespace().map(str::to_string).collect()
                },
                path,
            }
        })
        .collect()
}

/// `file:line` followed by something other than a digit (so `x.yaml:3` does not match `:30`).
fn has_location(stderr: &str, at: &str) -> bool {
    stderr.match_indices(at).any(|(i, m)| {
        !stderr[i + m.len()..]
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_digit())
    })
}

fn run_case(case: &Case, scratch: &Path) -> Result<(), String> {
    let out_dir = scratch.join("out");
    let cwd = scratch.join("cwd");
    std::fs::create_dir_all(&out_dir).unwrap();
    std::fs::create_dir_all(&cwd).unwrap();
    let out = out_dir.join("out.csv");
    let mut child = Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .arg("run")
        .arg(&case.path)
        .arg("--out")
        .arg(&out)
        .args(&case.args)
        .current_dir(&cwd)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            return Err("no answer within 60 s (a hang)".into());
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    let mut problems = Vec::new();
    if output.status.success() {
        problems.push("exited 0".to_string());
    }
    if output.status.code().is_none() {
        problems.push(format!("killed by a signal: {:?}", output.status));
    }
    if stderr.contains("panicked") {
        problems.push("panicked".into());
    }
    if !stderr.starts_with("error: ") {
        problems.push("stderr does not start with `error: `".into());
    }
    if !stderr.contains(&case.expect) {
        problems.push(format!("stderr lacks {:?}", case.expect));
    }
    if let Some(at) = &case.at {
        if !has_location(&stderr, at) {
            problems.push(format!("stderr lacks the location {at:?}"));
        }
    }
    let left: Vec<_> = std::fs::read_dir(&out_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    if !left.is_empty() {
        problems.push(format!("files left in the output directory: {left:?}"));
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{}\n    stderr: {}",
            problems.join("; "),
            stderr.trim_end()
        ))
    }
}

#[test]
fn every_bad_diagram_fails_cleanly() {
    let cases = cases();
    assert!(cases.len() >= 60, "only {} cases", cases.len());
    let root = Scratch::new("bad-diagrams");
    // Two workers: the cases are independent processes.
    let failures = std::sync::Mutex::new(Vec::new());
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                let Some(case) = cases.get(i) else { break };
                if let Err(e) = run_case(case, &root.join(i.to_string())) {
                    let name = case
                        .path
                        .file_name()
                        .unwrap()
                        .to_string_lossy()
                        .into_owned();
                    failures.lock().unwrap().push(format!("{name}: {e}"));
                }
            });
        }
    });
    let mut failures = failures.into_inner().unwrap();
    failures.sort();
    assert!(
        failures.is_empty(),
        "{} of {} bad diagrams misbehaved:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

/// `blocksim check` refuses what `run` would refuse before it starts: a delay or a sample time
/// that makes the run overspend its step budget. The expected message and location are the
/// catalogue's own headers for those files (`run`'s wording, checked above), derived there from
/// the closed form: a step of at most 1e-9 over [0, 10] is at least 10^10 steps, one of at most
/// 1e-5 over [0, 1000] at least 10^8, both above the default budget of 10^7.
#[test]
fn check_refuses_a_step_budget_the_run_would_overspend() {
    for name in [
        "delay_below_step_budget.yaml",
        "sample_time_below_step_budget.yaml",
    ] {
        let case = cases()
            .into_iter()
            .find(|c| c.path.file_name().is_some_and(|f| f == name))
            .unwrap_or_else(|| panic!("the catalogue lacks {name}"));
        assert!(case.args.is_empty(), "{name}: the check takes no run flags");
        let output = Command::new(env!("CARGO_BIN_EXE_blocksim"))
            .arg("check")
            .arg(&case.path)
            .stdin(Stdio::null())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{name}: {stderr}");
        assert!(stderr.starts_with("error: "), "{name}: {stderr}");
        assert!(stderr.contains(&case.expect), "{name}: {stderr}");
        let at = case.at.as_deref().expect("located");
        assert!(has_location(&stderr, at), "{name}: {stderr}");
        assert!(
            output.stdout.is_empty(),
            "{name}: a refused check prints no listing"
        );
    }
}
