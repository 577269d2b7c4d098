//! Sources: blocks with no inputs (`constant`, `step`, `ramp`, `sine`, `pulse`, `clock`,
//! `uniform_noise`, `gaussian_noise`, `chirp`).
//!
//! # Switching times are landings, not comparisons
//!
//! The engine lands exactly on breakpoints; at a breakpoint it evaluates the left-side value for
//! the step that ends there and the right-side value for the step that starts there, switching
//! the block in between. A source with a switching time therefore never decides its branch by
//! comparing `t` with the switching time inside [`Block::output`] (at `t == time` that
//! comparison would give the right-side value at the end of the step that ends there, and the
//! result would hinge on the last bit of `t`). It keeps a *mode* (`switched`, `started`, `on`)
//! that only [`Block::take_breakpoint`] changes, from the switching time the engine queued
//! (one of the times [`Block::next_breakpoint`] returned, or the start), never from the landing
//! time: a landing serves every cause within the loop's "same time", so a step at 0.8 may be
//! served by the landing at 0.7999999999999999 that a delayed image asked for, and a test
//! `t >= 0.8` there would lose the switch. The same formula produces the times and decides the
//! mode, so `take_breakpoint(t_b)` sees exactly the `t_b` it declared.

use blocksim_engine::block::{Block, LinearModel, Ports, SampleTime};
use blocksim_engine::registry::{BlockArgs, BlockType, BuildError, ParamDoc, ParamKind, Registry};

use crate::util::{integer, non_negative, positive, source_model};

/// Register the sources, in listing order.
pub(crate) fn register(registry: &mut Registry) {
    for t in [
        &CONSTANT,
        &STEP,
        &RAMP,
        &SINE,
        &PULSE,
        &CLOCK,
        &UNIFORM_NOISE,
        &GAUSSIAN_NOISE,
        &CHIRP,
    ] {
        registry.register(*t);
    }
}

fn source_ports() -> Ports {
    Ports::new(&[], &["y"])
}

// ---------------------------------------------------------------------------------------------
// constant

pub(crate) static CONSTANT: BlockType = BlockType {
    name: "constant",
    summary: "Constant output: y = value.",
    inputs: "none",
    outputs: "y",
    params: &[ParamDoc {
        name: "value",
        kind: ParamKind::Number,
        default: None,
        doc: "The output value (finite).",
    }],
    build: build_constant,
};

/// `y = value`.
#[derive(Clone, Debug)]
pub(crate) struct Constant {
    pub(crate) value: f64,
}

fn build_constant(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Constant {
        value: args.finite("value")?,
    }))
}

impl Block for Constant {
    fn ports(&self) -> Ports {
        source_ports()
    }
    fn output(&self, _t: f64, _x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = self.value;
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        Some(source_model())
    }
}

// ---------------------------------------------------------------------------------------------
// step

pub(crate) static STEP: BlockType = BlockType {
    name: "step",
    summary: "Step: y = initial for t < time, final for t >= time (breakpoint at `time`).",
    inputs: "none",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "time",
            kind: ParamKind::Number,
            default: Some("1"),
            doc: "Switching time (finite).",
        },
        ParamDoc {
            name: "initial",
            kind: ParamKind::Number,
            default: Some("0"),
            doc: "Output before the switching time.",
        },
        ParamDoc {
            name: "final",
            kind: ParamKind::Number,
            default: Some("1"),
            doc: "Output from the switching time on.",
        },
    ],
    build: build_step,
};

/// The switching rule of the sources that switch once at `time`: from the queued time `at` on,
/// the mode is `at >= time`. Returns whether it changed.
fn switch_at(mode: &mut bool, at: f64, time: f64) -> bool {
    let on = at >= time;
    std::mem::replace(mode, on) != on
}

/// The one switching time `time`, if it comes after `after`.
fn once_after(time: f64, after: f64) -> Option<f64> {
    (time > after).then_some(time)
}

/// A step at `time`. The mode `switched` is set by `take_breakpoint` only.
#[derive(Clone, Debug)]
pub(crate) struct Step {
    pub(crate) time: f64,
    pub(crate) initial: f64,
    pub(crate) final_value: f64,
    switched: bool,
}

impl Step {
    pub(crate) fn new(time: f64, initial: f64, final_value: f64) -> Step {
        Step {
            time,
            initial,
            final_value,
            switched: false,
        }
    }
    /// The current mode: has the step happened?
    #[cfg(test)]
    pub(crate) fn switched(&self) -> bool {
        self.switched
    }
}

fn build_step(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Step::new(
        args.finite_or("time", 1.0)?,
        args.finite_or("initial", 0.0)?,
        args.finite_or("final", 1.0)?,
    )))
}

impl Block for Step {
    fn ports(&self) -> Ports {
        source_ports()
    }
    fn output(&self, _t: f64, _x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = if self.switched {
            self.final_value
        } else {
            self.initial
        };
    }
    fn take_breakpoint(&mut self, at: f64) -> bool {
        switch_at(&mut self.switched, at, self.time)
    }
    fn next_breakpoint(&self, after: f64) -> Option<f64> {
        once_after(self.time, after)
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        Some(source_model())
    }
}

// ---------------------------------------------------------------------------------------------
// ramp

pub(crate) static RAMP: BlockType = BlockType {
    name: "ramp",
    summary: "Ramp: y = initial for t < start, initial + slope (t - start) after (breakpoint at `start`).",
    inputs: "none",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "slope",
            kind: ParamKind::Number,
            default: Some("1"),
            doc: "Slope after the start time.",
        },
        ParamDoc {
            name: "start",
            kind: ParamKind::Number,
            default: Some("0"),
            doc: "Time the ramp starts (finite).",
        },
        ParamDoc {
            name: "initial",
            kind: ParamKind::Number,
            default: Some("0"),
            doc: "Output before the start time, and the ramp's starting value.",
        },
    ],
    build: build_ramp,
};

/// A ramp from `start`. The mode `started` is set by `take_breakpoint` only.
#[derive(Clone, Debug)]
pub(crate) struct Ramp {
    pub(crate) slope: f64,
    pub(crate) start: f64,
    pub(crate) initial: f64,
    started: bool,
}

impl Ramp {
    pub(crate) fn new(slope: f64, start: f64, initial: f64) -> Ramp {
        Ramp {
            slope,
            start,
            initial,
            started: false,
        }
    }
}

fn build_ramp(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Ramp::new(
        args.finite_or("slope", 1.0)?,
        args.finite_or("start", 0.0)?,
        args.finite_or("initial", 0.0)?,
    )))
}

impl Block for Ramp {
    fn ports(&self) -> Ports {
        source_ports()
    }
    fn output(&self, t: f64, _x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = if self.started {
            self.initial + self.slope * (t - self.start)
        } else {
            self.initial
        };
    }
    fn take_breakpoint(&mut self, at: f64) -> bool {
        switch_at(&mut self.started, at, self.start)
    }
    fn next_breakpoint(&self, after: f64) -> Option<f64> {
        once_after(self.start, after)
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        Some(source_model())
    }
}

// ---------------------------------------------------------------------------------------------
// sine

pub(crate) static SINE: BlockType = BlockType {
    name: "sine",
    summary: "Sine wave: y = bias + amplitude sin(frequency t + phase).",
    inputs: "none",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "amplitude",
            kind: ParamKind::Number,
            default: Some("1"),
            doc: "Amplitude.",
        },
        ParamDoc {
            name: "frequency",
            kind: ParamKind::Number,
            default: Some("1"),
            doc: "Angular frequency in rad/s.",
        },
        ParamDoc {
            name: "phase",
            kind: ParamKind::Number,
            default: Some("0"),
            doc: "Phase in rad.",
        },
        ParamDoc {
            name: "bias",
            kind: ParamKind::Number,
            default: Some("0"),
            doc: "Offset added to the wave.",
        },
    ],
    build: build_sine,
};

/// `y = bias + amplitude sin(frequency t + phase)`.
#[derive(Clone, Debug)]
pub(crate) struct Sine {
    pub(crate) amplitude: f64,
    pub(crate) frequency: f64,
    pub(crate) phase: f64,
    pub(crate) bias: f64,
}

fn build_sine(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Sine {
        amplitude: args.finite_or("amplitude", 1.0)?,
        frequency: args.finite_or("frequency", 1.0)?,
        phase: args.finite_or("phase", 0.0)?,
        bias: args.finite_or("bias", 0.0)?,
    }))
}

impl Block for Sine {
    fn ports(&self) -> Ports {
        source_ports()
    }
    fn output(&self, t: f64, _x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = self.bias + self.amplitude * (self.frequency * t + self.phase).sin();
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        Some(source_model())
    }
}

// ---------------------------------------------------------------------------------------------
// pulse

pub(crate) static PULSE: BlockType = BlockType {
    name: "pulse",
    summary: "Pulse train: y = amplitude on [delay + k period, delay + (k + width) period), k = 0, 1, ..., else 0 (breakpoint at every edge).",
    inputs: "none",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "amplitude",
            kind: ParamKind::Number,
            default: Some("1"),
            doc: "Output while the pulse is on (0 while off).",
        },
        ParamDoc {
            name: "period",
            kind: ParamKind::Number,
            default: None,
            doc: "Period, > 0.",
        },
        ParamDoc {
            name: "width",
            kind: ParamKind::Number,
            default: Some("0.5"),
            doc: "Pulse width as a fraction of the period, strictly between 0 and 1.",
        },
        ParamDoc {
            name: "delay",
            kind: ParamKind::Number,
            default: Some("0"),
            doc: "Phase delay: time of the first rising edge, >= 0 (output 0 before it).",
        },
    ],
    build: build_pulse,
};

/// A pulse train; the mode `on` is set by `take_breakpoint` only.
#[derive(Clone, Debug)]
pub(crate) struct Pulse {
    pub(crate) amplitude: f64,
    pub(crate) period: f64,
    pub(crate) width: f64,
    pub(crate) delay: f64,
    on: bool,
}

impl Pulse {
    /// Checks `period > 0`, `0 < width < 1`, `delay >= 0`.
    pub(crate) fn new(
        amplitude: f64,
        period: f64,
        width: f64,
        delay: f64,
    ) -> Result<Pulse, BuildError> {
        positive("period", period)?;
        if !(width > 0.0 && width < 1.0) {
            return Err(BuildError::param(
                "width",
                format!("`width` is a fraction of the period and must be strictly between 0 and 1, got {width}"),
            ));
        }
        non_negative("delay", delay)?;
        Ok(Pulse {
            amplitude,
            period,
            width,
            delay,
            on: false,
        })
    }

    /// The rising edge of pulse `k`.
    fn rise(&self, k: f64) -> f64 {
        self.delay + k * self.period
    }

    /// The falling edge of pulse `k`.
    fn fall(&self, k: f64) -> f64 {
        self.delay + k * self.period + self.width * self.period
    }

    /// Is the pulse on at `t`? Uses the same edge formulas as [`Block::next_breakpoint`], so at
    /// an edge it gives the right-side value exactly.
    pub(crate) fn is_on_at(&self, t: f64) -> bool {
        if t < self.delay {
            return false;
        }
        let mut k = ((t - self.delay) / self.period).floor();
        // Correct the rounding of the division: want rise(k) <= t < rise(k + 1).
        if self.rise(k + 1.0) <= t {
            k += 1.0;
        } else if self.rise(k) > t {
            k -= 1.0;
        }
        t < self.fall(k)
    }

    /// The current mode.
    #[cfg(test)]
    pub(crate) fn on(&self) -> bool {
        self.on
    }
}

fn build_pulse(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Pulse::new(
        args.finite_or("amplitude", 1.0)?,
        args.number("period")?,
        args.number_or("width", 0.5)?,
        args.number_or("delay", 0.0)?,
    )?))
}

impl Block for Pulse {
    fn ports(&self) -> Ports {
        source_ports()
    }
    fn output(&self, _t: f64, _x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = if self.on { self.amplitude } else { 0.0 };
    }
    fn take_breakpoint(&mut self, at: f64) -> bool {
        let on = self.is_on_at(at);
        std::mem::replace(&mut self.on, on) != on
    }
    fn next_breakpoint(&self, after: f64) -> Option<f64> {
        if after.is_nan() {
            return None;
        }
        // The pulse whose rise is the last at or before `after` (0 before the first rise),
        // correcting the rounding of the division as `is_on_at` does.
        let mut k = ((after - self.delay) / self.period).floor().max(0.0);
        if k > 0.0 && self.rise(k) > after {
            k -= 1.0;
        }
        if self.rise(k + 1.0) <= after {
            k += 1.0;
        }
        // Past 2^53 pulses the edges cannot be told apart: the engine reports a next time that
        // does not come after `after`.
        [self.rise(k), self.fall(k)]
            .into_iter()
            .find(|&edge| edge > after)
            .or(Some(self.rise(k + 1.0)))
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        Some(source_model())
    }
}

// ---------------------------------------------------------------------------------------------
// clock

pub(crate) static CLOCK: BlockType = BlockType {
    name: "clock",
    summary: "Simulation time: y = t.",
    inputs: "none",
    outputs: "y",
    params: &[],
    build: build_clock,
};

/// `y = t`.
#[derive(Clone, Debug, Default)]
pub(crate) struct Clock;

fn build_clock(_args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Clock))
}

impl Block for Clock {
    fn ports(&self) -> Ports {
        source_ports()
    }
    fn output(&self, t: f64, _x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = t;
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        Some(source_model())
    }
}

// ---------------------------------------------------------------------------------------------
// uniform_noise

pub(crate) static UNIFORM_NOISE: BlockType = BlockType {
    name: "uniform_noise",
    summary: "Uniform random numbers in [min, max), a new one at every sample hit, held in between (deterministic SplitMix64 from `seed`).",
    inputs: "none",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "min",
            kind: ParamKind::Number,
            default: Some("-1"),
            doc: "Lower bound of the values.",
        },
        ParamDoc {
            name: "max",
            kind: ParamKind::Number,
            default: Some("1"),
            doc: "Upper bound of the values (exclusive), >= `min`.",
        },
        ParamDoc {
            name: "seed",
            kind: ParamKind::Number,
            default: Some("0"),
            doc: "Seed, an integer from 0 to 2^53: the same seed gives the same sequence on every platform.",
        },
        ParamDoc {
            name: "sample_time",
            kind: ParamKind::Number,
            default: None,
            doc: "Time between draws, > 0; draws at start + k sample_time.",
        },
    ],
    build: build_uniform_noise,
};

/// SplitMix64 (Steele, Lea & Flood 2014; the reference generator of Vigna's xoshiro family).
/// Hand-written on purpose: the sequence for a seed is fixed by these few lines, identical on
/// every platform and unaffected by any crate's version.
#[derive(Clone, Debug)]
pub(crate) struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    pub(crate) fn new(seed: u64) -> SplitMix64 {
        SplitMix64 { state: seed }
    }

    pub(crate) fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`, from the top 53 bits.
    pub(crate) fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// Held uniform noise. The value before the first sample hit is already a draw (made at
/// construction); each hit draws the next one.
#[derive(Clone, Debug)]
pub(crate) struct UniformNoise {
    pub(crate) min: f64,
    pub(crate) max: f64,
    pub(crate) sample_time: f64,
    seed: u64,
    rng: SplitMix64,
    value: f64,
}

impl UniformNoise {
    /// Checks `min <= max` and `sample_time > 0`.
    pub(crate) fn new(
        min: f64,
        max: f64,
        seed: u64,
        sample_time: f64,
    ) -> Result<UniformNoise, BuildError> {
        if min.is_nan() || max.is_nan() || min > max {
            return Err(BuildError::param(
                "max",
                format!("`max` ({max}) must be >= `min` ({min})"),
            ));
        }
        positive("sample_time", sample_time)?;
        let mut noise = UniformNoise {
            min,
            max,
            sample_time,
            seed,
            rng: SplitMix64::new(seed),
            value: 0.0,
        };
        noise.reset();
        Ok(noise)
    }

    fn draw(&mut self) -> f64 {
        let v = self.min + (self.max - self.min) * self.rng.next_f64();
        // Rounding of the affine map could reach `max` for a very narrow range; keep [min, max].
        v.clamp(self.min, self.max)
    }

    /// The value held now.
    #[cfg(test)]
    pub(crate) fn value(&self) -> f64 {
        self.value
    }
}

fn build_uniform_noise(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    let seed = integer("seed", args.number_or("seed", 0.0)?, 0, 1u64 << 53)?;
    Ok(Box::new(UniformNoise::new(
        args.finite_or("min", -1.0)?,
        args.finite_or("max", 1.0)?,
        seed,
        args.number("sample_time")?,
    )?))
}

impl Block for UniformNoise {
    fn ports(&self) -> Ports {
        source_ports()
    }
    fn output(&self, _t: f64, _x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = self.value;
    }
    fn sample_time(&self) -> Option<SampleTime> {
        Some(SampleTime {
            period: self.sample_time,
            offset: 0.0,
        })
    }
    /// The sequence starts again from the seed: a second run draws the same numbers.
    fn reset(&mut self) {
        self.rng = SplitMix64::new(self.seed);
        self.value = self.draw();
    }
    fn update_discrete(
        &mut self,
        _t: f64,
        _x: &[f64],
        _u: &[f64],
    ) -> Result<(), blocksim_engine::block::BlockError> {
        self.value = self.draw();
        Ok(())
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        Some(source_model())
    }
}

// ---------------------------------------------------------------------------------------------
// chirp

pub(crate) static CHIRP: BlockType = BlockType {
    name: "chirp",
    summary: "Linear chirp, as Simulink's Chirp Signal (with an amplitude): y = amplitude sin(2π (f0 t + (f1 - f0) t² / (2 t1))), the frequency f0 at t = 0 and f1 at t = t1 (simulation time), changing at the same rate after t1.",
    inputs: "none",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "amplitude",
            kind: ParamKind::Number,
            default: Some("1"),
            doc: "Amplitude, finite.",
        },
        ParamDoc {
            name: "f0",
            kind: ParamKind::Number,
            default: Some("0.1"),
            doc: "Frequency at t = 0, in Hz, finite (Simulink's default).",
        },
        ParamDoc {
            name: "f1",
            kind: ParamKind::Number,
            default: Some("1"),
            doc: "Frequency at t = t1, in Hz, finite.",
        },
        ParamDoc {
            name: "t1",
            kind: ParamKind::Number,
            default: Some("100"),
            doc: "Target time, > 0 and finite.",
        },
    ],
    build: build_chirp,
};

/// `chirp`: phase `2π (f0 t + (f1 - f0) t² / (2 t1))`, so the instantaneous frequency
/// (phase rate / 2π) is `f0 + (f1 - f0) t / t1`.
#[derive(Clone, Debug)]
pub(crate) struct Chirp {
    pub(crate) amplitude: f64,
    pub(crate) f0: f64,
    pub(crate) f1: f64,
    pub(crate) t1: f64,
}

impl Chirp {}

fn build_chirp(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Chirp {
        amplitude: args.finite_or("amplitude", 1.0)?,
        f0: args.finite_or("f0", 0.1)?,
        f1: args.finite_or("f1", 1.0)?,
        t1: positive("t1", args.number_or("t1", 100.0)?)?,
    }))
}

impl Block for Chirp {
    fn ports(&self) -> Ports {
        source_ports()
    }
    fn output(&self, t: f64, _x: &[f64], _u: &[f64], y: &mut [f64]) {
        let cycles = self.f0 * t + (self.f1 - self.f0) * t * t / (2.0 * self.t1);
        y[0] = self.amplitude * (2.0 * std::f64::consts::PI * cycles).sin();
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        Some(source_model())
    }
}

// ---------------------------------------------------------------------------------------------
// gaussian_noise

pub(crate) static GAUSSIAN_NOISE: BlockType = BlockType {
    name: "gaussian_noise",
    summary: "Normally distributed random numbers, as Simulink's Random Number: a new one at every sample hit, held in between (deterministic: SplitMix64 and the polar method with a hand-written logarithm, the same sequence on every platform).",
    inputs: "none",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "mean",
            kind: ParamKind::Number,
            default: Some("0"),
            doc: "Mean, finite.",
        },
        ParamDoc {
            name: "variance",
            kind: ParamKind::Number,
            default: Some("1"),
            doc: "Variance, >= 0 and finite (the standard deviation is its square root).",
        },
        ParamDoc {
            name: "seed",
            kind: ParamKind::Number,
            default: Some("0"),
            doc: "Seed, an integer from 0 to 2^53: the same seed gives the same sequence on every platform (not Simulink's sequence for that seed).",
        },
        ParamDoc {
            name: "sample_time",
            kind: ParamKind::Number,
            default: None,
            doc: "Time between draws, > 0; draws at start + k sample_time, as uniform_noise.",
        },
    ],
    build: build_gaussian_noise,
};

/// Natural logarithm of a positive, finite, normal `x`, from IEEE basic operations only
/// (no platform `libm`), so that the noise sequence is bit-identical everywhere:
/// `x = m 2^k` with `m` in `[√½, √2)`, `ln x = k ln 2 + 2 atanh(s)`, `s = (m - 1)/(m + 1)`,
/// `|s| < 0.1716`, and the odd series of atanh to `s^23` (the next term is below 1e-19 of
/// the sum). `ln 2` is split in two so `k ln 2` carries no rounding of its own.
pub fn portable_ln(x: f64) -> f64 {
    // fdlibm's split: LN2_HI has 32 trailing zero bits, so k * LN2_HI is exact for |k| < 2^11.
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    let bits = x.to_bits();
    let mut k = ((bits >> 52) & 0x7ff) as i64 - 1023;
    let mut m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    if m > std::f64::consts::SQRT_2 {
        m *= 0.5;
        k += 1;
    }
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    // Horner on 1 + s²/3 + s⁴/5 + ... + s²²/23.
    let mut series = 1.0 / 23.0;
    for odd in (1..=21).rev().step_by(2) {
        series = series * s2 + 1.0 / odd as f64;
    }
    let kf = k as f64;
    kf * LN2_HI + (2.0 * s * series + kf * LN2_LO)
}

/// Held Gaussian noise. Draws come in pairs from Marsaglia's polar method: `u, v` uniform in
/// `(-1, 1)` from SplitMix64 until `0 < s = u² + v² < 1`, then `u √(-2 ln s / s)` and
/// `v √(-2 ln s / s)` are independent standard normals (square root is exactly rounded in
/// IEEE arithmetic; the logarithm is [`portable_ln`]). As in `uniform_noise`, the value before
/// the first sample hit is already a draw.
#[derive(Clone, Debug)]
pub struct GaussianNoise {
    pub(crate) mean: f64,
    pub(crate) variance: f64,
    pub(crate) sample_time: f64,
    seed: u64,
    rng: SplitMix64,
    /// The second normal of the last pair, not used yet.
    spare: Option<f64>,
    value: f64,
}

impl GaussianNoise {
    /// Checks `variance >= 0` and `sample_time > 0`.
    pub fn new(
        mean: f64,
        variance: f64,
        seed: u64,
        sample_time: f64,
    ) -> Result<GaussianNoise, BuildError> {
        non_negative("variance", variance)?;
        positive("sample_time", sample_time)?;
        let mut noise = GaussianNoise {
            mean,
            variance,
            sample_time,
            seed,
            rng: SplitMix64::new(seed),
            spare: None,
            value: 0.0,
        };
        noise.value = noise.draw();
        Ok(noise)
    }

    /// The next standard normal.
    pub(crate) fn standard_normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        loop {
            let u = 2.0 * self.rng.next_f64() - 1.0;
            let v = 2.0 * self.rng.next_f64() - 1.0;
            let s = u * u + v * v;
            if s > 0.0 && s < 1.0 {
                let f = (-2.0 * portable_ln(s) / s).sqrt();
                self.spare = Some(v * f);
                return u * f;
            }
        }
    }

    fn draw(&mut self) -> f64 {
        self.mean + self.variance.sqrt() * self.standard_normal()
    }

    /// The value held now.
    pub fn value(&self) -> f64 {
        self.value
    }
}

fn build_gaussian_noise(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    let seed = integer("seed", args.number_or("seed", 0.0)?, 0, 1u64 << 53)?;
    Ok(Box::new(GaussianNoise::new(
        args.finite_or("mean", 0.0)?,
        args.number_or("variance", 1.0)?,
        seed,
        args.number("sample_time")?,
    )?))
}

impl Block for GaussianNoise {
    fn ports(&self) -> Ports {
        source_ports()
    }
    fn output(&self, _t: f64, _x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = self.value;
    }
    fn sample_time(&self) -> Option<SampleTime> {
        Some(SampleTime {
            period: self.sample_time,
            offset: 0.0,
        })
    }
    /// The sequence starts again from the seed (the spare normal dropped with it): a second
    /// run draws the same numbers.
    fn reset(&mut self) {
        self.rng = SplitMix64::new(self.seed);
        self.spare = None;
        self.value = self.draw();
    }
    fn update_discrete(
        &mut self,
        _t: f64,
        _x: &[f64],
        _u: &[f64],
    ) -> Result<(), blocksim_engine::block::BlockError> {
        self.value = self.draw();
        Ok(())
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        Some(source_model())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn out(b: &dyn Block, t: f64) -> f64 {
        let mut y = [f64::NAN];
        b.output(t, &[], &[], &mut y);
        y[0]
    }

    #[test]
    fn step_uses_mode_not_time_comparison() {
        let mut s = Step::new(2.0, -1.0, 3.0);
        assert!(!s.take_breakpoint(0.0));
        assert_eq!(out(&s, 1.0), -1.0);
        // End of the step that ends at the breakpoint: still the left value.
        assert_eq!(out(&s, 2.0), -1.0);
        assert_eq!(s.next_breakpoint(0.0), Some(2.0));
        assert!(s.take_breakpoint(2.0));
        assert!(s.switched());
        assert_eq!(out(&s, 2.0), 3.0);
        assert_eq!(out(&s, 5.0), 3.0);
        assert_eq!(s.next_breakpoint(2.0), None);
        // A landing a few ulps early has no say: the mode follows the queued time only, and
        // update_mode (every landing's mode sweep) leaves it alone.
        assert!(!s.update_mode(2.0f64.next_down(), &mut [], &[]));
        assert!(s.switched());
        // A step before the start is switched from the start on.
        let mut early = Step::new(-1.0, 0.0, 1.0);
        assert!(early.take_breakpoint(0.0));
        assert_eq!(early.next_breakpoint(0.0), None);
    }

    #[test]
    fn ramp_values() {
        let mut r = Ramp::new(2.0, 1.0, 0.5);
        r.take_breakpoint(0.0);
        assert_eq!(out(&r, 0.7), 0.5);
        assert_eq!(r.next_breakpoint(0.0), Some(1.0));
        r.take_breakpoint(1.0);
        assert_eq!(out(&r, 1.0), 0.5);
        assert_eq!(out(&r, 3.0), 0.5 + 2.0 * 2.0);
    }

    #[test]
    fn sine_closed_form() {
        let s = Sine {
            amplitude: 2.0,
            frequency: 3.0,
            phase: 0.5,
            bias: 1.0,
        };
        let t = 0.3_f64;
        assert!((out(&s, t) - (1.0 + 2.0 * (0.9_f64 + 0.5).sin())).abs() < 1e-15);
    }

    /// The edges from `start` on, as the engine asks for them, up to `stop`.
    fn edges(p: &Pulse, start: f64, stop: f64) -> Vec<f64> {
        let mut bp = Vec::new();
        let mut after = start;
        while let Some(t) = p.next_breakpoint(after) {
            if t > stop {
                break;
            }
            assert!(t > after, "{t} after {after}");
            bp.push(t);
            after = t;
        }
        bp
    }

    #[test]
    fn pulse_edges_and_modes() {
        let mut p = Pulse::new(2.0, 0.3, 0.25, 0.1).unwrap();
        let bp = edges(&p, 0.0, 1.0);
        // rises at 0.1, 0.4, 0.7, 1.0; falls at 0.175, 0.475, 0.775.
        let expect = [0.1, 0.175, 0.4, 0.475, 0.7, 0.775, 1.0];
        assert_eq!(bp.len(), expect.len(), "{bp:?}");
        for (a, e) in bp.iter().zip(expect) {
            assert!((a - e).abs() < 1e-12, "{bp:?}");
        }
        // At every edge take_breakpoint gives the right-side value.
        for (i, &t) in bp.iter().enumerate() {
            p.take_breakpoint(t);
            let rising = i % 2 == 0;
            assert_eq!(p.on(), rising, "at {t}");
            assert_eq!(out(&p, t), if rising { 2.0 } else { 0.0 });
        }
        assert!(!p.is_on_at(0.05));
        assert!(p.is_on_at(0.15));
        assert!(!p.is_on_at(0.3));
    }

    #[test]
    fn pulse_edges_exact_over_many_periods() {
        let p = Pulse::new(1.0, 0.1, 0.5, 0.0).unwrap();
        // From the start: the rise at 0 is the start's own mode, then 2000 edges up to 100.
        let bp = edges(&p, 0.0, 100.0);
        assert_eq!(bp.len(), 2000);
        for (i, &t) in bp.iter().enumerate() {
            assert_eq!(p.is_on_at(t), i % 2 == 1, "edge {i} at {t}");
        }
        // A window that starts mid-train.
        let bp = edges(&p, 50.02, 50.31);
        let expect = [50.05, 50.1, 50.15, 50.2, 50.25, 50.3];
        assert_eq!(bp.len(), expect.len(), "{bp:?}");
        for (a, e) in bp.iter().zip(expect) {
            assert!((a - e).abs() < 1e-9);
        }
        // Just before an edge and exactly on it.
        let e = p.rise(500.0);
        assert_eq!(p.next_breakpoint(e.next_down()), Some(e));
        assert_eq!(p.next_breakpoint(e), Some(p.fall(500.0)));
    }

    #[test]
    fn pulse_edges_past_2_53_do_not_advance() {
        // Edges that f64 cannot tell apart any more: the next time is not after `after`, which
        // the engine reports instead of looping.
        let p = Pulse::new(1.0, 1.0, 0.5, 0.0).unwrap();
        let after = 2f64.powi(60);
        let next = p.next_breakpoint(after).unwrap();
        assert!(next <= after);
    }

    #[test]
    fn pulse_rejects_bad_values() {
        assert_eq!(
            Pulse::new(1.0, 0.0, 0.5, 0.0).unwrap_err().param.as_deref(),
            Some("period")
        );
        assert_eq!(
            Pulse::new(1.0, 1.0, 1.0, 0.0).unwrap_err().param.as_deref(),
            Some("width")
        );
        assert_eq!(
            Pulse::new(1.0, 1.0, 0.0, 0.0).unwrap_err().param.as_deref(),
            Some("width")
        );
        assert_eq!(
            Pulse::new(1.0, 1.0, 0.5, -1.0)
                .unwrap_err()
                .param
                .as_deref(),
            Some("delay")
        );
    }

    #[test]
    fn splitmix64_reference_values() {
        // Reference output of Vigna's splitmix64.c for seed 0.
        let mut r = SplitMix64::new(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(r.next_u64(), 0x06C4_5D18_8009_454F);
    }

    #[test]
    fn noise_is_deterministic_and_in_range() {
        let mut a = UniformNoise::new(-2.0, 5.0, 42, 0.1).unwrap();
        let mut b = UniformNoise::new(-2.0, 5.0, 42, 0.1).unwrap();
        let mut c = UniformNoise::new(-2.0, 5.0, 43, 0.1).unwrap();
        assert_eq!(
            a.sample_time(),
            Some(SampleTime {
                period: 0.1,
                offset: 0.0
            })
        );
        let mut differs = false;
        let mut sum = 0.0;
        let n = 10_000;
        for k in 0..n {
            let (va, vb, vc) = (out(&a, 0.0), out(&b, 0.0), out(&c, 0.0));
            assert_eq!(va, vb);
            assert!((-2.0..5.0).contains(&va));
            differs |= va != vc;
            sum += va;
            let t = k as f64 * 0.1;
            a.update_discrete(t, &[], &[]).unwrap();
            b.update_discrete(t, &[], &[]).unwrap();
            c.update_discrete(t, &[], &[]).unwrap();
        }
        assert!(differs);
        // Mean of U(-2, 5) is 1.5, standard error 7/sqrt(12 n) = 0.02.
        assert!((sum / n as f64 - 1.5).abs() < 0.1);
    }

    #[test]
    fn noise_first_value_is_a_draw() {
        let n = UniformNoise::new(10.0, 11.0, 7, 1.0).unwrap();
        let mut r = SplitMix64::new(7);
        assert_eq!(n.value(), 10.0 + r.next_f64());
        assert!(UniformNoise::new(1.0, 0.0, 0, 1.0).is_err());
        assert!(UniformNoise::new(0.0, 1.0, 0, 0.0).is_err());
    }
}
