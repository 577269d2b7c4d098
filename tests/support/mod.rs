//! Helpers shared by the engine's integration tests: compile a diagram from a string with the
//! standard registry, run it into memory; write files for the tests that need them on disk.

#![allow(dead_code)]
// The engine's error carries its location (see engine/src/lib.rs).
#![allow(clippy::result_large_err)]

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use blocksim_engine::compile::{compile_file, compile_str, Model};
use blocksim_engine::error::Error;
use blocksim_engine::run::record::MemoryRecorder;
use blocksim_engine::run::sim::{simulate, RunStats};

pub mod lag_chain;

static COUNTER: AtomicUsize = AtomicUsize::new(0);
static REMOVE_AT_EXIT: std::sync::Once = std::sync::Once::new();

/// Removes this process's `blocksim-test-PID-*` directories when the test binary exits (the
/// harness returns from `main`, so `atexit` handlers run): a test's files outlive the test,
/// for reading after a failure, but not the run.
extern "C" fn remove_own_dirs() {
    let prefix = format!("blocksim-test-{}-", std::process::id());
    let Ok(entries) = std::fs::read_dir(std::env::temp_dir()) else {
        return;
    };
    for entry in entries.flatten() {
        if entry.file_name().to_string_lossy().starts_with(&prefix) {
            let _ = std::fs::remove_dir_all(entry.path());
        }
    }
}

/// A fresh directory for one test's files.
pub fn temp_dir() -> PathBuf {
    REMOVE_AT_EXIT.call_once(|| {
        // SAFETY: registering a plain `extern "C" fn()` that touches no Rust state torn down
        // before exit handlers run (it only reads the environment and the file system).
        unsafe { libc::atexit(remove_own_dirs) };
    });
    let n = COUNTER.fetch_add(1, Ordering::SeqCst);
    let dir = std::env::temp_dir().join(format!("blocksim-test-{}-{n}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Write `yaml` as `name` in a fresh directory; returns the file's path.
pub fn write(name: &str, yaml: &str) -> PathBuf {
    let path = temp_dir().join(name);
    std::fs::write(&path, yaml).unwrap();
    path
}

/// Compile a diagram given as text (no file written; messages name it `diagram.yaml`).
pub fn compile(yaml: &str) -> Result<Model, Error> {
    compile_str(yaml, &[], &blocksim::registry())
}

/// Compile and run the diagram file at `path` (for diagrams that need files of their own
/// next to them).
pub fn compile_file_at(path: &std::path::Path) -> (MemoryRecorder, RunStats) {
    let mut model = compile_file(path, &[], &blocksim::registry())
        .unwrap_or_else(|e| panic!("compile failed: {e}"));
    let mut rec = MemoryRecorder::new();
    let stats = simulate(&mut model, &mut rec).unwrap_or_else(|e| panic!("run failed: {e}"));
    (rec, stats)
}

pub fn run(yaml: &str) -> (MemoryRecorder, RunStats) {
    let mut model = compile(yaml).unwrap_or_else(|e| panic!("compile failed: {e}"));
    let mut rec = MemoryRecorder::new();
    let stats = simulate(&mut model, &mut rec).unwrap_or_else(|e| panic!("run failed: {e}"));
    (rec, stats)
}

pub fn run_err(yaml: &str) -> String {
    match compile(yaml) {
        Err(e) => e.to_string(),
        Ok(mut model) => {
            let mut rec = MemoryRecorder::new();
            match simulate(&mut model, &mut rec) {
                Err(e) => e.to_string(),
                Ok(_) => panic!("expected an error, the run succeeded"),
            }
        }
    }
}

/// The largest |recorded - f(t)| over the rows with t in [t0, t1].
pub fn max_error(
    rec: &MemoryRecorder,
    name: &str,
    t0: f64,
    t1: f64,
    f: impl Fn(f64) -> f64,
) -> f64 {
    let col = rec
        .column(name)
        .unwrap_or_else(|| panic!("no column {name}"));
    rec.t
        .iter()
        .zip(col)
        .filter(|(t, _)| **t >= t0 && **t <= t1)
        .map(|(t, v)| (v - f(*t)).abs())
        .fold(0.0, f64::max)
}

/// A CSV with a header row, as column names and rows of numbers (what `blocksim run` and
/// `blocksim freq` write).
pub fn parse_csv(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap_or_else(|| panic!("an empty CSV"))
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|v| {
                    v.parse::<f64>()
                        .unwrap_or_else(|_| panic!("bad number {v:?} in {l:?}"))
                })
                .collect()
        })
        .collect();
    (header, rows)
}
