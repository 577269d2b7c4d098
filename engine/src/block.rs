//! The `Block` contract: what the engine asks of every block.
//!
//! The engine knows no concrete block. It sees `dyn Block` and asks it about itself: its ports,
//! its states, its outputs and derivatives, where it has corners (zero crossings), which times it
//! knows in advance (breakpoints, asked for one at a time), what it does at sample hits, and its linear model.
//!
//! # Calling conventions
//!
//! * `x` is the block's slice of the flat state vector (length [`Ports::states`]); `u` its
//!   inputs, in port order; `y` its outputs, in port order. The engine owns all of them; a block
//!   never allocates in [`Block::output`], [`Block::derivative`] or [`Block::zero_crossings`].
//! * `output` may read `u[i]` only when input `i` has direct feedthrough
//!   ([`Ports::feedthrough`]); otherwise `u[i]` may be stale when `output` is called.
//! * Between two events a block's *mode* (which side of a corner it is on) is frozen: `output`,
//!   `derivative` and `zero_crossings` must be smooth functions of `(t, x, u)` for a fixed mode,
//!   and must not change the mode (they take `&self`). The engine watches the zero-crossing
//!   functions; when one changes sign it locates the time, ends the step there, and calls
//!   [`Block::update_mode`] with the values just past the crossing. This is the zero-crossing
//!   semantics Simulink documents.
//! * A block whose corners depend on how fast an input moves (a rate limiter: "the input's
//!   slope crosses the limit"; a backlash: "the input turns") declares those inputs in
//!   [`Ports::rate_inputs`]. The engine then appends `du_i/dt` of each of them, in the order
//!   declared, after the regular inputs in the `u` it passes to [`Block::zero_crossings`] and
//!   [`Block::update_mode`], never to `output` or `derivative` (there it would be circular
//!   through a loop: the rate of an input depends on the block's own output). The rate is the
//!   derivative along the flow in the current (frozen) modes, from the right at a landing; see
//!   ARCHITECTURE.md ("Input rates") for how it is computed and how accurate it is.
//! * A block that needs its own output just before a jump of its input (the value at the left
//!   of a landing, which `update_mode` does not see) sets [`Ports::step_accepted`] and keeps
//!   what it needs in [`Block::step_accepted`], which the engine calls at the end of every
//!   accepted step with the values from the left, before the landing at that time is handled.

#![warn(missing_docs)]

use std::fmt;

/// The static shape of a block instance, fixed once it is built.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Ports {
    /// Input port names, in port order (port `i` is `inputs[i]`).
    pub inputs: Vec<String>,
    /// Output port names, in port order.
    pub outputs: Vec<String>,
    /// For each input: does some output read it directly (direct feedthrough)?
    pub feedthrough: Vec<bool>,
    /// Number of continuous states.
    pub states: usize,
    /// Number of zero-crossing functions (fixed, whatever the mode).
    pub zero_crossings: usize,
    /// Inputs whose time rates the block reads: `du_i/dt` of each, in this order, follows the
    /// regular inputs in `u` in [`Block::zero_crossings`] and [`Block::update_mode`].
    pub rate_inputs: Vec<usize>,
    /// The engine calls [`Block::step_accepted`] at the end of every accepted step.
    pub step_accepted: bool,
}

impl Ports {
    /// A block with the given input and output names; every input has direct feedthrough,
    /// no states, no zero crossings. Adjust the fields for anything else.
    pub fn new(inputs: &[&str], outputs: &[&str]) -> Ports {
        Ports {
            inputs: inputs.iter().map(|s| s.to_string()).collect(),
            outputs: outputs.iter().map(|s| s.to_string()).collect(),
            feedthrough: vec![true; inputs.len()],
            states: 0,
            zero_crossings: 0,
            rate_inputs: Vec::new(),
            step_accepted: false,
        }
    }

    /// Builder: set the number of continuous states.
    pub fn with_states(mut self, n: usize) -> Ports {
        self.states = n;
        self
    }

    /// Builder: set the feedthrough flag of every input.
    pub fn with_feedthrough(mut self, feedthrough: bool) -> Ports {
        self.feedthrough = vec![feedthrough; self.inputs.len()];
        self
    }

    /// Builder: set the number of zero-crossing functions.
    pub fn with_zero_crossings(mut self, n: usize) -> Ports {
        self.zero_crossings = n;
        self
    }

    /// Builder: the inputs (port indices) whose time rates the block reads in
    /// [`Block::zero_crossings`] and [`Block::update_mode`], appended to `u` in this order.
    pub fn with_rate_inputs(mut self, inputs: &[usize]) -> Ports {
        self.rate_inputs = inputs.to_vec();
        self
    }

    /// Builder: the block wants [`Block::step_accepted`] called at every accepted step's end.
    pub fn with_step_accepted(mut self) -> Ports {
        self.step_accepted = true;
        self
    }
}

/// A periodic sample time: hits at `offset + k * period`, `k = 0, 1, ...`, counted from the
/// simulation start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleTime {
    /// Time between hits, > 0.
    pub period: f64,
    /// First hit after the start, >= 0.
    pub offset: f64,
}

/// What a transport-delay block tells the engine; the engine keeps the history itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TransportDelay {
    /// The delay, >= 0. Zero makes the block a direct-feedthrough wire.
    pub delay: f64,
    /// The output until `t = start + delay`.
    pub initial: f64,
}

/// A linear model of one block at its current mode, in the internal-delay form MATLAB's `ss`
/// uses for delay systems:
///
/// ```text
/// dx/dt  = A x + B [u; z]
/// [y; v] = C x + D [u; z]
/// z_j(t) = v_j(t - delays[j].delay)
/// ```
///
/// `u` are the block's inputs and `y` its outputs (port order); `v_j`, `z_j` the input and
/// output of the block's own internal delay `j` (an exact dead time between two of its internal
/// signals, as the TOM1A physics has between the bulb and the heat; analysis keeps it as an
/// exact `e^(-sD)`). The state `x` is the block's continuous states (as many as
/// [`Ports::states`]) followed by [`LinearModel::extra_states`]: the states of a model the block
/// is linearized through but does not integrate as continuous states (a sampled hardware block
/// linearized through its physics). With no internal delay and no extra state this is the
/// plain `dx = A x + B u`, `y = C x + D u`.
///
/// Matrices are dense, row-major, with `n = states + extra_states.len()`,
/// `m = inputs + delays.len()`, `p = outputs + delays.len()`: `a` is `n x n`, `b` is `n x m`,
/// `c` is `p x n`, `d` is `p x m`.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct LinearModel {
    /// `n x n`: the state's own dynamics.
    pub a: Vec<f64>,
    /// `n x m`: inputs and internal delays' outputs into the state.
    pub b: Vec<f64>,
    /// `p x n`: the state into outputs and internal delays' inputs.
    pub c: Vec<f64>,
    /// `p x m`: the direct paths.
    pub d: Vec<f64>,
    /// For a nonlinear block: the mode the slope belongs to (e.g. "linear", "at upper limit").
    /// A block linearized through a model of something else (hardware) says so here too.
    pub mode: Option<String>,
    /// States of the linear model beyond the block's continuous states, with their values at
    /// the operating point.
    pub extra_states: Vec<ModelState>,
    /// The block's internal delays (`z_j(t) = v_j(t - delay)`), in the order of the last
    /// columns of `b`, `d` and the last rows of `c`, `d`.
    pub delays: Vec<InternalDelay>,
}

/// A named state of a block's linear model that is not one of its continuous states.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelState {
    /// Short name, unique within the block (the analysis reports it as `<block>[<name>]`).
    pub name: String,
    /// Its value at the operating point.
    pub value: f64,
}

/// An exact dead time inside a block's linear model: `output(t) = input(t - delay)`.
#[derive(Clone, Debug, PartialEq)]
pub struct InternalDelay {
    /// The delay, >= 0 (0 is a wire).
    pub delay: f64,
    /// Names of the delayed internal signal `v` and of the delay's output `z`, unique within
    /// the block (the analysis reports them as `<block>:<name>`).
    pub input: String,
    /// The name of the delay's output `z` (see [`InternalDelay::input`]).
    pub output: String,
}

/// A failure raised by a block at run time (the hardware block is the main source).
#[derive(Debug, Clone, PartialEq)]
pub struct BlockError(pub String);

impl fmt::Display for BlockError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BlockError {}

/// The contract every block satisfies. See the module docs for the calling conventions.
pub trait Block: Send {
    /// Ports, states and zero crossings. Called once, at compile time.
    fn ports(&self) -> Ports;

    /// Write the initial continuous state.
    fn initial_state(&self, _x0: &mut [f64]) {}

    /// Outputs at `(t, x, u)` in the current mode.
    fn output(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]);

    /// State derivatives at `(t, x, u)` in the current mode.
    fn derivative(&self, _t: f64, _x: &[f64], _u: &[f64], _dx: &mut [f64]) {}

    /// Zero-crossing functions in the current mode: continuous in `(t, x, u)`; the engine
    /// locates every sign change. With [`Ports::rate_inputs`], `u` ends with those inputs'
    /// rates.
    fn zero_crossings(&self, _t: f64, _x: &[f64], _u: &[f64], _z: &mut [f64]) {}

    /// Choose the mode from the values at an event, a breakpoint, a sample hit or the start
    /// (values just past the crossing). May reset the block's states (a limited integrator
    /// clamps onto its limit). Returns true when the mode or the state changed. With
    /// [`Ports::rate_inputs`], `u` ends with those inputs' rates (from the right). The engine
    /// may call it several times at one time (until every block's mode settles): it must give
    /// the same answer for the same values, and report no change the second time.
    fn update_mode(&mut self, _t: f64, _x: &mut [f64], _u: &[f64]) -> bool {
        false
    }

    /// Called at the end of every accepted step (Simulink's major time step) when
    /// [`Ports::step_accepted`] is set, with the values there from the left: the block's
    /// inputs and states just before whatever the landing at `t`, if there is one, switches.
    /// A block keeps here what [`Block::update_mode`] needs of the time just before a jump
    /// (its own output). Not called at the start time. Must not allocate.
    fn step_accepted(&mut self, _t: f64, _x: &[f64], _u: &[f64]) {}

    /// The first time strictly after `after` at which this block's output has a corner or a
    /// jump known in advance (a step's switching time, a pulse's next edge), or `None`. The
    /// engine asks lazily, one time ahead, so a train of any length costs one queue entry; the
    /// times must increase by more than the run's time resolution (the engine reports the
    /// block otherwise).
    fn next_breakpoint(&self, _after: f64) -> Option<f64> {
        None
    }

    /// Take the mode that holds from `at` on, `at` being the start time or a time
    /// [`Block::next_breakpoint`] returned. The engine calls it at the landing that time falls
    /// in, which may lie a few ulps from `at` (0.1 + 0.7 is 0.7999999999999999 in f64, and a
    /// landing serves every cause within the loop's "same time"): decide from `at`, never from
    /// the landing time. Returns true when the mode changed. A block whose mode is a function
    /// of time alone switches only here, not in [`Block::update_mode`].
    fn take_breakpoint(&mut self, _at: f64) -> bool {
        false
    }

    /// The sample time of a discrete part (zero-order hold, noise, hardware), if any.
    fn sample_time(&self) -> Option<SampleTime> {
        None
    }

    /// The discrete update at a sample hit `t`, with the inputs at `t` after every block has
    /// switched at `t` (a zero-order hold at a step's switching time samples the new value, as
    /// in Simulink) and after every block upstream has taken its own hit at `t` (Simulink's
    /// order: a hold behind a hold samples the value it puts out at `t`; see
    /// `Model::sample_order`). This is the block's output at the hit: the engine recomputes
    /// its outputs right after. Outputs change only here for a purely discrete block.
    fn update_discrete(&mut self, _t: f64, _x: &[f64], _u: &[f64]) -> Result<(), BlockError> {
        Ok(())
    }

    /// Simulink's update phase of a sample hit `t`: called once every block has taken its
    /// output at `t` ([`Block::update_discrete`], in the sample order), with the inputs final
    /// at `t`. A block with a discrete state advances it here (`x[k+1] = f(x[k], u[k])`), so
    /// a unit delay in a loop reads the input its own new output caused; the output does not
    /// change until the next hit's [`Block::update_discrete`].
    fn update_after_hit(&mut self, _t: f64, _u: &[f64]) {}

    /// The linear model at `(t, x, u)` in the current mode; `None` when the block has none
    /// (the linear analysis then reports the block by name). Must not do I/O: a hardware block
    /// answers from its model of the hardware.
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        None
    }

    /// What [`Block::linear_model`]'s answer depends on, when that is less than the point:
    /// `Some(k)` promises the same model at every `(t, x, u)` for as long as the block answers
    /// the same `k` (a linear block: one constant; a block whose slopes are set by its mode:
    /// the mode's number). The stiff solver wants a model at every step and asks again only
    /// when `k` changes, so such a block costs it no allocation. `None` (the default): the
    /// model may move with the point and is asked for every time.
    fn linear_model_key(&self) -> Option<u64> {
        None
    }

    /// Called by linear analysis on a freshly compiled model, before it computes the operating
    /// point (and so before the run to `--at T`): from now on the block must not talk to the
    /// outside world. A hardware
    /// block stands in with its model of the hardware (the `tom1a` block serves its virtual
    /// rig in-process, whatever its backend, and writes no run log), so an analysis never
    /// needs the rig plugged in. Nothing to do for every other block.
    fn offline(&mut self) {}

    /// Return to the state the block was built in: what its discrete updates and sample hits
    /// changed (a held value, a random generator, a model advanced between hits). The engine
    /// calls it on every block at the start of every run, so the same compiled model re-runs
    /// bit-identically, noise included. Modes need nothing here: every run re-derives them at
    /// its start ([`Block::take_breakpoint`] at the start time, then [`Block::update_mode`]).
    fn reset(&mut self) {}

    /// `Some` for a transport delay, whose history the engine keeps.
    fn transport_delay(&self) -> Option<TransportDelay> {
        None
    }

    /// `Some` for a variable transport delay (`delay` is then its largest delay, the span of
    /// the history the engine keeps): the engine reads the input's history (port 0) at
    /// `t - τ`, τ being input port 1 clamped to `[0, delay]`. Images of jumps are not landed
    /// through it (they are not at a fixed lag).
    fn variable_transport_delay(&self) -> Option<TransportDelay> {
        None
    }

    /// Called once when the run ends, normally or not: the hardware block puts the rig in its
    /// safe state here.
    fn finish(&mut self) -> Result<(), BlockError> {
        Ok(())
    }
}
