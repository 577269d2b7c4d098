//! `fcn`: an expression of the inputs `u1..un` and the diagram's parameters, in the engine's
//! expression language ([`blocksim_engine::load::expr`]), like Simulink's Fcn block.
//!
//! At build time the parsed expression is compiled into a tree whose names are resolved:
//! `u1..un` become input slots, parameters and `pi`/`e` become numbers, and any call whose
//! arguments are all numbers (the paper's tuning rules included) is evaluated once. Evaluation
//! then walks that tree with no allocation and no name lookup.
//!
//! Every function of the registry the diagram is compiled with may be called, of the inputs
//! too: the built-in math ones as below, a host-registered one (`Registry::register_function`)
//! through its `fn` pointer, resolved at build time, its arguments gathered in a buffer of the
//! node's own (sized at build time). A registered function is taken as smooth (no mode, no
//! zero crossing); one that refuses its arguments at run time gives NaN, which the run reports
//! as this block's non-finite output. A polynomial-valued function (`Niy`) is for transfer
//! functions only.
//!
//! # Corners
//!
//! Every `abs`, `sign`, `min` and `max` left in the tree is a corner and gets a mode, frozen
//! within a step, and zero-crossing functions, as the blocks of the same names: `abs(a)` is
//! `±a` with `z = a`; `sign(a)` a constant with `z = a`; `min`/`max` of k arguments the chosen
//! argument, with `z_j = a_j - a_chosen` for the k - 1 others. Modes of nested corners are
//! chosen inside out. An exact tie at an event (the argument exactly 0, two arguments equal)
//! evaluates that node exactly until the next event, as in [`crate::math`].
//!
//! # Linear model
//!
//! The exact derivative of the expression at the operating point, by forward-mode dual numbers
//! over the tree (the corners in their current modes); a host-registered function's partial
//! derivatives by central differences (step `eps^(1/3) max(1, |a|)`, about 1e-10 relative for
//! a smooth function), the only part that is not exact.

use std::cell::RefCell;

use blocksim_engine::block::{Block, LinearModel, Ports};
use blocksim_engine::load::expr::{self, BinOp, Expr, Function, Functions, Scope};
use blocksim_engine::registry::{
    describe_expr_error, BlockArgs, BlockType, BuildError, ParamDoc, ParamKind, Registry,
};

use crate::util::{integer, numbered, ports_owned, signum0, static_model};

/// Register `fcn`.
pub(crate) fn register(registry: &mut Registry) {
    registry.register(FCN);
}

pub(crate) static FCN: BlockType = BlockType {
    name: "fcn",
    summary: "y = an expression of the inputs u1..un and the diagram's parameters, e.g. \"Kp*u1 - sin(u2)\" (direct feedthrough; abs, sign, min and max inside it are located zero crossings; linear model by exact differentiation).",
    inputs: "u1..un (n = `inputs`)",
    outputs: "y",
    params: &[
        ParamDoc {
            name: "expr",
            kind: ParamKind::Text,
            default: None,
            doc: "The expression: + - * / ^, the functions of expressions (exp ln log10 sqrt sin cos tan abs sign min max, and the host's: see \"Functions of expressions\"), pi, e, the parameters, and u1..un (an input name wins over a parameter of the same name). Unlike Simulink's Fcn there is no u(i) indexing: write u1, u2.",
        },
        ParamDoc {
            name: "inputs",
            kind: ParamKind::Number,
            default: Some("1"),
            doc: "Number of inputs n, an integer from 1 to 100.",
        },
    ],
    build: build_fcn,
};

/// A smooth function of one argument.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Smooth {
    Exp,
    Ln,
    Log10,
    Sqrt,
    Sin,
    Cos,
    Tan,
}

impl Smooth {
    fn from_name(name: &str) -> Option<Smooth> {
        Some(match name {
            "exp" => Smooth::Exp,
            "ln" => Smooth::Ln,
            "log10" => Smooth::Log10,
            "sqrt" => Smooth::Sqrt,
            "sin" => Smooth::Sin,
            "cos" => Smooth::Cos,
            "tan" => Smooth::Tan,
            _ => return None,
        })
    }

    fn value(self, x: f64) -> f64 {
        match self {
            Smooth::Exp => x.exp(),
            Smooth::Ln => x.ln(),
            Smooth::Log10 => x.log10(),
            Smooth::Sqrt => x.sqrt(),
            Smooth::Sin => x.sin(),
            Smooth::Cos => x.cos(),
            Smooth::Tan => x.tan(),
        }
    }

    /// d/dx at `x`.
    fn slope(self, x: f64) -> f64 {
        match self {
            Smooth::Exp => x.exp(),
            Smooth::Ln => 1.0 / x,
            Smooth::Log10 => 1.0 / (x * std::f64::consts::LN_10),
            Smooth::Sqrt => 0.5 / x.sqrt(),
            Smooth::Sin => x.cos(),
            Smooth::Cos => -x.sin(),
            Smooth::Tan => 1.0 + x.tan() * x.tan(),
        }
    }
}

/// A corner function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Corner {
    Abs,
    Sign,
    Min,
    Max,
}

/// The compiled expression.
#[derive(Clone, Debug)]
enum Node {
    Const(f64),
    Input(usize),
    Neg(Box<Node>),
    Binary(BinOp, Box<Node>, Box<Node>),
    Smooth(Smooth, Box<Node>),
    /// A host-registered function of non-constant arguments; `values` holds the arguments
    /// while it is called (one slot per argument, so evaluation allocates nothing; each node
    /// has its own, so nested calls do not share one).
    Call {
        function: Function,
        args: Vec<Node>,
        values: RefCell<Vec<f64>>,
    },
    /// A corner: its function, arguments, its index in the mode table and the offset of its
    /// first zero-crossing function.
    Corner {
        kind: Corner,
        args: Vec<Node>,
        mode: usize,
        zc: usize,
    },
}

/// The frozen choice of one corner: `abs` the sign (+1/-1), `sign` the value, `min`/`max` the
/// chosen argument; `tie` = evaluate exactly.
#[derive(Clone, Copy, Debug, PartialEq)]
struct CornerMode {
    choice: f64,
    tie: bool,
}

struct Compiler<'a> {
    scope: &'a Scope,
    text: &'a str,
    inputs: usize,
    modes: usize,
    zcs: usize,
}

impl Compiler<'_> {
    fn fail(&self, message: String, name: Option<&str>) -> BuildError {
        let column = name.and_then(|n| expr::locate_name(self.text, n));
        let e = expr::ExprError { message, column };
        BuildError::param("expr", describe_expr_error(self.text, &e))
    }

    fn input_index(&self, name: &str) -> Option<usize> {
        let digits = name.strip_prefix('u')?;
        if digits.is_empty()
            || !digits.bytes().all(|b| b.is_ascii_digit())
            || digits.starts_with('0')
        {
            return None;
        }
        digits.parse::<usize>().ok()
    }

    fn compile(&mut self, e: &Expr) -> Result<Node, BuildError> {
        Ok(match e {
            Expr::Num(v) => Node::Const(*v),
            Expr::Name(n) => {
                if let Some(k) = self.input_index(n) {
                    if k > self.inputs {
                        return Err(self.fail(
                            format!(
                                "'{n}' is not an input: this fcn has inputs u1..u{} (set `inputs`)",
                                self.inputs
                            ),
                            Some(n),
                        ));
                    }
                    Node::Input(k - 1)
                } else if let Some(v) = expr::constant(n).or_else(|| self.scope.get(n)) {
                    Node::Const(v)
                } else {
                    return Err(self.fail(
                        format!(
                            "unknown name '{n}': an fcn expression may use its inputs u1..u{} and the diagram's parameters",
                            self.inputs
                        ),
                        Some(n),
                    ));
                }
            }
            Expr::Neg(a) => match self.compile(a)? {
                Node::Const(v) => Node::Const(-v),
                a => Node::Neg(Box::new(a)),
            },
            Expr::Binary(op, a, b) => {
                let (a, b) = (self.compile(a)?, self.compile(b)?);
                match (&a, &b) {
                    (Node::Const(x), Node::Const(y)) => Node::Const(binary(*op, *x, *y)),
                    _ => Node::Binary(*op, Box::new(a), Box::new(b)),
                }
            }
            Expr::Call(name, args) => {
                let args = args
                    .iter()
                    .map(|a| self.compile(a))
                    .collect::<Result<Vec<_>, _>>()?;
                let consts: Option<Vec<f64>> = args
                    .iter()
                    .map(|a| match a {
                        Node::Const(v) => Some(*v),
                        _ => None,
                    })
                    .collect();
                let functions = self.scope.functions();
                if functions.polynomial(name).is_some() {
                    return Err(self.fail(Functions::polynomial_message(name), Some(name)));
                }
                if let Some(values) = consts {
                    // Every argument is a number: evaluate once (also the tuning rules).
                    return match functions.call(name, &values) {
                        Some(Ok(v)) => Ok(Node::Const(v)),
                        Some(Err(m)) => Err(self.fail(m, Some(name))),
                        None => Err(self.fail(functions.unknown_message(name), Some(name))),
                    };
                }
                if let Some(f) = Smooth::from_name(name) {
                    let a = args.into_iter().next().expect("the parser checked arity 1");
                    return Ok(Node::Smooth(f, Box::new(a)));
                }
                let kind = match name.as_str() {
                    "abs" => Corner::Abs,
                    "sign" => Corner::Sign,
                    "min" => Corner::Min,
                    "max" => Corner::Max,
                    _ => {
                        // Not a built-in: a function the host registered (the parser checked
                        // the name and the argument count against the same table).
                        let Some(function) = functions.get(name) else {
                            return Err(self.fail(functions.unknown_message(name), Some(name)));
                        };
                        let values = RefCell::new(vec![0.0; args.len()]);
                        return Ok(Node::Call {
                            function: *function,
                            args,
                            values,
                        });
                    }
                };
                let zc_count = match kind {
                    Corner::Abs | Corner::Sign => 1,
                    Corner::Min | Corner::Max => args.len() - 1,
                };
                let node = Node::Corner {
                    kind,
                    args,
                    mode: self.modes,
                    zc: self.zcs,
                };
                self.modes += 1;
                self.zcs += zc_count;
                node
            }
        })
    }
}

/// `function` of `args`, each argument's value from `arg`, gathered in `values`; NaN when the
/// function refuses them (the run then reports this block's output as not finite).
fn call_registered(
    function: &Function,
    args: &[Node],
    values: &RefCell<Vec<f64>>,
    mut arg: impl FnMut(&Node) -> f64,
) -> f64 {
    for (k, a) in args.iter().enumerate() {
        let v = arg(a);
        values.borrow_mut()[k] = v;
    }
    (function.f)(&values.borrow()).unwrap_or(f64::NAN)
}

/// The partial derivatives of `function` at `at` by central differences, step
/// `eps^(1/3) max(1, |a_k|)` (error about `eps^(2/3)` relative for a smooth function).
fn registered_slopes(function: &Function, at: &[f64]) -> Vec<f64> {
    let mut point = at.to_vec();
    (0..at.len())
        .map(|k| {
            let h = f64::EPSILON.cbrt() * at[k].abs().max(1.0);
            point[k] = at[k] + h;
            let up = (function.f)(&point).unwrap_or(f64::NAN);
            point[k] = at[k] - h;
            let down = (function.f)(&point).unwrap_or(f64::NAN);
            point[k] = at[k];
            (up - down) / (2.0 * h)
        })
        .collect()
}

fn binary(op: BinOp, x: f64, y: f64) -> f64 {
    match op {
        BinOp::Add => x + y,
        BinOp::Sub => x - y,
        BinOp::Mul => x * y,
        BinOp::Div => x / y,
        BinOp::Pow => x.powf(y),
    }
}

/// The index of the chosen argument of `min`/`max` among `values` (the first on equality).
fn chosen(kind: Corner, values: impl Iterator<Item = f64>) -> (usize, f64) {
    let mut best = (0, f64::NAN);
    for (i, v) in values.enumerate() {
        let better = match kind {
            Corner::Min => v < best.1,
            _ => v > best.1,
        };
        if i == 0 || better {
            best = (i, v);
        }
    }
    best
}

/// `fcn`.
#[derive(Clone, Debug)]
pub(crate) struct Fcn {
    root: Node,
    inputs: usize,
    modes: Vec<CornerMode>,
    zero_crossings: usize,
}

impl Fcn {
    /// Compile `text` with `inputs` inputs in `scope`.
    pub(crate) fn new(text: &str, inputs: usize, scope: &Scope) -> Result<Fcn, BuildError> {
        let parsed = expr::parse(text, scope.functions())
            .map_err(|e| BuildError::param("expr", describe_expr_error(text, &e)))?;
        let mut c = Compiler {
            scope,
            text,
            inputs,
            modes: 0,
            zcs: 0,
        };
        let root = c.compile(&parsed)?;
        Ok(Fcn {
            root,
            inputs,
            modes: vec![
                CornerMode {
                    choice: 0.0,
                    tie: true,
                };
                c.modes
            ],
            zero_crossings: c.zcs,
        })
    }

    /// Value of `node` with the modes frozen (exact where tied); writes the zero-crossing
    /// functions into `z` when given.
    fn eval(&self, node: &Node, u: &[f64], z: &mut Option<&mut [f64]>) -> f64 {
        match node {
            Node::Const(v) => *v,
            Node::Input(i) => u[*i],
            Node::Neg(a) => -self.eval(a, u, z),
            Node::Binary(op, a, b) => {
                let x = self.eval(a, u, z);
                binary(*op, x, self.eval(b, u, z))
            }
            Node::Smooth(f, a) => f.value(self.eval(a, u, z)),
            Node::Call {
                function,
                args,
                values,
            } => call_registered(function, args, values, |a| self.eval(a, u, z)),
            Node::Corner {
                kind,
                args,
                mode,
                zc,
            } => {
                let m = self.modes[*mode];
                match kind {
                    Corner::Abs | Corner::Sign => {
                        let a = self.eval(&args[0], u, z);
                        if let Some(z) = z.as_deref_mut() {
                            z[*zc] = a;
                        }
                        match (kind, m.tie) {
                            (Corner::Abs, true) => a.abs(),
                            (Corner::Abs, false) => m.choice * a,
                            (_, true) => signum0(a),
                            (_, false) => m.choice,
                        }
                    }
                    Corner::Min | Corner::Max => {
                        let sel = m.choice as usize;
                        let v_sel = self.eval(&args[sel], u, z);
                        let mut exact = v_sel;
                        let mut k = *zc;
                        for (j, a) in args.iter().enumerate() {
                            if j == sel {
                                continue;
                            }
                            let v = self.eval(a, u, z);
                            if let Some(z) = z.as_deref_mut() {
                                z[k] = v - v_sel;
                            }
                            k += 1;
                            exact = if *kind == Corner::Min {
                                exact.min(v)
                            } else {
                                exact.max(v)
                            };
                        }
                        if m.tie {
                            exact
                        } else {
                            v_sel
                        }
                    }
                }
            }
        }
    }

    /// Exact value of `node`, choosing the modes inside out; returns whether any changed.
    fn settle(&mut self, node: &Node, u: &[f64], changed: &mut bool) -> f64 {
        match node {
            Node::Const(v) => *v,
            Node::Input(i) => u[*i],
            Node::Neg(a) => -self.settle(a, u, changed),
            Node::Binary(op, a, b) => {
                let x = self.settle(a, u, changed);
                binary(*op, x, self.settle(b, u, changed))
            }
            Node::Smooth(f, a) => f.value(self.settle(a, u, changed)),
            Node::Call {
                function,
                args,
                values,
            } => call_registered(function, args, values, |a| self.settle(a, u, changed)),
            Node::Corner {
                kind, args, mode, ..
            } => {
                let (new, value) = match kind {
                    Corner::Abs | Corner::Sign => {
                        let a = self.settle(&args[0], u, changed);
                        let s = signum0(a);
                        let tie = s == 0.0;
                        let choice = if *kind == Corner::Abs && tie { 1.0 } else { s };
                        let value = if *kind == Corner::Abs { a.abs() } else { s };
                        (CornerMode { choice, tie }, value)
                    }
                    Corner::Min | Corner::Max => {
                        // Each argument settled once, in order (inner corners first).
                        let mut best = (0usize, f64::NAN);
                        for (i, a) in args.iter().enumerate() {
                            let v = self.settle(a, u, changed);
                            let better = match kind {
                                Corner::Min => v < best.1,
                                _ => v > best.1,
                            };
                            if i == 0 || better {
                                best = (i, v);
                            }
                        }
                        // A tie: another argument equals the chosen one.
                        let tie = args
                            .iter()
                            .enumerate()
                            .any(|(j, a)| j != best.0 && self.eval(a, u, &mut None) == best.1);
                        (
                            CornerMode {
                                choice: best.0 as f64,
                                tie,
                            },
                            best.1,
                        )
                    }
                };
                if self.modes[*mode] != new {
                    self.modes[*mode] = new;
                    *changed = true;
                }
                value
            }
        }
    }

    /// Value and gradient (one entry per input) of `node`, the corners in their modes.
    fn dual(&self, node: &Node, u: &[f64]) -> (f64, Vec<f64>) {
        let n = self.inputs;
        match node {
            Node::Const(v) => (*v, vec![0.0; n]),
            Node::Input(i) => {
                let mut g = vec![0.0; n];
                g[*i] = 1.0;
                (u[*i], g)
            }
            Node::Neg(a) => {
                let (v, g) = self.dual(a, u);
                (-v, g.into_iter().map(|x| -x).collect())
            }
            Node::Smooth(f, a) => {
                let (v, g) = self.dual(a, u);
                let d = f.slope(v);
                (f.value(v), g.into_iter().map(|x| d * x).collect())
            }
            Node::Call { function, args, .. } => {
                let duals: Vec<(f64, Vec<f64>)> = args.iter().map(|a| self.dual(a, u)).collect();
                let at: Vec<f64> = duals.iter().map(|(v, _)| *v).collect();
                let value = (function.f)(&at).unwrap_or(f64::NAN);
                let slopes = registered_slopes(function, &at);
                let mut g = vec![0.0; n];
                for (d, (_, ga)) in slopes.iter().zip(&duals) {
                    for (gi, ai) in g.iter_mut().zip(ga) {
                        // An argument that does not depend on input i adds nothing, even
                        // where the slope is not finite.
                        if *ai != 0.0 {
                            *gi += d * ai;
                        }
                    }
                }
                (value, g)
            }
            Node::Binary(op, a, b) => {
                let ((x, gx), (y, gy)) = (self.dual(a, u), self.dual(b, u));
                let combine = |dx: f64, dy: f64| -> Vec<f64> {
                    gx.iter()
                        .zip(&gy)
                        .map(|(a, b)| {
                            // 0 * inf terms of an unused side would give NaN.
                            let ta = if *a == 0.0 { 0.0 } else { dx * a };
                            let tb = if *b == 0.0 { 0.0 } else { dy * b };
                            ta + tb
                        })
                        .collect()
                };
                match op {
                    BinOp::Add => (x + y, combine(1.0, 1.0)),
                    BinOp::Sub => (x - y, combine(1.0, -1.0)),
                    BinOp::Mul => (x * y, combine(y, x)),
                    BinOp::Div => (x / y, combine(1.0 / y, -x / (y * y))),
                    BinOp::Pow => {
                        let p = x.powf(y);
                        (p, combine(y * x.powf(y - 1.0), p * x.ln()))
                    }
                }
            }
            Node::Corner {
                kind, args, mode, ..
            } => {
                let m = self.modes[*mode];
                match kind {
                    Corner::Abs => {
                        let (v, g) = self.dual(&args[0], u);
                        let s = if m.tie { 1.0 } else { m.choice };
                        (v.abs(), g.into_iter().map(|x| s * x).collect())
                    }
                    Corner::Sign => {
                        let (v, _) = self.dual(&args[0], u);
                        (signum0(v), vec![0.0; n])
                    }
                    Corner::Min | Corner::Max => {
                        let sel = if m.tie {
                            chosen(*kind, args.iter().map(|a| self.eval(a, u, &mut None))).0
                        } else {
                            m.choice as usize
                        };
                        self.dual(&args[sel], u)
                    }
                }
            }
        }
    }
}

fn build_fcn(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    let inputs = integer("inputs", args.number_or("inputs", 1.0)?, 1, 100)? as usize;
    let text = args
        .text("expr")?
        .ok_or_else(|| BuildError::param("expr", "missing required parameter `expr`"))?;
    Ok(Box::new(Fcn::new(text, inputs, args.scope())?))
}

impl Block for Fcn {
    fn ports(&self) -> Ports {
        ports_owned(numbered("u", self.inputs), vec!["y".to_string()])
            .with_zero_crossings(self.zero_crossings)
    }
    fn output(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) {
        y[0] = self.eval(&self.root, u, &mut None);
    }
    fn zero_crossings(&self, _t: f64, _x: &[f64], u: &[f64], z: &mut [f64]) {
        self.eval(&self.root, u, &mut Some(z));
    }
    fn update_mode(&mut self, _t: f64, _x: &mut [f64], u: &[f64]) -> bool {
        let mut changed = false;
        let root = std::mem::replace(&mut self.root, Node::Const(0.0));
        self.settle(&root, u, &mut changed);
        self.root = root;
        changed
    }
    fn linear_model(&self, _t: f64, _x: &[f64], u: &[f64]) -> Option<LinearModel> {
        let (_, g) = self.dual(&self.root, u);
        let mode = (!self.modes.is_empty()).then_some("abs/sign/min/max in their current modes");
        Some(static_model(g, mode))
    }
}
