//! Shared helpers of the `paper_*` tests: run a shipped diagram of `diagrams/` with `--set`-style
//! overrides and tight solver tolerances, and compare recorded columns with closed forms.
#![allow(dead_code)]

use std::path::PathBuf;

use blocksim_engine::compile::compile_file;
use blocksim_engine::compile::options::OptionOverrides;
use blocksim_engine::run::record::MemoryRecorder;
use blocksim_engine::run::sim::{simulate, RunStats};

/// The path of a shipped diagram, e.g. `diagram("fig03_rm_dtc_dipdt.yaml")`.
pub fn diagram(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("diagrams")
        .join(name)
}

/// Solver settings of a test run.
#[derive(Clone, Copy, Debug)]
pub struct Tight {
    pub rtol: f64,
    pub atol: f64,
    pub output_step: f64,
}

impl Default for Tight {
    fn default() -> Tight {
        Tight {
            rtol: 1e-10,
            atol: 1e-12,
            output_step: 0.01,
        }
    }
}

/// Compile the shipped file `name` with the overrides (each value is an expression, as after
/// `--set`), override the solver tolerances and the output grid, simulate, return the rows.
pub fn run_diagram(
    name: &str,
    sets: &[(&str, String)],
    tight: Tight,
) -> (MemoryRecorder, RunStats) {
    let registry = blocksim::registry();
    let overrides: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    let path = diagram(name);
    let mut model = compile_file(&path, &overrides, &registry)
        .unwrap_or_else(|e| panic!("{}: {e} (overrides {overrides:?})", path.display()));
    let tight_options = OptionOverrides {
        rtol: Some(tight.rtol),
        atol: Some(tight.atol),
        output_step: Some(tight.output_step),
        ..Default::default()
    };
    model
        .apply_overrides(&tight_options)
        .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.flag_message()));
    let mut rec = MemoryRecorder::new();
    let stats = simulate(&mut model, &mut rec)
        .unwrap_or_else(|e| panic!("{}: {e} (overrides {overrides:?})", path.display()));
    (rec, stats)
}

/// `--set` value text of a number that round-trips exactly.
pub fn num(x: f64) -> String {
    format!("{x:e}")
}

/// A recorded column, panicking with the list of names if it is missing.
pub fn col<'a>(rec: &'a MemoryRecorder, name: &str) -> &'a [f64] {
    rec.column(name)
        .unwrap_or_else(|| panic!("no column `{name}` among {:?}", rec.names))
}

/// Largest |column(t) - f(t)| over the rows with `from < t < to` (open interval, so the rows
/// exactly at a switching time, where a value could be taken on either side, are not compared),
/// and the time it happens.
pub fn max_error(
    rec: &MemoryRecorder,
    name: &str,
    from: f64,
    to: f64,
    f: impl Fn(f64) -> f64,
) -> (f64, f64) {
    let c = col(rec, name);
    let mut worst = (0.0, f64::NAN);
    for (&t, &v) in rec.t.iter().zip(c) {
        if t > from && t < to {
            let e = (v - f(t)).abs();
            if e > worst.0 || e.is_nan() {
                worst = (e, t);
            }
        }
    }
    worst
}

/// Largest |column| over `from < t < to`.
pub fn max_abs(rec: &MemoryRecorder, name: &str, from: f64, to: f64) -> f64 {
    max_error(rec, name, from, to, |_| 0.0).0
}

/// The rows of `name` with `from <= t <= to`.
pub fn window(rec: &MemoryRecorder, name: &str, from: f64, to: f64) -> Vec<(f64, f64)> {
    let c = col(rec, name);
    rec.t
        .iter()
        .zip(c)
        .filter(|(&t, _)| t >= from && t <= to)
        .map(|(&t, &v)| (t, v))
        .collect()
}

/// TV0 (30): total variation minus the net change, the deviation from monotonicity.
pub fn tv0(values: &[f64]) -> f64 {
    if values.len() < 2 {
        return 0.0;
    }
    let total: f64 = values.windows(2).map(|w| (w[1] - w[0]).abs()).sum();
    total - (values[values.len() - 1] - values[0]).abs()
}

/// The linearization of a shipped diagram (with parameter overrides) at its initial operating
/// point.
pub fn lin(name: &str, sets: &[(&str, String)]) -> blocksim_engine::linear::Linearization {
    let overrides: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    let mut m = compile_file(&diagram(name), &overrides, &blocksim::registry())
        .unwrap_or_else(|e| panic!("{e}"));
    let op = blocksim_engine::linear::initial_operating_point(&mut m).unwrap();
    blocksim_engine::linear::Linearization::new(&m, &op).unwrap()
}
