//! Linear analysis: a compiled [`Model`] linearized at an operating point, with every transport
//! delay kept as an exact `e^(-sD)`.
//!
//! # Why this exists
//!
//! The paper's controllers are designed in the frequency domain (the identities N2, N4, N5 of
//! the notes, the sensitivity peaks `M_s`, `M_t` of (43)), and their diagrams contain dead times.
//! A Padé-based linearization would make every such check approximate; this module keeps the
//! delays exact, as MATLAB's "internal delays" state-space models do, so a frequency response
//! is exact to rounding for any delay.
//!
//! # What it computes
//!
//! 1. [`initial_operating_point`], or [`operating_point_at`] a time `T` (the run of
//!    the engine's `run::sim::simulate_until` to `T`): the states, the signals, and every block's mode,
//!    as the simulation has them. Both first put every block [`offline`]: a hardware block
//!    then runs its model of the hardware instead of opening its port, so an analysis never
//!    touches a rig.
//! 2. [`Linearization::new`]: every block's [`LinearModel`] at that
//!    point (a nonlinear block gives the slope of its current mode, reported in
//!    [`LinearSystem::modes`]); a positive transport delay stays a delay. A block's model may
//!    have states of its own beyond the block's continuous states and internal delays of its
//!    own (the TOM1A physics: four states, and the dead time between the bulb and the heat):
//!    each internal delay becomes a pair of internal signals `v`, `z` (named
//!    `<block>:<name>`) joined by an exact `e^(-sD)`, exactly like a transport-delay block.
//! 3. [`Linearization::system`]: input points (a test input added at a signal, as Simulink's
//!    linearization input perturbation, or a loop opened at a signal: its consumers read the
//!    test input instead) and output signals give a [`LinearSystem`]. Only the blocks on a path
//!    from an input point to an output take part (MATLAB's "block reduction"); a block without
//!    a linear model is an error only when it is on such a path.
//! 4. [`LinearSystem::eval`]: the exact transfer matrix at a complex `s`. The whole diagram is
//!    written as one sparse-in-structure complex linear system in the states and signals:
//!    `s x_b = A_b x_b + B_b u_b`, `y_b = C_b x_b + D_b u_b` for each block,
//!    `y = e^(-sD) u` for each delay, `u = (the signals read)`, plus the test inputs. It is
//!    solved by LU with partial pivoting; direct-feedthrough chains are solved exactly, not
//!    iterated. Unlike a product of per-block transfer matrices `C(sI-A)^-1 B + D`, this stays
//!    finite when `s` is a pole of one block that the loop cancels (an integrator at `s = 0`
//!    inside a stable loop).
//! 5. [`LinearSystem::state_space`]: the "internal delay" state-space form ([`StateSpace`]):
//!
//!    ```text
//!    dx/dt  = A x + B [w; z]
//!    [y; v] = C x + D [w; z]
//!    z_j(t) = v_j(t - D_j)          (one pair per transport delay on the analysed path, and
//!                                    per internal delay of a block on it)
//!    ```
//!
//!    `w` the external inputs, `y` the outputs, `v` the delay inputs, `z` the delay outputs.
//!    The algebraic part `signals = M signals + ...` is solved exactly (`(I - M)^-1` by LU; the
//!    compile step guarantees there is no algebraic loop, so `I - M` is unit triangular in the
//!    execution order). [`StateSpace::pade`] closes the delays through Padé approximants of a
//!    chosen order, for export to tools without delays; that is the only approximate path.
//!
//! # Accuracy
//!
//! [`LinearSystem::eval`] is exact up to the rounding of one LU factorization of a matrix of
//! size `states + signals`. On the paper's diagrams (tests/linear_paper.rs, ω from `1e-3/Td` to
//! `1e3/Td`, random nominal parameters) the error against the closed forms N1, N2, N4, N5 is at
//! most 4e-16 times the size of the signals the diagram adds up to form the response; relative
//! to the response itself it is below 1e-11, except where the response is 1e-7..1e-9 of those
//! signals (`y/d_o -> 0` at low frequency: 2.5e-8), which no f64 evaluation of the diagram
//! (a simulation included) can beat. The state-space form is exact in the same sense; its
//! frequency response ([`StateSpace::eval`]) agrees with `eval` to about 1e-14 absolute on
//! O(1) responses. A sine simulated through a loop with a delay reaches the amplitude and phase
//! `eval` predicts to ~1e-12 (tests/linear_fixtures.rs). Padé: the usual `[N/N]` accuracy
//! (the error grows like `(ωD)^(2N+1)`).
//!
//! # The `blocksim linearize` file format
//!
//! [`StateSpace::to_json`] writes one JSON object (also documented in
//! `docs/linearize-format.md`):
//!
//! ```text
//! {
//!   "format": "blocksim-linearization", "version": 1,
//!   "model": "<diagram name>",
//!   "operating_point": {"t": <time>, "x": [<value of each state below>]},
//!   "states":  ["<block>[k]", ...],          // n names; k = the block's local state index,
//!                                            // or a name: a state of the block's own model
//!   "inputs":  ["<name>", ...],              // the external inputs w (nw)
//!   "outputs": ["<name>", ...],              // the outputs y (ny)
//!   "delays":  [{"block": "<path>", "delay": D, "input": "<signal>", "output": "<signal>"}, ...],
//!   "a": [[...], ...],                       // n x n
//!   "b": [[...], ...],                       // n x (nw + nd): columns w, then z
//!   "c": [[...], ...],                       // (ny + nd) x n: rows y, then v
//!   "d": [[...], ...],                       // (ny + nd) x (nw + nd)
//!   "modes": [{"block": "<path>", "type": "<type>", "mode": "<mode>"}, ...],
//!   "pade": null | {"order": N}              // when set, "delays" is empty: approximated
//! }
//! ```
//!
//! Matrices are lists of rows; a matrix with no rows is `[]`. Numbers are written in Rust's
//! shortest round-trip form, so no precision is lost.

use std::collections::HashMap;
use std::path::PathBuf;

use nalgebra::{Complex, DMatrix};
use serde::Serialize;

use crate::block::{InternalDelay, LinearModel, ModelState};
use crate::compile::Model;
use crate::error::{Error, Location};
use crate::linear::json;
use crate::run::sim::{System, MAX_MODE_SWEEPS};
use crate::suggest::did_you_mean;

/// Highest Padé order [`StateSpace::pade`] accepts (beyond it the coefficients lose precision).
pub(crate) const MAX_PADE_ORDER: usize = 12;

/// Everything that can go wrong in linear analysis.
#[derive(Debug, thiserror::Error)]
pub enum LinearError {
    /// A name given as an input point, output or loop-opening point is not a signal.
    #[error("{file}: {what} `{name}`: no such signal{suggestion}")]
    UnknownSignal {
        /// The diagram's file.
        file: PathBuf,
        /// "input point", "output", "loop-opening point".
        what: &'static str,
        /// The name as given.
        name: String,
        /// `" (did you mean 'x'?)"` or empty.
        suggestion: String,
    },
    /// A block on the analysed path has no linear model.
    #[error("{at}: block `{block}` ({kind}) has no linear model, and it lies on a path from the input points to the outputs; choose points that avoid it")]
    NoLinearModel {
        /// Where the block is written.
        at: Box<Location>,
        /// The block's path.
        block: String,
        /// Its YAML type name.
        kind: String,
    },
    /// A block's linear model has the wrong shape or non-finite entries at the operating point.
    #[error("{at}: block `{block}` ({kind}): linear model at the operating point: {message}")]
    BadModel {
        /// Where the block is written.
        at: Box<Location>,
        /// The block's path.
        block: String,
        /// Its YAML type name.
        kind: String,
        /// Which matrix is wrong and how (its shape against the block's ports and states, a
        /// non-finite entry).
        message: String,
    },
    /// The interconnection cannot be solved at this `s` (a pole on the imaginary axis, an
    /// algebraic loop closed by the chosen points).
    #[error("the linearized diagram is singular at s = {s}: {message}")]
    Singular {
        /// The complex frequency, as printed (`0+1i`).
        s: String,
        /// Why: a pole of the interconnection, or a response that is not finite.
        message: String,
    },
    /// A request that makes no sense (two loop openings at one signal, a bad frequency, ...).
    #[error("{what}: {message}")]
    Invalid {
        /// The request at fault (`--at`, `omega`, `omega range`, a loop-opening point).
        what: String,
        /// What is wrong and what would be valid.
        message: String,
    },
    /// A failure of the engine itself (loading, the run to the operating point). Boxed: it
    /// is large, and errors are cold.
    #[error(transparent)]
    Engine(Box<Error>),
}

impl From<Error> for LinearError {
    fn from(e: Error) -> LinearError {
        LinearError::Engine(Box::new(e))
    }
}

/// Linear-analysis results.
pub type Result<T, E = LinearError> = std::result::Result<T, E>;

/// The point a diagram is linearized at: [`crate::run::sim::OperatingPoint`] (time, states,
/// signals). The block modes are part of it but live in the blocks themselves (set by
/// [`initial_operating_point`], or by the run to `t` of [`operating_point_at`]).
pub use crate::run::sim::OperatingPoint;

/// Tell every block that an analysis is under way ([`crate::block::Block::offline`]): no block
/// talks to the outside world from now on (a hardware block uses its model of the hardware).
/// The operating-point functions below call it first.
pub fn offline(model: &mut Model) {
    for b in model.blocks.iter_mut() {
        b.offline();
    }
}

/// Run the model to `t` (the run loop's `simulate_until`) and return the operating point there;
/// the blocks are left in their modes at `t`. `t` equal to the start time gives
/// [`initial_operating_point`].
pub fn operating_point_at(model: &mut Model, t: f64) -> Result<OperatingPoint> {
    offline(model);
    if !t.is_finite() || t < model.options.start {
        return Err(LinearError::Invalid {
            what: "--at".into(),
            message: format!(
                "the operating time must be finite and >= the start time {}, got {t}",
                model.options.start
            ),
        });
    }
    if t == model.options.start {
        return initial_operating_point(model);
    }
    Ok(crate::run::sim::simulate_until(model, t)?)
}

/// The initial operating point: initial states, the signals at the start time (delays at
/// their initial outputs), and the block modes settled there exactly as a run starts (every
/// block's `take_breakpoint(start)`, then sweeps of `update_mode` in execution order until
/// nothing changes). Sets the modes in the blocks.
pub fn initial_operating_point(model: &mut Model) -> Result<OperatingPoint> {
    offline(model);
    let t = model.options.start;
    let mut x = vec![0.0; model.num_states()];
    for b in 0..model.blocks.len() {
        let (s0, s1) = (model.state_offset[b], model.state_offset[b + 1]);
        model.blocks[b].initial_state(&mut x[s0..s1]);
    }
    // Sources take their mode from the start on, as a run starts.
    for block in model.blocks.iter_mut() {
        block.take_breakpoint(t);
    }
    let mut sys = System::new(model);
    if let Err(b) = sys.settle_modes(t, &mut x) {
        return Err(Error::Numerical {
            t,
            block: sys.model.info[b].path.clone(),
            message: format!(
                "block modes do not settle after {MAX_MODE_SWEEPS} sweeps at the operating point"
            ),
        }
        .into());
    }
    Ok(OperatingPoint {
        t,
        x,
        signals: sys.signals.clone(),
    })
}

/// The input points and outputs of one [`Linearization::system`] call, as signals.
struct Points {
    /// (signal, input index) of each additive input point.
    additive: Vec<(usize, usize)>,
    /// signal -> the input index of the loop-opening point on it.
    opened: Vec<Option<usize>>,
    out_signals: Vec<usize>,
}

/// The states and delays of the relevant blocks, numbered.
struct Numbering {
    /// Each block's first state in the system.
    state_base: Vec<usize>,
    states: Vec<String>,
    state_values: Vec<f64>,
    modes: Vec<BlockMode>,
    delays: Vec<DelayTerm>,
    /// Zero internal delays: (z, v), z = v.
    internal_wires: Vec<(usize, usize)>,
}

/// One block's validated linear model (the internal-delay form of
/// [`LinearModel`](crate::block::LinearModel)).
#[derive(Clone, Debug)]
struct BlockLinear {
    /// All states: the block's continuous ones (`nc`), then `extra`.
    n: usize,
    nc: usize,
    /// All inputs: the block's (`mi`), then the outputs `z` of its internal delays.
    m: usize,
    mi: usize,
    /// All outputs: the block's (`po`), then the inputs `v` of its internal delays.
    p: usize,
    po: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
    mode: Option<String>,
    extra: Vec<ModelState>,
    delays: Vec<InternalDelay>,
    /// The first of the block's `2 * delays.len()` internal signals (after the diagram's):
    /// `v_0 .. v_{nd-1}`, then `z_0 .. z_{nd-1}`.
    internal: usize,
}

impl BlockLinear {
    /// A static gain `y = d u` with `m` inputs and `p` outputs.
    fn gain(m: usize, p: usize, d: Vec<f64>) -> BlockLinear {
        BlockLinear {
            n: 0,
            nc: 0,
            m,
            mi: m,
            p,
            po: p,
            a: vec![],
            b: vec![],
            c: vec![],
            d,
            mode: None,
            extra: vec![],
            delays: vec![],
            internal: 0,
        }
    }

    /// The signal that column `q` of `b`/`d` reads (`ins`: the block's input signals).
    fn input_signal(&self, ins: &[usize], q: usize) -> usize {
        if q < self.mi {
            ins[q]
        } else {
            self.internal + self.delays.len() + (q - self.mi)
        }
    }

    /// The signal that row `r` of `c`/`d` drives (`o0`: the block's first output signal).
    fn output_signal(&self, o0: usize, r: usize) -> usize {
        if r < self.po {
            o0 + r
        } else {
            self.internal + (r - self.po)
        }
    }
}

/// What one block is, linearly.
#[derive(Clone, Debug)]
enum BlockKind {
    Linear(BlockLinear),
    /// A positive transport delay: `y = e^(-sD) u`.
    Delay {
        delay: f64,
    },
    /// No linear model: an error only if the block is on the analysed path.
    Missing,
    /// A model the block gave but that cannot be used (message).
    Bad(String),
}

/// Validate a block's linear model against its ports: `nc` continuous states, `mi` inputs,
/// `po` outputs (`u`: the inputs at the operating point, for the message).
fn check_model(lm: LinearModel, nc: usize, mi: usize, po: usize, u: &[f64]) -> BlockKind {
    let nd = lm.delays.len();
    let (n, m, p) = (nc + lm.extra_states.len(), mi + nd, po + nd);
    let shape = [
        ("a", lm.a.len(), n * n),
        ("b", lm.b.len(), n * m),
        ("c", lm.c.len(), p * n),
        ("d", lm.d.len(), p * m),
    ];
    let mode = lm
        .mode
        .as_ref()
        .map(|m| format!(", mode {m}"))
        .unwrap_or_default();
    if let Some((name, got, want)) = shape.iter().find(|(_, got, want)| got != want) {
        let detail = if n > nc || nd > 0 {
            format!(
                ", counting {} states of the block's own model and {nd} internal delays",
                n - nc
            )
        } else {
            String::new()
        };
        return BlockKind::Bad(format!(
            "matrix `{name}` has {got} entries, expected {want} ({n} states, {m} inputs, {p} outputs{detail})"
        ));
    }
    if [&lm.a, &lm.b, &lm.c, &lm.d]
        .iter()
        .any(|v| v.iter().any(|e| !e.is_finite()))
        || lm.extra_states.iter().any(|x| !x.value.is_finite())
    {
        return BlockKind::Bad(format!(
            "non-finite entries (inputs at the operating point: {u:?}){mode}"
        ));
    }
    if let Some(d) = lm
        .delays
        .iter()
        .find(|d| !(d.delay.is_finite() && d.delay >= 0.0))
    {
        return BlockKind::Bad(format!(
            "internal delay `{}` -> `{}` is {} s: it must be finite and >= 0{mode}",
            d.input, d.output, d.delay
        ));
    }
    BlockKind::Linear(BlockLinear {
        n,
        nc,
        m,
        mi,
        p,
        po,
        a: lm.a,
        b: lm.b,
        c: lm.c,
        d: lm.d,
        mode: lm.mode,
        extra: lm.extra_states,
        delays: lm.delays,
        internal: 0,
    })
}

/// A block's mode at the operating point, as reported by its linear model.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BlockMode {
    /// The block's path.
    pub block: String,
    /// The YAML type name (`type` in the JSON documents).
    #[serde(rename = "type")]
    pub kind: String,
    /// The mode's name as the block reports it in `LinearModel::mode` (`linear`, `upper`,
    /// `on`, ...): the slope the linearisation used.
    pub mode: String,
}

/// Where a test input enters the diagram.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputKind {
    /// Added to the signal: every consumer reads `signal + w` (a source block so named is
    /// thereby replaced by the test input, its linearization being zero).
    Additive,
    /// The loop is opened at the signal: its consumers read `w` instead; the signal itself is
    /// still computed by its block (and may be requested as an output).
    Open,
}

/// A named input point.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct InputPoint {
    /// The signal's name, as `record:` takes it (`blk`, `blk.port`, `sub/inner`).
    pub name: String,
    /// Whether the test input is added to the signal or replaces it for its consumers.
    pub kind: InputKind,
}

impl InputPoint {
    /// A test input added to signal `name` ([`InputKind::Additive`]).
    pub fn additive(name: &str) -> InputPoint {
        InputPoint {
            name: name.to_string(),
            kind: InputKind::Additive,
        }
    }

    /// The loop opened at signal `name` ([`InputKind::Open`]).
    pub fn open(name: &str) -> InputPoint {
        InputPoint {
            name: name.to_string(),
            kind: InputKind::Open,
        }
    }
}

/// A diagram's blocks, linearized at one operating point, with its wiring. Build
/// [`LinearSystem`]s from it for any choice of input points and outputs.
#[derive(Clone, Debug)]
pub struct Linearization {
    /// The diagram's name.
    pub name: String,
    /// The diagram's file.
    pub file: PathBuf,
    /// The operating point's time, in the diagram's time unit.
    pub t: f64,
    x: Vec<f64>,
    blocks: Vec<BlockKind>,
    paths: Vec<String>,
    kinds: Vec<String>,
    at: Vec<Location>,
    state_offset: Vec<usize>,
    input_offset: Vec<usize>,
    input_signal: Vec<usize>,
    output_offset: Vec<usize>,
    /// Signal -> owning block.
    owner: Vec<usize>,
    signal_names: HashMap<String, usize>,
    display: Vec<String>,
    sources: Vec<String>,
    record: Vec<String>,
}

impl Linearization {
    /// Ask every block for its linear model at `op` (in the modes the blocks are in now).
    pub fn new(model: &Model, op: &OperatingPoint) -> Result<Linearization> {
        let nb = model.blocks.len();
        if op.x.len() != model.num_states() || op.signals.len() != model.num_signals() {
            return Err(LinearError::Invalid {
                what: "operating point".into(),
                message: format!(
                    "{} states and {} signals given, the model has {} and {}",
                    op.x.len(),
                    op.signals.len(),
                    model.num_states(),
                    model.num_signals()
                ),
            });
        }
        let mut blocks = Vec::with_capacity(nb);
        let mut u = Vec::new();
        for b in 0..nb {
            let ports = &model.info[b].ports;
            if let Some(d) = model.delay_of[b] {
                let delay = model.delays[d].delay;
                blocks.push(if model.delays[d].lag_input.is_some() {
                    // A variable delay's lag is a signal: no fixed e^(-sD) stands for it.
                    BlockKind::Missing
                } else if delay > 0.0 {
                    BlockKind::Delay { delay }
                } else {
                    BlockKind::Linear(BlockLinear::gain(1, 1, vec![1.0]))
                });
                continue;
            }
            u.clear();
            u.extend(
                model.input_signal[model.input_offset[b]..model.input_offset[b + 1]]
                    .iter()
                    .map(|&s| op.signals[s]),
            );
            let (s0, s1) = (model.state_offset[b], model.state_offset[b + 1]);
            let kind = match model.blocks[b].linear_model(op.t, &op.x[s0..s1], &u) {
                None => BlockKind::Missing,
                Some(lm) => check_model(
                    lm,
                    ports.states,
                    ports.inputs.len(),
                    ports.outputs.len(),
                    &u,
                ),
            };
            blocks.push(kind);
        }
        // The internal delays' signals follow the diagram's.
        let mut owner: Vec<usize> = model.signal_owner.iter().map(|&(b, _)| b).collect();
        let mut display: Vec<String> = (0..model.num_signals())
            .map(|s| model.signal_name(s))
            .collect();
        for (b, kind) in blocks.iter_mut().enumerate() {
            let BlockKind::Linear(lin) = kind else {
                continue;
            };
            if lin.delays.is_empty() {
                continue;
            }
            lin.internal = owner.len();
            let path = &model.info[b].path;
            for name in lin
                .delays
                .iter()
                .map(|d| &d.input)
                .chain(lin.delays.iter().map(|d| &d.output))
            {
                owner.push(b);
                display.push(format!("{path}:{name}"));
            }
        }
        let sources = (0..nb)
            .filter(|&b| {
                model.info[b].ports.inputs.is_empty()
                    && model.info[b].ports.outputs.len() == 1
                    && model.info[b].ports.states == 0
            })
            .map(|b| model.info[b].path.clone())
            .collect();
        Ok(Linearization {
            name: model.name.clone(),
            file: model.file.clone(),
            t: op.t,
            x: op.x.clone(),
            blocks,
            paths: model.info.iter().map(|i| i.path.clone()).collect(),
            kinds: model.info.iter().map(|i| i.kind.clone()).collect(),
            at: model.info.iter().map(|i| i.at.clone()).collect(),
            state_offset: model.state_offset.clone(),
            input_offset: model.input_offset.clone(),
            input_signal: model.input_signal.clone(),
            output_offset: model.output_offset.clone(),
            owner,
            signal_names: model.signal_names.clone(),
            display,
            sources,
            record: model.record.iter().map(|(n, _)| n.clone()).collect(),
        })
    }

    /// The names of the source blocks (no inputs, no states, one output): the default inputs
    /// of `blocksim linearize`.
    pub fn source_names(&self) -> &[String] {
        &self.sources
    }

    /// The recorded signals' names: the default outputs of `blocksim linearize`.
    pub fn recorded_names(&self) -> &[String] {
        &self.record
    }

    /// The signal a name refers to, or an error with near matches.
    pub fn resolve(&self, name: &str, what: &'static str) -> Result<usize> {
        self.signal_names.get(name.trim()).copied().ok_or_else(|| {
            let mut names: Vec<&str> = self.signal_names.keys().map(String::as_str).collect();
            names.sort_unstable();
            LinearError::UnknownSignal {
                file: self.file.clone(),
                what,
                name: name.to_string(),
                suggestion: did_you_mean(name.trim(), names),
            }
        })
    }

    /// The linear system from `inputs` to `outputs` (signal names).
    pub fn system(&self, inputs: &[InputPoint], outputs: &[String]) -> Result<LinearSystem> {
        let points = self.resolve_points(inputs, outputs)?;
        let relevant = self.relevant_blocks(&points);
        let numbering = self.number_states(&relevant, &points.opened)?;
        let [k, cx, bw, ax, bs, be] = self.assemble(&relevant, &points, &numbering, inputs.len());
        let Numbering {
            states,
            state_values,
            modes,
            delays,
            ..
        } = numbering;
        Ok(LinearSystem {
            name: self.name.clone(),
            t: self.t,
            inputs: inputs.iter().map(|i| i.name.clone()).collect(),
            outputs: outputs.iter().map(|o| o.trim().to_string()).collect(),
            states,
            state_values,
            modes,
            delays,
            out_signals: points.out_signals,
            signal_display: self.display.clone(),
            k,
            cx,
            bw,
            ax,
            bs,
            be,
        })
    }

    /// Phase 1 of [`Linearization::system`]: the input points and outputs as signals.
    fn resolve_points(&self, inputs: &[InputPoint], outputs: &[String]) -> Result<Points> {
        let nsig = self.owner.len();
        let mut additive: Vec<(usize, usize)> = Vec::new(); // (signal, input index)
        let mut opened: Vec<Option<usize>> = vec![None; nsig]; // signal -> input index
        for (j, ip) in inputs.iter().enumerate() {
            let what = match ip.kind {
                InputKind::Additive => "input point",
                InputKind::Open => "loop-opening point",
            };
            let s = self.resolve(&ip.name, what)?;
            match ip.kind {
                InputKind::Additive => additive.push((s, j)),
                InputKind::Open => {
                    if let Some(k) = opened[s] {
                        return Err(LinearError::Invalid {
                            what: format!("loop-opening point `{}`", ip.name),
                            message: format!(
                                "the signal is already opened as `{}`",
                                inputs[k].name
                            ),
                        });
                    }
                    opened[s] = Some(j);
                }
            }
        }
        let out_signals = outputs
            .iter()
            .map(|n| self.resolve(n, "output"))
            .collect::<Result<Vec<_>>>()?;
        Ok(Points {
            additive,
            opened,
            out_signals,
        })
    }

    /// Phase 2: the blocks on a path from an input point to an output (forward from the
    /// inputs, backward from the outputs); only these need a linear model.
    fn relevant_blocks(&self, points: &Points) -> Vec<bool> {
        let nsig = self.owner.len();
        let nb = self.blocks.len();
        let (additive, opened, out_signals) =
            (&points.additive, &points.opened, &points.out_signals);
        let mut consumers: Vec<Vec<usize>> = vec![Vec::new(); nsig];
        for b in 0..nb {
            for &s in &self.input_signal[self.input_offset[b]..self.input_offset[b + 1]] {
                if opened[s].is_none() && !consumers[s].contains(&b) {
                    consumers[s].push(b);
                }
            }
        }
        let mut fwd_block = vec![false; nb];
        let mut fwd_signal = vec![false; nsig];
        let mut stack: Vec<usize> = Vec::new(); // signals to visit
        for &(s, _) in additive {
            if !std::mem::replace(&mut fwd_signal[s], true) {
                stack.push(s);
            }
        }
        let mut block_stack: Vec<usize> = Vec::new();
        for (s, o) in opened.iter().enumerate() {
            if o.is_some() {
                for (b, fwd) in fwd_block.iter_mut().enumerate() {
                    if !*fwd
                        && self.input_signal[self.input_offset[b]..self.input_offset[b + 1]]
                            .contains(&s)
                    {
                        *fwd = true;
                        block_stack.push(b);
                    }
                }
            }
        }
        loop {
            if let Some(b) = block_stack.pop() {
                for (s, fwd) in fwd_signal
                    .iter_mut()
                    .enumerate()
                    .take(self.output_offset[b + 1])
                    .skip(self.output_offset[b])
                {
                    if !std::mem::replace(fwd, true) {
                        stack.push(s);
                    }
                }
            } else if let Some(s) = stack.pop() {
                for &b in &consumers[s] {
                    if !std::mem::replace(&mut fwd_block[b], true) {
                        block_stack.push(b);
                    }
                }
            } else {
                break;
            }
        }
        let mut need_block = vec![false; nb];
        let mut need_signal = vec![false; nsig];
        let mut stack: Vec<usize> = Vec::new();
        for &s in out_signals {
            if !std::mem::replace(&mut need_signal[s], true) {
                stack.push(s);
            }
        }
        while let Some(s) = stack.pop() {
            let b = self.owner[s];
            if !std::mem::replace(&mut need_block[b], true) {
                for &r in &self.input_signal[self.input_offset[b]..self.input_offset[b + 1]] {
                    if opened[r].is_none() && !std::mem::replace(&mut need_signal[r], true) {
                        stack.push(r);
                    }
                }
            }
        }
        let relevant: Vec<bool> = (0..nb).map(|b| fwd_block[b] && need_block[b]).collect();
        relevant
    }

    /// Phase 3: check the relevant blocks' models and number their states and delays.
    fn number_states(&self, relevant: &[bool], opened: &[Option<usize>]) -> Result<Numbering> {
        let nb = self.blocks.len();
        let mut state_base = vec![0usize; nb];
        let mut states = Vec::new();
        let mut state_values = Vec::new();
        let mut modes = Vec::new();
        let mut delays = Vec::new();
        // Zero internal delays: (z, v), z = v.
        let mut internal_wires: Vec<(usize, usize)> = Vec::new();
        for b in 0..nb {
            if !relevant[b] {
                continue;
            }
            match &self.blocks[b] {
                BlockKind::Missing => {
                    return Err(LinearError::NoLinearModel {
                        at: Box::new(self.at[b].clone()),
                        block: self.paths[b].clone(),
                        kind: self.kinds[b].clone(),
                    })
                }
                BlockKind::Bad(message) => {
                    return Err(LinearError::BadModel {
                        at: Box::new(self.at[b].clone()),
                        block: self.paths[b].clone(),
                        kind: self.kinds[b].clone(),
                        message: message.clone(),
                    })
                }
                BlockKind::Delay { delay } => delays.push(DelayTerm {
                    block: self.paths[b].clone(),
                    delay: *delay,
                    input: self.input_signal[self.input_offset[b]],
                    output: self.output_offset[b],
                    opened_input: opened[self.input_signal[self.input_offset[b]]],
                }),
                BlockKind::Linear(lin) => {
                    state_base[b] = states.len();
                    for k in 0..lin.nc {
                        states.push(if lin.n == 1 {
                            self.paths[b].clone()
                        } else {
                            format!("{}[{k}]", self.paths[b])
                        });
                        state_values.push(self.x[self.state_offset[b] + k]);
                    }
                    for x in &lin.extra {
                        states.push(format!("{}[{}]", self.paths[b], x.name));
                        state_values.push(x.value);
                    }
                    let nd = lin.delays.len();
                    for (j, dl) in lin.delays.iter().enumerate() {
                        let (v, z) = (lin.internal + j, lin.internal + nd + j);
                        if dl.delay > 0.0 {
                            delays.push(DelayTerm {
                                block: self.paths[b].clone(),
                                delay: dl.delay,
                                input: v,
                                output: z,
                                opened_input: None,
                            });
                        } else {
                            internal_wires.push((z, v));
                        }
                    }
                    if let Some(mode) = &lin.mode {
                        modes.push(BlockMode {
                            block: self.paths[b].clone(),
                            kind: self.kinds[b].clone(),
                            mode: mode.clone(),
                        });
                    }
                }
            }
        }
        Ok(Numbering {
            state_base,
            states,
            state_values,
            modes,
            delays,
            internal_wires,
        })
    }

    /// Phase 4: the real matrices `[K, Cx, Bw, Ax, Bs, Be]` of
    /// `(I - D S) σ = C x + (D E + F) w + G z`, `dx = A x + B S σ + B E w`.
    fn assemble(
        &self,
        relevant: &[bool],
        points: &Points,
        numbering: &Numbering,
        nw: usize,
    ) -> [DMatrix<f64>; 6] {
        let nsig = self.owner.len();
        let nb = self.blocks.len();
        let n = numbering.states.len();
        let (additive, opened) = (&points.additive, &points.opened);
        let (state_base, internal_wires) = (&numbering.state_base, &numbering.internal_wires);
        let mut k = DMatrix::<f64>::identity(nsig, nsig);
        let mut cx = DMatrix::<f64>::zeros(nsig, n);
        let mut bw = DMatrix::<f64>::zeros(nsig, nw);
        let mut ax = DMatrix::<f64>::zeros(n, n);
        let mut bs = DMatrix::<f64>::zeros(n, nsig);
        let mut be = DMatrix::<f64>::zeros(n, nw);
        for &(s, j) in additive {
            bw[(s, j)] += 1.0;
        }
        for &(z, v) in internal_wires {
            k[(z, v)] -= 1.0;
        }
        for b in 0..nb {
            let BlockKind::Linear(lin) = &self.blocks[b] else {
                continue;
            };
            if !relevant[b] {
                continue;
            }
            let x0 = state_base[b];
            let o0 = self.output_offset[b];
            let ins = &self.input_signal[self.input_offset[b]..self.input_offset[b + 1]];
            for i in 0..lin.n {
                for j in 0..lin.n {
                    ax[(x0 + i, x0 + j)] += lin.a[i * lin.n + j];
                }
                for q in 0..lin.m {
                    let v = lin.b[i * lin.m + q];
                    if v == 0.0 {
                        continue;
                    }
                    let s = lin.input_signal(ins, q);
                    match opened[s] {
                        Some(j) => be[(x0 + i, j)] += v,
                        None => bs[(x0 + i, s)] += v,
                    }
                }
            }
            for r in 0..lin.p {
                let row = lin.output_signal(o0, r);
                for j in 0..lin.n {
                    cx[(row, x0 + j)] += lin.c[r * lin.n + j];
                }
                for q in 0..lin.m {
                    let v = lin.d[r * lin.m + q];
                    if v == 0.0 {
                        continue;
                    }
                    let s = lin.input_signal(ins, q);
                    match opened[s] {
                        Some(j) => bw[(row, j)] += v,
                        None => k[(row, s)] -= v,
                    }
                }
            }
        }
        [k, cx, bw, ax, bs, be]
    }
}

/// A transport delay on the analysed path.
#[derive(Clone, Debug, PartialEq)]
pub struct DelayTerm {
    /// The path of the block that has the delay (a `transport_delay`, or a block with
    /// internal delays).
    pub block: String,
    /// The delay `D` of its exact `e^(-sD)`, in the diagram's time unit; `> 0`.
    pub delay: f64,
    /// Signal index of the delay's input.
    pub input: usize,
    /// Signal index of the delay's output.
    pub output: usize,
    /// When the loop is opened at the delay's input signal: the external input it reads
    /// instead.
    pub(crate) opened_input: Option<usize>,
}

/// The linearized diagram from chosen input points to chosen outputs. See the module docs.
#[derive(Clone, Debug)]
pub struct LinearSystem {
    /// The diagram's name.
    pub name: String,
    /// The operating point's time.
    pub t: f64,
    /// The input points' names, in the order of the system's inputs.
    pub inputs: Vec<String>,
    /// The outputs' signal names, in the order of the system's outputs.
    pub outputs: Vec<String>,
    /// The kept states (blocks on the analysed path), as `block` or `block[k]`.
    pub states: Vec<String>,
    /// Their values at the operating point.
    pub state_values: Vec<f64>,
    /// The modes of the nonlinear blocks on the path.
    pub modes: Vec<BlockMode>,
    /// The transport delays on the path.
    pub delays: Vec<DelayTerm>,
    out_signals: Vec<usize>,
    signal_display: Vec<String>,
    k: DMatrix<f64>,
    cx: DMatrix<f64>,
    bw: DMatrix<f64>,
    ax: DMatrix<f64>,
    bs: DMatrix<f64>,
    be: DMatrix<f64>,
}

impl LinearSystem {
    /// The exact transfer matrix (outputs x inputs) at `s`, delays as `e^(-sD)`.
    pub fn eval(&self, s: Complex<f64>) -> Result<DMatrix<Complex<f64>>> {
        let n = self.ax.nrows();
        let nsig = self.k.nrows();
        let nw = self.inputs.len();
        let size = n + nsig;
        let mut t = DMatrix::<Complex<f64>>::zeros(size, size);
        let c = |v: f64| Complex::new(v, 0.0);
        for i in 0..n {
            for j in 0..n {
                t[(i, j)] = c(-self.ax[(i, j)]);
            }
            t[(i, i)] += s;
            for j in 0..nsig {
                t[(i, n + j)] = c(-self.bs[(i, j)]);
            }
        }
        for i in 0..nsig {
            for j in 0..n {
                t[(n + i, j)] = c(-self.cx[(i, j)]);
            }
            for j in 0..nsig {
                t[(n + i, n + j)] = c(self.k[(i, j)]);
            }
        }
        let mut rhs = DMatrix::<Complex<f64>>::zeros(size, nw);
        for j in 0..nw {
            for i in 0..n {
                rhs[(i, j)] = c(self.be[(i, j)]);
            }
            for i in 0..nsig {
                rhs[(n + i, j)] = c(self.bw[(i, j)]);
            }
        }
        for d in &self.delays {
            let e = (-s * d.delay).exp();
            match d.opened_input {
                None => t[(n + d.output, n + d.input)] -= e,
                Some(j) => rhs[(n + d.output, j)] += e,
            }
        }
        if !s.re.is_finite() || !s.im.is_finite() {
            return Err(LinearError::Invalid {
                what: "frequency".into(),
                message: format!("s = {s} is not finite"),
            });
        }
        let sol = t.lu().solve(&rhs).ok_or_else(|| LinearError::Singular {
            s: format!("{s}"),
            message: "s is a pole of the interconnection (e.g. an open integrator at s = 0); choose another frequency".into(),
        })?;
        let mut y = DMatrix::<Complex<f64>>::zeros(self.out_signals.len(), nw);
        for (r, &o) in self.out_signals.iter().enumerate() {
            for j in 0..nw {
                y[(r, j)] = sol[(n + o, j)];
            }
        }
        if y.iter().any(|v| !v.re.is_finite() || !v.im.is_finite()) {
            return Err(LinearError::Singular {
                s: format!("{s}"),
                message: "the response is not finite (s is numerically a pole)".into(),
            });
        }
        Ok(y)
    }

    /// The exact response at `s = jω`.
    pub fn eval_omega(&self, omega: f64) -> Result<DMatrix<Complex<f64>>> {
        self.eval(Complex::new(0.0, omega))
    }

    /// The "internal delay" state-space form (module docs).
    pub fn state_space(&self) -> Result<StateSpace> {
        let n = self.ax.nrows();
        let nsig = self.k.nrows();
        let nw = self.inputs.len();
        let nd = self.delays.len();
        let ny = self.out_signals.len();
        // rhs = [C | DE + F | G]
        let mut rhs = DMatrix::<f64>::zeros(nsig, n + nw + nd);
        rhs.view_mut((0, 0), (nsig, n)).copy_from(&self.cx);
        rhs.view_mut((0, n), (nsig, nw)).copy_from(&self.bw);
        for (j, d) in self.delays.iter().enumerate() {
            rhs[(d.output, n + nw + j)] += 1.0;
        }
        let sigma = self
            .k
            .clone()
            .lu()
            .solve(&rhs)
            .ok_or_else(|| LinearError::Singular {
                s: "any".into(),
                message:
                    "the direct-feedthrough interconnection I - M is singular (an algebraic loop)"
                        .into(),
            })?;
        let sx = sigma.columns(0, n);
        let sw = sigma.columns(n, nw);
        let sz = sigma.columns(n + nw, nd);
        let a = &self.ax + &self.bs * sx;
        let mut b = DMatrix::<f64>::zeros(n, nw + nd);
        b.columns_mut(0, nw).copy_from(&(&self.be + &self.bs * sw));
        b.columns_mut(nw, nd).copy_from(&(&self.bs * sz));
        let rows: Vec<usize> = self
            .out_signals
            .iter()
            .copied()
            .chain(self.delays.iter().map(|d| d.input))
            .collect();
        let mut c = DMatrix::<f64>::zeros(ny + nd, n);
        let mut d = DMatrix::<f64>::zeros(ny + nd, nw + nd);
        for (r, &s) in rows.iter().enumerate() {
            if r >= ny {
                // A delay whose input signal is opened reads the external input directly.
                if let Some(j) = self.delays[r - ny].opened_input {
                    d[(r, j)] = 1.0;
                    continue;
                }
            }
            for j in 0..n {
                c[(r, j)] = sx[(s, j)];
            }
            for j in 0..nw {
                d[(r, j)] = sw[(s, j)];
            }
            for j in 0..nd {
                d[(r, nw + j)] = sz[(s, j)];
            }
        }
        Ok(StateSpace {
            name: self.name.clone(),
            t: self.t,
            states: self.states.clone(),
            state_values: self.state_values.clone(),
            inputs: self.inputs.clone(),
            outputs: self.outputs.clone(),
            delays: self
                .delays
                .iter()
                .map(|dl| DelaySpec {
                    block: dl.block.clone(),
                    delay: dl.delay,
                    input: self.signal_display[dl.input].clone(),
                    output: self.signal_display[dl.output].clone(),
                })
                .collect(),
            modes: self.modes.clone(),
            pade: None,
            a,
            b,
            c,
            d,
        })
    }
}

/// A delay of the internal-delay form, by names.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DelaySpec {
    /// The path of the block that has the delay.
    pub block: String,
    /// The delay, in the diagram's time unit; `> 0`.
    pub delay: f64,
    /// The signal the delay reads (its entry of `v`).
    pub input: String,
    /// The signal the delay drives (its entry of `z = e^(-sD) v`).
    pub output: String,
}

/// A state-space model with internal delays (module docs for the meaning of each part).
#[derive(Clone, Debug, PartialEq)]
pub struct StateSpace {
    /// The diagram's name.
    pub name: String,
    /// The operating point's time.
    pub t: f64,
    /// The states' names (`block` or `block[k]`), the order of `x`.
    pub states: Vec<String>,
    /// The states' values at the operating point.
    pub state_values: Vec<f64>,
    /// The input points' names, the order of `w`.
    pub inputs: Vec<String>,
    /// The outputs' names, the order of `y`.
    pub outputs: Vec<String>,
    /// The internal delays, the order of `z` and `v` (empty once closed by Padé).
    pub delays: Vec<DelaySpec>,
    /// The modes of the nonlinear blocks the model was taken in.
    pub modes: Vec<BlockMode>,
    /// The Padé order the delays were closed with, if they were.
    pub pade: Option<usize>,
    /// `n x n`.
    pub a: DMatrix<f64>,
    /// `n x (nw + nd)`.
    pub b: DMatrix<f64>,
    /// `(ny + nd) x n`.
    pub c: DMatrix<f64>,
    /// `(ny + nd) x (nw + nd)`.
    pub d: DMatrix<f64>,
}

impl StateSpace {
    /// The transfer matrix (outputs x inputs) at `s`, closing the delays exactly:
    /// `H11 + H12 Δ (I - H22 Δ)^-1 H21`, `Δ = diag(e^(-s D_j))`.
    pub fn eval(&self, s: Complex<f64>) -> Result<DMatrix<Complex<f64>>> {
        let n = self.a.nrows();
        let (nw, ny, nd) = (self.inputs.len(), self.outputs.len(), self.delays.len());
        let to_c = |m: &DMatrix<f64>| m.map(|v| Complex::new(v, 0.0));
        let mut si_a = -to_c(&self.a);
        for i in 0..n {
            si_a[(i, i)] += s;
        }
        let singular = || LinearError::Singular {
            s: format!("{s}"),
            message: "s is an eigenvalue of A".into(),
        };
        let x = si_a.lu().solve(&to_c(&self.b)).ok_or_else(singular)?;
        let h = to_c(&self.c) * x + to_c(&self.d);
        if nd == 0 {
            return Ok(h);
        }
        let h11 = h.view((0, 0), (ny, nw)).into_owned();
        let h12 = h.view((0, nw), (ny, nd)).into_owned();
        let h21 = h.view((ny, 0), (nd, nw)).into_owned();
        let h22 = h.view((ny, nw), (nd, nd)).into_owned();
        let delta = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
            nd,
            self.delays.iter().map(|d| (-s * d.delay).exp()),
        ));
        let m = DMatrix::<Complex<f64>>::identity(nd, nd) - &h22 * &delta;
        let inner = m.lu().solve(&h21).ok_or_else(|| LinearError::Singular {
            s: format!("{s}"),
            message: "I - H22 Δ is singular".into(),
        })?;
        Ok(h11 + h12 * delta * inner)
    }

    /// A delay-free model: every delay replaced by its `[order/order]` Padé approximant and the
    /// loop through the delays closed. The Padé states are appended, named
    /// `pade:<delay output>[k]` (for a delay block, its output is named as the block).
    pub fn pade(&self, order: usize) -> Result<StateSpace> {
        if order == 0 || order > MAX_PADE_ORDER {
            return Err(LinearError::Invalid {
                what: "--pade".into(),
                message: format!("the Padé order must be 1..={MAX_PADE_ORDER}, got {order}"),
            });
        }
        let n = self.a.nrows();
        let (nw, ny, nd) = (self.inputs.len(), self.outputs.len(), self.delays.len());
        if nd == 0 {
            let mut out = self.clone();
            out.pade = Some(order);
            return Ok(out);
        }
        // Block-diagonal Padé realization (Ad, Bd, Cd, Dd): nd inputs v, nd outputs z.
        let np = nd * order;
        let mut ad = DMatrix::<f64>::zeros(np, np);
        let mut bd = DMatrix::<f64>::zeros(np, nd);
        let mut cd = DMatrix::<f64>::zeros(nd, np);
        let mut dd = DMatrix::<f64>::zeros(nd, nd);
        for (j, dl) in self.delays.iter().enumerate() {
            let (a1, b1, c1, d1) = pade_realization(order, dl.delay);
            let o = j * order;
            ad.view_mut((o, o), (order, order)).copy_from(&a1);
            bd.view_mut((o, j), (order, 1)).copy_from(&b1);
            cd.view_mut((j, o), (1, order)).copy_from(&c1);
            dd[(j, j)] = d1;
        }
        let a = &self.a;
        let b1 = self.b.columns(0, nw);
        let b2 = self.b.columns(nw, nd);
        let c1 = self.c.rows(0, ny);
        let c2 = self.c.rows(ny, nd);
        let d11 = self.d.view((0, 0), (ny, nw));
        let d12 = self.d.view((0, nw), (ny, nd));
        let d21 = self.d.view((ny, 0), (nd, nw));
        let d22 = self.d.view((ny, nw), (nd, nd));
        // z = Q (Dd C2 x + Cd xd + Dd D21 w), Q = (I - Dd D22)^-1.
        let q = (DMatrix::<f64>::identity(nd, nd) - &dd * d22)
            .try_inverse()
            .ok_or_else(|| LinearError::Singular {
                s: "any".into(),
                message:
                    "closing the delays through their Padé feedthrough gives an algebraic loop"
                        .into(),
            })?;
        let zx = &q * &dd * c2;
        let zd = &q * &cd;
        let zw = &q * &dd * d21;
        // v = C2 x + D21 w + D22 z
        let vx = c2 + d22 * &zx;
        let vd = d22 * &zd;
        let vw = d21 + d22 * &zw;
        let nt = n + np;
        let mut a_new = DMatrix::<f64>::zeros(nt, nt);
        a_new.view_mut((0, 0), (n, n)).copy_from(&(a + b2 * &zx));
        a_new.view_mut((0, n), (n, np)).copy_from(&(b2 * &zd));
        a_new.view_mut((n, 0), (np, n)).copy_from(&(&bd * &vx));
        a_new
            .view_mut((n, n), (np, np))
            .copy_from(&(&ad + &bd * &vd));
        let mut b_new = DMatrix::<f64>::zeros(nt, nw);
        b_new.view_mut((0, 0), (n, nw)).copy_from(&(b1 + b2 * &zw));
        b_new.view_mut((n, 0), (np, nw)).copy_from(&(&bd * &vw));
        let mut c_new = DMatrix::<f64>::zeros(ny, nt);
        c_new.view_mut((0, 0), (ny, n)).copy_from(&(c1 + d12 * &zx));
        c_new.view_mut((0, n), (ny, np)).copy_from(&(d12 * &zd));
        let d_new = d11 + d12 * &zw;
        let mut states = self.states.clone();
        let mut state_values = self.state_values.clone();
        for dl in &self.delays {
            for k in 0..order {
                states.push(format!("pade:{}[{k}]", dl.output));
                state_values.push(0.0);
            }
        }
        Ok(StateSpace {
            name: self.name.clone(),
            t: self.t,
            states,
            state_values,
            inputs: self.inputs.clone(),
            outputs: self.outputs.clone(),
            delays: Vec::new(),
            modes: self.modes.clone(),
            pade: Some(order),
            a: a_new,
            b: b_new,
            c: c_new,
            d: d_new,
        })
    }

    /// The JSON document of the module docs.
    pub fn to_json(&self) -> String {
        json::to_document(&StateSpaceDocument {
            format: "blocksim-linearization",
            version: 1,
            model: &self.name,
            operating_point: OperatingPointDocument {
                t: self.t,
                x: &self.state_values,
            },
            states: &self.states,
            inputs: &self.inputs,
            outputs: &self.outputs,
            delays: &self.delays,
            a: Rows(&self.a),
            b: Rows(&self.b),
            c: Rows(&self.c),
            d: Rows(&self.d),
            modes: &self.modes,
            pade: self.pade.map(|order| PadeDocument { order }),
        })
    }
}

/// The `blocksim linearize` document (module docs), member by member in its order.
#[derive(Serialize)]
struct StateSpaceDocument<'a> {
    format: &'static str,
    version: u32,
    model: &'a str,
    operating_point: OperatingPointDocument<'a>,
    states: &'a [String],
    inputs: &'a [String],
    outputs: &'a [String],
    delays: &'a [DelaySpec],
    a: Rows<'a>,
    b: Rows<'a>,
    c: Rows<'a>,
    d: Rows<'a>,
    modes: &'a [BlockMode],
    pade: Option<PadeDocument>,
}

#[derive(Serialize)]
struct OperatingPointDocument<'a> {
    t: f64,
    x: &'a [f64],
}

#[derive(Serialize)]
struct PadeDocument {
    order: usize,
}

/// A matrix as a list of its rows.
struct Rows<'a>(&'a DMatrix<f64>);

impl Serialize for Rows<'_> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_seq(
            self.0
                .row_iter()
                .map(|row| row.iter().copied().collect::<Vec<_>>()),
        )
    }
}

/// The `[order/order]` Padé approximant of `e^(-sD)` as a state space `(A, B, C, D)` with one
/// input and one output. Realized in the scaled variable `p = sD` (controllable canonical form
/// in `p`, then `A/D`, `B/D`), so the coefficients do not overflow for small `D`.
pub(crate) fn pade_realization(
    order: usize,
    delay: f64,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, f64) {
    let n = order;
    // c_k = (2n-k)! n! / ((2n)! k! (n-k)!), den(p) = Σ c_k p^k, num(p) = Σ c_k (-p)^k.
    let mut c = vec![1.0f64; n + 1];
    for k in 0..n {
        c[k + 1] = c[k] * (n - k) as f64 / (((2 * n - k) * (k + 1)) as f64);
    }
    let lead = c[n];
    // Monic denominator: p^n + Σ a_k p^k, a_k = c_k / c_n.
    let a_coef: Vec<f64> = (0..n).map(|k| c[k] / lead).collect();
    let num: Vec<f64> = (0..=n)
        .map(|k| if k % 2 == 0 { c[k] } else { -c[k] } / lead)
        .collect();
    let d = num[n];
    // Remainder r_k = num_k - d * den_k (den monic).
    let r: Vec<f64> = (0..n).map(|k| num[k] - d * a_coef[k]).collect();
    let mut a = DMatrix::<f64>::zeros(n, n);
    for i in 0..n - 1 {
        a[(i, i + 1)] = 1.0;
    }
    for k in 0..n {
        a[(n - 1, k)] = -a_coef[k];
    }
    let mut b = DMatrix::<f64>::zeros(n, 1);
    b[(n - 1, 0)] = 1.0;
    let cm = DMatrix::from_row_slice(1, n, &r);
    (a / delay, b / delay, cm, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pade_matches_exp_at_low_frequency() {
        for order in 1..=8 {
            let d = 0.37;
            let (a, b, c, dd) = pade_realization(order, d);
            for &w in &[0.01, 0.1, 1.0] {
                let s = Complex::new(0.0, w);
                let mut m = a.map(|v| Complex::new(-v, 0.0));
                for i in 0..order {
                    m[(i, i)] += s;
                }
                let x = m.lu().solve(&b.map(|v| Complex::new(v, 0.0))).unwrap();
                let h = (c.map(|v| Complex::new(v, 0.0)) * x)[(0, 0)] + dd;
                let exact = (-s * d).exp();
                // [n/n] error ~ (wD)^(2n+1) / const
                let bound = 1e-12 + (w * d).powi(2 * order as i32 + 1);
                assert!(
                    (h - exact).norm() < bound,
                    "order {order} w {w}: {h} vs {exact}"
                );
                assert!((h.norm() - 1.0).abs() < 1e-12, "all-pass");
            }
        }
    }
}
