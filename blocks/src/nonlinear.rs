//! Discontinuities: `saturation`, `saturation_dynamic`.
//!
//! Both keep a mode (lower limit, linear, upper limit) chosen in [`Block::update_mode`] and
//! frozen within a step: inside a step the output is the limit or the input of that mode, a
//! smooth function, and the zero-crossing functions tell the engine when the mode is wrong.
//!
//! When `update_mode` sees the input exactly on a limit (typical at the start: `u = 0` with
//! `lower: 0`), no mode is right on both sides and the engine does not report a zero-crossing
//! function leaving an exact zero as a crossing. The block then marks a *tie* and outputs the
//! exact clamp until its next `update_mode`: restricted to the side the input leaves to, that
//! is smooth, and it is right whichever way the input goes (see also [`crate::math`]).

use blocksim_engine::block::{Block, LinearModel, Ports};
use blocksim_engine::registry::{BlockArgs, BlockType, BuildError, ParamDoc, ParamKind, Registry};

use crate::util::{not_nan, ordered_limits, static_model};

/// Register the discontinuity blocks, in listing order.
pub(crate) fn register(registry: &mut Registry) {
    for t in [&SATURATION, &SATURATION_DYNAMIC] {
        registry.register(*t);
    }
}

/// The mode of a saturation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SatMode {
    /// Output the lower limit.
    Lower,
    /// Output the input.
    Linear,
    /// Output the upper limit.
    Upper,
}

impl SatMode {
    fn describe(self) -> &'static str {
        match self {
            SatMode::Lower => "at lower limit",
            SatMode::Linear => "linear",
            SatMode::Upper => "at upper limit",
        }
    }
}

// ---------------------------------------------------------------------------------------------
// saturation

pub(crate) static SATURATION: BlockType = BlockType {
    name: "saturation",
    summary: "Saturation: y = min(max(u, lower), upper) (zero crossings at both limits; mode frozen within a step).",
    inputs: "u",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "lower",
            kind: ParamKind::Number,
            default: None,
            doc: "Lower limit (may be -inf).",
        },
        ParamDoc {
            name: "upper",
            kind: ParamKind::Number,
            default: None,
            doc: "Upper limit, >= `lower` (may be inf).",
        },
    ],
    build: build_saturation,
};

/// Fixed-limit saturation; `z = [u - lower, u - upper]`.
#[derive(Clone, Debug)]
pub(crate) struct Saturation {
    pub(crate) lower: f64,
    pub(crate) upper: f64,
    mode: SatMode,
    /// `u` was exactly on a limit at the last event: output the exact clamp.
    tie: bool,
}

impl Saturation {
    /// Checks `lower <= upper` (equal allowed), neither NaN, `lower < inf`, `upper > -inf`.
    pub(crate) fn new(lower: f64, upper: f64) -> Result<Saturation, BuildError> {
        if lower.is_nan() || lower == f64::INFINITY {
            return Err(BuildError::param(
                "lower",
                format!("`lower` must be a number below inf, got {lower}"),
            ));
        }
        if upper.is_nan() || upper == f64::NEG_INFINITY {
            return Err(BuildError::param(
                "upper",
                format!("`upper` must be a number above -inf, got {upper}"),
            ));
        }
        ordered_limits(lower, upper)?;
        Ok(Saturation {
            lower,
            upper,
            mode: SatMode::Linear,
            tie: false,
        })
    }

    /// The current mode.
    #[cfg(test)]
    pub(crate) fn mode(&self) -> SatMode {
        self.mode
    }
}

fn build_saturation(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Saturation::new(
        not_nan(args, "lower")?,
        not_nan(args, "upper")?,
    )?))
}

impl Block for Saturation {
    fn ports(&self) -> Ports {
        Ports::new(&["u"], &["y"]).with_zero_crossings(2)
    }
    fn output(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) {
        y[0] = if self.tie {
            u[0].max(self.lower).min(self.upper)
        } else {
            match self.mode {
                SatMode::Lower => self.lower,
                SatMode::Linear => u[0],
                SatMode::Upper => self.upper,
            }
        };
    }
    fn zero_crossings(&self, _t: f64, _x: &[f64], u: &[f64], z: &mut [f64]) {
        z[0] = u[0] - self.lower;
        z[1] = u[0] - self.upper;
    }
    fn update_mode(&mut self, _t: f64, _x: &mut [f64], u: &[f64]) -> bool {
        let m = if u[0] > self.upper {
            SatMode::Upper
        } else if u[0] < self.lower {
            SatMode::Lower
        } else {
            SatMode::Linear
        };
        let tie = u[0] == self.lower || u[0] == self.upper;
        let changed = m != self.mode || tie != self.tie;
        self.mode = m;
        self.tie = tie;
        changed
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        let d = if self.mode == SatMode::Linear {
            1.0
        } else {
            0.0
        };
        Some(static_model(vec![d], Some(self.mode.describe())))
    }
    fn linear_model_key(&self) -> Option<u64> {
        Some(self.mode as u64)
    }
}

// ---------------------------------------------------------------------------------------------
// saturation_dynamic

pub(crate) static SATURATION_DYNAMIC: BlockType = BlockType {
    name: "saturation_dynamic",
    summary: "Saturation with limits from signals: y = min(max(u, lo), up); when lo > up the upper limit wins (y = up).",
    inputs: "up, u, lo (in this port order, as Simulink's Saturation Dynamic)",
    outputs: "y",
    params: &[],
    build: build_saturation_dynamic,
};

/// `y = min(max(u, lo), up)`, inputs in the order `up, u, lo`. Zero crossings
/// `z = [u - up, u - lo, up - lo]`: the third catches the limits crossing each other, which
/// switches the mode when `lo > up` (where the upper limit wins).
#[derive(Clone, Debug)]
pub(crate) struct SaturationDynamic {
    mode: SatMode,
    /// Two of `u`, `up`, `lo` were exactly equal at the last event: output the exact formula.
    tie: bool,
}

impl Default for SaturationDynamic {
    fn default() -> SaturationDynamic {
        SaturationDynamic {
            mode: SatMode::Linear,
            tie: false,
        }
    }
}

impl SaturationDynamic {
    /// The current mode.
    #[cfg(test)]
    pub(crate) fn mode(&self) -> SatMode {
        self.mode
    }
}

const UP: usize = 0;
const U: usize = 1;
const LO: usize = 2;

fn build_saturation_dynamic(_args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(SaturationDynamic::default()))
}

impl Block for SaturationDynamic {
    fn ports(&self) -> Ports {
        Ports::new(&["up", "u", "lo"], &["y"]).with_zero_crossings(3)
    }
    fn output(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) {
        y[0] = if self.tie {
            u[U].max(u[LO]).min(u[UP])
        } else {
            match self.mode {
                SatMode::Lower => u[LO],
                SatMode::Linear => u[U],
                SatMode::Upper => u[UP],
            }
        };
    }
    fn zero_crossings(&self, _t: f64, _x: &[f64], u: &[f64], z: &mut [f64]) {
        z[0] = u[U] - u[UP];
        z[1] = u[U] - u[LO];
        z[2] = u[UP] - u[LO];
    }
    fn update_mode(&mut self, _t: f64, _x: &mut [f64], u: &[f64]) -> bool {
        // The mode of min(max(u, lo), up), the upper limit winning when lo > up.
        let m = if u[U].max(u[LO]) > u[UP] {
            SatMode::Upper
        } else if u[U] < u[LO] {
            SatMode::Lower
        } else {
            SatMode::Linear
        };
        let tie = u[U] == u[UP] || u[U] == u[LO] || u[UP] == u[LO];
        let changed = m != self.mode || tie != self.tie;
        self.mode = m;
        self.tie = tie;
        changed
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        let mut d = vec![0.0; 3];
        d[match self.mode {
            SatMode::Upper => UP,
            SatMode::Linear => U,
            SatMode::Lower => LO,
        }] = 1.0;
        Some(static_model(d, Some(self.mode.describe())))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn out(b: &dyn Block, u: &[f64]) -> f64 {
        let mut y = [f64::NAN];
        b.output(0.0, &[], u, &mut y);
        y[0]
    }

    #[test]
    fn saturation_modes_and_crossings() {
        let mut s = Saturation::new(-1.0, 2.0).unwrap();
        for (u, mode, y) in [
            (0.5, SatMode::Linear, 0.5),
            (3.0, SatMode::Upper, 2.0),
            (-4.0, SatMode::Lower, -1.0),
            (2.0, SatMode::Linear, 2.0),
            (-1.0, SatMode::Linear, -1.0),
        ] {
            s.update_mode(0.0, &mut [], &[u]);
            assert_eq!(s.mode(), mode, "u = {u}");
            assert_eq!(out(&s, &[u]), y);
        }
        // Frozen in the linear mode, the output follows u past the limit; the crossing sign
        // tells the engine.
        s.update_mode(0.0, &mut [], &[1.0]);
        assert_eq!(out(&s, &[2.5]), 2.5);
        let mut z = [0.0; 2];
        s.zero_crossings(0.0, &[], &[1.0], &mut z);
        assert_eq!(z, [2.0, -1.0]);
        s.zero_crossings(0.0, &[], &[2.5], &mut z);
        assert_eq!(z, [3.5, 0.5]);
        assert!(s.update_mode(0.0, &mut [], &[2.0 + 1e-12]));
        assert_eq!(s.mode(), SatMode::Upper);
        let lm = s.linear_model(0.0, &[], &[]).unwrap();
        assert_eq!(
            (lm.d, lm.mode.as_deref()),
            (vec![0.0], Some("at upper limit"))
        );
        // Equal limits are allowed; inverted ones are not.
        assert!(Saturation::new(1.0, 1.0).is_ok());
        let e = Saturation::new(2.0, -1.0).unwrap_err();
        assert_eq!(e.param.as_deref(), Some("upper"));
        assert_eq!(e.message, "`upper` (-1) must be >= `lower` (2)");
        assert!(Saturation::new(f64::NEG_INFINITY, f64::INFINITY).is_ok());
        assert!(Saturation::new(f64::NAN, 1.0).is_err());
    }

    #[test]
    fn saturation_dynamic_modes() {
        let mut s = SaturationDynamic::default();
        assert_eq!(s.ports().inputs, vec!["up", "u", "lo"]);
        // [up, u, lo]
        for (u, mode, y) in [
            ([2.0, 0.5, -1.0], SatMode::Linear, 0.5),
            ([2.0, 3.0, -1.0], SatMode::Upper, 2.0),
            ([2.0, -3.0, -1.0], SatMode::Lower, -1.0),
            // lo > up: the upper limit wins whatever u is.
            ([0.0, -3.0, 1.0], SatMode::Upper, 0.0),
            ([0.0, 0.5, 1.0], SatMode::Upper, 0.0),
            ([0.0, 3.0, 1.0], SatMode::Upper, 0.0),
        ] {
            s.update_mode(0.0, &mut [], &u);
            assert_eq!(s.mode(), mode, "u = {u:?}");
            assert_eq!(out(&s, &u), y);
            assert_eq!(y, u[1].max(u[2]).min(u[0]));
        }
        let mut z = [0.0; 3];
        s.zero_crossings(0.0, &[], &[2.0, 0.5, -1.0], &mut z);
        assert_eq!(z, [-1.5, 1.5, 3.0]);
        let lm = s.linear_model(0.0, &[], &[]).unwrap();
        assert_eq!(lm.d, vec![1.0, 0.0, 0.0]);
    }
}
