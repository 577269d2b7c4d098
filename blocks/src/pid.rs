//! `pid`: Simulink's continuous PID Controller and PID Controller (2DOF).
//!
//! Parallel form, with the setpoint weights `b` (proportional) and `c` (derivative) of the
//! 2DOF block:
//!
//! ```text
//! v = P (b r - y) + I/s (r - y) + D N s/(s + N) (c r - y)        (ideal: P, P I, P D)
//! u = min(max(v, lower), upper)
//! ```
//!
//! With `dof: 1` the single input `u` is the error (r - y with b = c = 1). States: the
//! integrator `x_i` (its output) and the derivative filter `x_f`, with
//! `D N s/(s + N) e = D N (e - x_f)`, `x_f' = N (e - x_f)`, both starting at 0 as Simulink's
//! defaults. The saturation is a mode like `saturation`'s (zero crossings `v - upper`,
//! `v - lower`, exact ties). Anti-windup, as Simulink's:
//! * `clamping`: the integrator stops while the output is saturated and the integrator input
//!   drives further into the limit; the integrator input is a third zero-crossing function, so
//!   both the start and the end of clamping are located;
//! * `back_calculation`: `x_i' = I e + kb (u - v)`, smooth in each saturation mode.
//!
//! # Discrete (`sample_time` given)
//!
//! Simulink's discrete PID Controller: `1/s` in the integral term becomes `F_i(z)` and in the
//! derivative filter `F_d(z)`, each `T/(z - 1)` (forward Euler), `T z/(z - 1)` (backward Euler)
//! or `(T/2)(z + 1)/(z - 1)` (trapezoidal):
//!
//! ```text
//! v = P e_p + I F_i(z) e_i + D N/(1 + N F_d(z)) e_d,   u = min(max(v, lower), upper)
//! ```
//!
//! Realised with one state per term, both starting at 0, and `α = 0, 1, 1/2` for the three
//! methods: `v_i = x_i + α_i T q` with `q = I e_i`, `x_i[k+1] = x_i + T q'` (`q' = q`, or 0 when
//! clamping holds, or `q + kb (u - v)` with back-calculation); `g = (e_d - x_f)/(1 + α_d T N)`,
//! the derivative term `D N g`, `x_f[k+1] = x_f + T N g`. See [`DiscretePid`].

use blocksim_engine::block::{Block, BlockError, LinearModel, Ports, SampleTime};
use blocksim_engine::registry::{BlockArgs, BlockType, BuildError, ParamDoc, ParamKind, Registry};

use crate::discrete::{sample_time_fields, sampled_model, IntegratorMethod, OFFSET};
use crate::nonlinear::SatMode;
use crate::util::{integer, ordered_limits};

/// Register `pid` and `discrete_pid`.
pub(crate) fn register(registry: &mut Registry) {
    registry.register(PID);
    registry.register(DISCRETE_PID);
}

pub(crate) static PID: BlockType = BlockType {
    name: "pid",
    summary: "PID controller, as Simulink's PID Controller (dof: 1, input u = error) or PID Controller (2DOF) (dof: 2, inputs r, y): P (b r - y) + I/s (r - y) + D N s/(s + N) (c r - y), saturated to [lower, upper] with anti-windup; continuous, or discrete with `sample_time` (1/s becomes the integrator_method's and filter_method's F(z), states updated after the hit's outputs, output held between hits).",
    inputs: "u (dof: 1, the error) or r, y (dof: 2, setpoint and measurement)",
    outputs: "y",
    params: &PID_PARAMS,
    build: build_pid,
};

/// Where `sample_time` is in [`PID_PARAMS`] (`discrete_pid` documents it as required).
const SAMPLE_TIME_PARAM: usize = 12;

/// `pid`'s fields, in listing order.
const PID_PARAMS: [ParamDoc; 16] = [
    ParamDoc {
        name: "dof",
        kind: ParamKind::Number,
        default: Some("1"),
        doc: "1 (one input, the error) or 2 (inputs r and y, setpoint weights b and c).",
    },
    ParamDoc {
        name: "form",
        kind: ParamKind::Text,
        default: Some("parallel"),
        doc: "\"parallel\" (P + I/s + D N s/(s+N)) or \"ideal\" (P (1 + I/s + D N s/(s+N))).",
    },
    ParamDoc {
        name: "p",
        kind: ParamKind::Number,
        default: Some("1"),
        doc: "Proportional gain P, finite.",
    },
    ParamDoc {
        name: "i",
        kind: ParamKind::Number,
        default: Some("1"),
        doc: "Integral gain I, finite.",
    },
    ParamDoc {
        name: "d",
        kind: ParamKind::Number,
        default: Some("0"),
        doc: "Derivative gain D, finite.",
    },
    ParamDoc {
        name: "n",
        kind: ParamKind::Number,
        default: Some("100"),
        doc: "Derivative filter coefficient N, > 0 and finite (the filter's pole is at -N).",
    },
    ParamDoc {
        name: "b",
        kind: ParamKind::Number,
        default: Some("1"),
        doc: "Setpoint weight of the proportional term (dof: 2 only), finite.",
    },
    ParamDoc {
        name: "c",
        kind: ParamKind::Number,
        default: Some("1"),
        doc: "Setpoint weight of the derivative term (dof: 2 only), finite.",
    },
    ParamDoc {
        name: "upper",
        kind: ParamKind::Number,
        default: Some(".inf"),
        doc: "Upper output limit (.inf: none), >= `lower`.",
    },
    ParamDoc {
        name: "lower",
        kind: ParamKind::Number,
        default: Some("-.inf"),
        doc: "Lower output limit (-.inf: none).",
    },
    ParamDoc {
        name: "anti_windup",
        kind: ParamKind::Text,
        default: Some("none"),
        doc: "\"none\", \"clamping\" (the integrator holds while the output is saturated and its input drives further into the limit; start and end located) or \"back_calculation\" (x_i' = I e + kb (u - v)); only matters with a limit. Both states start at 0, Simulink's default; its initial-condition, tracking and external-reset options are not offered.",
    },
    ParamDoc {
        name: "kb",
        kind: ParamKind::Number,
        default: Some("1"),
        doc: "Back-calculation gain, >= 0 and finite (anti_windup: back_calculation only).",
    },
    ParamDoc {
        name: "sample_time",
        kind: ParamKind::Number,
        default: Some("none (continuous)"),
        doc: "Absent: continuous. Given (> 0, finite): the controller is discrete (Simulink's discrete PID), with hits at start + offset + k sample_time, the output held between hits (0, clipped to the limits, before the first); its linear model is exactly H(e^(sT)), H(z) the formula above (0 while saturated; not Simulink's rate-converted model, docs/linear-analysis.md). Anti-windup then acts on the integrator's state update only (with a backward_euler or trapezoidal integrator Simulink also drops the clamped current sample from the output; we do not). With filter_method forward_euler and d != 0, n * sample_time must be < 2 (the filter is unstable otherwise).",
    },
    ParamDoc {
        doc: "Discrete only: the time of the first hit after the start, >= 0 and < sample_time.",
        ..OFFSET
    },
    ParamDoc {
        name: "integrator_method",
        kind: ParamKind::Text,
        default: Some("forward_euler"),
        doc: "Discrete only: the integral term's 1/s as \"forward_euler\" T/(z-1), \"backward_euler\" T z/(z-1) or \"trapezoidal\" (T/2)(z+1)/(z-1).",
    },
    ParamDoc {
        name: "filter_method",
        kind: ParamKind::Text,
        default: Some("forward_euler"),
        doc: "Discrete only: the derivative filter's 1/s, the same three choices.",
    },
];

/// `discrete_pid`'s fields: `pid`'s, `sample_time` required.
const DISCRETE_PID_PARAMS: [ParamDoc; 16] = {
    let mut params = PID_PARAMS;
    params[SAMPLE_TIME_PARAM] = ParamDoc {
        name: "sample_time",
        kind: ParamKind::Number,
        default: None,
        doc: "Required, > 0 and finite: the controller's sample time (everything else as `pid` with `sample_time`).",
    };
    params
};

pub(crate) static DISCRETE_PID: BlockType = BlockType {
    name: "discrete_pid",
    summary: "Discrete PID controller, as Simulink's Discrete PID Controller: the discrete form of `pid` (the same block and fields, `sample_time` required): 1/s in the integral term and the derivative filter becomes the integrator_method's and filter_method's F(z), states updated after the hit's outputs, output held between hits.",
    inputs: "u (dof: 1, the error) or r, y (dof: 2, setpoint and measurement)",
    outputs: "y",
    params: &DISCRETE_PID_PARAMS,
    build: build_discrete_pid,
};

/// `discrete_pid`: `pid` with `sample_time` required.
fn build_discrete_pid(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    if !args.has("sample_time") {
        return Err(BuildError::param(
            "sample_time",
            "`discrete_pid` needs `sample_time` (> 0 and finite, the time between hits); for the continuous controller use `pid`",
        ));
    }
    build_pid(args)
}

/// Anti-windup method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum AntiWindup {
    None,
    Clamping,
    BackCalculation(f64),
}

/// `pid`.
#[derive(Clone, Debug)]
pub(crate) struct Pid {
    two_dof: bool,
    /// Effective parallel gains (the ideal form's P I and P D already multiplied).
    p: f64,
    i: f64,
    d: f64,
    n: f64,
    b: f64,
    c: f64,
    lower: f64,
    upper: f64,
    anti_windup: AntiWindup,
    mode: SatMode,
    /// `v` exactly on a limit at the last event: output the exact clamp.
    tie: bool,
    /// Clamping anti-windup holds the integrator.
    clamped: bool,
    /// The integrator input was exactly 0 while saturated: decide clamping from it live.
    clamp_tie: bool,
}

const XI: usize = 0;
const XF: usize = 1;

impl Pid {
    /// The errors `(e_p, e_i, e_d)` of the three terms.
    fn errors(&self, u: &[f64]) -> (f64, f64, f64) {
        if self.two_dof {
            let (r, y) = (u[0], u[1]);
            (self.b * r - y, r - y, self.c * r - y)
        } else {
            (u[0], u[0], u[0])
        }
    }

    /// The unsaturated output `v`.
    fn unsaturated(&self, x: &[f64], u: &[f64]) -> f64 {
        let (ep, _, ed) = self.errors(u);
        self.p * ep + x[XI] + self.d * self.n * (ed - x[XF])
    }

    fn saturate(&self, v: f64, mode: SatMode) -> f64 {
        match mode {
            SatMode::Lower => self.lower,
            SatMode::Linear => v,
            SatMode::Upper => self.upper,
        }
    }

    fn mode_of(&self, v: f64) -> SatMode {
        if v > self.upper {
            SatMode::Upper
        } else if v < self.lower {
            SatMode::Lower
        } else {
            SatMode::Linear
        }
    }

    /// Does clamping hold the integrator in `mode` with integrator input `q`?
    fn holds(&self, mode: SatMode, q: f64) -> bool {
        self.anti_windup == AntiWindup::Clamping
            && match mode {
                SatMode::Upper => q > 0.0,
                SatMode::Lower => q < 0.0,
                SatMode::Linear => false,
            }
    }
}

fn build_pid(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    let dof = integer("dof", args.number_or("dof", 1.0)?, 1, 2)?;
    let two_dof = dof == 2;
    if !two_dof {
        for w in ["b", "c"] {
            if args.has(w) {
                return Err(BuildError::param(
                    w,
                    format!("`{w}` is a setpoint weight of the 2DOF controller: set `dof: 2` (inputs r, y) to use it"),
                ));
            }
        }
    }
    let ideal = match args.text("form")?.unwrap_or("parallel") {
        "parallel" => false,
        "ideal" => true,
        other => {
            return Err(BuildError::param(
                "form",
                format!("`form` must be \"parallel\" or \"ideal\", got \"{other}\""),
            ))
        }
    };
    let p = args.finite_or("p", 1.0)?;
    let i = args.finite_or("i", 1.0)?;
    let d = args.finite_or("d", 0.0)?;
    let n = args.finite_or("n", 100.0)?;
    if n <= 0.0 {
        return Err(BuildError::param(
            "n",
            format!("`n` must be > 0 and finite, got {n}"),
        ));
    }
    let upper = args.number_or("upper", f64::INFINITY)?;
    let lower = args.number_or("lower", f64::NEG_INFINITY)?;
    if upper.is_nan() || upper == f64::NEG_INFINITY {
        return Err(BuildError::param(
            "upper",
            format!("`upper` must be a number above -inf, got {upper}"),
        ));
    }
    if lower.is_nan() || lower == f64::INFINITY {
        return Err(BuildError::param(
            "lower",
            format!("`lower` must be a number below inf, got {lower}"),
        ));
    }
    ordered_limits(lower, upper)?;
    let anti_windup = match args.text("anti_windup")?.unwrap_or("none") {
        "none" => AntiWindup::None,
        "clamping" => AntiWindup::Clamping,
        "back_calculation" => {
            let kb = args.finite_or("kb", 1.0)?;
            if kb < 0.0 {
                return Err(BuildError::param(
                    "kb",
                    format!("`kb` must be >= 0 and finite, got {kb}"),
                ));
            }
            AntiWindup::BackCalculation(kb)
        }
        other => {
            return Err(BuildError::param(
                "anti_windup",
                format!("`anti_windup` must be \"none\", \"clamping\" or \"back_calculation\", got \"{other}\""),
            ))
        }
    };
    if args.has("kb") && !matches!(anti_windup, AntiWindup::BackCalculation(_)) {
        return Err(BuildError::param(
            "kb",
            "`kb` is the back-calculation gain: set `anti_windup: back_calculation` to use it",
        ));
    }
    let scale = if ideal { p } else { 1.0 };
    let b = if two_dof {
        args.finite_or("b", 1.0)?
    } else {
        1.0
    };
    let c = if two_dof {
        args.finite_or("c", 1.0)?
    } else {
        1.0
    };
    if args.has("sample_time") {
        let sample = sample_time_fields(args)?;
        let alpha = |field: &str| -> Result<f64, BuildError> {
            let method =
                IntegratorMethod::parse(field, args.text(field)?.unwrap_or("forward_euler"))?;
            Ok(match method {
                IntegratorMethod::ForwardEuler => 0.0,
                IntegratorMethod::BackwardEuler => 1.0,
                IntegratorMethod::Trapezoidal => 0.5,
            })
        };
        let (alpha_i, alpha_d) = (alpha("integrator_method")?, alpha("filter_method")?);
        // The filter's own gain 1/(1 + α T N) at a hit: a pole outside the unit circle
        // (forward Euler with T N >= 2) makes the filter unstable, as Simulink warns.
        if d != 0.0 && alpha_d == 0.0 && sample.period * n >= 2.0 {
            return Err(BuildError::param(
                "n",
                format!("with filter_method forward_euler the derivative filter is unstable unless n * sample_time < 2, got {n} * {} = {}; lower n or use backward_euler or trapezoidal", sample.period, n * sample.period),
            ));
        }
        let gains = PidGains {
            two_dof,
            p,
            i: i * scale,
            d: d * scale,
            n,
            b,
            c,
        };
        return Ok(Box::new(DiscretePid::new(
            gains,
            lower,
            upper,
            anti_windup,
            sample,
            alpha_i,
            alpha_d,
        )));
    }
    for field in ["offset", "integrator_method", "filter_method"] {
        if args.has(field) {
            return Err(BuildError::param(
                field,
                format!("`{field}` belongs to the discrete PID: give `sample_time` to use it"),
            ));
        }
    }
    Ok(Box::new(Pid {
        two_dof,
        p,
        i: i * scale,
        d: d * scale,
        n,
        b,
        c,
        lower,
        upper,
        anti_windup,
        mode: SatMode::Linear,
        tie: false,
        clamped: false,
        clamp_tie: false,
    }))
}

impl Block for Pid {
    fn ports(&self) -> Ports {
        let inputs: &[&str] = if self.two_dof { &["r", "y"] } else { &["u"] };
        Ports::new(inputs, &["y"])
            .with_states(2)
            .with_zero_crossings(3)
    }
    fn output(&self, _t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        let v = self.unsaturated(x, u);
        y[0] = if self.tie {
            v.max(self.lower).min(self.upper)
        } else {
            self.saturate(v, self.mode)
        };
    }
    fn derivative(&self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let (_, ei, ed) = self.errors(u);
        let q = self.i * ei;
        dx[XF] = self.n * (ed - x[XF]);
        dx[XI] = match self.anti_windup {
            AntiWindup::None => q,
            AntiWindup::Clamping => {
                let held = if self.clamp_tie {
                    self.holds(self.mode, q)
                } else {
                    self.clamped
                };
                if held {
                    0.0
                } else {
                    q
                }
            }
            AntiWindup::BackCalculation(kb) => {
                let v = self.unsaturated(x, u);
                let out = if self.tie {
                    v.max(self.lower).min(self.upper)
                } else {
                    self.saturate(v, self.mode)
                };
                q + kb * (out - v)
            }
        };
    }
    fn zero_crossings(&self, _t: f64, x: &[f64], u: &[f64], z: &mut [f64]) {
        let v = self.unsaturated(x, u);
        z[0] = v - self.upper;
        z[1] = v - self.lower;
        // The integrator input matters only to clamping; elsewhere a constant (never crosses).
        z[2] = if self.anti_windup == AntiWindup::Clamping {
            self.i * self.errors(u).1
        } else {
            1.0
        };
    }
    fn update_mode(&mut self, _t: f64, x: &mut [f64], u: &[f64]) -> bool {
        let v = self.unsaturated(x, u);
        let mode = self.mode_of(v);
        let tie = v == self.upper || v == self.lower;
        let q = self.i * self.errors(u).1;
        let clamped = self.holds(mode, q);
        let clamp_tie = self.anti_windup == AntiWindup::Clamping && q == 0.0;
        let changed = mode != self.mode
            || tie != self.tie
            || clamped != self.clamped
            || clamp_tie != self.clamp_tie;
        self.mode = mode;
        self.tie = tie;
        self.clamped = clamped;
        self.clamp_tie = clamp_tie;
        changed
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        // Input coefficients of the three errors: e = w_r r + w_y y.
        let (wp, wi, wd): (Vec<f64>, Vec<f64>, Vec<f64>) = if self.two_dof {
            (vec![self.b, -1.0], vec![1.0, -1.0], vec![self.c, -1.0])
        } else {
            (vec![1.0], vec![1.0], vec![1.0])
        };
        let m = wp.len();
        let (dn, n) = (self.d * self.n, self.n);
        // v = P e_p + x_i + D N (e_d - x_f): its row over [x_i, x_f] and over the inputs.
        let v_x = [1.0, -dn];
        let v_u: Vec<f64> = (0..m).map(|k| self.p * wp[k] + dn * wd[k]).collect();
        let linear = self.mode == SatMode::Linear;
        // Integrator row.
        let (mut ai, mut bi): ([f64; 2], Vec<f64>) =
            ([0.0, 0.0], wi.iter().map(|w| self.i * w).collect());
        match self.anti_windup {
            AntiWindup::Clamping if self.clamped => {
                bi = vec![0.0; m];
            }
            AntiWindup::BackCalculation(kb) if !linear => {
                // x_i' = I e_i + kb (limit - v).
                ai = [-kb * v_x[0], -kb * v_x[1]];
                for k in 0..m {
                    bi[k] -= kb * v_u[k];
                }
            }
            _ => {}
        }
        let a = vec![ai[0], ai[1], 0.0, -n];
        let mut b = bi;
        b.extend(wd.iter().map(|w| n * w));
        let (c, d) = if linear {
            (v_x.to_vec(), v_u)
        } else {
            (vec![0.0, 0.0], vec![0.0; m])
        };
        let mode = match (self.mode, self.clamped) {
            (SatMode::Linear, _) => "linear",
            (SatMode::Upper, true) => "at upper limit, integrator clamped",
            (SatMode::Upper, false) => "at upper limit",
            (SatMode::Lower, true) => "at lower limit, integrator clamped",
            (SatMode::Lower, false) => "at lower limit",
        };
        Some(LinearModel {
            a,
            b,
            c,
            d,
            mode: Some(mode.to_string()),
            ..LinearModel::default()
        })
    }
}

// ---------------------------------------------------------------------------------------------
// The discrete PID

/// The gains of a PID, the ideal form's already multiplied out.
#[derive(Clone, Copy, Debug)]
struct PidGains {
    two_dof: bool,
    p: f64,
    i: f64,
    d: f64,
    n: f64,
    b: f64,
    c: f64,
}

/// Simulink's discrete PID (see the module docs): the output at a hit from the states and the
/// inputs at the hit, held until the next; the states advance after every output of the hit.
#[derive(Clone, Debug)]
pub(crate) struct DiscretePid {
    gains: PidGains,
    lower: f64,
    upper: f64,
    anti_windup: AntiWindup,
    sample: SampleTime,
    /// `α T` of the integrator and `1/(1 + α T N)` of the filter.
    alpha_ts_i: f64,
    filter_gain: f64,
    x_i: f64,
    x_f: f64,
    /// At the last hit: the filter's `g`, the unsaturated and the saturated output.
    g: f64,
    v: f64,
    y: f64,
}

impl DiscretePid {
    fn new(
        gains: PidGains,
        lower: f64,
        upper: f64,
        anti_windup: AntiWindup,
        sample: SampleTime,
        alpha_i: f64,
        alpha_d: f64,
    ) -> DiscretePid {
        let ts = sample.period;
        DiscretePid {
            gains,
            lower,
            upper,
            anti_windup,
            sample,
            alpha_ts_i: alpha_i * ts,
            filter_gain: 1.0 / (1.0 + alpha_d * ts * gains.n),
            x_i: 0.0,
            x_f: 0.0,
            g: 0.0,
            v: 0.0,
            y: 0.0,
        }
    }

    /// `(e_p, e_i, e_d)`.
    fn errors(&self, u: &[f64]) -> (f64, f64, f64) {
        if self.gains.two_dof {
            let (r, y) = (u[0], u[1]);
            (self.gains.b * r - y, r - y, self.gains.c * r - y)
        } else {
            (u[0], u[0], u[0])
        }
    }
}

impl Block for DiscretePid {
    fn ports(&self) -> Ports {
        let inputs: &[&str] = if self.gains.two_dof {
            &["r", "y"]
        } else {
            &["u"]
        };
        // The output at a hit reads that hit's inputs unless only a forward-Euler integral
        // term is left.
        let feedthrough = self.gains.p != 0.0
            || self.gains.d != 0.0
            || (self.gains.i != 0.0 && self.alpha_ts_i != 0.0);
        Ports::new(inputs, &["y"]).with_feedthrough(feedthrough)
    }
    fn output(&self, _t: f64, _x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = self.y;
    }
    fn sample_time(&self) -> Option<SampleTime> {
        Some(self.sample)
    }
    fn update_discrete(&mut self, _t: f64, _x: &[f64], u: &[f64]) -> Result<(), BlockError> {
        let (ep, ei, ed) = self.errors(u);
        let k = self.gains;
        self.g = (ed - self.x_f) * self.filter_gain;
        self.v = k.p * ep + self.x_i + self.alpha_ts_i * k.i * ei + k.d * k.n * self.g;
        self.y = self.v.max(self.lower).min(self.upper);
        Ok(())
    }
    fn update_after_hit(&mut self, _t: f64, u: &[f64]) {
        let ts = self.sample.period;
        let q = self.gains.i * self.errors(u).1;
        let q = match self.anti_windup {
            AntiWindup::None => q,
            // Simulink's clamping: hold while saturated and q drives further into the limit.
            AntiWindup::Clamping => {
                let into_limit =
                    (self.v > self.upper && q > 0.0) || (self.v < self.lower && q < 0.0);
                if into_limit {
                    0.0
                } else {
                    q
                }
            }
            AntiWindup::BackCalculation(kb) => q + kb * (self.y - self.v),
        };
        self.x_i += ts * q;
        self.x_f += ts * self.gains.n * self.g;
    }
    /// Unsaturated: exactly `H(e^(sT))`, `H(z) = P + I F_i(z) + D N/(1 + N F_d(z))` (per input,
    /// with the 2DOF weights), the block's own recursion on its two states, each a signal
    /// delayed by one period (`x_i`, `x_f`). Saturated at the last hit: 0, as the continuous
    /// PID (the anti-windup moves only a state the output does not see).
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        let k = self.gains;
        let (wp, wi, wd): (Vec<f64>, Vec<f64>, Vec<f64>) = if k.two_dof {
            (vec![k.b, -1.0], vec![1.0, -1.0], vec![k.c, -1.0])
        } else {
            (vec![1.0], vec![1.0], vec![1.0])
        };
        let m = wp.len();
        let mode = if self.v > self.upper {
            SatMode::Upper
        } else if self.v < self.lower {
            SatMode::Lower
        } else {
            SatMode::Linear
        };
        let describe = match mode {
            SatMode::Linear => "linear",
            SatMode::Upper => "at upper limit",
            SatMode::Lower => "at lower limit",
        };
        if mode != SatMode::Linear {
            return Some(LinearModel {
                d: vec![0.0; m],
                mode: Some(describe.to_string()),
                ..LinearModel::default()
            });
        }
        let ts = self.sample.period;
        let (fg, dn) = (self.filter_gain, k.d * k.n);
        // Columns: the inputs, then x_i[k], x_f[k]. Rows: y, x_i[k+1], x_f[k+1], from
        // g = fg (e_d - x_f), y = P e_p + x_i + α T I e_i + D N g, x_i += T I e_i,
        // x_f += T N g.
        let cols = m + 2;
        let mut d = vec![0.0; 3 * cols];
        for q in 0..m {
            d[q] = k.p * wp[q] + self.alpha_ts_i * k.i * wi[q] + dn * fg * wd[q];
            d[cols + q] = ts * k.i * wi[q];
            d[2 * cols + q] = ts * k.n * fg * wd[q];
        }
        d[m] = 1.0;
        d[m + 1] = -dn * fg;
        d[cols + m] = 1.0;
        d[2 * cols + m + 1] = 1.0 - ts * k.n * fg;
        Some(sampled_model(
            ts,
            &["x_i".to_string(), "x_f".to_string()],
            d,
            Some(describe.to_string()),
        ))
    }
    fn reset(&mut self) {
        self.x_i = 0.0;
        self.x_f = 0.0;
        self.g = 0.0;
        self.v = 0.0;
        self.y = 0.0_f64.max(self.lower).min(self.upper);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `discrete_pid` lists `pid`'s fields, only `sample_time` documented as required.
    #[test]
    fn discrete_pid_lists_pids_fields_with_sample_time_required() {
        assert_eq!(PID_PARAMS[SAMPLE_TIME_PARAM].name, "sample_time");
        assert!(PID_PARAMS[SAMPLE_TIME_PARAM].default.is_some());
        assert!(DISCRETE_PID_PARAMS[SAMPLE_TIME_PARAM].default.is_none());
        for (k, (a, b)) in PID_PARAMS.iter().zip(&DISCRETE_PID_PARAMS).enumerate() {
            assert_eq!(a.name, b.name);
            if k != SAMPLE_TIME_PARAM {
                assert_eq!((a.default, a.doc), (b.default, b.doc));
            }
        }
    }
}
