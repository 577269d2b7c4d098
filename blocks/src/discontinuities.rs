//! More discontinuities, with Simulink's semantics: `dead_zone`, `relay`, `quantizer`,
//! `coulomb_viscous_friction`.
//!
//! Each keeps a mode chosen in [`Block::update_mode`] and frozen within a step (which side of
//! the dead zone, relay on or off, which quantization level, the sign of the velocity); inside a
//! step the output is a smooth function of the input for that mode, and the zero-crossing
//! functions tell the engine when the mode is wrong, as for `saturation` ([`crate::nonlinear`]).
//!
//! # Exact ties
//!
//! When `update_mode` sees the input exactly on a corner (typical at the start, when every
//! signal is 0), the engine does not report a zero-crossing function *leaving* that exact zero
//! as a crossing. Each block then marks a *tie* and outputs the exact function of the input
//! (with the relay's hysteresis state as it is) until its next `update_mode`. Restricted to the
//! side the input leaves to, that is smooth; a jump happens at most once, right at the start of
//! the step, where the value is the one the exact function gives. Every other corner stays
//! watched by a zero-crossing function whose sign is known, so a later crossing is located and
//! ends the tie.

use blocksim_engine::block::{Block, LinearModel, Ports};
use blocksim_engine::registry::{BlockArgs, BlockType, BuildError, ParamDoc, ParamKind, Registry};

use crate::math::Sign;
use crate::util::{not_nan, positive, static_model};

/// Register the blocks of this module, in listing order.
pub(crate) fn register(registry: &mut Registry) {
    for t in [&DEAD_ZONE, &RELAY, &QUANTIZER, &COULOMB_VISCOUS_FRICTION] {
        registry.register(*t);
    }
}

/// A finite number (relay values, friction coefficients).
fn finite(args: &BlockArgs, name: &str, default: f64) -> Result<f64, BuildError> {
    args.finite_or(name, default)
}

// ---------------------------------------------------------------------------------------------
// dead_zone

pub(crate) static DEAD_ZONE: BlockType = BlockType {
    name: "dead_zone",
    summary: "Dead zone, as Simulink's: y = 0 for start <= u <= end, u - start below it, u - end above it (zero crossings at both ends).",
    inputs: "u",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "start",
            kind: ParamKind::Number,
            default: Some("-0.5"),
            doc: "Lower end of the dead zone (may be -inf: no lower part).",
        },
        ParamDoc {
            name: "end",
            kind: ParamKind::Number,
            default: Some("0.5"),
            doc: "Upper end of the dead zone, >= `start` (may be inf: no upper part).",
        },
    ],
    build: build_dead_zone,
};

/// Which part of the dead-zone characteristic the input is in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum DeadZoneMode {
    /// `u < start`: `y = u - start`.
    Below,
    /// `start <= u <= end`: `y = 0`.
    Inside,
    /// `u > end`: `y = u - end`.
    Above,
}

/// `dead_zone`; `z = [u - start, u - end]`.
#[derive(Clone, Debug)]
pub(crate) struct DeadZone {
    pub(crate) start: f64,
    pub(crate) end: f64,
    mode: DeadZoneMode,
    /// `u` was exactly on an end at the last event: output the exact characteristic.
    tie: bool,
}

impl DeadZone {
    /// Checks `start <= end`, neither NaN, `start < inf`, `end > -inf`.
    pub(crate) fn new(start: f64, end: f64) -> Result<DeadZone, BuildError> {
        if start == f64::INFINITY {
            return Err(BuildError::param(
                "start",
                "`start` must be a number below inf, got inf",
            ));
        }
        if end == f64::NEG_INFINITY {
            return Err(BuildError::param(
                "end",
                "`end` must be a number above -inf, got -inf",
            ));
        }
        if start > end {
            return Err(BuildError::param(
                "end",
                format!("`end` ({end}) must be >= `start` ({start})"),
            ));
        }
        Ok(DeadZone {
            start,
            end,
            mode: DeadZoneMode::Inside,
            tie: false,
        })
    }

    fn exact(&self, u: f64) -> f64 {
        if u < self.start {
            u - self.start
        } else if u > self.end {
            u - self.end
        } else {
            0.0
        }
    }
}

fn build_dead_zone(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    let start = if args.has("start") {
        not_nan(args, "start")?
    } else {
        -0.5
    };
    let end = if args.has("end") {
        not_nan(args, "end")?
    } else {
        0.5
    };
    Ok(Box::new(DeadZone::new(start, end)?))
}

impl Block for DeadZone {
    fn ports(&self) -> Ports {
        Ports::new(&["u"], &["y"]).with_zero_crossings(2)
    }
    fn output(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) {
        y[0] = if self.tie {
            self.exact(u[0])
        } else {
            match self.mode {
                DeadZoneMode::Below => u[0] - self.start,
                DeadZoneMode::Inside => 0.0,
                DeadZoneMode::Above => u[0] - self.end,
            }
        };
    }
    fn zero_crossings(&self, _t: f64, _x: &[f64], u: &[f64], z: &mut [f64]) {
        z[0] = u[0] - self.start;
        z[1] = u[0] - self.end;
    }
    fn update_mode(&mut self, _t: f64, _x: &mut [f64], u: &[f64]) -> bool {
        let m = if u[0] < self.start {
            DeadZoneMode::Below
        } else if u[0] > self.end {
            DeadZoneMode::Above
        } else {
            DeadZoneMode::Inside
        };
        let tie = u[0] == self.start || u[0] == self.end;
        let changed = m != self.mode || tie != self.tie;
        self.mode = m;
        self.tie = tie;
        changed
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        let (d, mode) = match self.mode {
            DeadZoneMode::Below => (1.0, "below the dead zone"),
            DeadZoneMode::Inside => (0.0, "inside the dead zone"),
            DeadZoneMode::Above => (1.0, "above the dead zone"),
        };
        Some(static_model(vec![d], Some(mode)))
    }
}

// ---------------------------------------------------------------------------------------------
// relay

pub(crate) static RELAY: BlockType = BlockType {
    name: "relay",
    summary: "Relay with hysteresis, as Simulink's: once on it stays on until u drops below `off_point`; once off it stays off until u exceeds `on_point` (both located as zero crossings).",
    inputs: "u",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "on_point",
            kind: ParamKind::Number,
            default: Some("2.220446049250313e-16"),
            doc: "The relay switches on when u > on_point; >= `off_point`. The default is Simulink's, eps = 2^-52.",
        },
        ParamDoc {
            name: "off_point",
            kind: ParamKind::Number,
            default: Some("2.220446049250313e-16"),
            doc: "The relay switches off when u < off_point. Equal points make a plain threshold.",
        },
        ParamDoc {
            name: "on_value",
            kind: ParamKind::Number,
            default: Some("1"),
            doc: "Output when on.",
        },
        ParamDoc {
            name: "off_value",
            kind: ParamKind::Number,
            default: Some("0"),
            doc: "Output when off. At the start the relay is on only if u > on_point (Simulink: an initial input between the points gives the off value).",
        },
    ],
    build: build_relay,
};

/// `relay`; one zero-crossing function, the point that would switch it: `z = u - on_point`
/// while off, `u - off_point` while on. (Watching both points always would cost an event
/// right after every switch, when the input turns back through the point it just crossed.)
/// In a tie the exact rule holds; the input can then only come back to the other state by
/// crossing the watched point again, whose sign is known by then, so nothing is missed.
#[derive(Clone, Debug)]
pub(crate) struct Relay {
    pub(crate) on_point: f64,
    pub(crate) off_point: f64,
    pub(crate) on_value: f64,
    pub(crate) off_value: f64,
    on: bool,
    /// The input was exactly on a switching point at the last event: apply the switching rule
    /// to the input itself until the next event.
    tie: bool,
}

impl Relay {
    /// Checks `on_point >= off_point`, all finite.
    pub(crate) fn new(
        on_point: f64,
        off_point: f64,
        on_value: f64,
        off_value: f64,
    ) -> Result<Relay, BuildError> {
        if on_point < off_point {
            return Err(BuildError::param(
                "on_point",
                format!("`on_point` ({on_point}) must be >= `off_point` ({off_point})"),
            ));
        }
        Ok(Relay {
            on_point,
            off_point,
            on_value,
            off_value,
            on: false,
            tie: false,
        })
    }

    /// The state after seeing `u` from state `on`.
    fn next(&self, on: bool, u: f64) -> bool {
        if on {
            u >= self.off_point
        } else {
            u > self.on_point
        }
    }
}

fn build_relay(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Relay::new(
        finite(args, "on_point", f64::EPSILON)?,
        finite(args, "off_point", f64::EPSILON)?,
        finite(args, "on_value", 1.0)?,
        finite(args, "off_value", 0.0)?,
    )?))
}

impl Block for Relay {
    fn ports(&self) -> Ports {
        Ports::new(&["u"], &["y"]).with_zero_crossings(1)
    }
    fn output(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) {
        let on = if self.tie {
            self.next(self.on, u[0])
        } else {
            self.on
        };
        y[0] = if on { self.on_value } else { self.off_value };
    }
    fn zero_crossings(&self, _t: f64, _x: &[f64], u: &[f64], z: &mut [f64]) {
        z[0] = u[0]
            - if self.on {
                self.off_point
            } else {
                self.on_point
            };
    }
    fn update_mode(&mut self, _t: f64, _x: &mut [f64], u: &[f64]) -> bool {
        let on = self.next(self.on, u[0]);
        // A tie only matters where the rule would switch on the other side of the point.
        let tie = (on && u[0] == self.off_point) || (!on && u[0] == self.on_point);
        let changed = on != self.on || tie != self.tie;
        self.on = on;
        self.tie = tie;
        changed
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        // Piecewise constant: zero slope in either state (Simulink linearizes it to 0 too).
        Some(static_model(
            vec![0.0],
            Some(if self.on { "on" } else { "off" }),
        ))
    }
}

// ---------------------------------------------------------------------------------------------
// quantizer

pub(crate) static QUANTIZER: BlockType = BlockType {
    name: "quantizer",
    summary: "Quantizer, as Simulink's: y = interval * round(u / interval), halves rounded away from zero (each level boundary a zero crossing).",
    inputs: "u",
    outputs: "y",
    params: &[ParamDoc {
        name: "interval",
        kind: ParamKind::Number,
        default: Some("0.5"),
        doc: "Quantization interval q, > 0 and finite. Levels k q; the boundary between k and k+1 is (k + 1/2) q.",
    }],
    build: build_quantizer,
};

/// `quantizer`. The mode is the level `k` (an integer held as f64, so any finite input has
/// one); `z` watches the boundaries `b(k-1)` and `b(k)` with `b(j) = (j + 1/2) q`, and in a tie
/// at `b(j)` the boundaries `b(j-1)`, `b(j)`, `b(j+1)`.
///
/// The level of `u` is decided against those same computed boundaries, not by `round(u/q)`
/// alone, so that the level chosen just past a located crossing always lies on the far side
/// of the boundary that was crossed (`round` of a quotient can disagree with `(k + 1/2) q`
/// by an ulp).
#[derive(Clone, Debug)]
pub(crate) struct Quantizer {
    pub(crate) interval: f64,
    level: f64,
    /// `Some(j)`: `u` was exactly on the boundary `b(j)` at the last event.
    tie: Option<f64>,
}

impl Quantizer {
    /// Checks `interval > 0`, finite.
    pub(crate) fn new(interval: f64) -> Result<Quantizer, BuildError> {
        positive("interval", interval)?;
        Ok(Quantizer {
            interval,
            level: 0.0,
            tie: None,
        })
    }

    fn boundary(&self, j: f64) -> f64 {
        (j + 0.5) * self.interval
    }

    /// Is `u` in level `k`? Halves go away from zero: level `k > 0` is `[b(k-1), b(k))`,
    /// `k < 0` is `(b(k-1), b(k)]`, `k = 0` is `(b(-1), b(0))`.
    fn in_level(&self, k: f64, u: f64) -> bool {
        let (lo, hi) = (self.boundary(k - 1.0), self.boundary(k));
        if k > 0.0 {
            lo <= u && u < hi
        } else if k < 0.0 {
            lo < u && u <= hi
        } else {
            lo < u && u < hi
        }
    }

    /// The level of `u` (finite).
    fn level_of(&self, u: f64) -> f64 {
        let mut k = (u / self.interval).round();
        // `round` of the quotient is right to within one level; settle on the boundaries.
        for _ in 0..4 {
            if self.in_level(k, u) {
                break;
            }
            if u >= self.boundary(k) {
                k += 1.0;
            } else {
                k -= 1.0;
            }
        }
        k
    }
}

fn build_quantizer(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Quantizer::new(args.number_or("interval", 0.5)?)?))
}

impl Block for Quantizer {
    fn ports(&self) -> Ports {
        Ports::new(&["u"], &["y"]).with_zero_crossings(3)
    }
    fn output(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) {
        let k = if self.tie.is_some() && u[0].is_finite() {
            self.level_of(u[0])
        } else {
            self.level
        };
        y[0] = k * self.interval;
    }
    fn zero_crossings(&self, _t: f64, _x: &[f64], u: &[f64], z: &mut [f64]) {
        match self.tie {
            Some(j) => {
                z[0] = u[0] - self.boundary(j - 1.0);
                z[1] = u[0] - self.boundary(j);
                z[2] = u[0] - self.boundary(j + 1.0);
            }
            None => {
                z[0] = u[0] - self.boundary(self.level - 1.0);
                z[1] = u[0] - self.boundary(self.level);
                z[2] = z[1];
            }
        }
    }
    fn update_mode(&mut self, _t: f64, _x: &mut [f64], u: &[f64]) -> bool {
        if !u[0].is_finite() {
            // The engine reports the non-finite signal; keep the mode.
            return false;
        }
        let k = self.level_of(u[0]);
        let tie = if u[0] == self.boundary(k) {
            Some(k)
        } else if u[0] == self.boundary(k - 1.0) {
            Some(k - 1.0)
        } else {
            None
        };
        let changed = k != self.level || tie != self.tie;
        self.level = k;
        self.tie = tie;
        changed
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        // A staircase: zero slope on every level.
        Some(static_model(vec![0.0], Some("on a level (zero slope)")))
    }
}

// ---------------------------------------------------------------------------------------------
// coulomb_viscous_friction

pub(crate) static COULOMB_VISCOUS_FRICTION: BlockType = BlockType {
    name: "coulomb_viscous_friction",
    summary: "Coulomb and viscous friction, as Simulink's: y = sign(u) (gain |u| + offset), so y(0) = 0 and a jump of 2 offset at u = 0 (a zero crossing).",
    inputs: "u",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "offset",
            kind: ParamKind::Number,
            default: Some("1"),
            doc: "Coulomb friction level (the jump on each side of u = 0), finite.",
        },
        ParamDoc {
            name: "gain",
            kind: ParamKind::Number,
            default: Some("1"),
            doc: "Viscous friction coefficient (slope), finite.",
        },
    ],
    build: build_coulomb_viscous_friction,
};

/// `coulomb_viscous_friction`; the mode is the sign of `u` (-1, 0, 1), `z = [u]`.
#[derive(Clone, Debug)]
pub(crate) struct CoulombViscousFriction {
    pub(crate) offset: f64,
    pub(crate) gain: f64,
    /// The mode is the sign block's: sign(u) chosen at events, exact while u sits on 0.
    sign: Sign,
}

impl CoulombViscousFriction {
    pub(crate) fn new(offset: f64, gain: f64) -> CoulombViscousFriction {
        CoulombViscousFriction {
            offset,
            gain,
            sign: Sign::default(),
        }
    }

    fn with_sign(&self, sign: f64, u: f64) -> f64 {
        self.gain * u + self.offset * sign
    }
}

fn build_coulomb_viscous_friction(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(CoulombViscousFriction::new(
        finite(args, "offset", 1.0)?,
        finite(args, "gain", 1.0)?,
    )))
}

impl Block for CoulombViscousFriction {
    fn ports(&self) -> Ports {
        Ports::new(&["u"], &["y"]).with_zero_crossings(1)
    }
    fn output(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        self.sign.output(t, x, u, y);
        y[0] = self.with_sign(y[0], u[0]);
    }
    fn zero_crossings(&self, t: f64, x: &[f64], u: &[f64], z: &mut [f64]) {
        self.sign.zero_crossings(t, x, u, z);
    }
    fn update_mode(&mut self, t: f64, x: &mut [f64], u: &[f64]) -> bool {
        self.sign.update_mode(t, x, u)
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        let mode = if self.sign.value() > 0.0 {
            "u > 0"
        } else if self.sign.value() < 0.0 {
            "u < 0"
        } else {
            "u = 0 (the viscous slope; the Coulomb jump has no slope)"
        };
        Some(static_model(vec![self.gain], Some(mode)))
    }
}
