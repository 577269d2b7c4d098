//! blocksim-python: the `blocksim._blocksim` extension module behind the `blocksim` Python
//! package.
//!
//! Control engineers who work in Python (Jupyter, numpy, python-control) should not have to
//! shell out to the CLI and parse CSV. This crate gives them the engine in-process: load a
//! diagram, run it, take its frequency responses, loop measures and state-space model, sweep
//! it over a grid. It is a thin layer over [`blocksim_engine::Simulation`] and the engine's
//! analyses, so every number is the one the CLI prints, bit for bit.
//!
//! Arrays cross the boundary as `bytes` of native-endian `f64` (complex numbers as `re, im`
//! pairs) that the Python side wraps with `numpy.frombuffer`: one copy, and no dependency on
//! numpy's C API here. The GIL is released during runs, analyses and sweeps; a run polls
//! Python's signal handlers every few milliseconds, so Ctrl-C ends it with KeyboardInterrupt.
//! A panic inside the engine is caught and raised as a `RuntimeError`.

// The engine's one error type carries the file, line, block and message of a fault, on the
// cold path (see engine/src/lib.rs); it is handed on, not boxed.
#![allow(clippy::result_large_err)]

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, MutexGuard, TryLockError};
use std::time::{Duration, Instant};

use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyBytes, PyDict, PyList};
use rayon::prelude::*;

use blocksim::metrics::{parse_metric, MetricSpec};
use blocksim_engine::block::BlockError;
use blocksim_engine::compile::options::OptionOverrides;
use blocksim_engine::error::{printable, Location};
use blocksim_engine::linear::freq::{self, Complex, Crossing, Peak};
use blocksim_engine::linear::{InputPoint, LinearError};
use blocksim_engine::run::sim::RunHook;
use blocksim_engine::{DiagramSource, Error, FileSystem, MemorySource, Simulation};

create_exception!(
    _blocksim,
    DiagramError,
    PyException,
    "A diagram that cannot be loaded, compiled, run or analysed. `str(e)` is the CLI's \
     message; `.file`, `.line`, `.column`, `.block`, `.port`, `.t` say where (None where the fault has \
     no such place)."
);

/// The name a diagram given as text has in messages (the engine's own name for it).
const TEXT_DIAGRAM: &str = "diagram.yaml";

/// How often a run looks at Python's signal handlers.
const SIGNAL_POLL: Duration = Duration::from_millis(20);

/// Where a diagram came from, so that a sweep can compile it once per grid point and an
/// analysis afresh.
#[derive(Clone)]
enum Origin {
    /// A file, with the `--lib-path` directories to look for subsystem files in.
    File {
        path: PathBuf,
        lib_path: Vec<PathBuf>,
    },
    /// Text held in memory.
    Text(String),
}

impl Origin {
    fn simulation(&self, overrides: &[(String, String)]) -> Result<Simulation, Error> {
        let registry = blocksim::registry();
        match self {
            Origin::File { path, lib_path } => {
                Simulation::from_source_with(file_source(lib_path), path, overrides, &registry)
            }
            Origin::Text(text) => Simulation::from_source_with(
                MemorySource::new().with(TEXT_DIAGRAM, text.as_str()),
                TEXT_DIAGRAM,
                overrides,
                &registry,
            ),
        }
    }

    /// The diagram's top-level parameter names, for the sweep's check of its axes.
    fn file_name(&self) -> String {
        match self {
            Origin::File { path, .. } => path.display().to_string(),
            Origin::Text(_) => TEXT_DIAGRAM.into(),
        }
    }
}

/// The CLI's diagram source: the `lib_path` directories, then those of `BLOCKSIM_PATH`.
fn file_source(lib_path: &[PathBuf]) -> impl DiagramSource + Send + 'static {
    let mut search_path = lib_path.to_vec();
    if let Some(value) = std::env::var_os("BLOCKSIM_PATH") {
        search_path.extend(std::env::split_paths(&value).filter(|p| !p.as_os_str().is_empty()));
    }
    FileSystem::with_search_path(search_path)
}

/// A `DiagramError` carrying the location of an engine error.
fn diagram_error(py: Python<'_>, e: &Error) -> PyErr {
    let message = printable(&e.to_string());
    let (mut at, mut block, mut port, mut t): (Option<&Location>, Option<&str>, _, _) =
        (None, None, None::<&str>, None::<f64>);
    let mut file = None;
    match e {
        Error::Read { path, .. } => file = Some(path.display().to_string()),
        Error::Yaml { at: a, .. }
        | Error::Param { at: a, .. }
        | Error::AlgebraicLoop { at: a, .. }
        | Error::Record { at: a, .. }
        | Error::Option { at: a, .. } => at = Some(a),
        Error::Block {
            at: a, block: b, ..
        } => (at, block) = (Some(a), Some(b.as_str())),
        Error::Wiring {
            at: a,
            block: b,
            port: p,
            ..
        } => (at, block, port) = (Some(a), Some(b.as_str()), p.as_deref()),
        Error::Numerical {
            t: time, block: b, ..
        }
        | Error::Runtime {
            t: time, block: b, ..
        } => (t, block) = (Some(*time), Some(b.as_str())),
        Error::Stopped { t: time, .. } => t = Some(*time),
        Error::Output(_) => {}
    }
    if let Some(a) = at {
        file = Some(a.file.display().to_string());
    }
    let line = at.and_then(|a| a.line);
    let err = new_diagram_error(py, message, file, line, block.map(str::to_string), port, t);
    let _ = err.value(py).setattr("column", at.and_then(|a| a.column));
    err
}

fn new_diagram_error(
    py: Python<'_>,
    message: String,
    file: Option<String>,
    line: Option<usize>,
    block: Option<String>,
    port: Option<&str>,
    t: Option<f64>,
) -> PyErr {
    let err = DiagramError::new_err(message.clone());
    let value = err.value(py);
    // Setting an attribute on a fresh exception object cannot fail short of memory running out,
    // and then the exception without it is still the right one to raise.
    let _ = value.setattr("message", message);
    let _ = value.setattr("file", file);
    let _ = value.setattr("line", line);
    let _ = value.setattr("block", block);
    let _ = value.setattr("port", port);
    let _ = value.setattr("t", t);
    let _ = value.setattr("column", None::<usize>);
    err
}

/// A `DiagramError` for an analysis error, with the engine error's location where it has one.
fn linear_error(py: Python<'_>, e: &LinearError) -> PyErr {
    let message = printable(&e.to_string());
    match e {
        LinearError::Engine(inner) => diagram_error(py, inner),
        LinearError::NoLinearModel { at, block, .. } | LinearError::BadModel { at, block, .. } => {
            new_diagram_error(
                py,
                message,
                Some(at.file.display().to_string()),
                at.line,
                Some(block.clone()),
                None,
                None,
            )
        }
        LinearError::UnknownSignal { file, .. } => new_diagram_error(
            py,
            message,
            Some(file.display().to_string()),
            None,
            None,
            None,
            None,
        ),
        _ => new_diagram_error(py, message, None, None, None, None, None),
    }
}

/// Run `f` without the GIL, turning a panic into a `RuntimeError`.
fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    py.detach(|| catch_unwind(AssertUnwindSafe(f)))
        .map_err(|panic| {
            PyRuntimeError::new_err(format!("internal error (panic): {}", panic_text(&panic)))
        })
}

fn panic_text(panic: &Box<dyn std::any::Any + Send>) -> String {
    panic
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_default()
}

/// Looks at Python's signal handlers every [`SIGNAL_POLL`] of a run (taking the GIL for that
/// moment); a handler's exception (KeyboardInterrupt) stops the run and is kept to be raised.
struct SignalPoll {
    last: Instant,
    steps: u32,
    raised: Option<PyErr>,
}

impl SignalPoll {
    fn new() -> SignalPoll {
        SignalPoll {
            last: Instant::now(),
            steps: 0,
            raised: None,
        }
    }

    fn poll(&mut self) -> Result<(), BlockError> {
        // The clock is read every 64 steps only: a step of the Fig. 3 loop takes about a
        // microsecond.
        self.steps = self.steps.wrapping_add(1);
        if !self.steps.is_multiple_of(64) || self.last.elapsed() < SIGNAL_POLL {
            return Ok(());
        }
        self.last = Instant::now();
        match Python::attach(|py| py.check_signals()) {
            Ok(()) => Ok(()),
            Err(e) => {
                self.raised = Some(e);
                Err(BlockError(
                    "interrupted from Python (a signal handler raised)".into(),
                ))
            }
        }
    }
}

impl RunHook for SignalPoll {
    fn at_sample_hit(&mut self, _t: f64) -> Result<(), BlockError> {
        self.poll()
    }
    fn after_step(&mut self, _t: f64) -> Result<(), BlockError> {
        self.poll()
    }
}

/// A sweep's runs look at this after every step: set when Python's handlers raised.
struct StopFlag<'a>(&'a AtomicBool);

impl RunHook for StopFlag<'_> {
    fn after_step(&mut self, _t: f64) -> Result<(), BlockError> {
        if self.0.load(Ordering::Relaxed) {
            Err(BlockError("the sweep was interrupted".into()))
        } else {
            Ok(())
        }
    }
}

/// `values` as a `bytearray` (mutable, so the numpy array over it is writable without a
/// second copy), written straight into the Python object.
fn f64_bytes<'py>(py: Python<'py>, values: &[f64]) -> PyResult<Bound<'py, PyByteArray>> {
    PyByteArray::new_with(py, values.len() * 8, |buffer| {
        for (chunk, v) in buffer.chunks_exact_mut(8).zip(values) {
            chunk.copy_from_slice(&v.to_ne_bytes());
        }
        Ok(())
    })
}

fn complex_bytes<'py>(py: Python<'py>, values: &[Complex<f64>]) -> Bound<'py, PyBytes> {
    let mut bytes = Vec::with_capacity(values.len() * 16);
    for v in values {
        bytes.extend_from_slice(&v.re.to_ne_bytes());
        bytes.extend_from_slice(&v.im.to_ne_bytes());
    }
    PyBytes::new(py, &bytes)
}

/// A matrix as `(rows, cols, bytes in row-major order)`.
fn matrix_bytes<'py>(
    py: Python<'py>,
    m: &nalgebra::DMatrix<f64>,
) -> PyResult<(usize, usize, Bound<'py, PyByteArray>)> {
    let (r, c) = m.shape();
    let row_major: Vec<f64> = (0..r)
        .flat_map(|i| (0..c).map(move |j| (i, j)))
        .map(|(i, j)| m[(i, j)])
        .collect();
    Ok((r, c, f64_bytes(py, &row_major)?))
}

/// A compiled diagram (the `blocksim.Diagram` Python class wraps it).
#[pyclass(module = "blocksim._blocksim")]
struct Core {
    origin: Origin,
    overrides: Vec<(String, String)>,
    /// A simulation is `Send` but not `Sync`; Python may call from several threads.
    sim: Mutex<Simulation>,
}

impl Core {
    /// The simulation, for a call that holds the GIL. It never waits: a run in another
    /// Python thread holds the lock without the GIL and takes the GIL to poll signals, so
    /// waiting here could deadlock. A panic in an earlier call (already raised as
    /// RuntimeError) leaves it usable, since every run starts from the blocks as built.
    fn sim(&self) -> PyResult<MutexGuard<'_, Simulation>> {
        match self.sim.try_lock() {
            Ok(guard) => Ok(guard),
            Err(TryLockError::Poisoned(poisoned)) => Ok(poisoned.into_inner()),
            Err(TryLockError::WouldBlock) => Err(PyRuntimeError::new_err(
                "this diagram is busy in another thread (a run or an analysis); wait for it, or load the diagram once per thread",
            )),
        }
    }
}

/// `(name, expression)` overrides from a Python dict of numbers or strings.
fn overrides_of(set: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, String)>> {
    let mut out = Vec::new();
    let Some(set) = set else { return Ok(out) };
    for (k, v) in set.iter() {
        let name: String = k
            .extract()
            .map_err(|_| PyValueError::new_err("set: parameter names must be strings"))?;
        let text = if let Ok(s) = v.extract::<String>() {
            s
        } else if let Ok(x) = v.extract::<f64>() {
            // As Simulation::set_parameter writes a number: shortest round-trip form.
            if x.is_finite() {
                format!("{x:?}")
            } else {
                format!("{x}")
            }
        } else {
            return Err(PyValueError::new_err(format!(
                "set: parameter `{name}`: expected a number or an expression string, got {}",
                v.get_type().name()?
            )));
        };
        out.push((name, text));
    }
    Ok(out)
}

#[pymethods]
impl Core {
    #[new]
    #[pyo3(signature = (path=None, text=None, set=None, lib_path=None))]
    fn new(
        py: Python<'_>,
        path: Option<PathBuf>,
        text: Option<String>,
        set: Option<&Bound<'_, PyDict>>,
        lib_path: Option<Vec<PathBuf>>,
    ) -> PyResult<Core> {
        let origin =
            match (path, text) {
                (Some(path), None) => Origin::File {
                    path,
                    lib_path: lib_path.unwrap_or_default(),
                },
                (None, Some(text)) => Origin::Text(text),
                _ => return Err(PyValueError::new_err(
                    "load: give exactly one of path= (a diagram file) or text= (the YAML itself)",
                )),
            };
        let overrides = overrides_of(set)?;
        let built = {
            let (origin, overrides) = (origin.clone(), overrides.clone());
            detached(py, move || origin.simulation(&overrides))?
        };
        let sim = built.map_err(|e| diagram_error(py, &e))?;
        Ok(Core {
            origin,
            overrides,
            sim: Mutex::new(sim),
        })
    }

    /// The recorded names, the diagram's start and stop time.
    fn info(&self) -> PyResult<(Vec<String>, f64, f64, String)> {
        let sim = self.sim()?;
        let o = sim.options();
        Ok((
            sim.recorded_names(),
            o.start,
            o.stop,
            self.origin.file_name(),
        ))
    }

    /// Run; returns `(t bytes, names, [column bytes], stats dict)`.
    #[pyo3(signature = (stop=None, rtol=None, atol=None, solver=None, output_step=None, step=None, max_steps=None, max_rows=None))]
    #[allow(clippy::too_many_arguments)]
    fn run<'py>(
        &self,
        py: Python<'py>,
        stop: Option<f64>,
        rtol: Option<f64>,
        atol: Option<f64>,
        solver: Option<String>,
        output_step: Option<f64>,
        step: Option<f64>,
        max_steps: Option<u64>,
        max_rows: Option<u64>,
    ) -> PyResult<Bound<'py, PyAny>> {
        // The command line's `run` options, applied and checked as src/main.rs does.
        let overrides = OptionOverrides {
            stop,
            solver,
            rtol,
            atol,
            step,
            output_step,
            max_rows,
            max_steps,
        };
        // Refused here as a ValueError with the keyword's name; the run applies them again.
        self.sim()?
            .options()
            .with_overrides(&overrides)
            .map_err(|e| PyValueError::new_err(e.keyword_message()))?;
        let cell = &self.sim;
        let (result, raised) = detached(py, move || {
            let mut sim = cell.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
            let mut poll = SignalPoll::new();
            let result = sim.run_with(&overrides, Some(&mut poll)).map(|_| ());
            (result, poll.raised)
        })?;
        if let Some(e) = raised {
            return Err(e);
        }
        result.map_err(|e| diagram_error(py, &e))?;
        let sim = self.sim()?;
        let rec = sim.recording();
        let columns = PyList::empty(py);
        for c in &rec.columns {
            columns.append(f64_bytes(py, c)?)?;
        }
        let s = sim.stats();
        let stats = PyDict::new(py);
        for (k, v) in [
            ("accepted_steps", s.accepted_steps),
            ("rejected_steps", s.rejected_steps),
            ("events", s.events),
            ("breakpoints", s.breakpoints),
            ("rhs_evaluations", s.rhs_evaluations),
            ("output_evaluations", s.output_evaluations),
            ("rows", s.rows),
            ("max_history_segments", s.max_history_segments),
            ("max_pending_breakpoints", s.max_pending_breakpoints),
        ] {
            stats.set_item(k, v)?;
        }
        let out = (f64_bytes(py, &rec.t)?, rec.names.clone(), columns, stats);
        Ok(out.into_pyobject(py)?.into_any())
    }

    /// The value of any signal where the last run ended (None before a run or for no signal).
    fn value(&self, name: &str) -> PyResult<Option<f64>> {
        Ok(self.sim()?.value(name))
    }

    /// Frequency responses from `from_` to each of `to`: `[bytes of complex]`, one per output.
    #[pyo3(signature = (from_, to, omega, at=None))]
    fn freq<'py>(
        &self,
        py: Python<'py>,
        from_: String,
        to: Vec<String>,
        omega: Vec<f64>,
        at: Option<f64>,
    ) -> PyResult<Vec<Bound<'py, PyBytes>>> {
        let cell = &self.sim;
        let result = detached(
            py,
            move || -> Result<Vec<Vec<Complex<f64>>>, LinearError> {
                freq::check_omegas(&omega)?;
                let lin = cell
                    .lock()
                    .unwrap_or_else(|poisoned| poisoned.into_inner())
                    .linearize(at)?;
                let sys = lin.system(&[InputPoint::additive(&from_)], &to)?;
                Ok(freq::response(&sys, &omega)?.values)
            },
        )?;
        let values = result.map_err(|e| linear_error(py, &e))?;
        Ok(values.iter().map(|v| complex_bytes(py, v)).collect())
    }

    /// The loop opened at `at_signal`: L, S, T on the grid and the measures `blocksim freq
    /// --loop --json` reports, as a dict with the same keys.
    #[pyo3(signature = (at_signal, omega, at=None))]
    fn loop_measures<'py>(
        &self,
        py: Python<'py>,
        at_signal: String,
        omega: Vec<f64>,
        at: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let cell = &self.sim;
        let name = at_signal.clone();
        let result = detached(py, move || {
            freq::check_omegas(&omega)?;
            let lin = cell
                .lock()
                .unwrap_or_else(|poisoned| poisoned.into_inner())
                .linearize(at)?;
            let ls = freq::loop_transfer(&lin, &name)?;
            let l: Vec<Complex<f64>> = omega
                .iter()
                .map(|&w| ls.eval(w))
                .collect::<Result<_, _>>()?;
            let m = freq::loop_measures(|w| ls.eval(w), &omega)?;
            let modes: Vec<(String, String, String)> = ls
                .sys
                .modes
                .iter()
                .map(|b| (b.block.clone(), b.kind.clone(), b.mode.clone()))
                .collect();
            Ok::<_, LinearError>((lin.t, omega, l, m, modes))
        })?;
        let (t, omega, l, m, modes) = result.map_err(|e| linear_error(py, &e))?;
        let one = Complex::new(1.0, 0.0);
        let s: Vec<Complex<f64>> = l.iter().map(|&v| one / (one + v)).collect();
        let tt: Vec<Complex<f64>> = l.iter().map(|&v| v / (one + v)).collect();
        let crossing = |c: &Crossing, key: &str| -> PyResult<Bound<'py, PyDict>> {
            let d = PyDict::new(py);
            d.set_item("omega", c.omega)?;
            d.set_item(key, c.margin)?;
            d.set_item("re", c.l.re)?;
            d.set_item("im", c.l.im)?;
            Ok(d)
        };
        let peak = |p: &Peak| -> PyResult<Bound<'py, PyDict>> {
            let d = PyDict::new(py);
            d.set_item("value", p.value)?;
            d.set_item("omega", p.omega)?;
            d.set_item("at_grid_end", p.at_grid_end)?;
            Ok(d)
        };
        let out = PyDict::new(py);
        out.set_item("loop", &at_signal)?;
        out.set_item("t", t)?;
        out.set_item(
            "omega_range",
            (omega[0], omega[omega.len() - 1], omega.len()),
        )?;
        out.set_item(
            "phase_margin",
            m.phase_margin
                .as_ref()
                .map(|c| crossing(c, "deg"))
                .transpose()?,
        )?;
        out.set_item(
            "gain_margin",
            m.gain_margin
                .as_ref()
                .map(|c| crossing(c, "db"))
                .transpose()?,
        )?;
        out.set_item("ms", peak(&m.ms)?)?;
        out.set_item("mt", peak(&m.mt)?)?;
        let gc = m
            .gain_crossovers
            .iter()
            .map(|c| crossing(c, "deg"))
            .collect::<PyResult<Vec<_>>>()?;
        let pc = m
            .phase_crossovers
            .iter()
            .map(|c| crossing(c, "db"))
            .collect::<PyResult<Vec<_>>>()?;
        out.set_item("gain_crossovers", gc)?;
        out.set_item("phase_crossovers", pc)?;
        out.set_item("modes", modes)?;
        out.set_item("L", complex_bytes(py, &l))?;
        out.set_item("S", complex_bytes(py, &s))?;
        out.set_item("T", complex_bytes(py, &tt))?;
        Ok(out)
    }

    /// The state space with internal delays (or `pade` applied), as a dict of names and
    /// `(rows, cols, bytes)` matrices.
    #[pyo3(signature = (at=None, inputs=None, outputs=None, pade=None))]
    fn linearize<'py>(
        &self,
        py: Python<'py>,
        at: Option<f64>,
        inputs: Option<Vec<String>>,
        outputs: Option<Vec<String>>,
        pade: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let cell = &self.sim;
        let file = self.origin.file_name();
        let result = detached(py, move || {
            let lin = cell
                .lock()
                .unwrap_or_else(|poisoned| poisoned.into_inner())
                .linearize(at)?;
            let inputs = inputs.unwrap_or_else(|| lin.source_names().to_vec());
            let outputs = outputs.unwrap_or_else(|| lin.recorded_names().to_vec());
            if inputs.is_empty() {
                return Ok(Err(format!(
                    "{file}: the diagram has no source block; name the input points with inputs=[...]"
                )));
            }
            if outputs.is_empty() {
                return Ok(Err(format!(
                    "{file}: nothing is recorded; name the outputs with outputs=[...]"
                )));
            }
            let points: Vec<InputPoint> = inputs.iter().map(|n| InputPoint::additive(n)).collect();
            let sys = lin.system(&points, &outputs)?;
            let mut ss = sys.state_space()?;
            if let Some(n) = pade {
                ss = ss.pade(n)?;
            }
            Ok::<_, LinearError>(Ok(ss))
        })?;
        let ss = result
            .map_err(|e| linear_error(py, &e))?
            .map_err(PyValueError::new_err)?;
        let d = PyDict::new(py);
        d.set_item("model", &ss.name)?;
        d.set_item("t", ss.t)?;
        d.set_item("x", f64_bytes(py, &ss.state_values)?)?;
        d.set_item("states", &ss.states)?;
        d.set_item("inputs", &ss.inputs)?;
        d.set_item("outputs", &ss.outputs)?;
        let delays: Vec<(String, f64, String, String)> = ss
            .delays
            .iter()
            .map(|x| (x.block.clone(), x.delay, x.input.clone(), x.output.clone()))
            .collect();
        d.set_item("delays", delays)?;
        d.set_item("pade", ss.pade)?;
        d.set_item("a", matrix_bytes(py, &ss.a)?)?;
        d.set_item("b", matrix_bytes(py, &ss.b)?)?;
        d.set_item("c", matrix_bytes(py, &ss.c)?)?;
        d.set_item("d", matrix_bytes(py, &ss.d)?)?;
        Ok(d)
    }

    /// Run the diagram at every point of a grid (`axes`: names and their value lists, the last
    /// axis fastest, as `blocksim sweep` orders its rows) and evaluate `metrics` on each run.
    /// Returns `(axis names, [value lists per axis], [metric bytes], [error per run])`.
    #[pyo3(signature = (axes, metrics, threads=None))]
    fn sweep<'py>(
        &self,
        py: Python<'py>,
        axes: Vec<(String, Vec<f64>)>,
        metrics: Vec<String>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut specs: Vec<MetricSpec> = Vec::new();
        for (k, text) in metrics.iter().enumerate() {
            let m = parse_metric(text)
                .map_err(|e| PyValueError::new_err(format!("metric {text:?}: {e}")))?;
            if metrics[..k].iter().any(|t| t.trim() == text.trim()) {
                return Err(PyValueError::new_err(format!(
                    "metric {text:?}: given twice"
                )));
            }
            specs.push(m);
        }
        let params: Vec<String> = self
            .sim()?
            .parameters()
            .into_iter()
            .map(|(n, _)| n)
            .collect();
        for (k, (name, values)) in axes.iter().enumerate() {
            if !params.iter().any(|p| p == name) {
                return Err(PyValueError::new_err(format!(
                    "grid {name:?}: not a parameter of {} (its parameters: {})",
                    self.origin.file_name(),
                    params.join(", ")
                )));
            }
            if axes[..k].iter().any(|(n, _)| n == name) {
                return Err(PyValueError::new_err(format!("grid {name:?}: given twice")));
            }
            if self.overrides.iter().any(|(n, _)| n == name) {
                return Err(PyValueError::new_err(format!(
                    "grid {name:?}: also given in load(set=...); give it once"
                )));
            }
            if values.is_empty() {
                return Err(PyValueError::new_err(format!("grid {name:?}: no values")));
            }
        }
        // Every metric must read recorded signals: checked once, before any run.
        let recorded = &self.sim()?.recorded_names();
        for (text, m) in metrics.iter().zip(&specs) {
            if let Some(s) = m
                .signals()
                .into_iter()
                .find(|s| !recorded.iter().any(|r| r == s))
            {
                return Err(PyValueError::new_err(format!(
                    "metric {text:?}: `{s}` is not recorded by {} (recorded: {})",
                    self.origin.file_name(),
                    recorded.join(", ")
                )));
            }
        }
        if threads == Some(0) {
            return Err(PyValueError::new_err("threads=0: need at least one thread"));
        }
        // The CLI's guard against a grid typed too fine (src/sweep.rs, MAX_RUNS).
        const MAX_RUNS: usize = 10_000_000;
        let total = axes
            .iter()
            .try_fold(1usize, |acc, (_, v)| acc.checked_mul(v.len()))
            .filter(|&n| n <= MAX_RUNS)
            .ok_or_else(|| {
                PyValueError::new_err(format!("the grid has more than {MAX_RUNS} runs"))
            })?;
        let points: Vec<Vec<f64>> = (0..total)
            .map(|mut k| {
                let mut point = vec![0.0; axes.len()];
                for (slot, (_, values)) in point.iter_mut().zip(&axes).rev() {
                    *slot = values[k % values.len()];
                    k /= values.len();
                }
                point
            })
            .collect();
        let stop = AtomicBool::new(false);
        let (origin, base) = (&self.origin, &self.overrides);
        let names: Vec<&str> = axes.iter().map(|(n, _)| n.as_str()).collect();
        let outcomes = detached(py, || {
            std::thread::scope(|scope| {
                let worker = scope.spawn(|| {
                    let mut builder = rayon::ThreadPoolBuilder::new();
                    if let Some(n) = threads {
                        builder = builder.num_threads(n);
                    }
                    let pool = builder
                        .build()
                        .map_err(|e| format!("cannot start the worker threads: {e}"))?;
                    Ok::<_, String>(pool.install(|| {
                        points
                            .par_iter()
                            .map(|point| {
                                let mut overrides = base.clone();
                                for (name, v) in names.iter().zip(point) {
                                    overrides.push((name.to_string(), format!("{v:?}")));
                                }
                                run_point(origin, &overrides, &specs, &stop)
                            })
                            .collect::<Vec<_>>()
                    }))
                });
                // This thread watches Python's signal handlers while the workers run.
                let mut raised = None;
                while !worker.is_finished() {
                    std::thread::sleep(SIGNAL_POLL);
                    if raised.is_none() {
                        if let Err(e) = Python::attach(|py| py.check_signals()) {
                            raised = Some(e);
                            stop.store(true, Ordering::Relaxed);
                        }
                    }
                }
                let outcomes = worker
                    .join()
                    .unwrap_or_else(|p| Err(format!("internal error (panic): {}", panic_text(&p))));
                (outcomes, raised)
            })
        })?;
        let (outcomes, raised) = outcomes;
        if let Some(e) = raised {
            return Err(e);
        }
        let outcomes = outcomes.map_err(PyRuntimeError::new_err)?;
        let mut columns = vec![Vec::with_capacity(total); specs.len()];
        let mut errors = Vec::with_capacity(total);
        for (values, error) in &outcomes {
            for (c, v) in columns.iter_mut().zip(values) {
                c.push(v.unwrap_or(f64::NAN));
            }
            errors.push(error.clone().unwrap_or_default());
        }
        let axis_columns: Vec<Bound<'py, PyByteArray>> = (0..axes.len())
            .map(|a| f64_bytes(py, &points.iter().map(|p| p[a]).collect::<Vec<_>>()))
            .collect::<PyResult<_>>()?;
        let metric_columns: Vec<Bound<'py, PyByteArray>> = columns
            .iter()
            .map(|c| f64_bytes(py, c))
            .collect::<PyResult<_>>()?;
        Ok((axis_columns, metric_columns, errors)
            .into_pyobject(py)?
            .into_any())
    }
}

/// One run of a sweep, as `blocksim sweep` runs it (compiled from the file with the point's
/// overrides, run with the diagram's options): one value per metric and the joined errors.
fn run_point(
    origin: &Origin,
    overrides: &[(String, String)],
    specs: &[MetricSpec],
    stop: &AtomicBool,
) -> (Vec<Option<f64>>, Option<String>) {
    let one_line = |s: &str| s.split_whitespace().collect::<Vec<_>>().join(" ");
    let fail = |message: String| (vec![None; specs.len()], Some(one_line(&message)));
    let result = catch_unwind(AssertUnwindSafe(|| -> Result<_, String> {
        let mut sim = origin.simulation(overrides).map_err(|e| e.to_string())?;
        let rec = sim
            .run_with(&OptionOverrides::default(), Some(&mut StopFlag(stop)))
            .map_err(|e| e.to_string())?;
        let columns: Vec<(&str, &[f64])> = rec
            .names
            .iter()
            .map(String::as_str)
            .zip(rec.columns.iter().map(Vec::as_slice))
            .collect();
        let mut errors = Vec::new();
        let values = specs
            .iter()
            .map(|m| match m.evaluate_table(&rec.t, &columns) {
                Ok(v) => Some(v),
                Err(e) => {
                    errors.push(format!("{m}: {e}"));
                    None
                }
            })
            .collect();
        Ok((
            values,
            (!errors.is_empty()).then(|| one_line(&errors.join("; "))),
        ))
    }));
    match result {
        Ok(Ok(outcome)) => outcome,
        Ok(Err(message)) => fail(message),
        Err(panic) => fail(format!("internal error (panic): {}", panic_text(&panic))),
    }
}

/// `n` frequencies log-spaced from `lo` to `hi` rad/s, exactly the grid of the CLI's
/// `--omega-range LO:HI:N`.
#[pyfunction]
fn log_space<'py>(
    py: Python<'py>,
    lo: f64,
    hi: f64,
    n: usize,
) -> PyResult<Bound<'py, PyByteArray>> {
    let grid = freq::log_space(lo, hi, n).map_err(|e| PyValueError::new_err(e.to_string()))?;
    f64_bytes(py, &grid)
}

#[pymodule]
fn _blocksim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("DiagramError", m.py().get_type::<DiagramError>())?;
    m.add_class::<Core>()?;
    m.add_function(wrap_pyfunction!(log_space, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
