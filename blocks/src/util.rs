//! Small helpers shared by the block families: port names, parameter checks, linear models.

use blocksim_engine::block::{LinearModel, Ports};
use blocksim_engine::registry::{BlockArgs, BuildError};

/// `prefix1 .. prefixN`.
pub(crate) fn numbered(prefix: &str, n: usize) -> Vec<String> {
    (1..=n).map(|i| format!("{prefix}{i}")).collect()
}

/// Ports with owned names; every input has direct feedthrough, no states, no zero crossings.
pub(crate) fn ports_owned(inputs: Vec<String>, outputs: Vec<String>) -> Ports {
    let n = inputs.len();
    Ports {
        inputs,
        outputs,
        feedthrough: vec![true; n],
        ..Ports::default()
    }
}

/// The linear model of a memoryless block: no states, `y = D u` (`d` is outputs x inputs).
pub(crate) fn static_model(d: Vec<f64>, mode: Option<&str>) -> LinearModel {
    LinearModel {
        a: Vec::new(),
        b: Vec::new(),
        c: Vec::new(),
        d,
        mode: mode.map(str::to_string),
        ..LinearModel::default()
    }
}

/// The linear model of a source (no states, no inputs): its output does not depend on any
/// state or input, so every matrix is empty. The linear analysis treats the output as an
/// exogenous signal.
pub(crate) fn source_model() -> LinearModel {
    static_model(Vec::new(), None)
}

/// A number that may be infinite but not NaN (saturation limits).
pub(crate) fn not_nan(args: &BlockArgs, name: &str) -> Result<f64, BuildError> {
    let v = args.number(name)?;
    if v.is_nan() {
        return Err(BuildError::param(
            name,
            format!("`{name}` must be a number (infinite allowed), got NaN"),
        ));
    }
    Ok(v)
}

/// A strictly positive, finite number (periods, sample times).
pub(crate) fn positive(name: &str, v: f64) -> Result<f64, BuildError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(BuildError::param(
            name,
            format!("`{name}` must be > 0 and finite, got {v}"),
        ))
    }
}

/// A non-negative, finite number (delays).
pub(crate) fn non_negative(name: &str, v: f64) -> Result<f64, BuildError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(BuildError::param(
            name,
            format!("`{name}` must be >= 0 and finite, got {v}"),
        ))
    }
}

/// An integer in `[min, max]`, written as a number.
pub(crate) fn integer(name: &str, v: f64, min: u64, max: u64) -> Result<u64, BuildError> {
    if v.is_finite() && v.fract() == 0.0 && v >= min as f64 && v <= max as f64 {
        Ok(v as u64)
    } else {
        Err(BuildError::param(
            name,
            format!("`{name}` must be an integer from {min} to {max}, got {v}"),
        ))
    }
}

/// `lower <= upper`, with the message the saturation-like blocks share.
pub(crate) fn ordered_limits(lower: f64, upper: f64) -> Result<(), BuildError> {
    if lower <= upper {
        Ok(())
    } else {
        Err(BuildError::param(
            "upper",
            format!("`upper` ({upper}) must be >= `lower` ({lower})"),
        ))
    }
}

/// -1, 0 or 1 (`f64::signum` gives 1 for +0): the mode of every block with a corner at u = 0.
pub(crate) fn signum0(u: f64) -> f64 {
    if u > 0.0 {
        1.0
    } else if u < 0.0 {
        -1.0
    } else {
        0.0
    }
}
