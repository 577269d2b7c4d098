//! `blocksim sweep` and `blocksim merge`: parameter sweeps of a diagram, evaluated by
//! performance measures (engine/src/metrics.rs), one CSV row per run.
//!
//! A sweep is the cartesian product of `--grid` axes (and, with `--seeds K`, a `seed` axis
//! `0..K-1`, innermost). Every run compiles the diagram afresh with its values as `--set`
//! overrides, simulates it into memory and evaluates each `--metric`. Runs go in parallel on a
//! rayon pool, but each run is independent of every other (its own compiled model, seeded noise
//! from its own overrides) and rows are written in grid order, so the table is byte-identical
//! whatever the thread count, and whether it comes from one process or from merged shards.
//!
//! A run that fails (the diagram does not compile with its values, the solver gives up, a
//! metric cannot be evaluated) does not abort the sweep: its row has empty metric cells where
//! no value exists and the message in the `error` column.
//!
//! See docs/sweeps.md for the command line and the shard/merge workflow.

use std::io::{IsTerminal, Write};
use std::ops::Range;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use clap::Args;
use rayon::prelude::*;

use blocksim::metrics::{parse_metric, MetricSpec};
use blocksim_engine::compile::compile_from;
use blocksim_engine::run::record::MemoryRecorder;
use blocksim_engine::run::sim;

use crate::output::write_atomically;

/// Load and compile through the CLI's diagram source (its search path).
// The engine's error carries its location (see engine/src/lib.rs).
#[allow(clippy::result_large_err)]
fn compile_file(
    file: &std::path::Path,
    overrides: &[(String, String)],
    registry: &blocksim_engine::registry::Registry,
) -> blocksim_engine::error::Result<blocksim_engine::compile::Model> {
    compile_from(
        &blocksim::diagram_source(),
        file,
        overrides,
        registry,
        &|_| {},
    )
}

/// The most runs one sweep may have (a guard against a typo such as `0:1e-9:1`).
pub const MAX_RUNS: usize = 10_000_000;

/// The metric language, for `blocksim sweep --help` (docs/sweeps.md has the same list).
pub const METRIC_HELP: &str = "\
Metrics (--metric EXPR), on recorded signal names or numbers, with an optional window:
  iae(w,y)                 integral of |w - y| dt (29)
  ise(w,y)                 integral of (w - y)^2 dt
  tv(u)                    total variation, sum of |u(k+1) - u(k)|
  tv0(y)                   deviation from monotonicity (30): TV(y) - |y(end) - y(start)|
  tv2(u)                   deviation from the two-pulse shape (31)
  overshoot(y[,w])         overshoot in % of the step from y(t0) to the target: w at the
                           window end (default: y at the window end); overshoot_abs(y[,w])
                           the same in y's units
  settling(y[,w[,band]])   time from the window start after which y stays within
                           target ± band·|step| (band default 0.02)
  rise(y[,w[,lo,hi]])      time from lo to hi of the step (default 0.1, 0.9)
  max(y), min(y), final(y) largest, smallest and last value
Window: EXPR@t0:t1 (either edge may be left out: @10: or @:20); default: the whole run.
Arguments are signal names as `blocksim run` records them (plant.y, ctrl.u) or numbers
(iae(1,y) against the constant 1). Every metric signal is checked before any run.
Examples: --metric 'iae(w,plant.y)@1:20' --metric 'tv2(ctrl.u)' --metric 'settling(y,w,0.05)'";

/// Arguments of `blocksim sweep`.
#[derive(Args)]
#[command(after_long_help = METRIC_HELP)]
pub struct SweepArgs {
    /// The diagram.
    pub file: PathBuf,
    /// A grid axis: NAME=LO:STEP:HI (LO, LO+STEP, ... up to HI) or NAME=v1,v2,... (each value an
    /// expression, as in --set). Repeatable; the first axis varies slowest.
    #[arg(long = "grid", value_name = "NAME=LO:STEP:HI|v1,v2,...")]
    pub grid: Vec<String>,
    /// Add an innermost axis `seed` = 0..K-1 (the diagram must have a `seed` parameter, e.g.
    /// used by `uniform_noise` blocks as `seed: seed`).
    #[arg(long, value_name = "K")]
    pub seeds: Option<usize>,
    /// A performance measure, e.g. `iae(w,plant.y)@1:20` (repeatable; one column each); the
    /// whole language under `blocksim sweep --help`.
    #[arg(long = "metric", value_name = "EXPR", required = true)]
    pub metric: Vec<String>,
    /// The CSV table (written atomically).
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    /// Override a parameter in every run: NAME=EXPR (repeatable).
    #[arg(long = "set", value_name = "NAME=EXPR")]
    pub set: Vec<String>,
    /// Worker threads (default: every core).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Run only the I-th of N contiguous slices of the runs (I in 1..=N); the table then has the
    /// columns `run` (index in the whole sweep) and `runs` (their number) first, for `merge`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
}

/// Arguments of `blocksim merge`.
#[derive(Args)]
pub struct MergeArgs {
    /// Shard tables written by `sweep --shard I/N`, in any order.
    #[arg(required = true, num_args = 1..)]
    pub files: Vec<PathBuf>,
    /// The merged table: exactly what the sweep without --shard writes.
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
}

/// One axis of the grid: a parameter name and its values (override texts).
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub name: String,
    pub values: Vec<String>,
}

/// A number as override and table text: rounded to 12 significant digits (so that
/// `-0.2 + 2·0.1` prints as `0`, not `2.7755575615628914e-17`), shortest form, no `-0`.
pub fn number_text(v: f64) -> String {
    let rounded: f64 = format!("{v:.11e}").parse().unwrap_or(v);
    format!("{}", rounded + 0.0)
}

/// Parse `NAME=LO:STEP:HI` or `NAME=v1,v2,...`.
///
/// The range form needs numbers, `STEP > 0`, `LO <= HI`; it gives `LO + k STEP` for every `k`
/// with `LO + k STEP <= HI` (with a tolerance of 1e-9 STEP, so `0:0.1:1` ends at 1). The list
/// form takes each item as written (an expression, like `--set`); items cannot contain commas
/// or double quotes.
pub fn parse_axis(s: &str) -> Result<Axis, String> {
    let bad = |why: &str| format!("--grid {s}: {why}; expected NAME=LO:STEP:HI or NAME=v1,v2,...");
    let (name, spec) = s.split_once('=').ok_or_else(|| bad("no `=`"))?;
    let (name, spec) = (name.trim(), spec.trim());
    if name.is_empty() || !name.chars().all(|c| c.is_alphanumeric() || c == '_') {
        return Err(bad(&format!("`{name}` is not a parameter name")));
    }
    if spec.is_empty() {
        return Err(bad("no values"));
    }
    let values = if spec.contains(':') && !spec.contains(',') {
        let parts: Vec<&str> = spec.split(':').map(str::trim).collect();
        if parts.len() != 3 {
            return Err(bad(&format!(
                "a range has three parts, `{spec}` has {}",
                parts.len()
            )));
        }
        let num = |what: &str, text: &str| -> Result<f64, String> {
            match text.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(bad(&format!("{what} `{text}` is not a finite number"))),
            }
        };
        let (lo, step, hi) = (
            num("LO", parts[0])?,
            num("STEP", parts[1])?,
            num("HI", parts[2])?,
        );
        if step <= 0.0 {
            return Err(bad(&format!("STEP must be > 0, got {step}")));
        }
        if lo > hi {
            return Err(bad(&format!("LO ({lo}) is above HI ({hi})")));
        }
        let steps = ((hi - lo) / step + 1e-9).floor();
        if steps.is_nan() || steps >= MAX_RUNS as f64 {
            return Err(bad(&format!("{steps} steps; at most {MAX_RUNS} values")));
        }
        (0..=steps as usize)
            .map(|k| number_text(lo + k as f64 * step))
            .collect()
    } else {
        let items: Vec<String> = spec.split(',').map(|v| v.trim().to_string()).collect();
        if let Some(k) = items.iter().position(|v| v.is_empty()) {
            return Err(bad(&format!("value {} is empty", k + 1)));
        }
        if let Some(v) = items.iter().find(|v| v.contains(['"', '\n', '\r'])) {
            return Err(bad(&format!(
                "value `{v}` contains a quote or a line break"
            )));
        }
        items
    };
    Ok(Axis {
        name: name.to_string(),
        values,
    })
}

/// Parse `I/N` into the 1-based shard `I` of `N`.
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let bad = |why: String| {
        format!("--shard {s}: {why}; expected I/N with 1 <= I <= N, e.g. --shard 2/3")
    };
    let (i, n) = s.split_once('/').ok_or_else(|| bad("no `/`".into()))?;
    let i: usize = i
        .trim()
        .parse()
        .map_err(|_| bad(format!("`{}` is not a whole number", i.trim())))?;
    let n: usize = n
        .trim()
        .parse()
        .map_err(|_| bad(format!("`{}` is not a whole number", n.trim())))?;
    if n == 0 || i == 0 || i > n {
        return Err(bad(format!("{i} is not in 1..={n}")));
    }
    Ok((i, n))
}

/// The runs of shard `i` of `n` (1-based) among `total`: the contiguous slice
/// `[(i-1)·total/n, i·total/n)` (integer division), so the shards in order cover every run once.
pub fn shard_range(i: usize, n: usize, total: usize) -> Range<usize> {
    let edge = |k: usize| ((k as u128 * total as u128) / n as u128) as usize;
    edge(i - 1)..edge(i)
}

/// The grid: axes in order (the first varies slowest).
#[derive(Clone, Debug, Default)]
pub struct Grid {
    pub axes: Vec<Axis>,
}

impl Grid {
    /// Build from `--grid` texts and `--seeds K`; checks for repeated names.
    pub fn new(grid: &[String], seeds: Option<usize>) -> Result<Grid, String> {
        let mut axes = grid
            .iter()
            .map(|g| parse_axis(g))
            .collect::<Result<Vec<_>, _>>()?;
        if let Some(k) = seeds {
            if k == 0 {
                return Err("--seeds 0: need at least one seed".into());
            }
            if axes.iter().any(|a| a.name == "seed") {
                return Err("--seeds and --grid seed=... both set `seed`: give one of them".into());
            }
            axes.push(Axis {
                name: "seed".into(),
                values: (0..k).map(|s| s.to_string()).collect(),
            });
        }
        for (k, a) in axes.iter().enumerate() {
            if axes[..k].iter().any(|b| b.name == a.name) {
                return Err(format!(
                    "--grid {}: the parameter appears in two axes",
                    a.name
                ));
            }
        }
        let grid = Grid { axes };
        grid.len()?;
        Ok(grid)
    }

    /// The number of runs (the product of the axis lengths; 1 without axes).
    pub fn len(&self) -> Result<usize, String> {
        self.axes
            .iter()
            .try_fold(1usize, |acc, a| acc.checked_mul(a.values.len()))
            .filter(|&n| n <= MAX_RUNS)
            .ok_or_else(|| format!("the grid has more than {MAX_RUNS} runs"))
    }

    /// The values of run `k` (mixed radix, the last axis fastest).
    pub fn point(&self, mut k: usize) -> Vec<&str> {
        let mut out = vec![""; self.axes.len()];
        for (slot, a) in out.iter_mut().zip(&self.axes).rev() {
            let n = a.values.len();
            *slot = &a.values[k % n];
            k /= n;
        }
        out
    }
}

/// One simulation of a sweep: a diagram, its overrides, the measures to evaluate.
#[derive(Clone, Debug)]
pub struct Job {
    pub file: PathBuf,
    pub overrides: Vec<(String, String)>,
    pub metrics: Vec<MetricSpec>,
}

/// What a run gave: one value per metric (`None` where it could not be evaluated) and the
/// error messages, joined, if anything failed.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    pub values: Vec<Option<f64>>,
    pub error: Option<String>,
}

/// One line: whitespace runs (line breaks included) become single blanks.
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Compile, simulate and evaluate one job. Never panics outward: a panic inside the engine is
/// reported as the run's error.
pub fn run_job(job: &Job) -> Outcome {
    let fail = |message: String| Outcome {
        values: vec![None; job.metrics.len()],
        error: Some(one_line(&message)),
    };
    let result = catch_unwind(AssertUnwindSafe(|| -> Result<Outcome, String> {
        let mut model = compile_file(&job.file, &job.overrides, &blocksim::registry())
            .map_err(|e| e.to_string())?;
        crate::output::protect("a file of the diagram", model.files());
        let mut rec = MemoryRecorder::new();
        sim::simulate(&mut model, &mut rec).map_err(|e| e.to_string())?;
        let columns: Vec<(&str, &[f64])> = rec
            .names
            .iter()
            .map(String::as_str)
            .zip(rec.columns.iter().map(Vec::as_slice))
            .collect();
        let mut errors = Vec::new();
        let values = job
            .metrics
            .iter()
            .map(|m| match m.evaluate_table(&rec.t, &columns) {
                Ok(v) => Some(v),
                Err(e) => {
                    errors.push(format!("{m}: {e}"));
                    None
                }
            })
            .collect();
        Ok(Outcome {
            values,
            error: (!errors.is_empty()).then(|| one_line(&errors.join("; "))),
        })
    }));
    match result {
        Ok(Ok(outcome)) => outcome,
        Ok(Err(message)) => fail(message),
        Err(panic) => {
            let what = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            fail(format!("internal error (panic): {what}"))
        }
    }
}

/// Run `jobs` on `threads` workers (default: every core) and return their outcomes in the
/// order of `jobs`. A progress bar goes to stderr when it is a terminal.
pub fn run_jobs(jobs: &[Job], threads: Option<usize>) -> Result<Vec<Outcome>, String> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        if n == 0 {
            return Err("--threads 0: need at least one thread".into());
        }
        builder = builder.num_threads(n);
    }
    let pool = builder
        .build()
        .map_err(|e| format!("cannot start the worker threads: {e}"))?;
    let progress = Progress::new(jobs.len());
    let outcomes = pool.install(|| {
        jobs.par_iter()
            .map(|job| {
                let outcome = run_job(job);
                progress.one_done();
                outcome
            })
            .collect()
    });
    progress.clear();
    Ok(outcomes)
}

/// The sweep's progress on stderr when it is a terminal: one line rewritten in place, at most
/// ten times a second, cleared at the end. Hand-written because the progress-bar crates pull
/// libc, which a build without default features must not.
struct Progress {
    total: usize,
    done: std::sync::atomic::AtomicUsize,
    started: std::time::Instant,
    /// When the line was last drawn; `None` before the first time, or when stderr is no
    /// terminal (then nothing is drawn).
    last_drawn: Option<std::sync::Mutex<Option<std::time::Instant>>>,
}

impl Progress {
    fn new(total: usize) -> Progress {
        Progress {
            total,
            done: std::sync::atomic::AtomicUsize::new(0),
            started: std::time::Instant::now(),
            last_drawn: std::io::stderr()
                .is_terminal()
                .then(|| std::sync::Mutex::new(None)),
        }
    }

    fn one_done(&self) {
        let done = self.done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
        let Some(last_drawn) = &self.last_drawn else {
            return;
        };
        let mut last = last_drawn.lock().unwrap_or_else(|e| e.into_inner());
        let now = std::time::Instant::now();
        if done < self.total
            && last.is_some_and(|t| now - t < std::time::Duration::from_millis(100))
        {
            return;
        }
        *last = Some(now);
        let elapsed = self.started.elapsed().as_secs_f64();
        let eta = elapsed / done as f64 * (self.total - done.min(self.total)) as f64;
        // A lost progress line is no error: stderr may be gone.
        let _ = write!(
            std::io::stderr(),
            "\r{done}/{} runs, {elapsed:.0} s (eta {eta:.0} s)\x1b[K",
            self.total
        );
    }

    fn clear(&self) {
        if self.last_drawn.is_some() {
            let _ = write!(std::io::stderr(), "\r\x1b[K");
        }
    }
}

/// A CSV field: quoted (with `"` doubled) when it holds a comma, a quote or a line break.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// A metric value as table text (shortest round-trip form, as in run CSVs); empty if none.
pub fn value_text(v: Option<f64>) -> String {
    v.map(|v| format!("{:?}", v + 0.0)).unwrap_or_default()
}

/// Render a table: every field through [`csv_field`], `\n` after every line.
pub fn render_csv(header: &[String], rows: &[Vec<String>]) -> String {
    let mut out = String::new();
    for line in std::iter::once(header).chain(rows.iter().map(Vec::as_slice)) {
        let fields: Vec<String> = line.iter().map(|f| csv_field(f)).collect();
        out.push_str(&fields.join(","));
        out.push('\n');
    }
    out
}

/// Write `text` to `path` atomically.
pub fn write_text(path: &Path, text: &str) -> Result<(), String> {
    write_atomically(path, |mut file| {
        file.write_all(text.as_bytes())
            .and_then(|_| file.sync())
            .map_err(|e| format!("{}: cannot write: {e}", path.display()))
    })
}

/// Parse CSV text (RFC 4180 quoting; `\n` or `\r\n` line ends) into rows of fields.
pub fn parse_csv(text: &str) -> Result<Vec<Vec<String>>, String> {
    let mut rows = Vec::new();
    let mut row = Vec::new();
    let mut field = String::new();
    let mut chars = text.chars().peekable();
    let (mut quoted, mut line) = (false, 1usize);
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                field.push('"');
            }
            (true, '"') => quoted = false,
            (true, c) => {
                if c == '\n' {
                    line += 1;
                }
                field.push(c);
            }
            (false, '"') if field.is_empty() => quoted = true,
            (false, '"') => return Err(format!("line {line}: a quote inside an unquoted field")),
            (false, ',') => row.push(std::mem::take(&mut field)),
            (false, '\r') if chars.peek() == Some(&'\n') => {}
            (false, '\n') => {
                row.push(std::mem::take(&mut field));
                rows.push(std::mem::take(&mut row));
                line += 1;
            }
            (false, c) => field.push(c),
        }
    }
    if quoted {
        return Err(format!("line {line}: a quoted field is not closed"));
    }
    if !field.is_empty() || !row.is_empty() {
        row.push(field);
        rows.push(row);
    }
    Ok(rows)
}

/// The parameter names of a diagram file's top level (to check grid names before running).
fn top_params(file: &Path) -> Result<Vec<String>, String> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| format!("{}: cannot read: {e}", file.display()))?;
    match blocksim_engine::load::yaml::parse_diagram(&text) {
        Ok(spec) => Ok(spec.params.keys().cloned().collect()),
        // Not a diagram: no run could succeed; the loader words the error (with its location).
        Err(e) => Err(match compile_file(file, &[], &blocksim::registry()) {
            Err(err) => err.to_string(),
            Ok(_) => format!("{}: {}", file.display(), e.message),
        }),
    }
}

/// `blocksim sweep`.
pub fn command(args: &SweepArgs) -> Result<(), String> {
    let sets = crate::parse_sets(&args.set)?;
    let grid = Grid::new(&args.grid, args.seeds)?;
    let mut metrics = Vec::new();
    let mut names: Vec<String> = Vec::new();
    for text in &args.metric {
        let m = parse_metric(text).map_err(|e| format!("--metric {text}: {e}"))?;
        let name = text.trim().to_string();
        if names.contains(&name) {
            return Err(format!("--metric {name}: given twice"));
        }
        names.push(name);
        metrics.push(m);
    }
    let params = top_params(&args.file)?;
    // The table must not replace the diagram (its subsystem files are protected as the runs
    // load them, before the table is written).
    crate::output::protect("the diagram", [&args.file]);
    crate::output::check_not_an_input(&args.out)?;
    for a in &grid.axes {
        let flag = if a.name == "seed" && args.seeds.is_some() {
            "--seeds"
        } else {
            "--grid"
        };
        if !params.contains(&a.name) {
            return Err(format!(
                "{flag} {}: not a parameter of {} (its parameters: {})",
                a.name,
                args.file.display(),
                params.join(", ")
            ));
        }
        if sets.iter().any(|(n, _)| *n == a.name) {
            return Err(format!(
                "{flag} {}: also given with --set; give it once",
                a.name
            ));
        }
    }
    let total = grid.len()?;
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    check_metric_signals(&args.file, &sets, &grid, &args.metric, &metrics)?;
    let range = match shard {
        Some((i, n)) => shard_range(i, n, total),
        None => 0..total,
    };
    let jobs: Vec<Job> = range
        .clone()
        .map(|k| {
            let mut overrides = sets.clone();
            for (a, v) in grid.axes.iter().zip(grid.point(k)) {
                overrides.push((a.name.clone(), v.to_string()));
            }
            Job {
                file: args.file.clone(),
                overrides,
                metrics: metrics.clone(),
            }
        })
        .collect();
    let outcomes = run_jobs(&jobs, args.threads)?;

    let mut header: Vec<String> = Vec::new();
    if shard.is_some() {
        header.extend(["run".to_string(), "runs".to_string()]);
    }
    header.extend(grid.axes.iter().map(|a| a.name.clone()));
    header.extend(names.iter().cloned());
    header.push("error".into());
    let mut failed = 0;
    let rows: Vec<Vec<String>> = range
        .zip(&outcomes)
        .map(|(k, o)| {
            let mut row = Vec::with_capacity(header.len());
            if shard.is_some() {
                row.extend([k.to_string(), total.to_string()]);
            }
            row.extend(grid.point(k).into_iter().map(str::to_string));
            row.extend(o.values.iter().map(|&v| value_text(v)));
            failed += o.error.is_some() as usize;
            row.push(o.error.clone().unwrap_or_default());
            row
        })
        .collect();
    write_text(&args.out, &render_csv(&header, &rows))?;
    // A run failed when it gave no value at all (it did not compile, the solver gave up, or no
    // metric could be evaluated); a sweep of only such runs is a failure of the command.
    let void = |o: &Outcome| o.error.is_some() && o.values.iter().all(Option::is_none);
    if !outcomes.is_empty() && outcomes.iter().all(void) {
        let first = outcomes
            .iter()
            .find_map(|o| o.error.as_deref())
            .unwrap_or_default();
        return Err(format!(
            "every one of the {} runs failed (the first: {first}); the table with each run's error is {}",
            outcomes.len(),
            args.out.display()
        ));
    }
    if failed > 0 {
        eprintln!(
            "warning: {failed} of {} runs reported an error (see the `error` column of {})",
            rows.len(),
            args.out.display()
        );
    }
    Ok(())
}

/// Check, before any run, that every metric reads signals the diagram records: compile it once
/// (with the `--set` overrides, else also the first grid point) and compare the metrics'
/// signals with its recorded names. A diagram that does not compile at all is left to the runs,
/// which report their own errors.
fn check_metric_signals(
    file: &Path,
    sets: &[(String, String)],
    grid: &Grid,
    texts: &[String],
    metrics: &[MetricSpec],
) -> Result<(), String> {
    let registry = blocksim::registry();
    let mut first_point = sets.to_vec();
    if grid.len().unwrap_or(0) > 0 {
        for (a, v) in grid.axes.iter().zip(grid.point(0)) {
            first_point.push((a.name.clone(), v.to_string()));
        }
    }
    let compiled = compile_file(file, sets, &registry)
        .ok()
        .or_else(|| compile_file(file, &first_point, &registry).ok());
    let Some(model) = compiled else {
        return Ok(());
    };
    let recorded: Vec<&str> = model.recorded().collect();
    for (text, m) in texts.iter().zip(metrics) {
        if let Some(s) = m.signals().into_iter().find(|s| !recorded.contains(s)) {
            return Err(format!(
                "--metric {}: signal `{s}` is not recorded by {} (its `record:` list); recorded: {}{}",
                text.trim(),
                file.display(),
                if recorded.is_empty() {
                    "nothing".to_string()
                } else {
                    recorded.join(", ")
                },
                blocksim_engine::suggest::did_you_mean(s, recorded.iter().copied())
            ));
        }
    }
    Ok(())
}

/// Join shard tables (`sweep --shard`) into the table of the whole sweep. Checks that every file
/// has the same header beginning with `run,runs`, that all agree on the number of runs, and that
/// every run index appears exactly once.
pub fn merge_tables(files: &[(String, String)]) -> Result<String, String> {
    let mut header: Option<(Vec<String>, &str)> = None;
    let mut total: Option<(usize, &str)> = None;
    let mut rows: Vec<Option<(Vec<String>, &str)>> = Vec::new();
    for (name, text) in files {
        let mut lines = parse_csv(text)
            .map_err(|e| format!("{name}: {e}"))?
            .into_iter();
        let head = lines
            .next()
            .ok_or_else(|| format!("{name}: empty file, not a shard table"))?;
        if head.len() < 3 || head[0] != "run" || head[1] != "runs" {
            return Err(format!(
                "{name}: not a shard table (its header should begin with `run,runs`; write shards with `sweep --shard I/N`)"
            ));
        }
        match &header {
            None => header = Some((head.clone(), name)),
            Some((h, first)) if *h != head => {
                return Err(format!(
                    "{name}: its header differs from {first}'s:\n  {first}: {}\n  {name}: {}",
                    h.join(","),
                    head.join(",")
                ))
            }
            Some(_) => {}
        }
        for (k, row) in lines.enumerate() {
            let at = || format!("{name}: line {}", k + 2);
            if row.len() != head.len() {
                return Err(format!(
                    "{}: {} fields, the header has {}",
                    at(),
                    row.len(),
                    head.len()
                ));
            }
            let run: usize = row[0]
                .parse()
                .map_err(|_| format!("{}: run `{}` is not an index", at(), row[0]))?;
            let runs: usize = row[1]
                .parse()
                .map_err(|_| format!("{}: runs `{}` is not a count", at(), row[1]))?;
            match total {
                None => {
                    if runs > MAX_RUNS {
                        return Err(format!("{}: {runs} runs is more than {MAX_RUNS}", at()));
                    }
                    total = Some((runs, name));
                    rows = vec![None; runs];
                }
                Some((t, first)) if t != runs => {
                    return Err(format!(
                    "{}: the sweep has {runs} runs, {first} says {t}: shards of different sweeps?",
                    at()
                ))
                }
                Some(_) => {}
            }
            let slot = rows
                .get_mut(run)
                .ok_or_else(|| format!("{}: run {run} is not below {runs}", at()))?;
            if let Some((_, other)) = slot {
                return Err(format!("run {run} appears twice: in {other} and in {name}"));
            }
            *slot = Some((row[2..].to_vec(), name));
        }
    }
    let (header, _) = header.ok_or("no shard tables given")?;
    let missing: Vec<usize> = rows
        .iter()
        .enumerate()
        .filter(|(_, r)| r.is_none())
        .map(|(k, _)| k)
        .collect();
    if !missing.is_empty() {
        let list: Vec<String> = missing.iter().take(20).map(|k| k.to_string()).collect();
        return Err(format!(
            "{} of {} runs missing ({}{}): is a shard left out?",
            missing.len(),
            rows.len(),
            list.join(", "),
            if missing.len() > 20 { ", ..." } else { "" }
        ));
    }
    let rows: Vec<Vec<String>> = rows.into_iter().flatten().map(|(r, _)| r).collect();
    Ok(render_csv(&header[2..], &rows))
}

/// `blocksim merge`.
pub fn merge_command(args: &MergeArgs) -> Result<(), String> {
    // The merged table must not replace one of its shards.
    crate::output::protect("one of the tables to merge", &args.files);
    crate::output::check_not_an_input(&args.out)?;
    let files = args
        .files
        .iter()
        .map(|f| {
            std::fs::read_to_string(f)
                .map(|text| (f.display().to_string(), text))
                .map_err(|e| format!("{}: cannot read: {e}", f.display()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    write_text(&args.out, &merge_tables(&files)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_and_points() {
        let a = parse_axis("a=-0.2:0.1:0.2").unwrap();
        assert_eq!(a.values, ["-0.2", "-0.1", "0", "0.1", "0.2"]);
        assert_eq!(parse_axis("x=0:0.1:1").unwrap().values.len(), 11);
        assert_eq!(
            parse_axis("k = 1, 2*Td ,3").unwrap().values,
            ["1", "2*Td", "3"]
        );
        for bad in [
            "a",
            "=1",
            "a=",
            "a=1:2",
            "a=0:0:1",
            "a=1:0.1:0",
            "a=x:1:2",
            "a=1,,2",
            "a b=1",
        ] {
            assert!(parse_axis(bad).is_err(), "{bad}");
        }
        let g = Grid::new(&["a=1,2".into(), "b=1,2,3".into()], Some(2)).unwrap();
        assert_eq!(g.len().unwrap(), 12);
        assert_eq!(g.point(0), ["1", "1", "0"]);
        assert_eq!(g.point(1), ["1", "1", "1"]);
        assert_eq!(g.point(11), ["2", "3", "1"]);
        assert!(Grid::new(&["a=1".into(), "a=2".into()], None).is_err());
    }

    #[test]
    fn shards_cover_every_run_once() {
        for total in 0..20 {
            for n in 1..6 {
                let mut next = 0;
                for i in 1..=n {
                    let r = shard_range(i, n, total);
                    assert_eq!(r.start, next);
                    next = r.end;
                }
                assert_eq!(next, total);
            }
        }
        assert!(
            parse_shard("0/3").is_err() && parse_shard("4/3").is_err() && parse_shard("1").is_err()
        );
        assert_eq!(parse_shard("2/3").unwrap(), (2, 3));
    }

    #[test]
    fn csv_round_trip() {
        let header = vec!["a".to_string(), "iae(w,y)".to_string(), "error".to_string()];
        let rows = vec![vec!["1".into(), "".into(), "say \"no\", twice".into()]];
        let text = render_csv(&header, &rows);
        let back = parse_csv(&text).unwrap();
        assert_eq!(back[0], header);
        assert_eq!(back[1], rows[0]);
    }
}
