//! `rate_limiter` and `backlash`: the Discontinuities blocks whose corners depend on how the
//! input moves, not only on where it is.
//!
//! Both read their input's time rate in [`Block::zero_crossings`] and [`Block::update_mode`]
//! (declared with [`Ports::with_rate_inputs`]: the engine appends `du/dt` after `u`) and their
//! own output just before a landing (kept in [`Block::step_accepted`], which the engine calls at
//! the end of every accepted step with the values from the left), so every corner is a located
//! event and a jump of the input leaves the right output.
//!
//! A jump of the input is told from a continuous input by `|u - y_left|` against
//! [`JUMP_TOLERANCE`] relative: below it the input counts as continuous (the output then
//! snaps onto the input's value at the landing, a difference of at most that much).

use blocksim_engine::block::{Block, LinearModel, Ports};
use blocksim_engine::registry::{BlockArgs, BlockType, BuildError, ParamDoc, ParamKind, Registry};

use crate::util::static_model;

/// Register `rate_limiter` and `backlash`, in listing order.
pub(crate) fn register(registry: &mut Registry) {
    for t in [&RATE_LIMITER, &BACKLASH] {
        registry.register(*t);
    }
}

/// Relative size below which a difference between the input at a landing and the output just
/// before it is rounding (the solver's and the location's), not a jump.
pub const JUMP_TOLERANCE: f64 = 1e-9;

fn jump_tolerance(a: f64, b: f64) -> f64 {
    JUMP_TOLERANCE * 1f64.max(a.abs()).max(b.abs())
}

/// The output just before the landing at `t`: what [`Block::step_accepted`] kept when it was
/// called at `t`, else (the start) the output of the current mode.
fn left_output(last: Option<(f64, f64)>, t: f64, current: f64) -> f64 {
    match last {
        Some((tl, y)) if tl == t => y,
        _ => current,
    }
}

/// The ports of both blocks: one input, whose rate they read (their corners), and the output
/// kept at every accepted step (the value before a jump); two corner functions.
fn rate_and_jump_ports() -> Ports {
    Ports::new(&["u"], &["y"])
        .with_zero_crossings(2)
        .with_rate_inputs(&[0])
        .with_step_accepted()
}

// ---------------------------------------------------------------------------------------------
// rate_limiter

pub(crate) static RATE_LIMITER: BlockType = BlockType {
    name: "rate_limiter",
    summary: "Rate limiter, continuous and exact: y follows u while falling <= du/dt <= rising, otherwise ramps at the limit (slope `rising` or `falling`) until it meets u; y(start) = u(start). Every corner is a located event (the input's slope crossing a limit, the ramp meeting the input) and a jump of u makes y ramp from its value before the jump. Unlike Simulink's continuous Rate Limiter, which limits (u(i) - y(i-1))/(t(i) - t(i-1)) per major step and so depends on the step size, this output is the exact limited signal. Linear model: 1 while tracking, 0 while ramping (the ramp is a signal of time).",
    inputs: "u",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "rising",
            kind: ParamKind::Number,
            default: Some("1"),
            doc: "Rising slew rate, > 0 and finite: the output's slope never exceeds it.",
        },
        ParamDoc {
            name: "falling",
            kind: ParamKind::Number,
            default: Some("-1"),
            doc: "Falling slew rate, < 0 and finite: the output's slope never goes below it.",
        },
    ],
    build: build_rate_limiter,
};

/// What the rate limiter's output is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RateMode {
    /// `y = u`.
    Tracking,
    /// `y = y0 + rate (t - t0)`, `rate` being `rising` or `falling`.
    Ramp {
        /// The slope.
        rate: f64,
        /// Where the ramp starts.
        t0: f64,
        /// Its value there.
        y0: f64,
    },
}

/// `y` with `falling <= dy/dt <= rising`. Zero crossings: tracking, `[du/dt - rising,
/// du/dt - falling]`; ramping, `[u - y, 0]`.
#[derive(Clone, Debug)]
pub struct RateLimiter {
    rising: f64,
    falling: f64,
    mode: RateMode,
    /// `(t, y)` at the end of the last accepted step.
    last: Option<(f64, f64)>,
}

impl RateLimiter {
    /// Checks `rising > 0`, `falling < 0`, both finite.
    pub fn new(rising: f64, falling: f64) -> Result<RateLimiter, BuildError> {
        if !(rising.is_finite() && rising > 0.0) {
            return Err(BuildError::param(
                "rising",
                format!("`rising` must be > 0 and finite (the largest slope of the output), got {rising}"),
            ));
        }
        if !(falling.is_finite() && falling < 0.0) {
            return Err(BuildError::param(
                "falling",
                format!("`falling` must be < 0 and finite (the most negative slope of the output), got {falling}"),
            ));
        }
        Ok(RateLimiter {
            rising,
            falling,
            mode: RateMode::Tracking,
            last: None,
        })
    }

    /// The current mode.
    pub fn mode(&self) -> RateMode {
        self.mode
    }

    fn value(&self, t: f64, u: f64) -> f64 {
        match self.mode {
            RateMode::Tracking => u,
            RateMode::Ramp { rate, t0, y0 } => y0 + rate * (t - t0),
        }
    }

    /// The mode from the input `u`, its rate `du` and the output just before, `y_left`.
    fn decide(&self, t: f64, u: f64, du: f64, y_left: f64) -> RateMode {
        let d = u - y_left;
        let tol = jump_tolerance(u, y_left);
        let ramp = |rate: f64, y0: f64| RateMode::Ramp { rate, t0: t, y0 };
        if d > tol {
            ramp(self.rising, y_left)
        } else if d < -tol {
            ramp(self.falling, y_left)
        } else if du > self.rising {
            ramp(self.rising, u)
        } else if du < self.falling {
            ramp(self.falling, u)
        } else {
            RateMode::Tracking
        }
    }
}

fn build_rate_limiter(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(RateLimiter::new(
        args.number_or("rising", 1.0)?,
        args.number_or("falling", -1.0)?,
    )?))
}

impl Block for RateLimiter {
    fn ports(&self) -> Ports {
        rate_and_jump_ports()
    }
    fn output(&self, t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) {
        y[0] = self.value(t, u[0]);
    }
    fn zero_crossings(&self, t: f64, _x: &[f64], u: &[f64], z: &mut [f64]) {
        match self.mode {
            RateMode::Tracking => {
                z[0] = u[1] - self.rising;
                z[1] = u[1] - self.falling;
            }
            RateMode::Ramp { .. } => {
                z[0] = u[0] - self.value(t, u[0]);
                z[1] = 0.0;
            }
        }
    }
    fn update_mode(&mut self, t: f64, _x: &mut [f64], u: &[f64]) -> bool {
        let y_left = left_output(self.last, t, self.value(t, u[0]));
        let next = self.decide(t, u[0], u[1], y_left);
        let same = match (self.mode, next) {
            (RateMode::Tracking, RateMode::Tracking) => true,
            // The same ramp, anchored earlier: it passes through y_left.
            (RateMode::Ramp { rate: a, .. }, RateMode::Ramp { rate: b, .. }) => a == b,
            _ => false,
        };
        if !same {
            self.mode = next;
        }
        !same
    }
    fn step_accepted(&mut self, t: f64, _x: &[f64], u: &[f64]) {
        self.last = Some((t, self.value(t, u[0])));
    }
    fn reset(&mut self) {
        self.mode = RateMode::Tracking;
        self.last = None;
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        Some(match self.mode {
            RateMode::Tracking => static_model(vec![1.0], Some("tracking")),
            RateMode::Ramp { rate, .. } if rate > 0.0 => {
                static_model(vec![0.0], Some("ramping at the rising limit"))
            }
            RateMode::Ramp { .. } => static_model(vec![0.0], Some("ramping at the falling limit")),
        })
    }
}

// ---------------------------------------------------------------------------------------------
// backlash

pub(crate) static BACKLASH: BlockType = BlockType {
    name: "backlash",
    summary: "Backlash, as Simulink's: a play of `width` centred on the output; disengaged the output holds, engaged (the input pushing on either end of the play) it is u - width/2 going up or u + width/2 going down. Corners are located events: engaging where u reaches an end of the play, disengaging where du/dt changes sign; a jump of u while engaged moves the output with it (or leaves it held inside the play). Linear model: 1 engaged, 0 disengaged.",
    inputs: "u",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "width",
            kind: ParamKind::Number,
            default: Some("1"),
            doc: "Width of the dead band (the play), >= 0 and finite (0: y = u).",
        },
        ParamDoc {
            name: "initial",
            kind: ParamKind::Number,
            default: Some("0"),
            doc: "The output at the start, finite (the centre of the play then; engaged at once when u(start) lies outside it).",
        },
    ],
    build: build_backlash,
};

/// Which side of the play the backlash is on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BacklashMode {
    /// The output holds `y`; the input engages at `up` (going up) or `down` (going down).
    Held {
        /// The held output.
        y: f64,
        /// Where the input engages going up (`y + width/2`).
        up: f64,
        /// Where it engages going down (`y - width/2`).
        down: f64,
    },
    /// `y = u - width/2`, the input rising.
    Up,
    /// `y = u + width/2`, the input falling.
    Down,
}

/// Simulink's Backlash. Zero crossings: held, `[u - up, u - down]`; engaged, `[du/dt, 0]`.
#[derive(Clone, Debug)]
pub struct Backlash {
    half: f64,
    initial: f64,
    mode: BacklashMode,
    /// `(t, y)` at the end of the last accepted step.
    last: Option<(f64, f64)>,
}

impl Backlash {
    /// Checks `width >= 0` and `initial`, both finite.
    pub fn new(width: f64, initial: f64) -> Result<Backlash, BuildError> {
        if !(width.is_finite() && width >= 0.0) {
            return Err(BuildError::param(
                "width",
                format!("`width` (the dead band) must be >= 0 and finite, got {width}"),
            ));
        }
        if !initial.is_finite() {
            return Err(BuildError::param(
                "initial",
                format!("`initial` must be finite, got {initial}"),
            ));
        }
        let half = 0.5 * width;
        Ok(Backlash {
            half,
            initial,
            mode: Self::held(initial, half),
            last: None,
        })
    }

    fn held(y: f64, half: f64) -> BacklashMode {
        BacklashMode::Held {
            y,
            up: y + half,
            down: y - half,
        }
    }

    /// The current mode.
    pub fn mode(&self) -> BacklashMode {
        self.mode
    }

    fn value(&self, u: f64) -> f64 {
        match self.mode {
            BacklashMode::Held { y, .. } => y,
            BacklashMode::Up => u - self.half,
            BacklashMode::Down => u + self.half,
        }
    }

    /// The mode from the input `u`, its rate `du` and the output just before, `y_left`.
    fn decide(&self, u: f64, du: f64, y_left: f64) -> BacklashMode {
        let up_gap = u - (y_left + self.half);
        let down_gap = u - (y_left - self.half);
        let tol = jump_tolerance(u, y_left);
        let at_up = up_gap.abs() <= tol;
        let at_down = down_gap.abs() <= tol;
        if up_gap > tol || (at_up && du > 0.0) {
            BacklashMode::Up
        } else if down_gap < -tol || (at_down && du < 0.0) {
            BacklashMode::Down
        } else {
            // Held; an end the input is on is put exactly at the input, so its function starts
            // at an exact zero and takes its sign from where the input goes.
            BacklashMode::Held {
                y: y_left,
                up: if at_up { u } else { y_left + self.half },
                down: if at_down { u } else { y_left - self.half },
            }
        }
    }
}

fn build_backlash(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Backlash::new(
        args.number_or("width", 1.0)?,
        args.number_or("initial", 0.0)?,
    )?))
}

impl Block for Backlash {
    fn ports(&self) -> Ports {
        rate_and_jump_ports()
    }
    fn output(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) {
        y[0] = self.value(u[0]);
    }
    fn zero_crossings(&self, _t: f64, _x: &[f64], u: &[f64], z: &mut [f64]) {
        match self.mode {
            BacklashMode::Held { up, down, .. } => {
                z[0] = u[0] - up;
                z[1] = u[0] - down;
            }
            BacklashMode::Up | BacklashMode::Down => {
                z[0] = u[1];
                z[1] = 0.0;
            }
        }
    }
    fn update_mode(&mut self, t: f64, _x: &mut [f64], u: &[f64]) -> bool {
        let y_left = left_output(self.last, t, self.value(u[0]));
        let next = self.decide(u[0], u[1], y_left);
        let same = match (self.mode, next) {
            // Still held at the same value: keep the ends it has.
            (BacklashMode::Held { y: a, .. }, BacklashMode::Held { y: b, .. }) => a == b,
            (a, b) => a == b,
        };
        if !same {
            self.mode = next;
        }
        !same
    }
    fn step_accepted(&mut self, t: f64, _x: &[f64], u: &[f64]) {
        self.last = Some((t, self.value(u[0])));
    }
    fn reset(&mut self) {
        self.mode = Self::held(self.initial, self.half);
        self.last = None;
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        Some(match self.mode {
            BacklashMode::Held { .. } => static_model(vec![0.0], Some("disengaged")),
            BacklashMode::Up => static_model(vec![1.0], Some("engaged, going up")),
            BacklashMode::Down => static_model(vec![1.0], Some("engaged, going down")),
        })
    }
}
