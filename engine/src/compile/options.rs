//! Solver options: read from the `simulation:` section, overridable from the command line.

use crate::error::{Error, Location, Result};
use crate::load::expr::Scope;
use crate::load::registry::value_to_number;
use crate::load::spec::{SimulationSpec, Value};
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
    /// Every solver's name as `simulation: {solver: NAME}` and `--solver` take it, in the
    /// order messages and the editor schema list them (`ode45` is also read, as `dopri5`).
    pub const NAMES: [&'static str; 5] = ["euler", "rk4", "dopri5", "rodas4", "auto"];

    /// The solver a name stands for: one of [`SolverKind::NAMES`] or `ode45`; None for any
    /// other text (no trimming, no case folding).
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

    /// The solver's name, as in [`SolverKind::NAMES`] (`dopri5` for what `ode45` read).
    pub fn name(self) -> &'static str {
        match self {
            SolverKind::Euler => "euler",
            SolverKind::Rk4 => "rk4",
            SolverKind::Dopri5 => "dopri5",
            SolverKind::Rodas4 => "rodas4",
            SolverKind::Auto => "auto",
        }
    }

    /// Whether the method takes one fixed step (`euler`, `rk4`: the options must give
    /// `step`) rather than choosing its steps by an error estimate.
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

/// Every solver option, evaluated; times and steps in seconds. A value of this type may hold
/// anything: [`SimOptions::validate`] says whether it is a valid set, and a
/// [`crate::compile::Model`] holds only valid ones (its setters check). The defaults
/// ([`SimOptions::default`]) are what a file without a `simulation:` section runs with.
#[derive(Clone, Debug, PartialEq)]
pub struct SimOptions {
    /// Start time (default 0); finite.
    pub start: f64,
    /// Stop time (default 10); finite, greater than `start`.
    pub stop: f64,
    /// The integration method (default [`SolverKind::Dopri5`]).
    pub solver: SolverKind,
    /// Relative tolerance of the adaptive solvers (default 1e-6), in [1e-14, 1).
    pub rtol: f64,
    /// Absolute tolerance of the adaptive solvers (default 1e-9), positive and finite.
    pub atol: f64,
    /// Largest step; default `(stop - start) / 50` as Simulink's "auto". Like every optional
    /// step below, positive and finite when given.
    pub max_step: Option<f64>,
    /// A step that would have to go below this is an error (default: none, but never below
    /// 16 ulps of t); at most `max_step`.
    pub min_step: Option<f64>,
    /// First step of the adaptive solver (default: chosen from the derivatives).
    pub initial_step: Option<f64>,
    /// The fixed step of `euler` and `rk4` (required by them).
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
    /// Evaluate the `simulation:` section in the diagram's scope and check the result
    /// ([`SimOptions::validate`]); an error names the option and is located by `at(option)`
    /// (the loader's [`crate::load::OptionLocations::of`]: the option's line in the file).
    pub(crate) fn from_spec(
        spec: &SimulationSpec,
        scope: &Scope,
        at: &dyn Fn(&str) -> Location,
    ) -> Result<SimOptions> {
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

    /// Check ranges and consistency: each field's range (see the fields), `min_step <=
    /// max_step`, a `step` for a fixed-step solver, and the budgets against what the options
    /// alone imply (the `output_step` grid's rows, the steps `max_step` or `step` force). On
    /// failure, the option at fault (its name in `simulation:`) and why.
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
    pub(crate) fn check_step_floor(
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

    /// The largest step the solver may take, in seconds: `max_step`, or a fiftieth of the
    /// span when it is not given.
    pub fn effective_max_step(&self) -> f64 {
        self.max_step.unwrap_or((self.stop - self.start) / 50.0)
    }
}

/// Changes to a model's options from outside its file: the command line's `run` flags
/// (`--stop`, `--solver`, `--rtol`, `--atol`, `--step`, `--output-step`, `--max-rows`,
/// `--max-steps`) and the Python `run` keywords of the same names. A field left `None` keeps
/// the file's value. [`SimOptions::with_overrides`] applies them and checks the result with
/// [`SimOptions::validate`], the check the file's own options went through.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OptionOverrides {
    /// Stop time, in seconds (`--stop`).
    pub stop: Option<f64>,
    /// A solver's name, one of [`SolverKind::NAMES`].
    pub solver: Option<String>,
    /// Relative tolerance (`--rtol`).
    pub rtol: Option<f64>,
    /// Absolute tolerance (`--atol`).
    pub atol: Option<f64>,
    /// The fixed step of `euler` and `rk4`, in seconds (`--step`).
    pub step: Option<f64>,
    /// The recording grid's spacing, in seconds (`--output-step`).
    pub output_step: Option<f64>,
    /// The row budget; 0 counts as 1.
    pub max_rows: Option<u64>,
    /// The step budget; 0 counts as 1.
    pub max_steps: Option<u64>,
}

/// Why options were refused: by [`SimOptions::with_overrides`] (overrides) or by
/// [`crate::compile::Model::set_options`] (a whole set).
#[derive(Clone, Debug, PartialEq)]
pub enum OverrideError {
    /// The solver override names no solver.
    UnknownSolver(String),
    /// The options (with the overrides) fail [`SimOptions::validate`]: the option at fault
    /// (its name in `simulation:`) and why.
    Invalid {
        /// The option's name in `simulation:` (`max_step`, `output_step`, ...).
        option: &'static str,
        /// What is wrong, without the option's name (`must be at least 1`).
        message: String,
    },
}

impl OverrideError {
    /// As the engine's error, located in the diagram `file` (the options of a run that a
    /// host changed: no line of the file is at fault).
    pub fn at(self, file: &std::path::Path) -> Error {
        let at = Location::new(file, None);
        match self {
            OverrideError::UnknownSolver(name) => Error::Option {
                at,
                option: "solver".into(),
                message: format!(
                    "unknown solver `{name}`{}; valid: {}",
                    did_you_mean(&name, SolverKind::NAMES),
                    SolverKind::NAMES.join(", ")
                ),
            },
            OverrideError::Invalid { option, message } => Error::Option {
                at,
                option: option.to_string(),
                message,
            },
        }
    }

    /// Worded for the command line, the option as its flag: `--max-steps: must be at least 1`,
    /// `--solver NAME: unknown solver; valid: ...`.
    pub fn flag_message(&self) -> String {
        match self {
            OverrideError::UnknownSolver(name) => format!(
                "--solver {name}: unknown solver; valid: {}",
                SolverKind::NAMES.join(", ")
            ),
            OverrideError::Invalid { option, message } => {
                format!("--{}: {message}", option.replace('_', "-"))
            }
        }
    }

    /// Worded for a keyword argument: `max_steps: must be at least 1`,
    /// `solver="NAME": unknown solver; valid: ...`.
    pub fn keyword_message(&self) -> String {
        match self {
            OverrideError::UnknownSolver(name) => format!(
                "solver={name:?}: unknown solver; valid: {}",
                SolverKind::NAMES.join(", ")
            ),
            OverrideError::Invalid { option, message } => format!("{option}: {message}"),
        }
    }
}

impl SimOptions {
    /// These options with `overrides` applied, checked as a whole ([`SimOptions::validate`]):
    /// an override may make another option invalid (`--solver rk4` without a `step`).
    pub fn with_overrides(
        &self,
        overrides: &OptionOverrides,
    ) -> std::result::Result<SimOptions, OverrideError> {
        let mut options = self.clone();
        if let Some(stop) = overrides.stop {
            options.stop = stop;
        }
        if let Some(name) = &overrides.solver {
            options.solver = SolverKind::parse(name)
                .ok_or_else(|| OverrideError::UnknownSolver(name.clone()))?;
        }
        if let Some(v) = overrides.rtol {
            options.rtol = v;
        }
        if let Some(v) = overrides.atol {
            options.atol = v;
        }
        if let Some(v) = overrides.step {
            options.step = Some(v);
        }
        if let Some(v) = overrides.output_step {
            options.output_step = Some(v);
        }
        if let Some(v) = overrides.max_rows {
            options.max_rows = v.max(1);
        }
        if let Some(v) = overrides.max_steps {
            options.max_steps = v.max(1);
        }
        options
            .validate()
            .map_err(|(option, message)| OverrideError::Invalid { option, message })?;
        Ok(options)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_are_applied_then_checked_as_a_whole() {
        let file = SimOptions::default();
        let faster = OptionOverrides {
            stop: Some(2.0),
            rtol: Some(1e-8),
            max_steps: Some(1000),
            ..Default::default()
        };
        let options = file.with_overrides(&faster).unwrap();
        assert_eq!((options.stop, options.rtol), (2.0, 1e-8));
        assert_eq!(options.max_steps, 1000);
        assert_eq!(options.atol, file.atol);

        // A budget of 0 counts as 1, and one step cannot cover [0, 2] at max_step 2/50.
        let one_step = OptionOverrides {
            max_steps: Some(0),
            ..faster.clone()
        };
        assert_eq!(
            file.with_overrides(&one_step).unwrap_err().flag_message(),
            "--max-step: max_step = 0.04 limits every step, so [0, 2] takes at least 50 steps, more than the step budget max_steps = 1; raise `max_steps` in `simulation:` (or --max-steps) if that many are meant"
        );

        // rk4 is fixed-step: the file gives no `step`, so the override alone is refused.
        let rk4 = OptionOverrides {
            solver: Some("rk4".into()),
            ..Default::default()
        };
        let e = file.with_overrides(&rk4).unwrap_err();
        assert_eq!(
            e.flag_message(),
            "--step: solver `rk4` is fixed-step: give `step`"
        );
        assert_eq!(
            e.keyword_message(),
            "step: solver `rk4` is fixed-step: give `step`"
        );

        let unknown = OptionOverrides {
            solver: Some("rk45".into()),
            ..Default::default()
        };
        let e = file.with_overrides(&unknown).unwrap_err();
        let valid = SolverKind::NAMES.join(", ");
        assert_eq!(
            e.flag_message(),
            format!("--solver rk45: unknown solver; valid: {valid}")
        );
        assert_eq!(
            e.keyword_message(),
            format!("solver=\"rk45\": unknown solver; valid: {valid}")
        );

        let bad = OptionOverrides {
            output_step: Some(-1.0),
            ..Default::default()
        };
        assert_eq!(
            file.with_overrides(&bad).unwrap_err().flag_message(),
            "--output-step: must be a positive finite number, got -1"
        );
    }
}
