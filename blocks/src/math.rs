//! Math operations: `gain`, `sum`, `product`, `abs`, `sign`, `min_max`.
//!
//! `abs`, `sign` and `min_max` have corners. Each keeps a mode chosen in
//! [`Block::update_mode`] and frozen in between: inside a step `abs` outputs `+u` or `-u`
//! (smooth), `sign` a constant, `min_max` one chosen input; the zero-crossing functions tell the
//! engine when the frozen choice stops being the right one.
//!
//! # Exact ties
//!
//! When `update_mode` sees the input exactly on a corner (`u == 0` for `abs` and `sign`, two
//! inputs equal for `min_max`; typical at the start, when every signal is 0), no mode is right
//! on both sides, and the engine does not report a zero-crossing function leaving an exact zero
//! as a crossing. The block then marks the mode as a *tie* and outputs the exact function
//! (`|u|`, `sign(u)`, the true min or max) until its next `update_mode`. Restricted to the side
//! the input leaves to, that is smooth (`abs`, `min_max`; `sign` jumps once, right at the start
//! of the step), and the output is right whichever way the input goes. Any later crossing is
//! located as usual and ends the tie.

use blocksim_engine::block::{Block, LinearModel, Ports};
use blocksim_engine::registry::{BlockArgs, BlockType, BuildError, ParamDoc, ParamKind, Registry};

use crate::util::{integer, numbered, ports_owned, signum0, static_model};

/// Register the math blocks, in listing order.
pub(crate) fn register(registry: &mut Registry) {
    for t in [&GAIN, &SUM, &PRODUCT, &ABS, &SIGN, &MIN_MAX] {
        registry.register(*t);
    }
}

// ---------------------------------------------------------------------------------------------
// gain

pub(crate) static GAIN: BlockType = BlockType {
    name: "gain",
    summary: "Gain: y = gain u.",
    inputs: "u",
    outputs: "y",
    params: &[ParamDoc {
        name: "gain",
        kind: ParamKind::Number,
        default: None,
        doc: "The gain (finite).",
    }],
    build: build_gain,
};

/// `y = k u`.
#[derive(Clone, Debug)]
pub(crate) struct Gain {
    pub(crate) gain: f64,
}

fn build_gain(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Gain {
        gain: args.finite("gain")?,
    }))
}

impl Block for Gain {
    fn ports(&self) -> Ports {
        Ports::new(&["u"], &["y"])
    }
    fn output(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) {
        y[0] = self.gain * u[0];
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        Some(static_model(vec![self.gain], None))
    }
    fn linear_model_key(&self) -> Option<u64> {
        Some(0) // linear: one model
    }
}

// ---------------------------------------------------------------------------------------------
// sum

pub(crate) static SUM: BlockType = BlockType {
    name: "sum",
    summary: "Sum: y = Σ ±u_i, one input per sign.",
    inputs: "in1..inN, one per character of `signs`",
    outputs: "y",
    params: &[ParamDoc {
        name: "signs",
        kind: ParamKind::Text,
        default: Some("\"++\""),
        doc: "One '+' or '-' per input, in port order (e.g. \"+-\" is in1 - in2).",
    }],
    build: build_sum,
};

/// `y = Σ w_i u_i` with `w_i = ±1`.
#[derive(Clone, Debug)]
pub(crate) struct Sum {
    weights: Vec<f64>,
}

impl Sum {
    /// From a string of '+' and '-'.
    pub(crate) fn new(signs: &str) -> Result<Sum, BuildError> {
        if signs.is_empty() {
            return Err(BuildError::param(
                "signs",
                "`signs` must contain at least one '+' or '-', got \"\"",
            ));
        }
        let weights = signs
            .chars()
            .map(|c| match c {
                '+' => Ok(1.0),
                '-' => Ok(-1.0),
                _ => Err(BuildError::param(
                    "signs",
                    format!("`signs` must contain only '+' and '-', got \"{signs}\""),
                )),
            })
            .collect::<Result<Vec<f64>, _>>()?;
        Ok(Sum { weights })
    }
}

fn build_sum(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Sum::new(args.text("signs")?.unwrap_or("++"))?))
}

impl Block for Sum {
    fn ports(&self) -> Ports {
        ports_owned(numbered("in", self.weights.len()), vec!["y".into()])
    }
    fn output(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) {
        y[0] = self.weights.iter().zip(u).map(|(w, u)| w * u).sum();
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        Some(static_model(self.weights.clone(), None))
    }
    fn linear_model_key(&self) -> Option<u64> {
        Some(0) // linear: one model
    }
}

// ---------------------------------------------------------------------------------------------
// product

pub(crate) static PRODUCT: BlockType = BlockType {
    name: "product",
    summary: "Product: y = Π u_i or 1/u_i, one input per operator (division by zero gives inf).",
    inputs: "in1..inN, one per character of `ops`",
    outputs: "y",
    params: &[ParamDoc {
        name: "ops",
        kind: ParamKind::Text,
        default: Some("\"**\""),
        doc: "One '*' (multiply) or '/' (divide) per input, in port order (\"*/\" is in1 / in2, \"/\" is 1 / in1).",
    }],
    build: build_product,
};

/// `y = Π u_i^{±1}`.
#[derive(Clone, Debug)]
pub(crate) struct Product {
    /// `true` for a divisor.
    divide: Vec<bool>,
}

impl Product {
    /// From a string of '*' and '/'.
    pub(crate) fn new(ops: &str) -> Result<Product, BuildError> {
        if ops.is_empty() {
            return Err(BuildError::param(
                "ops",
                "`ops` must contain at least one '*' or '/', got \"\"",
            ));
        }
        let divide = ops
            .chars()
            .map(|c| match c {
                '*' => Ok(false),
                '/' => Ok(true),
                _ => Err(BuildError::param(
                    "ops",
                    format!("`ops` must contain only '*' and '/', got \"{ops}\""),
                )),
            })
            .collect::<Result<Vec<bool>, _>>()?;
        Ok(Product { divide })
    }
}

fn build_product(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Product::new(args.text("ops")?.unwrap_or("**"))?))
}

impl Block for Product {
    fn ports(&self) -> Ports {
        ports_owned(numbered("in", self.divide.len()), vec!["y".into()])
    }
    fn output(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) {
        let mut p = 1.0;
        for (&d, &v) in self.divide.iter().zip(u) {
            if d {
                p /= v;
            } else {
                p *= v;
            }
        }
        y[0] = p;
    }
    /// The Jacobian at `u`: `dy/du_i = Π_{j≠i} f_j · f_i'(u_i)` with `f = u` or `1/u`.
    fn linear_model(&self, _t: f64, _x: &[f64], u: &[f64]) -> Option<LinearModel> {
        let n = self.divide.len();
        let factor = |j: usize| if self.divide[j] { 1.0 / u[j] } else { u[j] };
        let d = (0..n)
            .map(|i| {
                let others: f64 = (0..n).filter(|&j| j != i).map(factor).product();
                let slope = if self.divide[i] {
                    -1.0 / (u[i] * u[i])
                } else {
                    1.0
                };
                others * slope
            })
            .collect();
        Some(static_model(d, None))
    }
}

// ---------------------------------------------------------------------------------------------
// abs

pub(crate) static ABS: BlockType = BlockType {
    name: "abs",
    summary: "Absolute value: y = |u| (zero crossing at u = 0; the sign is frozen within a step).",
    inputs: "u",
    outputs: "y",
    params: &[],
    build: build_abs,
};

/// `y = |u|`. Mode: `u >= 0` at the last event; inside a step `y = ±u`, `z = u`.
#[derive(Clone, Debug)]
pub(crate) struct Abs {
    nonnegative: bool,
    /// `u == 0` exactly at the last event: output `|u|` (see the module docs).
    tie: bool,
}

impl Default for Abs {
    fn default() -> Abs {
        Abs {
            nonnegative: true,
            tie: false,
        }
    }
}

impl Abs {}

fn build_abs(_args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Abs::default()))
}

impl Block for Abs {
    fn ports(&self) -> Ports {
        Ports::new(&["u"], &["y"]).with_zero_crossings(1)
    }
    fn output(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) {
        y[0] = if self.tie {
            u[0].abs()
        } else if self.nonnegative {
            u[0]
        } else {
            -u[0]
        };
    }
    fn zero_crossings(&self, _t: f64, _x: &[f64], u: &[f64], z: &mut [f64]) {
        z[0] = u[0];
    }
    fn update_mode(&mut self, _t: f64, _x: &mut [f64], u: &[f64]) -> bool {
        let m = u[0] >= 0.0;
        let tie = u[0] == 0.0;
        let changed = m != self.nonnegative || tie != self.tie;
        self.nonnegative = m;
        self.tie = tie;
        changed
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        Some(if self.nonnegative {
            static_model(vec![1.0], Some("u >= 0"))
        } else {
            static_model(vec![-1.0], Some("u < 0"))
        })
    }
}

// ---------------------------------------------------------------------------------------------
// sign

pub(crate) static SIGN: BlockType = BlockType {
    name: "sign",
    summary: "Sign: y = -1, 0 or +1 as u < 0, u = 0, u > 0 (zero crossing at u = 0; frozen within a step).",
    inputs: "u",
    outputs: "y",
    params: &[],
    build: build_sign,
};

/// `y = sign(u)`; the mode is the output value, chosen at events; `z = u`.
#[derive(Clone, Debug, Default)]
pub(crate) struct Sign {
    value: f64,
    /// `u == 0` exactly at the last event: output `sign(u)` itself (see the module docs).
    tie: bool,
}

impl Sign {
    /// The current mode (the output): -1, 0 or 1.
    pub(crate) fn value(&self) -> f64 {
        self.value
    }
}

fn build_sign(_args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    Ok(Box::new(Sign::default()))
}

impl Block for Sign {
    fn ports(&self) -> Ports {
        Ports::new(&["u"], &["y"]).with_zero_crossings(1)
    }
    fn output(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) {
        y[0] = if self.tie { signum0(u[0]) } else { self.value };
    }
    fn zero_crossings(&self, _t: f64, _x: &[f64], u: &[f64], z: &mut [f64]) {
        z[0] = u[0];
    }
    fn update_mode(&mut self, _t: f64, _x: &mut [f64], u: &[f64]) -> bool {
        let v = signum0(u[0]);
        let tie = v == 0.0;
        let changed = v != self.value || tie != self.tie;
        self.value = v;
        self.tie = tie;
        changed
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        let mode = if self.value > 0.0 {
            "u > 0"
        } else if self.value < 0.0 {
            "u < 0"
        } else {
            "u = 0"
        };
        Some(static_model(vec![0.0], Some(mode)))
    }
}

// ---------------------------------------------------------------------------------------------
// min_max

pub(crate) static MIN_MAX: BlockType = BlockType {
    name: "min_max",
    summary: "Minimum or maximum of the inputs (the selected input is frozen within a step; a zero crossing when another overtakes it).",
    inputs: "in1..inN (N = `inputs`)",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "function",
            kind: ParamKind::Text,
            default: None,
            doc: "\"min\" or \"max\".",
        },
        ParamDoc {
            name: "inputs",
            kind: ParamKind::Number,
            default: Some("2"),
            doc: "Number of inputs, an integer from 1 to 1000.",
        },
    ],
    build: build_min_max,
};

/// `y = max_i u_i` (or min). Mode: the index `a` of the selected input. Zero crossings:
/// `z_i = u_a - u_i` for max (`u_i - u_a` for min), `>= 0` while `a` is the right choice;
/// `z_a = 1`. When another input overtakes, its `z_i` turns negative.
#[derive(Clone, Debug)]
pub(crate) struct MinMax {
    max: bool,
    n: usize,
    active: usize,
    /// Another input equalled the selected one at the last event: output the exact min or
    /// max (see the module docs).
    tie: bool,
}

impl MinMax {
    pub(crate) fn new(max: bool, n: usize) -> MinMax {
        MinMax {
            max,
            n,
            active: 0,
            tie: false,
        }
    }
    /// The current mode: index of the selected input.
    #[cfg(test)]
    pub(crate) fn active(&self) -> usize {
        self.active
    }
    /// Does `a` beat `b` strictly?
    fn beats(&self, a: f64, b: f64) -> bool {
        if self.max {
            a > b
        } else {
            a < b
        }
    }
}

fn build_min_max(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    let max = match args.text("function")? {
        Some("max") => true,
        Some("min") => false,
        Some(other) => {
            return Err(BuildError::param(
                "function",
                format!("`function` must be \"min\" or \"max\", got \"{other}\""),
            ))
        }
        None => {
            return Err(BuildError::param(
                "function",
                "missing required parameter `function` (\"min\" or \"max\")",
            ))
        }
    };
    let n = integer("inputs", args.number_or("inputs", 2.0)?, 1, 1000)? as usize;
    Ok(Box::new(MinMax::new(max, n)))
}

impl Block for MinMax {
    fn ports(&self) -> Ports {
        let z = if self.n > 1 { self.n } else { 0 };
        ports_owned(numbered("in", self.n), vec!["y".into()]).with_zero_crossings(z)
    }
    fn output(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) {
        y[0] = if self.tie {
            let first = u[0];
            u[1..self.n]
                .iter()
                .fold(first, |a, &b| if self.beats(b, a) { b } else { a })
        } else {
            u[self.active]
        };
    }
    fn zero_crossings(&self, _t: f64, _x: &[f64], u: &[f64], z: &mut [f64]) {
        if self.n < 2 {
            return;
        }
        let ua = u[self.active];
        for (i, (zi, &ui)) in z.iter_mut().zip(u).enumerate() {
            *zi = if i == self.active {
                1.0
            } else if self.max {
                ua - ui
            } else {
                ui - ua
            };
        }
    }
    /// Selects the best input; on a tie keeps the current one, else the lowest index.
    fn update_mode(&mut self, _t: f64, _x: &mut [f64], u: &[f64]) -> bool {
        let mut best = self.active;
        for (i, &ui) in u.iter().enumerate().take(self.n) {
            if self.beats(ui, u[best]) {
                best = i;
            }
        }
        let tie = u
            .iter()
            .take(self.n)
            .enumerate()
            .any(|(i, &ui)| i != best && ui == u[best]);
        let changed = best != self.active || tie != self.tie;
        self.active = best;
        self.tie = tie;
        changed
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        let mut d = vec![0.0; self.n];
        d[self.active] = 1.0;
        let mode = format!("in{} selected", self.active + 1);
        Some(static_model(d, Some(&mode)))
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
    fn gain_and_sum() {
        let g = Gain { gain: -2.5 };
        assert_eq!(out(&g, &[4.0]), -10.0);
        let s = Sum::new("+-+").unwrap();
        assert_eq!(s.ports().inputs, vec!["in1", "in2", "in3"]);
        assert_eq!(out(&s, &[1.0, 2.0, 4.0]), 3.0);
        assert_eq!(
            s.linear_model(0.0, &[], &[]).unwrap().d,
            vec![1.0, -1.0, 1.0]
        );
        let e = Sum::new("+x").unwrap_err();
        assert_eq!(e.param.as_deref(), Some("signs"));
        assert!(
            e.message.contains("only '+' and '-', got \"+x\""),
            "{}",
            e.message
        );
        assert!(Sum::new("").is_err());
        assert!(Sum::new("+|-").is_err());
    }

    #[test]
    fn product_and_its_jacobian() {
        let p = Product::new("*/*").unwrap();
        let u = [3.0, 2.0, 5.0];
        assert_eq!(out(&p, &u), 7.5);
        let d = p.linear_model(0.0, &[], &u).unwrap().d;
        // y = a c / b: dy/da = c/b, dy/db = -a c / b^2, dy/dc = a/b.
        let expect = [2.5, -15.0 / 4.0, 1.5];
        for (a, e) in d.iter().zip(expect) {
            assert!((a - e).abs() < 1e-15);
        }
        assert_eq!(out(&Product::new("/").unwrap(), &[4.0]), 0.25);
        assert_eq!(
            out(&Product::new("*/").unwrap(), &[1.0, 0.0]),
            f64::INFINITY
        );
        assert!(Product::new("*x").is_err());
        // Jacobian where one factor is zero: d(a b)/da = b even at a = 0.
        let d = Product::new("**")
            .unwrap()
            .linear_model(0.0, &[], &[0.0, 3.0])
            .unwrap()
            .d;
        assert_eq!(d, vec![3.0, 0.0]);
    }

    #[test]
    fn abs_mode_frozen_within_step() {
        let mut a = Abs::default();
        a.update_mode(0.0, &mut [], &[2.0]);
        assert_eq!(out(&a, &[2.0]), 2.0);
        // Frozen mode: smooth continuation past zero until the engine switches the mode.
        assert_eq!(out(&a, &[-0.5]), -0.5);
        let mut z = [0.0];
        a.zero_crossings(0.0, &[], &[-0.5], &mut z);
        assert_eq!(z[0], -0.5);
        assert!(a.update_mode(0.0, &mut [], &[-1e-12]));
        assert_eq!(out(&a, &[-0.5]), 0.5);
        assert_eq!(a.linear_model(0.0, &[], &[-1.0]).unwrap().d, vec![-1.0]);
        // Tie at exactly 0: |u| either way.
        a.update_mode(0.0, &mut [], &[0.0]);
        assert_eq!((out(&a, &[-0.5]), out(&a, &[0.25])), (0.5, 0.25));
    }

    #[test]
    fn sign_modes() {
        let mut s = Sign::default();
        s.update_mode(0.0, &mut [], &[0.0]);
        assert_eq!(s.value(), 0.0);
        // Tie at exactly 0: the exact sign, whichever way u leaves.
        assert_eq!(out(&s, &[0.0]), 0.0);
        assert_eq!(out(&s, &[3.0]), 1.0);
        assert_eq!(out(&s, &[-3.0]), -1.0);
        assert!(s.update_mode(0.0, &mut [], &[3.0]));
        // Decided: frozen within the step.
        assert_eq!(out(&s, &[-3.0]), 1.0);
        assert!(s.update_mode(0.0, &mut [], &[-3.0]));
        assert_eq!(out(&s, &[-3.0]), -1.0);
        assert!(!s.update_mode(0.0, &mut [], &[-1.0]));
    }

    #[test]
    fn min_max_selection_and_crossings() {
        let mut m = MinMax::new(true, 3);
        m.update_mode(0.0, &mut [], &[1.0, 5.0, 2.0]);
        assert_eq!(m.active(), 1);
        assert_eq!(out(&m, &[1.0, 5.0, 2.0]), 5.0);
        let mut z = [0.0; 3];
        m.zero_crossings(0.0, &[], &[1.0, 5.0, 2.0], &mut z);
        assert_eq!(z, [4.0, 1.0, 3.0]);
        // in3 overtakes: its crossing turns negative.
        m.zero_crossings(0.0, &[], &[1.0, 5.0, 6.0], &mut z);
        assert!(z[2] < 0.0 && z[0] > 0.0);
        assert!(m.update_mode(0.0, &mut [], &[1.0, 5.0, 5.0 + 1e-12]));
        assert_eq!(m.active(), 2);
        // A tie keeps the current selection, and outputs the exact max while it lasts.
        m.update_mode(0.0, &mut [], &[1.0, 5.0, 5.0]);
        assert_eq!(m.active(), 2);
        assert_eq!(out(&m, &[1.0, 5.5, 5.0]), 5.5);
        assert!(m.update_mode(0.0, &mut [], &[1.0, 5.0, 6.0]));
        assert_eq!(out(&m, &[1.0, 6.5, 6.0]), 6.0);
        let lm = m.linear_model(0.0, &[], &[]).unwrap();
        assert_eq!(lm.d, vec![0.0, 0.0, 1.0]);
        assert_eq!(lm.mode.as_deref(), Some("in3 selected"));

        let mut m = MinMax::new(false, 2);
        m.update_mode(0.0, &mut [], &[3.0, -1.0]);
        assert_eq!(out(&m, &[3.0, -1.0]), -1.0);
        m.zero_crossings(0.0, &[], &[3.0, -1.0], &mut z[..2]);
        assert_eq!(&z[..2], &[4.0, 1.0]);
        // Single input: no crossings.
        assert_eq!(MinMax::new(true, 1).ports().zero_crossings, 0);
    }
}
