//! Continuous dynamics: `integrator`, `integrator_limited`, `transfer_fcn`, `state_space`,
//! `transport_delay`.

use blocksim_engine::block::{Block, LinearModel, Ports, TransportDelay};
use blocksim_engine::load::spec::Value;
use blocksim_engine::load::tf::TransferFunction;
use blocksim_engine::registry::{
    value_to_number, BlockArgs, BlockType, BuildError, ParamDoc, ParamKind, Registry,
};

use crate::util::{non_negative, not_nan, numbered};

/// Register the continuous blocks, in listing order.
pub(crate) fn register(registry: &mut Registry) {
    for t in [
        &INTEGRATOR,
        &INTEGRATOR_LIMITED,
        &TRANSFER_FCN,
        &STATE_SPACE,
        &TRANSPORT_DELAY,
        &VARIABLE_TRANSPORT_DELAY,
    ] {
        registry.register(*t);
    }
}

// ---------------------------------------------------------------------------------------------
// integrator

pub(crate) static INTEGRATOR: BlockType = BlockType {
    name: "integrator",
    summary: "Integrator: dx = u, y = x.",
    inputs: "u",
    outputs: "y",
    params: &[ParamDoc {
        name: "initial",
        kind: ParamKind::Number,
        default: Some("0"),
        doc: "Initial state.",
    }],
    build: build_integrator,
};

/// `dx = u`, `y = x`; no direct feedthrough.
#[derive(Clone, Debug)]
pub(crate) struct Integrator {
    pub(crate) initial: f64,
}

fn build_integrator(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Integrator {
        initial: args.finite_or("initial", 0.0)?,
    }))
}

impl Block for Integrator {
    fn ports(&self) -> Ports {
        Ports::new(&["u"], &["y"])
            .with_states(1)
            .with_feedthrough(false)
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0[0] = self.initial;
    }
    fn output(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = x[0];
    }
    fn derivative(&self, _t: f64, _x: &[f64], u: &[f64], dx: &mut [f64]) {
        dx[0] = u[0];
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        Some(LinearModel {
            a: vec![0.0],
            b: vec![1.0],
            c: vec![1.0],
            d: vec![0.0],
            mode: None,
            ..LinearModel::default()
        })
    }
    fn linear_model_key(&self) -> Option<u64> {
        Some(0) // linear: one model
    }
}

// ---------------------------------------------------------------------------------------------
// integrator_limited

pub(crate) static INTEGRATOR_LIMITED: BlockType = BlockType {
    name: "integrator_limited",
    summary: "Integrator with state limits (no windup): dx = u inside [lower, upper]; at a limit the state stays there while u points outward and leaves as soon as u turns.",
    inputs: "u",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "lower",
            kind: ParamKind::Number,
            default: None,
            doc: "Lower limit of the state (may be -inf).",
        },
        ParamDoc {
            name: "upper",
            kind: ParamKind::Number,
            default: None,
            doc: "Upper limit of the state, > `lower` (may be inf).",
        },
        ParamDoc {
            name: "initial",
            kind: ParamKind::Number,
            default: Some("0"),
            doc: "Initial state, within [lower, upper].",
        },
    ],
    build: build_integrator_limited,
};

/// The mode of a limited integrator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LimitMode {
    /// `dx = u`; `z = [x - lower, x - upper]` (positive, negative inside).
    Free,
    /// Held at `lower` while `u <= 0`: `dx = 0`, `y = lower`, `z = [u, -1]`.
    AtLower,
    /// Held at `upper` while `u >= 0`: `dx = 0`, `y = upper`, `z = [1, u]`.
    AtUpper,
    /// On `lower` with `u == 0` exactly at the last event (typical at the start): the input may
    /// leave either way, and the engine does not report a zero-crossing function leaving an
    /// exact zero as a crossing, so the block integrates the exact one-sided dynamics
    /// `dx = max(u, 0)`, `y = x`, with the free mode's `z` until its next `update_mode`.
    TouchLower,
    /// On `upper` with `u == 0` exactly: `dx = min(u, 0)`, `y = x`, `z` as when free.
    TouchUpper,
}

/// A limited integrator. `z[0]` always watches the lower limit and `z[1]` the upper one.
#[derive(Clone, Debug)]
pub struct IntegratorLimited {
    pub(crate) lower: f64,
    pub(crate) upper: f64,
    pub(crate) initial: f64,
    mode: LimitMode,
}

impl IntegratorLimited {
    /// Checks `lower < upper` and `lower <= initial <= upper`.
    pub fn new(lower: f64, upper: f64, initial: f64) -> Result<IntegratorLimited, BuildError> {
        if lower.is_nan() || upper.is_nan() || lower >= upper {
            return Err(BuildError::param(
                "upper",
                format!("`upper` ({upper}) must be > `lower` ({lower})"),
            ));
        }
        if !initial.is_finite() || initial < lower || initial > upper {
            return Err(BuildError::param(
                "initial",
                format!(
                    "`initial` ({initial}) must lie within [`lower`, `upper`] = [{lower}, {upper}]"
                ),
            ));
        }
        Ok(IntegratorLimited {
            lower,
            upper,
            initial,
            mode: LimitMode::Free,
        })
    }

    /// The current mode.
    pub fn mode(&self) -> LimitMode {
        self.mode
    }
}

fn build_integrator_limited(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(IntegratorLimited::new(
        not_nan(args, "lower")?,
        not_nan(args, "upper")?,
        args.finite_or("initial", 0.0)?,
    )?))
}

impl Block for IntegratorLimited {
    fn ports(&self) -> Ports {
        Ports::new(&["u"], &["y"])
            .with_states(1)
            .with_feedthrough(false)
            .with_zero_crossings(2)
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0[0] = self.initial;
    }
    fn output(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = match self.mode {
            LimitMode::Free | LimitMode::TouchLower | LimitMode::TouchUpper => x[0],
            LimitMode::AtLower => self.lower,
            LimitMode::AtUpper => self.upper,
        };
    }
    fn derivative(&self, _t: f64, _x: &[f64], u: &[f64], dx: &mut [f64]) {
        dx[0] = match self.mode {
            LimitMode::Free => u[0],
            LimitMode::AtLower | LimitMode::AtUpper => 0.0,
            LimitMode::TouchLower => u[0].max(0.0),
            LimitMode::TouchUpper => u[0].min(0.0),
        };
    }
    fn zero_crossings(&self, _t: f64, x: &[f64], u: &[f64], z: &mut [f64]) {
        match self.mode {
            LimitMode::Free | LimitMode::TouchLower | LimitMode::TouchUpper => {
                z[0] = x[0] - self.lower;
                z[1] = x[0] - self.upper;
            }
            LimitMode::AtLower => {
                z[0] = u[0];
                z[1] = -1.0;
            }
            LimitMode::AtUpper => {
                z[0] = 1.0;
                z[1] = u[0];
            }
        }
    }
    /// Clamps a state that overshot a limit (the engine calls this just past the crossing,
    /// where `x` may exceed the limit by rounding) and holds it there while `u` points outward.
    fn update_mode(&mut self, _t: f64, x: &mut [f64], u: &[f64]) -> bool {
        let before = (self.mode, x[0]);
        self.mode = if x[0] >= self.upper {
            x[0] = self.upper;
            if u[0] > 0.0 {
                LimitMode::AtUpper
            } else if u[0] == 0.0 {
                LimitMode::TouchUpper
            } else {
                LimitMode::Free
            }
        } else if x[0] <= self.lower {
            x[0] = self.lower;
            if u[0] < 0.0 {
                LimitMode::AtLower
            } else if u[0] == 0.0 {
                LimitMode::TouchLower
            } else {
                LimitMode::Free
            }
        } else {
            LimitMode::Free
        };
        before != (self.mode, x[0])
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        let (b, mode) = match self.mode {
            LimitMode::Free => (1.0, "free"),
            LimitMode::AtLower | LimitMode::TouchLower => (0.0, "at lower limit"),
            LimitMode::AtUpper | LimitMode::TouchUpper => (0.0, "at upper limit"),
        };
        Some(LinearModel {
            a: vec![0.0],
            b: vec![b],
            c: vec![1.0],
            d: vec![0.0],
            mode: Some(mode.to_string()),
            ..LinearModel::default()
        })
    }
    fn linear_model_key(&self) -> Option<u64> {
        Some(self.mode as u64)
    }
}

// ---------------------------------------------------------------------------------------------
// transfer_fcn

pub(crate) static TRANSFER_FCN: BlockType = BlockType {
    name: "transfer_fcn",
    summary: "Proper rational transfer function num(s)/den(s), realised in scaled controllable canonical form (zero initial state).",
    inputs: "u",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "tf",
            kind: ParamKind::TransferFunction,
            default: None,
            doc: "Rational expression in s, e.g. \"(1 + b1*s)/(1 + To*s)^2\"; or give `num` and `den`.",
        },
        ParamDoc {
            name: "num",
            kind: ParamKind::NumberList,
            default: None,
            doc: "Numerator coefficients, highest power first (with `den`, instead of `tf`).",
        },
        ParamDoc {
            name: "den",
            kind: ParamKind::NumberList,
            default: None,
            doc: "Denominator coefficients, highest power first (with `num`, instead of `tf`).",
        },
    ],
    build: build_transfer_fcn,
};

/// A state-space realisation of `num/den`.
///
/// With `n = deg den`, the denominator normalised to be monic (`s^n + α_{n-1} s^{n-1} + ... +
/// α_0`), `D = β_n` (the normalised numerator's `s^n` coefficient, zero when strictly proper)
/// and `c(s) = β(s) - D α(s)` the strictly proper remainder, the controllable canonical form
/// has states `ξ, ξ', ..., ξ^{(n-1)}` with `den(d/dt) ξ = u`. Those states differ in scale by
/// powers of the poles' magnitude (a plant with poles at 100 rad/s has `ξ'''` a million times
/// `ξ'`), which hurts an adaptive solver's error control. The states are therefore scaled:
/// `x_i = ω^{n-i} ξ^{(i)}` with `ω` a power of two close to the geometric mean of the poles'
/// magnitudes (`|α_0|^{1/n}`), so that for `(1 + τ s)^n` every state has the size of the input
/// at DC and `A = ω · companion(binomials)`. Powers of two scale exactly, so this is the
/// textbook realisation up to a similarity transform with no rounding at all:
///
/// ```text
/// dx_i     = ω x_{i+1}                                   (i < n-1)
/// dx_{n-1} = -Σ α_i ω^{i+1-n} x_i + ω u
/// y        = Σ c_i ω^{i-n} x_i + D u
/// ```
#[derive(Clone, Debug)]
pub struct TransferFcn {
    /// Number of states, `deg den`.
    n: usize,
    /// The scaling (a power of two).
    omega: f64,
    /// Last row of `A`.
    last_row: Vec<f64>,
    /// `B[n-1]` (= ω); the rest of `B` is zero.
    b_last: f64,
    /// `C`.
    c: Vec<f64>,
    /// `D`.
    d: f64,
}

impl TransferFcn {
    /// Realise a proper transfer function. Checks the shape and finiteness of the coefficients
    /// (the engine's parser already does; this keeps a hand-made value from panicking).
    pub fn new(tf: &TransferFunction) -> Result<TransferFcn, BuildError> {
        let den = &tf.den.0;
        let mut num: &[f64] = &tf.num.0;
        while num.last() == Some(&0.0) {
            num = &num[..num.len() - 1];
        }
        if den.iter().chain(num).any(|c| !c.is_finite()) {
            return Err(BuildError::param(
                "tf",
                "the transfer function's coefficients must be finite",
            ));
        }
        let an = match den.last() {
            Some(&a) if a != 0.0 => a,
            _ => return Err(BuildError::param(
                "tf",
                "the denominator must be a non-zero polynomial with a non-zero leading coefficient",
            )),
        };
        let n = den.len() - 1;
        if num.len() > den.len() {
            return Err(BuildError::param(
                "tf",
                format!(
                    "the transfer function must be proper: numerator degree {} > denominator degree {n}",
                    num.len() - 1
                ),
            ));
        }
        let alpha: Vec<f64> = den[..n].iter().map(|a| a / an).collect();
        let beta: Vec<f64> = (0..=n)
            .map(|i| num.get(i).map_or(0.0, |b| b / an))
            .collect();
        let d = beta[n];
        let omega = scaling(&alpha);
        let n_i = n as i32;
        let last_row = (0..n)
            .map(|i| -alpha[i] * omega.powi(i as i32 + 1 - n_i))
            .collect();
        let c = (0..n)
            .map(|i| (beta[i] - d * alpha[i]) * omega.powi(i as i32 - n_i))
            .collect();
        Ok(TransferFcn {
            n,
            omega,
            last_row,
            b_last: omega,
            c,
            d,
        })
    }

    /// The number of states.
    pub fn states(&self) -> usize {
        self.n
    }

    /// The dense matrices `(A, B, C, D)`, row-major.
    pub fn matrices(&self) -> LinearModel {
        let n = self.n;
        let mut a = vec![0.0; n * n];
        for i in 0..n.saturating_sub(1) {
            a[i * n + i + 1] = self.omega;
        }
        if n > 0 {
            a[(n - 1) * n..].copy_from_slice(&self.last_row);
        }
        let mut b = vec![0.0; n];
        if n > 0 {
            b[n - 1] = self.b_last;
        }
        LinearModel {
            a,
            b,
            c: self.c.clone(),
            d: vec![self.d],
            mode: None,
            ..LinearModel::default()
        }
    }
}

/// A power of two near the geometric mean of the poles' magnitudes of the monic polynomial
/// with lower coefficients `alpha`: `|α_k|^{1/(n-k)}` for the lowest non-zero `α_k` (poles at
/// the origin do not count), 1 when every `α_k` is zero.
fn scaling(alpha: &[f64]) -> f64 {
    let n = alpha.len();
    match alpha.iter().position(|&a| a != 0.0) {
        None => 1.0,
        Some(k) => {
            let log2 = alpha[k].abs().log2() / (n - k) as f64;
            2f64.powi(log2.round().clamp(-300.0, 300.0) as i32)
        }
    }
}

fn build_transfer_fcn(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    let tf = args.transfer_function("tf")?;
    Ok(Box::new(TransferFcn::new(&tf)?))
}

impl Block for TransferFcn {
    fn ports(&self) -> Ports {
        Ports::new(&["u"], &["y"])
            .with_states(self.n)
            .with_feedthrough(self.d != 0.0)
    }
    fn output(&self, _t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        let mut v: f64 = self.c.iter().zip(x).map(|(c, x)| c * x).sum();
        if self.d != 0.0 {
            v += self.d * u[0];
        }
        y[0] = v;
    }
    fn derivative(&self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let n = self.n;
        if n == 0 {
            return;
        }
        for i in 0..n - 1 {
            dx[i] = self.omega * x[i + 1];
        }
        let s: f64 = self.last_row.iter().zip(x).map(|(a, x)| a * x).sum();
        dx[n - 1] = s + self.b_last * u[0];
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        Some(self.matrices())
    }
    fn linear_model_key(&self) -> Option<u64> {
        Some(0) // linear: one model
    }
}

// ---------------------------------------------------------------------------------------------
// state_space

pub(crate) static STATE_SPACE: BlockType = BlockType {
    name: "state_space",
    summary: "Linear state space: dx = A x + B u, y = C x + D u (inputs in1..inM, outputs out1..outP).",
    inputs: "in1..inM (M = columns of `b`)",
    outputs: "out1..outP (P = rows of `c`)",
    params: &[
        ParamDoc {
            name: "a",
            kind: ParamKind::Matrix,
            default: None,
            doc: "State matrix, n x n, as a list of rows: [[a11, a12], [a21, a22]] (a number for 1 x 1).",
        },
        ParamDoc {
            name: "b",
            kind: ParamKind::Matrix,
            default: None,
            doc: "Input matrix, n x M, as a list of rows (a column is [[b1], [b2]]).",
        },
        ParamDoc {
            name: "c",
            kind: ParamKind::Matrix,
            default: None,
            doc: "Output matrix, P x n, as a list of rows.",
        },
        ParamDoc {
            name: "d",
            kind: ParamKind::Matrix,
            default: Some("zeros"),
            doc: "Feedthrough matrix, P x M, as a list of rows; input j has direct feedthrough when column j has a non-zero.",
        },
        ParamDoc {
            name: "initial",
            kind: ParamKind::NumberList,
            default: Some("zeros"),
            doc: "Initial state, a list of n numbers.",
        },
    ],
    build: build_state_space,
};

/// `dx = A x + B u`, `y = C x + D u`, dense row-major.
#[derive(Clone, Debug)]
pub(crate) struct StateSpace {
    pub(crate) n: usize,
    pub(crate) m: usize,
    pub(crate) p: usize,
    pub(crate) a: Vec<f64>,
    pub(crate) b: Vec<f64>,
    pub(crate) c: Vec<f64>,
    pub(crate) d: Vec<f64>,
    pub(crate) x0: Vec<f64>,
}

pub(crate) type Matrix = Vec<Vec<f64>>;

fn check_rows(
    name: &str,
    m: &Matrix,
    rows: usize,
    cols: usize,
    why: &str,
) -> Result<(), BuildError> {
    let shape_err = |got: String| {
        BuildError::param(
            name,
            format!("`{name}` must be {rows} x {cols} ({why}), {got}"),
        )
    };
    if m.len() != rows {
        return Err(shape_err(format!("got {} rows", m.len())));
    }
    for (i, r) in m.iter().enumerate() {
        if r.len() != cols {
            return Err(shape_err(format!("row {} has {} entries", i + 1, r.len())));
        }
        if let Some(v) = r.iter().find(|v| !v.is_finite()) {
            return Err(BuildError::param(
                name,
                format!(
                    "`{name}` must contain finite numbers, row {} has {v}",
                    i + 1
                ),
            ));
        }
    }
    Ok(())
}

impl StateSpace {
    /// Checks the shapes: `a` n x n (n >= 1), `b` n x M (M >= 1), `c` P x n (P >= 1), `d`
    /// P x M (zeros when `None`), `initial` n long (zeros when `None`).
    pub(crate) fn new(
        a: Matrix,
        b: Matrix,
        c: Matrix,
        d: Option<Matrix>,
        initial: Option<Vec<f64>>,
    ) -> Result<StateSpace, BuildError> {
        let n = a.len();
        if n == 0 {
            return Err(BuildError::param(
                "a",
                "`a` must be a non-empty square matrix (at least one state); for a static gain use `gain`",
            ));
        }
        check_rows("a", &a, n, n, "states x states, square")?;
        let m = b.first().map_or(0, Vec::len);
        if m == 0 {
            return Err(BuildError::param(
                "b",
                format!("`b` must be {n} x M with M >= 1 inputs (one row per state, from `a`), as a list of rows such as [[1], [0]]"),
            ));
        }
        check_rows("b", &b, n, m, "states from `a` x inputs from row 1 of `b`")?;
        let p = c.len();
        if p == 0 {
            return Err(BuildError::param(
                "c",
                format!("`c` must be P x {n} with P >= 1 outputs (one column per state, from `a`)"),
            ));
        }
        check_rows("c", &c, p, n, "outputs x states from `a`")?;
        let d = match d {
            Some(d) => {
                check_rows("d", &d, p, m, "outputs from `c` x inputs from `b`")?;
                d
            }
            None => vec![vec![0.0; m]; p],
        };
        let x0 = match initial {
            Some(x0) => {
                if x0.len() != n {
                    return Err(BuildError::param(
                        "initial",
                        format!(
                            "`initial` must have {n} entries (one per state, from `a`), got {}",
                            x0.len()
                        ),
                    ));
                }
                if let Some(v) = x0.iter().find(|v| !v.is_finite()) {
                    return Err(BuildError::param(
                        "initial",
                        format!("`initial` must contain finite numbers, got {v}"),
                    ));
                }
                x0
            }
            None => vec![0.0; n],
        };
        let flat = |m: Matrix| m.into_iter().flatten().collect::<Vec<f64>>();
        Ok(StateSpace {
            n,
            m,
            p,
            a: flat(a),
            b: flat(b),
            c: flat(c),
            d: flat(d),
            x0,
        })
    }
}

/// A matrix field: a list of rows (each a list of numbers or expressions), or a single number
/// for a 1 x 1 matrix.
pub(crate) fn matrix_field(args: &BlockArgs, name: &str) -> Result<Option<Matrix>, BuildError> {
    let scope = args.scope();
    let num = |v: &Value| value_to_number(v, scope).map_err(|m| BuildError::param(name, m));
    match args.value(name) {
        None => Ok(None),
        Some(v @ (Value::Number(_) | Value::Text(_))) => Ok(Some(vec![vec![num(v)?]])),
        Some(Value::List(rows)) => rows
            .iter()
            .enumerate()
            .map(|(i, row)| match row {
                Value::List(items) => items.iter().map(num).collect::<Result<Vec<f64>, _>>(),
                other => Err(BuildError::param(
                    name,
                    format!(
                        "`{name}` must be a list of rows such as [[1, 0], [0, 1]] (a column is [[1], [0]]); entry {} is {}, not a list",
                        i + 1,
                        other.kind()
                    ),
                )),
            })
            .collect::<Result<Matrix, _>>()
            .map(Some),
        Some(other) => Err(BuildError::param(
            name,
            format!("`{name}` must be a list of rows such as [[1, 0], [0, 1]], found {}", other.kind()),
        )),
    }
}

pub(crate) fn required_matrix(args: &BlockArgs, name: &str) -> Result<Matrix, BuildError> {
    matrix_field(args, name)?.ok_or_else(|| {
        BuildError::param(
            name,
            format!("missing required parameter `{name}` (a list of rows)"),
        )
    })
}

fn build_state_space(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    let a = required_matrix(args, "a")?;
    let b = required_matrix(args, "b")?;
    let c = required_matrix(args, "c")?;
    let d = matrix_field(args, "d")?;
    let initial = args.numbers("initial")?;
    Ok(Box::new(StateSpace::new(a, b, c, d, initial)?))
}

impl Block for StateSpace {
    fn ports(&self) -> Ports {
        let feedthrough = (0..self.m)
            .map(|j| (0..self.p).any(|i| self.d[i * self.m + j] != 0.0))
            .collect();
        Ports {
            inputs: numbered("in", self.m),
            outputs: numbered("out", self.p),
            feedthrough,
            states: self.n,
            zero_crossings: 0,
            ..Ports::default()
        }
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0.copy_from_slice(&self.x0);
    }
    fn output(&self, _t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        for (i, yi) in y.iter_mut().enumerate().take(self.p) {
            let crow = &self.c[i * self.n..(i + 1) * self.n];
            let mut v: f64 = crow.iter().zip(x).map(|(c, x)| c * x).sum();
            let drow = &self.d[i * self.m..(i + 1) * self.m];
            for (&dij, &uj) in drow.iter().zip(u) {
                // Skip zero entries: an input without feedthrough may be stale here.
                if dij != 0.0 {
                    v += dij * uj;
                }
            }
            *yi = v;
        }
    }
    fn derivative(&self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        for (i, dxi) in dx.iter_mut().enumerate().take(self.n) {
            let arow = &self.a[i * self.n..(i + 1) * self.n];
            let brow = &self.b[i * self.m..(i + 1) * self.m];
            *dxi = arow.iter().zip(x).map(|(a, x)| a * x).sum::<f64>()
                + brow.iter().zip(u).map(|(b, u)| b * u).sum::<f64>();
        }
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        Some(LinearModel {
            a: self.a.clone(),
            b: self.b.clone(),
            c: self.c.clone(),
            d: self.d.clone(),
            mode: None,
            ..LinearModel::default()
        })
    }
    fn linear_model_key(&self) -> Option<u64> {
        Some(0) // linear: one model
    }
}

// ---------------------------------------------------------------------------------------------
// transport_delay

pub(crate) static TRANSPORT_DELAY: BlockType = BlockType {
    name: "transport_delay",
    summary: "Transport delay: y(t) = u(t - delay), `initial` until start + delay (the engine keeps the history).",
    inputs: "u",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "delay",
            kind: ParamKind::Number,
            default: None,
            doc: "The delay, >= 0 and finite (0 makes the block a wire).",
        },
        ParamDoc {
            name: "initial",
            kind: ParamKind::Number,
            default: Some("0"),
            doc: "Output until start + delay.",
        },
    ],
    build: build_transport_delay,
};

/// A transport delay. The engine keeps the input's history and computes the output; this
/// block only describes itself. Its `output` (`initial`) is a fallback the engine never needs.
#[derive(Clone, Debug)]
pub(crate) struct TransportDelayBlock {
    pub(crate) delay: f64,
    pub(crate) initial: f64,
}

impl TransportDelayBlock {
    /// Checks `delay >= 0` and finite.
    pub(crate) fn new(delay: f64, initial: f64) -> Result<TransportDelayBlock, BuildError> {
        non_negative("delay", delay)?;
        Ok(TransportDelayBlock { delay, initial })
    }
}

fn build_transport_delay(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(TransportDelayBlock::new(
        args.number("delay")?,
        args.finite_or("initial", 0.0)?,
    )?))
}

impl Block for TransportDelayBlock {
    fn ports(&self) -> Ports {
        Ports::new(&["u"], &["y"]).with_feedthrough(self.delay == 0.0)
    }
    fn output(&self, _t: f64, _x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = self.initial;
    }
    fn transport_delay(&self) -> Option<TransportDelay> {
        Some(TransportDelay {
            delay: self.delay,
            initial: self.initial,
        })
    }
    /// A zero delay is the identity; a positive delay has no finite-dimensional linear model
    /// (the linear analysis sees [`Block::transport_delay`] and treats it itself).
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        (self.delay == 0.0).then(|| crate::util::static_model(vec![1.0], None))
    }
}

// ---------------------------------------------------------------------------------------------
// variable_transport_delay

pub(crate) static VARIABLE_TRANSPORT_DELAY: BlockType = BlockType {
    name: "variable_transport_delay",
    summary: "Variable transport delay, as Simulink's Variable Transport Delay: y(t) = u(t - τ(t)) with τ the `delay` input clamped to [0, max_delay] (Simulink also clamps, with a warning; we clamp silently), read from the same error-controlled history as transport_delay; `initial` while t - τ is before the start. Jumps of u reach y at t - τ(t) = t_jump, a time nobody knows in advance: unlike transport_delay they are not landed on, so the step there is found by error control only. When τ is shorter than the current step the output is the newest history point (the input at the step's start), not u(t - τ): u has no direct feedthrough, so the block breaks algebraic loops; τ does have direct feedthrough. No linear model.",
    inputs: "u (the delayed signal), delay (τ, seconds)",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "max_delay",
            kind: ParamKind::Number,
            default: None,
            doc: "Largest delay, > 0 and finite: τ is clamped to it and the engine keeps this much history.",
        },
        ParamDoc {
            name: "initial",
            kind: ParamKind::Number,
            default: Some("0"),
            doc: "Output while t - τ(t) is before the start, finite.",
        },
    ],
    build: build_variable_transport_delay,
};

/// A variable transport delay. The engine keeps the input's history (over `max_delay`) and
/// reads it at the lag its second input gives; this block only describes itself. Its
/// `output` (`initial`) is a fallback the engine never needs.
#[derive(Clone, Debug)]
pub(crate) struct VariableTransportDelay {
    pub(crate) max_delay: f64,
    pub(crate) initial: f64,
}

fn build_variable_transport_delay(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    let max_delay = args.number("max_delay")?;
    if !(max_delay.is_finite() && max_delay > 0.0) {
        return Err(BuildError::param(
            "max_delay",
            format!("`max_delay` must be > 0 and finite, got {max_delay} (for no delay, wire the signal directly)"),
        ));
    }
    Ok(Box::new(VariableTransportDelay {
        max_delay,
        initial: args.finite_or("initial", 0.0)?,
    }))
}

impl Block for VariableTransportDelay {
    fn ports(&self) -> Ports {
        let mut ports = Ports::new(&["u", "delay"], &["y"]);
        ports.feedthrough = vec![false, true];
        ports
    }
    fn output(&self, _t: f64, _x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = self.initial;
    }
    fn variable_transport_delay(&self) -> Option<TransportDelay> {
        Some(TransportDelay {
            delay: self.max_delay,
            initial: self.initial,
        })
    }
}
