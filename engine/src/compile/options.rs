//! Solver options: read from the `simulation:` section, overridable from the command line.

use crate::error::{Error, Location, Result};
use crate::load::expr::Scope;
use crate::load::registry::value_to_number;
use crate::load::spec::{SimulationSpec, Value};
use crate::load::yaml::SourceMap;
use crate::suggest::did_you_mean;

/// Which integration method.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolverKind {
    /// Forward Euler, fixed step (first order).
    Euler,
    /// Classical Runge–Kutta, fixed step (fourth order).
    Rk4,
    /// Dormand–Prince 5(4), adaptive, with dense output (the default, like ode45).
    Dopri5,
    /// Rosenbrock RODAS 4(3), adaptive, L-stable, for stiff diagrams (like ode23s/ode15s).
    Rodas4,
    /// Dopri5 while the diagram is not stiff, rodas4 while it is (switching during the run).
    Auto,
}

impl SolverKind {
    pub const NAMES: [&'static str; 5] = ["euler", "rk4", "dopri5", "rodas4", "auto"];

    pub fn parse(name: &str) -> Option<SolverKind> {
        match name {
            "euler" => Some(SolverKind::Euler),
            "rk4" => Some(SolverKind::Rk4),
            "dopri5" | "ode45" => Some(SolverKind::Dopri5),
            "rodas4" => Some(SolverKind::Rodas4),
            "auto" => Some(SolverKind::Auto),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            SolverKind::Euler => "euler",
            SolverKind::Rk4 => "rk4",
            SolverKind::Dopri5 => "dopri5",
            SolverKind::Rodas4 => "rodas4",
            SolverKind::Auto => "auto",
        }
    }

    pub fn is_fixed_step(self) -> bool {
        !matches!(
            self,
            SolverKind::Dopri5 | SolverKind::Rodas4 | SolverKind::Auto
        )
    }
}

/// The default budget of solver steps (accepted and rejected) of one run: about ten seconds of
/// a small diagram. A 1e-9 s delay used to be accepted and wrote 2–4 GB in 30 s.
pub const DEFAULT_MAX_STEPS: u64 = 10_000_000;

/// The default budget of recorded rows of one run: 10^6 rows of ten columns are about 200 MB
/// of CSV (`output_step` could ask for 27 GB).
pub const DEFAULT_MAX_ROWS: u64 = 1_000_000;

/// Every solver option, evaluated.
#[derive(Clone, Debug, PartialEq)]
pub struct SimOptions {
    pub start: f64,
    pub stop: f64,
    pub solver: SolverKind,
    pub rtol: f64,
    pub atol: f64,
    /// Largest step; default `(stop - start) / 50` as Simulink's "auto".
    pub max_step: Option<f64>,
    /// A step that would have to go below this is an error (default: none, but never below
    /// 16 ulps of t).
    pub min_step: Option<f64>,
    /// First step of the adaptive solver (default: chosen from the derivatives).
    pub initial_step: Option<f64>,
    /// The fixed step of `euler` and `rk4`.
    pub step: Option<f64>,
    /// Record on this uniform grid (from dense output) instead of at every accepted step.
    pub output_step: Option<f64>,
    /// Zero-crossing functions are checked at the end and the quarter points of every step
    /// (the points the delay histories use), and also at least this often inside a step when
    /// given: two crossings closer than the spacing of these points can be missed.
    pub zero_crossing_interval: Option<f64>,
    /// A budget of solver steps, accepted and rejected ([`DEFAULT_MAX_STEPS`]). Bounds any
    /// run; checked before the run against what the step limits imply, and at every step.
    pub max_steps: u64,
    /// A budget of recorded rows ([`DEFAULT_MAX_ROWS`]); checked before the run against the
    /// output grid or the smallest possible step count, and at every row.
    pub max_rows: u64,
}

impl Default for SimOptions {
    fn default() -> SimOptions {
        SimOptions {
            start: 0.0,
            stop: 10.0,
            solver: SolverKind::Dopri5,
            rtol: 1e-6,
            atol: 1e-9,
            max_step: None,
            min_step: None,
            initial_step: None,
            step: None,
            output_step: None,
            zero_crossing_interval: None,
            max_steps: DEFAULT_MAX_STEPS,
            max_rows: DEFAULT_MAX_ROWS,
        }
    }
}

impl SimOptions {
    /// Evaluate the `simulation:` section in the diagram's scope.
    pub fn from_spec(
        spec: &SimulationSpec,
        scope: &Scope,
        file: &std::path::Path,
        source: &SourceMap,
    ) -> Result<SimOptions> {
        let at = |option: &str| {
            Location::new(
                file,
                source
                    .field("simulation", option, option)
                    .or_else(|| source.entry("simulation", option))
                    .or_else(|| source.top_key("simulation")),
            )
        };
        let number = |option: &str, v: &Option<Value>| -> Result<Option<f64>> {
            match v {
                None | Some(Value::Null) => Ok(None),
                Some(v) => value_to_number(v, scope)
                    .map(Some)
                    .map_err(|message| Error::Option {
                        at: at(option),
                        option: option.to_string(),
                        message,
                    }),
            }
        };
        let mut options = SimOptions::default();
        if let Some(v) = number("start", &spec.start)? {
            options.start = v;
        }
        if let Some(v) = number("stop", &spec.stop)? {
            options.stop = v;
        }
        if let Some(name) = &spec.solver {
            options.solver = SolverKind::parse(name).ok_or_else(|| Error::Option {
                at: at("solver"),
                option: "solver".into(),
                message: format!(
                    "unknown solver `{name}`{}; valid: {}",
                    did_you_mean(name, SolverKind::NAMES),
                    SolverKind::NAMES.join(", ")
                ),
            })?;
        }
        if let Some(v) = number("rtol", &spec.rtol)? {
            options.rtol = v;
        }
        if let Some(v) = number("atol", &spec.atol)? {
            options.atol = v;
        }
        options.max_step = number("max_step", &spec.max_step)?;
        options.min_step = number("min_step", &spec.min_step)?;
        options.initial_step = number("initial_step", &spec.initial_step)?;
        options.step = number("step", &spec.step)?;
        options.output_step = number("output_step", &spec.output_step)?;
        options.zero_crossing_interval =
            number("zero_crossing_interval", &spec.zero_crossing_interval)?;
        for (option, value, budget) in [
            ("max_steps", &spec.max_steps, &mut options.max_steps),
            ("max_rows", &spec.max_rows, &mut options.max_rows),
        ] {
            if let Some(n) = number(option, value)? {
                if !((1.0..=9e15).contains(&n) && n.fract() == 0.0) {
                    return Err(Error::Option {
                        at: at(option),
                        option: option.into(),
                        message: format!("must be a whole number from 1 to 9e15, got {n}"),
                    });
                }
                *budget = n as u64;
            }
        }
        options
            .validate()
            .map_err(|(option, message)| Error::Option {
                at: at(option),
                option: option.to_string(),
                message,
            })?;
        Ok(options)
    }

    /// Check ranges and consistency; on failure, the option at fault and why.
    pub fn validate(&self) -> std::result::Result<(), (&'static str, String)> {
        let finite = |name: &'static str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err((name, format!("must be a finite number, got {v}")))
            }
        };
        finite("start", self.start)?;
        finite("stop", self.stop)?;
        if self.stop <= self.start {
            return Err((
                "stop",
                format!(
                    "must be greater than start ({}), got {}",
                    self.start, self.stop
                ),
            ));
        }
        if !(self.rtol > 0.0 && self.rtol < 1.0) {
            return Err(("rtol", format!("must lie in (0, 1), got {}", self.rtol)));
        }
        if self.rtol < 1e-14 {
            return Err((
                "rtol",
                format!(
                    "{} is below what f64 arithmetic can deliver; use 1e-14 or more",
                    self.rtol
                ),
            ));
        }
        if !(self.atol > 0.0 && self.atol.is_finite()) {
            return Err((
                "atol",
                format!("must be a positive finite number, got {}", self.atol),
            ));
        }
        for (name, v) in [
            ("max_step", self.max_step),
            ("min_step", self.min_step),
            ("initial_step", self.initial_step),
            ("step", self.step),
            ("output_step", self.output_step),
            ("zero_crossing_interval", self.zero_crossing_interval),
        ] {
            if let Some(v) = v {
                if !(v > 0.0 && v.is_finite()) {
                    return Err((name, format!("must be a positive finite number, got {v}")));
                }
            }
        }
        if let (Some(min), Some(max)) = (self.min_step, self.max_step) {
            if min > max {
                return Err(("min_step", format!("{min} is larger than max_step ({max})")));
            }
        }
        if self.solver.is_fixed_step() && self.step.is_none() {
            return Err((
                "step",
                format!("solver `{}` is fixed-step: give `step`", self.solver.name()),
            ));
        }
        for (name, v) in [("max_steps", self.max_steps), ("max_rows", self.max_rows)] {
            if v == 0 {
                return Err((name, "must be at least 1".into()));
            }
        }
        let span = self.stop - self.start;
        if let Some(out) = self.output_step {
            let rows = (span / out).floor() + 1.0;
            if rows > self.max_rows as f64 {
                return Err((
                    "output_step",
                    format!(
                        "{out} gives {} rows over [{}, {}], more than the row budget max_rows = {}; use a larger output_step, or raise `max_rows` in `simulation:` (or --max-rows) if that many are meant",
                        show_count(rows),
                        self.start,
                        self.stop,
                        self.max_rows
                    ),
                ));
            }
        }
        if let Some(interval) = self.zero_crossing_interval {
            if span / interval > 1e9 {
                return Err((
                    "zero_crossing_interval",
                    format!(
                        "{interval} checks zero crossings at more than 1e9 points over [{}, {}]",
                        self.start, self.stop
                    ),
                ));
            }
        }
        let (option, bound) = if self.solver.is_fixed_step() {
            ("step", self.step.unwrap_or(span))
        } else {
            ("max_step", self.effective_max_step())
        };
        self.check_step_floor(bound, &|| format!("{option} = {bound}"))
            .map_err(|message| (option, message))
    }

    /// Every step is at most `floor` (a fixed step, `max_step`, the smallest delay, the
    /// shortest sample time: `what` says which), so the run takes at least span / floor steps
    /// and, recording every step, writes as many rows. Either past its budget is an error
    /// before the run.
    pub fn check_step_floor(
        &self,
        floor: f64,
        what: &dyn Fn() -> String,
    ) -> std::result::Result<(), String> {
        let steps = ((self.stop - self.start) / floor).ceil();
        if steps > self.max_steps as f64 {
            return Err(format!(
                "{} limits every step, so [{}, {}] takes at least {} steps, more than the step budget max_steps = {}; raise `max_steps` in `simulation:` (or --max-steps) if that many are meant",
                what(),
                self.start,
                self.stop,
                show_count(steps),
                self.max_steps
            ));
        }
        if self.output_step.is_none() && steps + 1.0 > self.max_rows as f64 {
            return Err(format!(
                "{} limits every step, so recording every step over [{}, {}] writes at least {} rows, more than the row budget max_rows = {}; give an `output_step`, or raise `max_rows` in `simulation:` (or --max-rows)",
                what(),
                self.start,
                self.stop,
                show_count(steps + 1.0),
                self.max_rows
            ));
        }
        Ok(())
    }

    /// The largest step the solver may take.
    pub fn effective_max_step(&self) -> f64 {
        self.max_step.unwrap_or((self.stop - self.start) / 50.0)
    }
}

/// A step or row count for messages: exact up to 10^15, else in e-notation.
fn show_count(n: f64) -> String {
    if n < 1e15 {
        format!("{n:.0}")
    } else {
        format!("{n:e}")
    }
}
