//! Discrete blocks: `zero_order_hold`, `unit_delay`, `discrete_transfer_fcn`,
//! `discrete_state_space`, `discrete_integrator`.
//!
//! (`uniform_noise`, also discrete, lives with the sources.)
//!
//! # Simulink's two phases
//!
//! At a sample hit Simulink computes every block's output (in the sample order), then every
//! block's state update. The engine calls [`Block::update_discrete`] for the first (the
//! output at the hit, from the state and, with direct feedthrough, the input at the hit) and
//! [`Block::update_after_hit`] for the second (`x[k+1]` from `x[k]` and the final `u[k]`). A
//! block's output between hits is the one it computed at the last hit, held.
//!
//! Hits are at `start + offset + k sample_time`, computed from the integer `k` (the engine's
//! sample counter), so they stay exact over any number of samples.
//!
//! # Linear models
//!
//! The linear analysis is continuous-time with exact delays, and `z^-1` is the exact delay
//! `e^(-sT)`. So a linear discrete block, as an operator on its samples, is reported exactly,
//! as `H(e^(sT))`: its own realisation `x[k+1] = A x[k] + B u[k]`, `y[k] = C x[k] + D u[k]`
//! with the state as `n` internal signals delayed by `T` (`v = A z + B u`, `z(t) = v(t - T)`,
//! `y = C z + D u`). We keep the block's state space rather than convert it to a transfer
//! function: no polynomial is formed, so a high order is as well conditioned as the run, and
//! the model is the very recursion the run computes. The hold between hits is not in it (it
//! is not LTI); the zero-order hold reports the usual describing approximation
//! `(1 - e^(-sT))/(sT)`, the exact response of a staircase's component at the input's
//! frequency. Simulink's linearisation differs: by default it returns a discrete model at the
//! least common multiple of the rates, the continuous parts discretised with a zero-order hold; with sample time 0 it
//! converts the discrete blocks to continuous ones (`RateConversionMethod`, `zoh` by default:
//! a rational model whose hold-equivalent is `H(z)`). Neither is `H(e^(jωT))`, which is periodic
//! in `ω` as the sampled operator is (docs/linear-analysis.md, "Discrete blocks").

use blocksim_engine::block::{
    Block, BlockError, InternalDelay, LinearModel, ModelState, Ports, SampleTime,
};
use blocksim_engine::load::tf::TransferFunction;
use blocksim_engine::registry::{BlockArgs, BlockType, BuildError, ParamDoc, ParamKind, Registry};

use crate::continuous::{matrix_field, required_matrix, StateSpace};
use crate::util::{not_nan, numbered, ordered_limits, positive};

/// Register the discrete blocks, in listing order.
pub(crate) fn register(registry: &mut Registry) {
    for t in [
        &ZERO_ORDER_HOLD,
        &UNIT_DELAY,
        &DISCRETE_TRANSFER_FCN,
        &DISCRETE_STATE_SPACE,
        &DISCRETE_INTEGRATOR,
    ] {
        registry.register(*t);
    }
}

const SAMPLE_TIME: ParamDoc = ParamDoc {
    name: "sample_time",
    kind: ParamKind::Number,
    default: None,
    doc: "Time between hits, > 0 and finite; hits at start + offset + k sample_time, from the integer k.",
};

pub(crate) const OFFSET: ParamDoc = ParamDoc {
    name: "offset",
    kind: ParamKind::Number,
    default: Some("0"),
    doc: "Time of the first hit after the start, >= 0 and < sample_time (Simulink's sample-time offset).",
};

/// `sample_time` and `offset`, checked as Simulink does (0 <= offset < sample_time).
pub(crate) fn sample_time_fields(args: &BlockArgs) -> Result<SampleTime, BuildError> {
    let period = positive("sample_time", args.number("sample_time")?)?;
    let offset = args.number_or("offset", 0.0)?;
    if !(offset.is_finite() && offset >= 0.0 && offset < period) {
        return Err(BuildError::param(
            "offset",
            format!("`offset` must be >= 0 and < `sample_time` ({period}), got {offset}"),
        ));
    }
    Ok(SampleTime { period, offset })
}

/// The internal-delay model of a discrete recursion on `nd` sampled signals `z` (each the
/// value its input `v` had one period `period` earlier): `[y; v] = d [u; z]`, `d` being
/// `(outputs + nd) x (inputs + nd)`, row-major. `z_j` is named `{name}[k]`, `v_j`
/// `{name}[k+1]`, with `names[j]` as `name`.
pub(crate) fn sampled_model(
    period: f64,
    names: &[String],
    d: Vec<f64>,
    mode: Option<String>,
) -> LinearModel {
    LinearModel {
        d,
        mode,
        delays: names
            .iter()
            .map(|name| InternalDelay {
                delay: period,
                input: format!("{name}[k+1]"),
                output: format!("{name}[k]"),
            })
            .collect(),
        ..LinearModel::default()
    }
}

pub(crate) static ZERO_ORDER_HOLD: BlockType = BlockType {
    name: "zero_order_hold",
    summary: "Zero-order hold: samples u at start + offset + k sample_time and holds it, 0 before the first hit (no direct feedthrough: breaks algebraic loops). Linear model: the describing approximation (1 - e^(-sT))/(sT), not LTI so not exact, and not Simulink's rate transition (docs/linear-analysis.md).",
    inputs: "u",
    outputs: "y",
    params: &[SAMPLE_TIME, OFFSET],
    build: build_zero_order_hold,
};

/// A zero-order hold.
///
/// The engine calls [`Block::update_discrete`] at each hit with the input at the hit (after
/// every block upstream, another hold included, has taken its own hit: Simulink's order) and
/// then recomputes the outputs, so the output changes at the hit itself although `output` reads only
/// the held value. That is why the input has no direct feedthrough (a ZOH in a loop breaks the
/// algebraic loop). The held value before the first hit is 0. Its linear model is the
/// describing approximation `(1 - e^(-sT))/(sT)` (see the module docs).
#[derive(Clone, Debug)]
pub(crate) struct ZeroOrderHold {
    pub(crate) sample_time: f64,
    pub(crate) offset: f64,
    held: f64,
}

impl ZeroOrderHold {
    /// Checks `sample_time > 0` and finite; hits from the start on (no offset).
    #[cfg(test)]
    fn new(sample_time: f64) -> Result<ZeroOrderHold, BuildError> {
        positive("sample_time", sample_time)?;
        Ok(ZeroOrderHold {
            sample_time,
            offset: 0.0,
            held: 0.0,
        })
    }
}

fn build_zero_order_hold(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    let sample = sample_time_fields(args)?;
    Ok(Box::new(ZeroOrderHold {
        sample_time: sample.period,
        offset: sample.offset,
        held: 0.0,
    }))
}

impl Block for ZeroOrderHold {
    fn ports(&self) -> Ports {
        Ports::new(&["u"], &["y"]).with_feedthrough(false)
    }
    fn output(&self, _t: f64, _x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = self.held;
    }
    fn sample_time(&self) -> Option<SampleTime> {
        Some(SampleTime {
            period: self.sample_time,
            offset: self.offset,
        })
    }
    fn update_discrete(&mut self, _t: f64, _x: &[f64], u: &[f64]) -> Result<(), BlockError> {
        self.held = u[0];
        Ok(())
    }
    fn reset(&mut self) {
        self.held = 0.0;
    }
    /// The describing approximation `(1 - e^(-sT))/(sT)`, the sample-and-hold's exact gain
    /// from a sine at `ω` to the staircase's component at `ω` (not LTI, so nothing exact
    /// exists): a state `m' = (u(t) - u(t - T))/T`, the mean of `u` over the last period,
    /// reported at the held value.
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        let inv_t = 1.0 / self.sample_time;
        Some(LinearModel {
            a: vec![0.0],
            // Columns u, u(t - T).
            b: vec![inv_t, -inv_t],
            // Rows y, then the delay's input u.
            c: vec![1.0, 0.0],
            d: vec![0.0, 0.0, 1.0, 0.0],
            mode: None,
            extra_states: vec![ModelState {
                name: "mean".into(),
                value: self.held,
            }],
            delays: vec![InternalDelay {
                delay: self.sample_time,
                input: "u".into(),
                output: "u(t-T)".into(),
            }],
        })
    }
}

// ---------------------------------------------------------------------------------------------
// unit_delay, discrete_transfer_fcn, discrete_state_space: one linear discrete system

pub(crate) static UNIT_DELAY: BlockType = BlockType {
    name: "unit_delay",
    summary: "Unit delay, as Simulink's Unit Delay: y[k] = u[k-1] at the hits, `initial` at the first hit and before it (no direct feedthrough: breaks algebraic loops); the output is held between hits. Linear model: exactly e^(-sT) (z^-1 at z = e^(sT); Simulink's linearize rate-converts instead).",
    inputs: "u",
    outputs: "y",
    params: &[
        SAMPLE_TIME,
        OFFSET,
        ParamDoc {
            name: "initial",
            kind: ParamKind::Number,
            default: Some("0"),
            doc: "The output until the second hit (the state before the first), finite.",
        },
    ],
    build: build_unit_delay,
};

pub(crate) static DISCRETE_TRANSFER_FCN: BlockType = BlockType {
    name: "discrete_transfer_fcn",
    summary: "Discrete transfer function num(z)/den(z), as Simulink's Discrete Transfer Fcn: proper, realised in controllable canonical form with zero initial state; y[k] = C x[k] + D u[k] at the hits, held between them; direct feedthrough (and so an algebraic loop in a loop) only when num and den have the same degree. Linear model: exactly H(e^(sT)), that realisation's state delayed by one period (Simulink's linearize rate-converts instead).",
    inputs: "u",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "tf",
            kind: ParamKind::DiscreteTransferFunction,
            default: None,
            doc: "Rational expression in z, e.g. \"0.5/(z - 0.5)\" (z^-1 is written 1/z); or give `num` and `den`.",
        },
        ParamDoc {
            name: "num",
            kind: ParamKind::NumberList,
            default: None,
            doc: "Numerator coefficients, descending powers of z (with `den`, instead of `tf`).",
        },
        ParamDoc {
            name: "den",
            kind: ParamKind::NumberList,
            default: None,
            doc: "Denominator coefficients, descending powers of z (with `num`, instead of `tf`); the numerator's degree must not exceed the denominator's.",
        },
        SAMPLE_TIME,
        OFFSET,
    ],
    build: build_discrete_transfer_fcn,
};

pub(crate) static DISCRETE_STATE_SPACE: BlockType = BlockType {
    name: "discrete_state_space",
    summary: "Discrete state space, as Simulink's Discrete State-Space: y[k] = C x[k] + D u[k] at the hits (held between them), then x[k+1] = A x[k] + B u[k]; input j has direct feedthrough when column j of D is not all zero. Linear model: exactly C (e^(sT) I - A)^-1 B + D, the state as N signals delayed by one period (Simulink's linearize rate-converts instead).",
    inputs: "in1..inM (M = columns of b)",
    outputs: "out1..outP (P = rows of c)",
    params: &[
        ParamDoc {
            name: "a",
            kind: ParamKind::Matrix,
            default: None,
            doc: "N x N state matrix, as a list of rows such as [[0.5, 0], [0, 0.25]] (N >= 1).",
        },
        ParamDoc {
            name: "b",
            kind: ParamKind::Matrix,
            default: None,
            doc: "N x M input matrix, a list of rows (a column is [[1], [0]]).",
        },
        ParamDoc {
            name: "c",
            kind: ParamKind::Matrix,
            default: None,
            doc: "P x N output matrix, a list of rows.",
        },
        ParamDoc {
            name: "d",
            kind: ParamKind::Matrix,
            default: Some("zeros"),
            doc: "P x M feedthrough matrix, a list of rows.",
        },
        ParamDoc {
            name: "initial",
            kind: ParamKind::NumberList,
            default: Some("zeros"),
            doc: "x[0], N finite numbers (Simulink's initial conditions; named as in `state_space`). The output before the first hit is C x[0].",
        },
        SAMPLE_TIME,
        OFFSET,
    ],
    build: build_discrete_state_space,
};

/// A linear discrete system `y[k] = C x[k] + D u[k]`, `x[k+1] = A x[k] + B u[k]` (dense,
/// row-major), the three blocks above. `update_discrete` computes the output at a hit;
/// `update_after_hit` advances the state once every output at the hit is known.
#[derive(Clone, Debug)]
pub(crate) struct DiscreteLinear {
    n: usize,
    m: usize,
    p: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
    x0: Vec<f64>,
    /// The state x[k] between the output and the update of hit k, then x[k+1].
    x: Vec<f64>,
    /// Scratch for x[k+1] (no allocation at a hit).
    next: Vec<f64>,
    /// The output computed at the last hit (C x0 before the first), held.
    y: Vec<f64>,
    sample: SampleTime,
    /// `u`/`y` port names for the single-input single-output blocks, `in*`/`out*` otherwise.
    siso_names: bool,
}

impl DiscreteLinear {
    fn new(ss: StateSpace, sample: SampleTime, siso_names: bool) -> DiscreteLinear {
        let mut block = DiscreteLinear {
            n: ss.n,
            m: ss.m,
            p: ss.p,
            x: ss.x0.clone(),
            next: vec![0.0; ss.n],
            y: vec![0.0; ss.p],
            a: ss.a,
            b: ss.b,
            c: ss.c,
            d: ss.d,
            x0: ss.x0,
            sample,
            siso_names,
        };
        block.reset();
        block
    }

    /// The unit delay: `x[k+1] = u[k]`, `y[k] = x[k]`, `x[0] = initial`.
    pub(crate) fn unit_delay(sample: SampleTime, initial: f64) -> DiscreteLinear {
        let ss = StateSpace {
            n: 1,
            m: 1,
            p: 1,
            a: vec![0.0],
            b: vec![1.0],
            c: vec![1.0],
            d: vec![0.0],
            x0: vec![initial],
        };
        DiscreteLinear::new(ss, sample, true)
    }

    /// The controllable canonical form of a normalised (monic denominator) transfer function
    /// in `z`: with `den = z^n + α_{n-1} z^{n-1} + ... + α_0` and `D` the numerator's `z^n`
    /// coefficient, `x_i[k+1] = x_{i+1}[k]` (i < n-1), `x_{n-1}[k+1] = u[k] - Σ α_i x_i[k]`,
    /// `y = Σ (β_i - D α_i) x_i + D u`. Zero initial state, as in Simulink.
    pub(crate) fn transfer_function(tf: &TransferFunction, sample: SampleTime) -> DiscreteLinear {
        let n = tf.order();
        let coeff = |i: usize| tf.num.0.get(i).copied().unwrap_or(0.0);
        let d = coeff(n);
        let mut a = vec![0.0; n * n];
        for i in 0..n.saturating_sub(1) {
            a[i * n + i + 1] = 1.0;
        }
        let mut b = vec![0.0; n];
        if n > 0 {
            for i in 0..n {
                a[(n - 1) * n + i] = -tf.den.0[i];
            }
            b[n - 1] = 1.0;
        }
        let c = (0..n).map(|i| coeff(i) - d * tf.den.0[i]).collect();
        let ss = StateSpace {
            n,
            m: 1,
            p: 1,
            a,
            b,
            c,
            d: vec![d],
            x0: vec![0.0; n],
        };
        DiscreteLinear::new(ss, sample, true)
    }

    /// The state now (x[k+1] after hit k's update).
    #[cfg(test)]
    pub(crate) fn state(&self) -> &[f64] {
        &self.x
    }
}

fn build_unit_delay(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    let sample = sample_time_fields(args)?;
    let initial = args.finite_or("initial", 0.0)?;
    Ok(Box::new(DiscreteLinear::unit_delay(sample, initial)))
}

fn build_discrete_transfer_fcn(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    let tf = args.transfer_function_in("tf", "z")?;
    let sample = sample_time_fields(args)?;
    Ok(Box::new(DiscreteLinear::transfer_function(&tf, sample)))
}

fn build_discrete_state_space(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    let a = required_matrix(args, "a")?;
    let b = required_matrix(args, "b")?;
    let c = required_matrix(args, "c")?;
    let d = matrix_field(args, "d")?;
    let initial = args.numbers("initial")?;
    let ss = StateSpace::new(a, b, c, d, initial)?;
    let sample = sample_time_fields(args)?;
    Ok(Box::new(DiscreteLinear::new(ss, sample, false)))
}

impl Block for DiscreteLinear {
    fn ports(&self) -> Ports {
        let feedthrough = (0..self.m)
            .map(|j| (0..self.p).any(|i| self.d[i * self.m + j] != 0.0))
            .collect();
        let (inputs, outputs) = if self.siso_names {
            (vec!["u".to_string()], vec!["y".to_string()])
        } else {
            (numbered("in", self.m), numbered("out", self.p))
        };
        Ports {
            inputs,
            outputs,
            feedthrough,
            states: 0,
            zero_crossings: 0,
            ..Ports::default()
        }
    }
    fn output(&self, _t: f64, _x: &[f64], _u: &[f64], y: &mut [f64]) {
        y.copy_from_slice(&self.y);
    }
    fn sample_time(&self) -> Option<SampleTime> {
        Some(self.sample)
    }
    fn update_discrete(&mut self, _t: f64, _x: &[f64], u: &[f64]) -> Result<(), BlockError> {
        for (i, yi) in self.y.iter_mut().enumerate() {
            let crow = &self.c[i * self.n..(i + 1) * self.n];
            let mut v: f64 = crow.iter().zip(&self.x).map(|(c, x)| c * x).sum();
            let drow = &self.d[i * self.m..(i + 1) * self.m];
            for (&dij, &uj) in drow.iter().zip(u) {
                // Zero entries are skipped: an input without feedthrough may be stale here.
                if dij != 0.0 {
                    v += dij * uj;
                }
            }
            *yi = v;
        }
        Ok(())
    }
    fn update_after_hit(&mut self, _t: f64, u: &[f64]) {
        for (i, next) in self.next.iter_mut().enumerate() {
            let arow = &self.a[i * self.n..(i + 1) * self.n];
            let brow = &self.b[i * self.m..(i + 1) * self.m];
            *next = arow.iter().zip(&self.x).map(|(a, x)| a * x).sum::<f64>()
                + brow.iter().zip(u).map(|(b, u)| b * u).sum::<f64>();
        }
        std::mem::swap(&mut self.x, &mut self.next);
    }
    /// Exactly `H(e^(sT)) = C (e^(sT) I - A)^-1 B + D`: the block's own recursion, its state
    /// `n` signals delayed by one period, `[y; x[k+1]] = [D C; B A] [u; x[k]]`.
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        let (n, m, p) = (self.n, self.m, self.p);
        let cols = m + n;
        let mut d = vec![0.0; (p + n) * cols];
        for i in 0..p {
            d[i * cols..i * cols + m].copy_from_slice(&self.d[i * m..(i + 1) * m]);
            d[i * cols + m..(i + 1) * cols].copy_from_slice(&self.c[i * n..(i + 1) * n]);
        }
        for i in 0..n {
            let row = (p + i) * cols;
            d[row..row + m].copy_from_slice(&self.b[i * m..(i + 1) * m]);
            d[row + m..row + cols].copy_from_slice(&self.a[i * n..(i + 1) * n]);
        }
        let names: Vec<String> = if n == 1 {
            vec!["x".into()]
        } else {
            numbered("x", n)
        };
        Some(sampled_model(self.sample.period, &names, d, None))
    }
    fn reset(&mut self) {
        self.x.copy_from_slice(&self.x0);
        for (i, yi) in self.y.iter_mut().enumerate() {
            let crow = &self.c[i * self.n..(i + 1) * self.n];
            *yi = crow.iter().zip(&self.x0).map(|(c, x)| c * x).sum();
        }
    }
}

// ---------------------------------------------------------------------------------------------
// discrete_integrator

pub(crate) static DISCRETE_INTEGRATOR: BlockType = BlockType {
    name: "discrete_integrator",
    summary: "Discrete-time integrator, as Simulink's Discrete-Time Integrator with an explicit sample time T: y[0] = initial, then y[k] = y[k-1] + gain T u[k-1] (forward_euler), + gain T u[k] (backward_euler) or + gain T (u[k] + u[k-1])/2 (trapezoidal), clipped to [lower, upper] (Simulink's state realisation, so a limit clips the output and the state as there); held between hits. Not offered: accumulation mode, external reset and initial-condition ports, the state port. Linear model: exactly H(e^(sT)), gain T/(z - 1), gain T z/(z - 1) or (gain T/2)(z + 1)/(z - 1), 0 with the output on a limit and the input driving into it (Simulink's linearize rate-converts instead).",
    inputs: "u",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "method",
            kind: ParamKind::Text,
            default: Some("forward_euler"),
            doc: "\"forward_euler\" (no direct feedthrough: breaks algebraic loops), \"backward_euler\" or \"trapezoidal\" (both read u[k] directly).",
        },
        ParamDoc {
            name: "gain",
            kind: ParamKind::Number,
            default: Some("1"),
            doc: "Gain K on the input, finite.",
        },
        ParamDoc {
            name: "initial",
            kind: ParamKind::Number,
            default: Some("0"),
            doc: "The output at the first hit and before it, finite; clipped to the limits, as in Simulink.",
        },
        ParamDoc {
            name: "upper",
            kind: ParamKind::Number,
            default: Some(".inf"),
            doc: "Upper limit of the output (.inf: none), >= `lower`.",
        },
        ParamDoc {
            name: "lower",
            kind: ParamKind::Number,
            default: Some("-.inf"),
            doc: "Lower limit of the output (-.inf: none).",
        },
        SAMPLE_TIME,
        OFFSET,
    ],
    build: build_discrete_integrator,
};

/// The integration rule of a [`DiscreteIntegrator`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum IntegratorMethod {
    /// `1/s ≈ T/(z - 1)`.
    ForwardEuler,
    /// `1/s ≈ T z/(z - 1)`.
    BackwardEuler,
    /// `1/s ≈ (T/2)(z + 1)/(z - 1)`.
    Trapezoidal,
}

impl IntegratorMethod {
    /// From the YAML word.
    pub(crate) fn parse(field: &str, word: &str) -> Result<IntegratorMethod, BuildError> {
        match word {
            "forward_euler" => Ok(IntegratorMethod::ForwardEuler),
            "backward_euler" => Ok(IntegratorMethod::BackwardEuler),
            "trapezoidal" => Ok(IntegratorMethod::Trapezoidal),
            other => Err(BuildError::param(
                field,
                format!("`{field}` must be \"forward_euler\", \"backward_euler\" or \"trapezoidal\", got \"{other}\""),
            )),
        }
    }
}

/// Simulink's Discrete-Time Integrator (explicit sample time `T`, `kt = K T`), in its state
/// realisation: at hit 0 `y = clip(initial)`; at hit k > 0 `y = x` (forward Euler),
/// `clip(x + kt u)` (backward Euler) or `clip(x + kt/2 u)` (trapezoidal); then the update
/// `x = clip(y + kt u)`, `y` or `y + kt/2 u` respectively.
#[derive(Clone, Debug)]
pub(crate) struct DiscreteIntegrator {
    method: IntegratorMethod,
    kt: f64,
    initial: f64,
    lower: f64,
    upper: f64,
    sample: SampleTime,
    x: f64,
    y: f64,
    first: bool,
}

impl DiscreteIntegrator {
    /// Checks `lower <= upper`; `gain`, `initial` finite are the caller's.
    pub(crate) fn new(
        method: IntegratorMethod,
        gain: f64,
        initial: f64,
        lower: f64,
        upper: f64,
        sample: SampleTime,
    ) -> Result<DiscreteIntegrator, BuildError> {
        ordered_limits(lower, upper)?;
        let mut block = DiscreteIntegrator {
            method,
            kt: gain * sample.period,
            initial,
            lower,
            upper,
            sample,
            x: 0.0,
            y: 0.0,
            first: true,
        };
        block.reset();
        Ok(block)
    }

    fn clip(&self, v: f64) -> f64 {
        v.clamp(self.lower, self.upper)
    }
}

fn build_discrete_integrator(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    let method =
        IntegratorMethod::parse("method", args.text("method")?.unwrap_or("forward_euler"))?;
    let gain = args.finite_or("gain", 1.0)?;
    let initial = args.finite_or("initial", 0.0)?;
    let upper = if args.has("upper") {
        not_nan(args, "upper")?
    } else {
        f64::INFINITY
    };
    let lower = if args.has("lower") {
        not_nan(args, "lower")?
    } else {
        f64::NEG_INFINITY
    };
    let sample = sample_time_fields(args)?;
    Ok(Box::new(DiscreteIntegrator::new(
        method, gain, initial, lower, upper, sample,
    )?))
}

impl Block for DiscreteIntegrator {
    fn ports(&self) -> Ports {
        let feedthrough = self.method != IntegratorMethod::ForwardEuler && self.kt != 0.0;
        Ports::new(&["u"], &["y"]).with_feedthrough(feedthrough)
    }
    fn output(&self, _t: f64, _x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = self.y;
    }
    fn sample_time(&self) -> Option<SampleTime> {
        Some(self.sample)
    }
    fn update_discrete(&mut self, _t: f64, _x: &[f64], u: &[f64]) -> Result<(), BlockError> {
        self.y = if std::mem::replace(&mut self.first, false) {
            self.clip(self.initial)
        } else {
            match self.method {
                IntegratorMethod::ForwardEuler => self.x,
                IntegratorMethod::BackwardEuler => self.clip(self.x + self.kt * u[0]),
                IntegratorMethod::Trapezoidal => self.clip(self.x + 0.5 * self.kt * u[0]),
            }
        };
        Ok(())
    }
    fn update_after_hit(&mut self, _t: f64, u: &[f64]) {
        self.x = match self.method {
            IntegratorMethod::ForwardEuler => self.clip(self.y + self.kt * u[0]),
            IntegratorMethod::BackwardEuler => self.y,
            IntegratorMethod::Trapezoidal => self.y + 0.5 * self.kt * u[0],
        };
    }
    /// Free: exactly `H(e^(sT))`, `kt/(z - 1)`, `kt z/(z - 1)` or `(kt/2)(z + 1)/(z - 1)`, the
    /// recursion `x[k+1] = x[k] + kt u[k]` on one signal delayed by a period, `y = x + α kt u`
    /// (`α = 0, 1, 1/2`). With the output on a finite limit and the input driving into it
    /// (or 0) the sensitivity is 0, as for `saturation` and the continuous `integrator`; an
    /// input leading away from the limit frees it.
    fn linear_model(&self, _t: f64, _x: &[f64], u: &[f64]) -> Option<LinearModel> {
        let limited = self.lower > f64::NEG_INFINITY || self.upper < f64::INFINITY;
        let step = self.kt * u[0];
        let mode = if self.y >= self.upper && step >= 0.0 {
            "at upper limit"
        } else if self.y <= self.lower && step <= 0.0 {
            "at lower limit"
        } else {
            "linear"
        };
        if mode != "linear" {
            return Some(LinearModel {
                d: vec![0.0],
                mode: Some(mode.to_string()),
                ..LinearModel::default()
            });
        }
        let direct = match self.method {
            IntegratorMethod::ForwardEuler => 0.0,
            IntegratorMethod::BackwardEuler => self.kt,
            IntegratorMethod::Trapezoidal => 0.5 * self.kt,
        };
        // Rows y, x[k+1]; columns u, x[k].
        let d = vec![direct, 1.0, self.kt, 1.0];
        Some(sampled_model(
            self.sample.period,
            &["x".to_string()],
            d,
            limited.then(|| mode.to_string()),
        ))
    }
    fn reset(&mut self) {
        self.first = true;
        self.x = 0.0;
        self.y = self.clip(self.initial);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holds_the_sample() {
        let mut h = ZeroOrderHold::new(0.5).unwrap();
        assert_eq!(h.ports().feedthrough, vec![false]);
        let mut y = [f64::NAN];
        h.output(0.0, &[], &[7.0], &mut y);
        assert_eq!(y[0], 0.0);
        h.update_discrete(0.0, &[], &[3.0]).unwrap();
        h.output(0.2, &[], &[9.0], &mut y);
        assert_eq!(y[0], 3.0);
        assert_eq!(h.sample_time().unwrap().period, 0.5);
        assert!(ZeroOrderHold::new(0.0).is_err());
        assert!(ZeroOrderHold::new(f64::INFINITY).is_err());
    }

    fn sample(period: f64) -> SampleTime {
        SampleTime {
            period,
            offset: 0.0,
        }
    }

    #[test]
    fn feedthrough_only_where_the_output_reads_u_at_the_hit() {
        let tf = |num: &[f64], den: &[f64]| {
            let g = blocksim_engine::load::tf::from_coefficients(num, den).unwrap();
            DiscreteLinear::transfer_function(&g, sample(0.1))
        };
        // 0.5/(z - 0.5) is strictly proper; (2z - 0.5)/(z - 0.25) has D = 2.
        assert_eq!(tf(&[0.5], &[1.0, -0.5]).ports().feedthrough, vec![false]);
        assert_eq!(
            tf(&[2.0, -0.5], &[1.0, -0.25]).ports().feedthrough,
            vec![true]
        );
        assert_eq!(
            DiscreteLinear::unit_delay(sample(0.1), 0.0)
                .ports()
                .feedthrough,
            vec![false]
        );
        let integrator = |method| {
            DiscreteIntegrator::new(
                method,
                1.0,
                0.0,
                f64::NEG_INFINITY,
                f64::INFINITY,
                sample(0.1),
            )
            .unwrap()
            .ports()
            .feedthrough
        };
        assert_eq!(integrator(IntegratorMethod::ForwardEuler), vec![false]);
        assert_eq!(integrator(IntegratorMethod::BackwardEuler), vec![true]);
        assert_eq!(integrator(IntegratorMethod::Trapezoidal), vec![true]);
    }

    #[test]
    fn unit_delay_outputs_the_state_then_takes_the_input() {
        let mut d = DiscreteLinear::unit_delay(sample(0.5), 7.0);
        let mut y = [f64::NAN];
        d.output(0.0, &[], &[1.0], &mut y);
        assert_eq!(y[0], 7.0);
        d.update_discrete(0.0, &[], &[1.0]).unwrap();
        d.update_after_hit(0.0, &[1.0]);
        // The output changes only at the next hit's output phase.
        d.output(0.25, &[], &[2.0], &mut y);
        assert_eq!(y[0], 7.0);
        d.update_discrete(0.5, &[], &[2.0]).unwrap();
        d.output(0.5, &[], &[2.0], &mut y);
        assert_eq!(y[0], 1.0);
        d.reset();
        d.output(0.0, &[], &[2.0], &mut y);
        assert_eq!((y[0], d.state()), (7.0, &[7.0][..]));
    }
}
