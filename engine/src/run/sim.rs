//! The run loop: integrate a compiled [`Model`] from `start` to `stop`.
//!
//! One loop serves every solver. Each step:
//! 1. limits `h` by the next landing (a queued source switch or delayed image, a sample hit,
//!    `stop`), by `max_step` and by the smallest positive delay (so a delay's output is always
//!    read from stored history, never extrapolated);
//! 2. takes a trial step with the block modes frozen (so the right-hand side is smooth);
//!    for the adaptive solvers (`dopri5`, `rodas4`, `auto`) rejects and shrinks on the error
//!    estimate, which covers the states and the interpolation error of each delay's history;
//! 3. checks the zero-crossing functions at the step's quarter points and end (and more often
//!    with `zero_crossing_interval`); at the first sign change it locates the crossing on the
//!    dense output (secant with bisection safeguard, to 1e-13 relative), takes a real step to
//!    it (so the states keep the solver's order), lets the blocks switch modes, and restarts;
//! 4. appends each delay's input over the step to its history, records rows, handles the
//!    landing (every queued cause in its window, sample hits, modes, discrete updates, the next
//!    images), and checks every signal is finite.
//!
//! # Landings carry their causes
//!
//! The queue holds `(time, cause)`: a block's declared switching time (`Cause::Switch`) or the
//! image of a jump through a delay (`Cause::Image`). A landing at `t` applies every entry up to
//! `t + time_eps(t)`, whatever the block order: a switch calls the block's `take_breakpoint`
//! with the time the block declared, never the landing time, so coincident causes a few ulps
//! apart cannot lose a switch. Each source has one entry queued (its next switching time is
//! asked for when one is applied), and a jump's images are generated lazily: when a landing
//! applies the jumps of some blocks, the delays downstream of them get one image each, and
//! those images, once landed, give the next ones. So chains and loops of delays of any depth are
//! followed to `stop` while the queue stays the size of one delay span's worth of jumps.
//! `stop` absorbs every landing within its window.
//!
//! The step itself is `step.rs` beside this file: `Run::integrate` and one function per phase
//! (choose the step, the trial, its error norm, a rejection, the event and the step to it, the
//! grid rows, the accept, the step's end, the next step size); `events.rs` finds and locates a
//! zero crossing within a trial. This file sets a run up and owns the landing queue and the
//! time points.
//!
//! Nothing in the loop allocates once the buffers are sized (the delay histories and the
//! queue grow to their working size and stay there) and nothing looks up a name.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::block::BlockError;
use crate::compile::options::{OptionOverrides, SimOptions, SolverKind};
use crate::compile::Model;
use crate::error::{Error, Result};
use crate::run::auto::Auto;
use crate::run::delay::{
    interpolation_error, time_eps, DelayLine, Side, SEGMENT_POINTS, SEGMENT_THETAS,
};
use crate::run::jacobian::{JacobianSource, JacobianWork};
use crate::run::rates::RateWork;
use crate::run::record::Recorder;
use crate::run::rosenbrock::Rodas4;
use crate::run::solver::{Dopri5, FixedStep, JacobianRef, LinearAlgebra, Problem, Stepper};

mod events;
mod step;

/// How many mode sweeps may follow one another at one time before the modes count as chattering.
pub(crate) const MAX_MODE_SWEEPS: usize = 32;
/// How many events may follow one another without time advancing measurably.
const MAX_STALLED_EVENTS: usize = 1000;

/// Counters of one run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunStats {
    /// Steps accepted by the error control (every step of a fixed-step solver).
    pub accepted_steps: usize,
    /// Trial steps rejected by the error control and retried smaller.
    pub rejected_steps: usize,
    /// Located zero crossings.
    pub events: usize,
    /// Breakpoints landed on (source switches, sample hits, their delayed images).
    pub breakpoints: usize,
    /// Right-hand-side evaluations (outputs and derivatives).
    pub rhs_evaluations: usize,
    /// Output-only evaluations (dense history points, event location, recording).
    pub output_evaluations: usize,
    /// Rows given to the recorder.
    pub rows: usize,
    /// Largest number of segments any delay history held at once.
    pub max_history_segments: usize,
    /// Largest number of entries the landing queue held at once (switching times and delayed
    /// images waiting to be landed on).
    pub max_pending_breakpoints: usize,
    /// How the implicit method stored its Jacobian and solved with it (None: no Jacobian was
    /// needed).
    pub jacobian: Option<LinearAlgebra>,
}

/// What the run calls back while it goes: real-time pacing, a stop request (Ctrl-C).
/// An error ends the run like a block's error (every block's `finish` still runs).
pub trait RunHook {
    /// At every sample hit, before the discrete updates.
    fn at_sample_hit(&mut self, _t: f64) -> std::result::Result<(), BlockError> {
        Ok(())
    }
    /// At the end of every accepted step.
    fn after_step(&mut self, _t: f64) -> std::result::Result<(), BlockError> {
        Ok(())
    }
}

/// The recorded blocks and every block they read through direct feedthrough, transitively, in
/// execution order. A block outside it cannot change a recorded value at the same time point.
fn record_cone(model: &Model) -> Vec<usize> {
    let roots: Vec<usize> = model
        .record
        .iter()
        .map(|&(_, s)| model.signal_owner[s].0)
        .collect();
    cone(model, roots)
}

/// What the zero-crossing functions read at one time point: the blocks that drive any input of
/// a block with zero crossings (a function may read an input its outputs do not), and their
/// direct-feedthrough ancestors, in execution order.
fn zero_crossing_cone(model: &Model) -> Vec<usize> {
    let mut roots = Vec::new();
    for &b in &model.with_zc {
        roots.push(b);
        for k in model.input_offset[b]..model.input_offset[b + 1] {
            roots.push(model.signal_owner[model.input_signal[k]].0);
        }
    }
    cone(model, roots)
}

/// `roots` and every block they read through direct feedthrough, transitively, in execution
/// order.
pub(crate) fn cone(model: &Model, mut stack: Vec<usize>) -> Vec<usize> {
    let nb = model.blocks.len();
    let mut needed = vec![false; nb];
    while let Some(b) = stack.pop() {
        if std::mem::replace(&mut needed[b], true) {
            continue;
        }
        let inputs = model.input_offset[b]..model.input_offset[b + 1];
        for (i, k) in inputs.enumerate() {
            if model.info[b]
                .ports
                .feedthrough
                .get(i)
                .copied()
                .unwrap_or(true)
            {
                stack.push(model.signal_owner[model.input_signal[k]].0);
            }
        }
    }
    model.order.iter().copied().filter(|&b| needed[b]).collect()
}

/// Why the run loop must land at a time: what the landing applies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Cause {
    /// A switching time block `.0` declared (`Block::next_breakpoint`).
    Switch(u32),
    /// The image of a jump through delay `.0`: its output has a discontinuity of order `.1`
    /// here (0: a jump, 1: a corner, k: in the k-th derivative).
    Image(u32, u8),
}

/// Images of a discontinuity in the 5th derivative or a higher one are not landed on: a delay
/// history is a quartic per step and dopri5's local error is of fifth order, so a step across
/// it loses nothing. Each block without direct feedthrough on the way to a delay (an
/// integrator, a strictly proper transfer function) counts as one order (a lower bound: s^-2
/// smooths by two), so a jump is followed around a loop through a plant a few times and
/// through feedthrough-only chains and loops (sums, gains, delays) for as long as it falls
/// before stop.
const SMOOTH_ORDER: u8 = 5;

/// f64 with a total order, for the landing queue.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Time(f64);
impl Eq for Time {}
impl PartialOrd for Time {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Time {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// Run a compiled model with its options ([`Model::options`]).
pub fn simulate(model: &mut Model, recorder: &mut dyn Recorder) -> Result<RunStats> {
    simulate_with(model, recorder, None)
}

/// Run a compiled model with its options ([`Model::options`]: change them with
/// [`Model::set_options`] or [`Model::apply_overrides`]) and an optional hook.
pub fn simulate_with(
    model: &mut Model,
    recorder: &mut dyn Recorder,
    hook: Option<&mut dyn RunHook>,
) -> Result<RunStats> {
    let no_overrides = OptionOverrides::default();
    simulate_inner(model, &no_overrides, recorder, hook).map(|(stats, _)| stats)
}

/// The state of a run where it stopped: what linear analysis linearizes about.
#[derive(Clone, Debug, PartialEq)]
pub struct OperatingPoint {
    /// The time reached, in the diagram's time unit.
    pub t: f64,
    /// The continuous states.
    pub x: Vec<f64>,
    /// Every signal, seen from the right at `t`.
    pub signals: Vec<f64>,
}

/// Run to `t_end` (instead of the model's stop time) and return where the run ended. The
/// blocks keep the modes they are in at `t_end`, so a linearization that follows sees the
/// slopes of those modes.
pub(crate) fn simulate_until(model: &mut Model, t_end: f64) -> Result<OperatingPoint> {
    let until = OptionOverrides {
        stop: Some(t_end),
        ..Default::default()
    };
    let mut recorder = crate::run::record::NullRecorder;
    simulate_inner(model, &until, &mut recorder, None).map(|(_, op)| op)
}

/// Run with the model's options and `overrides` into `recorder`, and return where the run
/// ended too.
pub(crate) fn simulate_recording(
    model: &mut Model,
    overrides: &OptionOverrides,
    recorder: &mut dyn Recorder,
    hook: Option<&mut dyn RunHook>,
) -> Result<(RunStats, OperatingPoint)> {
    simulate_inner(model, overrides, recorder, hook)
}

/// The run: the model's options (valid: [`Model::options`]), with `overrides` applied and
/// checked as a whole when there are any ([`SimOptions::with_overrides`]), then the budgets
/// against the model's own step bounds (its delays and sample times).
fn simulate_inner(
    model: &mut Model,
    overrides: &OptionOverrides,
    recorder: &mut dyn Recorder,
    hook: Option<&mut dyn RunHook>,
) -> Result<(RunStats, OperatingPoint)> {
    let options = if *overrides == OptionOverrides::default() {
        model.options().clone()
    } else {
        model
            .options()
            .with_overrides(overrides)
            .map_err(|e| e.at(model.file()))?
    };
    model.check_budgets_with(&options)?;
    // A compiled model may run again: every run starts from the blocks as built.
    for block in &mut model.blocks {
        block.reset();
    }
    let mut run = Run::new(model, options, hook);
    let result = run.run(recorder);
    // Every block gets its `finish`, whatever happened (the hardware block's safe state).
    let mut finish_error = None;
    for (b, block) in run.sys.model.blocks.iter_mut().enumerate() {
        if let Err(e) = block.finish() {
            finish_error.get_or_insert(Error::Runtime {
                t: run.t,
                block: run.sys.model.info[b].path.clone(),
                message: e.0,
            });
        }
    }
    let stats = result?;
    recorder.finish().map_err(Error::Output)?;
    match finish_error {
        Some(e) => Err(e),
        None => Ok((
            stats,
            OperatingPoint {
                t: run.t,
                x: run.x.clone(),
                signals: run.sys.signals.clone(),
            },
        )),
    }
}

/// Where one block's states, inputs, outputs and zero crossings are in the flat arrays; kept
/// together so the evaluation loops touch one small record per block.
#[derive(Clone, Copy, Debug)]
struct Slot {
    states: (u32, u32),
    inputs: (u32, u32),
    outputs: (u32, u32),
    zero_crossings: (u32, u32),
    /// Index into the delays, or `u32::MAX`.
    delay: u32,
}

/// The model with its signal buffers and delay histories: what a stepper evaluates.
pub struct System<'m> {
    /// The compiled model evaluated: its blocks' modes and states are changed through it.
    pub model: &'m mut Model,
    /// Every block's outputs at the last evaluation, at `model.output_offset`.
    pub(crate) signals: Vec<f64>,
    /// One block's inputs (and its input rates after them, [`crate::run::rates`]).
    pub(crate) inbuf: Vec<f64>,
    pub(crate) lines: Vec<DelayLine>,
    slots: Vec<Slot>,
    rhs_evaluations: usize,
    output_evaluations: usize,
    /// The implicit method's Jacobian and its scratch ([`Problem::jacobian`]).
    jacobian_work: Option<JacobianWork>,
    /// The input rates and accepted-step notices (`None`: no block asks for either).
    pub(crate) rate_work: Option<RateWork>,
    /// The time scale the input rates are differenced on (the run's largest step).
    pub(crate) rate_time_scale: f64,
}

impl<'m> System<'m> {
    /// The evaluator of `model`, its buffers sized (signals, inputs, one delay history per
    /// transport delay, starting empty): nothing allocates after this.
    pub fn new(model: &'m mut Model) -> System<'m> {
        let max_inputs = (0..model.blocks.len())
            .map(|b| model.input_offset[b + 1] - model.input_offset[b])
            .max()
            .unwrap_or(0);
        let lines = model
            .delays
            .iter()
            .map(|d| DelayLine::new(d.delay, d.initial))
            .collect();
        let rate_work = RateWork::new(model, |roots| cone(model, roots));
        let max_rates = rate_work.as_ref().map_or(0, RateWork::max_per_block);
        let pair = |v: &[usize], b: usize| (v[b] as u32, v[b + 1] as u32);
        let slots = (0..model.blocks.len())
            .map(|b| Slot {
                states: pair(&model.state_offset, b),
                inputs: pair(&model.input_offset, b),
                outputs: pair(&model.output_offset, b),
                zero_crossings: pair(&model.zc_offset, b),
                delay: model.delay_of[b].map_or(u32::MAX, |d| d as u32),
            })
            .collect();
        System {
            signals: vec![0.0; model.num_signals()],
            inbuf: vec![0.0; max_inputs + max_rates],
            lines,
            slots,
            rhs_evaluations: 0,
            output_evaluations: 0,
            jacobian_work: None,
            rate_work,
            rate_time_scale: model.options.effective_max_step(),
            model,
        }
    }

    /// Copy block `b`'s inputs into the input buffer; returns how many.
    #[inline]
    pub(crate) fn gather(&mut self, b: usize) -> usize {
        let (i0, i1) = self.slots[b].inputs;
        let (i0, i1) = (i0 as usize, i1 as usize);
        let sources = &self.model.input_signal[i0..i1];
        let buf = &mut self.inbuf[..i1 - i0];
        for (slot, &s) in buf.iter_mut().zip(sources) {
            *slot = self.signals[s];
        }
        i1 - i0
    }

    /// The outputs of block `b` at `(t, x)`.
    #[inline]
    fn block_output(&mut self, b: usize, t: f64, x: &[f64], side: Side) {
        let slot = self.slots[b];
        let (o0, o1) = (slot.outputs.0 as usize, slot.outputs.1 as usize);
        if slot.delay != u32::MAX {
            let d = slot.delay as usize;
            let info = &self.model.delays[d];
            self.signals[o0] = if let Some(lag) = info.lag_input {
                let lag = self.signals[lag].clamp(0.0, info.delay);
                self.lines[d].output_at(t, lag, side)
            } else if info.delay > 0.0 {
                self.lines[d].output(t, side)
            } else {
                self.signals[info.input]
            };
            return;
        }
        let ni = self.gather(b);
        let (s0, s1) = (slot.states.0 as usize, slot.states.1 as usize);
        self.model.blocks[b].output(t, &x[s0..s1], &self.inbuf[..ni], &mut self.signals[o0..o1]);
    }

    /// Every output at `(t, x)`; delays read their history on `side`.
    pub fn outputs(&mut self, t: f64, x: &[f64], side: Side) {
        self.output_evaluations += 1;
        for k in 0..self.model.order.len() {
            let b = self.model.order[k];
            self.block_output(b, t, x, side);
        }
    }

    /// The outputs of the given blocks only (a subset of the execution order, in that order).
    pub(crate) fn outputs_of(&mut self, blocks: &[usize], t: f64, x: &[f64], side: Side) {
        self.output_evaluations += 1;
        for &b in blocks {
            self.block_output(b, t, x, side);
        }
    }

    /// The zero-crossing functions at the current signals, inside a step (input rates from
    /// the left).
    pub fn zero_crossings(&mut self, t: f64, x: &[f64], z: &mut [f64]) {
        self.zero_crossings_on(t, x, z, Side::Left);
    }

    /// The zero-crossing functions at the current signals, input rates taken on `side` (with
    /// rate inputs, every signal is recomputed at `(t, x)` first).
    pub(crate) fn zero_crossings_on(&mut self, t: f64, x: &[f64], z: &mut [f64], side: Side) {
        self.compute_input_rates(t, x, side);
        for k in 0..self.model.with_zc.len() {
            let b = self.model.with_zc[k];
            let ni = self.gather(b);
            let ni = self.append_rates(b, ni);
            let slot = self.slots[b];
            let (s0, s1) = (slot.states.0 as usize, slot.states.1 as usize);
            let (z0, z1) = (
                slot.zero_crossings.0 as usize,
                slot.zero_crossings.1 as usize,
            );
            self.model.blocks[b].zero_crossings(t, &x[s0..s1], &self.inbuf[..ni], &mut z[z0..z1]);
        }
    }

    /// Let every block choose its mode from the values at `t` (right side), sweeping in
    /// execution order until a whole sweep changes nothing; the signals are then those of the
    /// settled modes. A block whose mode changes has its outputs refreshed at once, so the
    /// blocks after it in the same sweep read them; signals further downstream catch up in the
    /// next sweep. The run loop (at every landing) and the linearisation (at the initial
    /// operating point) both settle modes here, so an analysis sees the modes a run starts in.
    /// `Err` names the block that changed last when [`MAX_MODE_SWEEPS`] sweeps do not settle.
    pub(crate) fn settle_modes(&mut self, t: f64, x: &mut [f64]) -> std::result::Result<(), usize> {
        let mut last_changed = 0;
        for _ in 0..MAX_MODE_SWEEPS {
            let mut changed = false;
            self.outputs(t, x, Side::Right);
            self.compute_input_rates(t, x, Side::Right);
            for k in 0..self.model.order.len() {
                let b = self.model.order[k];
                let ni = self.gather(b);
                let ni = self.append_rates(b, ni);
                let (s0, s1) = (self.model.state_offset[b], self.model.state_offset[b + 1]);
                if self.model.blocks[b].update_mode(t, &mut x[s0..s1], &self.inbuf[..ni]) {
                    changed = true;
                    last_changed = b;
                    self.block_output(b, t, x, Side::Right);
                }
            }
            if !changed {
                self.outputs(t, x, Side::Right);
                return Ok(());
            }
        }
        Err(last_changed)
    }

    /// The first non-finite signal, as (block, message).
    fn non_finite_signal(&self) -> Option<(usize, String)> {
        let s = self.signals.iter().position(|v| !v.is_finite())?;
        let (b, p) = self.model.signal_owner[s];
        Some((
            b,
            format!(
                "output `{}` is {} (the first non-finite signal in execution order)",
                self.model.info[b].ports.outputs[p], self.signals[s]
            ),
        ))
    }
}

impl Problem for System<'_> {
    fn outputs(&mut self, t: f64, x: &[f64], side: Side) {
        System::outputs(self, t, x, side);
    }

    /// The scratch is made at the first call (an explicit run never needs it), then kept.
    fn jacobian(
        &mut self,
        t: f64,
        x: &[f64],
        f0: &[f64],
        side: Side,
    ) -> (JacobianSource, JacobianRef<'_>) {
        let mut work = self
            .jacobian_work
            .take()
            .unwrap_or_else(|| JacobianWork::new(self.model));
        let source = System::jacobian(self, t, x, f0, side, &mut work);
        let work = self.jacobian_work.insert(work);
        (source, work.matrix())
    }

    /// Every output in execution order, then every stateful block's derivative.
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64], side: Side) {
        self.rhs_evaluations += 1;
        self.output_evaluations -= 1; // counted as a right-hand side, not an output pass
        self.outputs(t, x, side);
        for k in 0..self.model.stateful.len() {
            let b = self.model.stateful[k];
            let ni = self.gather(b);
            let (s0, s1) = self.slots[b].states;
            let (s0, s1) = (s0 as usize, s1 as usize);
            self.model.blocks[b].derivative(t, &x[s0..s1], &self.inbuf[..ni], &mut dx[s0..s1]);
        }
    }
}

struct Run<'m, 'h> {
    sys: System<'m>,
    opts: SimOptions,
    hook: Option<&'h mut dyn RunHook>,
    stats: RunStats,
    t: f64,
    x: Vec<f64>,
    x1: Vec<f64>,
    x_dense: Vec<f64>,
    /// Zero-crossing values at the step start and at the trial end; scratch for location.
    z0: Vec<f64>,
    z1: Vec<f64>,
    z_try: Vec<f64>,
    /// Last non-zero sign of each zero-crossing function (0 = not known yet).
    zsign: Vec<i8>,
    /// Signals saved at the trial end while the dense points are evaluated.
    signals_end: Vec<f64>,
    /// Each delay's input over the current step at the SEGMENT_THETAS.
    delay_points: Vec<[f64; SEGMENT_POINTS]>,
    /// The largest |input| each delay has seen in accepted steps (its error scale).
    delay_peak: Vec<f64>,
    max_step: f64,
    /// Switching times and delayed images to land on, with their causes.
    queue: BinaryHeap<Reverse<(Time, Cause)>>,
    /// `stop` and the landings it absorbs: anything queued beyond this is never landed.
    stop_window: f64,
    sample_counts: Vec<u64>,
    /// `hits[k]`: discrete block `k` has a sample hit at the time point being handled.
    hits: Vec<bool>,
    /// Blocks whose output may jump at the time point being handled (their switch, sample hit,
    /// zero crossing or delayed image landed there): their downstream delays get images.
    origins: Vec<usize>,
    /// `is_origin[b]`: `b` is in `origins` already (each block gives its images once), and the
    /// lowest order of the discontinuities it has there.
    is_origin: Vec<bool>,
    origin_order: Vec<u8>,
    /// The landing time and order each delay's image was last queued from (one image per
    /// delay and time, of the lowest order).
    image_queued_from: Vec<(f64, u8)>,
    /// Zero-crossing functions at one interior point of a step, and the blocks they read.
    z_point: Vec<f64>,
    zero_crossing_cone: Vec<usize>,
    row: Vec<f64>,
    /// The blocks a recorded signal depends on within one time point (the recorded blocks and
    /// their direct-feedthrough ancestors), in execution order: what a row on the output grid
    /// evaluates, instead of every block.
    record_cone: Vec<usize>,
    next_output: u64,
    output_count: u64,
}

impl<'m, 'h> Run<'m, 'h> {
    fn new(
        model: &'m mut Model,
        opts: SimOptions,
        hook: Option<&'h mut dyn RunHook>,
    ) -> Run<'m, 'h> {
        let n = model.num_states();
        let nz = model.num_zero_crossings();
        let min_positive_delay = model
            .delays
            .iter()
            .filter(|d| d.lag_input.is_none())
            .map(|d| d.delay)
            .filter(|&d| d > 0.0)
            .fold(f64::INFINITY, f64::min);
        // A fixed-step solver takes its own step; only an explicit max_step and the delays
        // limit it.
        let max_step = if opts.solver.is_fixed_step() {
            opts.max_step.unwrap_or(f64::INFINITY)
        } else {
            opts.effective_max_step()
        }
        .min(min_positive_delay);
        let output_count = match opts.output_step {
            Some(dt) => ((opts.stop - opts.start) / dt * (1.0 + 1e-12)).floor() as u64,
            None => 0,
        };
        let nd = model.delays.len();
        let nrec = model.record.len();
        let ndisc = model.discrete.len();
        let cone = record_cone(model);
        let zc_cone = zero_crossing_cone(model);
        let nb = model.blocks.len();
        let stop_window = opts.stop + time_eps(opts.stop);
        let mut sys = System::new(model);
        sys.rate_time_scale = max_step.min(opts.stop - opts.start);
        Run {
            signals_end: vec![0.0; sys.signals.len()],
            sys,
            t: opts.start,
            x: vec![0.0; n],
            x1: vec![0.0; n],
            x_dense: vec![0.0; n],
            z0: vec![0.0; nz],
            z1: vec![0.0; nz],
            z_try: vec![0.0; nz],
            zsign: vec![0; nz],
            delay_points: vec![[0.0; SEGMENT_POINTS]; nd],
            delay_peak: vec![0.0; nd],
            max_step,
            queue: BinaryHeap::new(),
            stop_window,
            sample_counts: vec![0; ndisc],
            hits: vec![false; ndisc],
            origins: Vec::with_capacity(nb),
            is_origin: vec![false; nb],
            origin_order: vec![0; nb],
            image_queued_from: vec![(f64::NAN, 0); nd],
            z_point: vec![0.0; nz],
            zero_crossing_cone: zc_cone,
            row: vec![0.0; nrec],
            record_cone: cone,
            next_output: 0,
            output_count,
            stats: RunStats::default(),
            opts,
            hook,
        }
    }

    fn model(&self) -> &Model {
        self.sys.model
    }

    fn run(&mut self, recorder: &mut dyn Recorder) -> Result<RunStats> {
        let names: Vec<String> = self.model().record.iter().map(|(n, _)| n.clone()).collect();
        recorder.start(&names).map_err(Error::Output)?;
        for b in 0..self.model().blocks.len() {
            let (s0, s1) = (
                self.model().state_offset[b],
                self.model().state_offset[b + 1],
            );
            self.sys.model.blocks[b].initial_state(&mut self.x[s0..s1]);
        }
        // Every block takes its mode from the start on and queues its first switching time
        // after it.
        let start = self.opts.start;
        for b in 0..self.sys.model.blocks.len() {
            self.sys.model.blocks[b].take_breakpoint(start);
            self.queue_next_switch(b, start)?;
        }
        // A delay's output switches from its initial value to its history at start + D: a
        // corner (or a jump) there, carried on through the delays downstream of it once landed.
        for d in 0..self.sys.model.delays.len() {
            if self.sys.model.delays[d].delay > 0.0 {
                self.queue_image(d, start, 0);
            }
        }
        self.t = start;
        self.handle_time_point(start, recorder)?;
        match self.opts.solver {
            SolverKind::Dopri5 => {
                let mut stepper = Dopri5::new(self.x.len());
                self.integrate(&mut stepper, recorder)?;
            }
            SolverKind::Rodas4 => {
                let mut stepper = Rodas4::new(self.sys.model.num_states());
                self.integrate(&mut stepper, recorder)?;
            }
            SolverKind::Auto => {
                let mut stepper = Auto::new(self.sys.model.num_states());
                self.integrate(&mut stepper, recorder)?;
            }
            SolverKind::Rk4 | SolverKind::Euler => {
                let mut stepper = FixedStep::new(self.opts.solver, self.x.len());
                self.integrate(&mut stepper, recorder)?;
            }
        }
        self.stats.rhs_evaluations = self.sys.rhs_evaluations;
        self.stats.output_evaluations = self.sys.output_evaluations;
        self.stats.jacobian = self
            .sys
            .jacobian_work
            .as_ref()
            .map(JacobianWork::linear_algebra);
        Ok(self.stats.clone())
    }

    /// Queue block `b`'s first switching time after `after` (`after` itself is applied), if
    /// it comes before stop. A time that does not come after `after` (a pulse past 2^53
    /// periods) is an error, not a loop.
    fn queue_next_switch(&mut self, b: usize, after: f64) -> Result<()> {
        let Some(next) = self.sys.model.blocks[b].next_breakpoint(after) else {
            return Ok(());
        };
        if next.is_nan() || next <= after {
            return Err(Error::Runtime {
                t: after,
                block: self.sys.model.info[b].path.clone(),
                message: format!(
                    "its next switching time after {after:?} is {next:?}: its switching times do not advance (a period too small for this time)"
                ),
            });
        }
        if next <= self.stop_window {
            self.queue
                .push(Reverse((Time(next), Cause::Switch(b as u32))));
            self.note_queue_length();
        }
        Ok(())
    }

    /// Queue the image at `t + D` of a discontinuity of `order` at `t` in delay `d`'s input,
    /// once per landing (of the lowest order), unless it is smooth enough not to matter.
    fn queue_image(&mut self, d: usize, t: f64, order: u8) {
        // Through a variable delay the image is not at a fixed lag: not landed (documented).
        if order >= SMOOTH_ORDER || self.sys.model.delays[d].lag_input.is_some() {
            return;
        }
        let (from, queued) = self.image_queued_from[d];
        if from == t && queued <= order {
            return;
        }
        self.image_queued_from[d] = (t, order);
        let image = t + self.sys.model.delays[d].delay;
        if image <= self.stop_window {
            self.queue
                .push(Reverse((Time(image), Cause::Image(d as u32, order))));
            self.note_queue_length();
        }
    }

    fn note_queue_length(&mut self) {
        self.stats.max_pending_breakpoints =
            self.stats.max_pending_breakpoints.max(self.queue.len());
    }

    /// Block `b`'s output may have a discontinuity of `order` at the time point being handled.
    fn mark_origin(&mut self, b: usize, order: u8) {
        if !std::mem::replace(&mut self.is_origin[b], true) {
            self.origins.push(b);
            self.origin_order[b] = order;
        } else {
            self.origin_order[b] = self.origin_order[b].min(order);
        }
    }

    /// Apply every queued cause whose time lies in the window of the landing at `t`: switch the
    /// sources at the times they declared (and queue their next ones), and mark the blocks
    /// whose output jumps here.
    fn apply_landed(&mut self, t: f64) -> Result<()> {
        let window = t + time_eps(t);
        while let Some(&Reverse((Time(at), cause))) = self.queue.peek() {
            if at > window {
                break;
            }
            self.queue.pop();
            match cause {
                Cause::Switch(b) => {
                    let b = b as usize;
                    self.sys.model.blocks[b].take_breakpoint(at);
                    self.mark_origin(b, 0);
                    self.queue_next_switch(b, at)?;
                    if let Some(&Reverse((Time(next), Cause::Switch(c)))) = self.queue.peek() {
                        if c as usize == b && next <= window {
                            return Err(Error::Runtime {
                                t,
                                block: self.sys.model.info[b].path.clone(),
                                message: format!(
                                    "two of its switching times ({at:?} and {next:?}) lie within the time resolution of this run at this time ({:e}): its period is too small for the horizon",
                                    time_eps(t)
                                ),
                            });
                        }
                    }
                }
                Cause::Image(d, order) => {
                    let b = self.sys.model.delays[d as usize].block;
                    self.mark_origin(b, order);
                }
            }
        }
        Ok(())
    }

    /// The next time the solver must land on: a queued switch or image, a sample hit, or stop
    /// (which absorbs a landing within its window, rather than leave a step of a few ulps).
    fn next_landing(&mut self) -> f64 {
        let stop = self.opts.stop;
        let mut next = stop;
        if let Some(Reverse((Time(at), _))) = self.queue.peek() {
            next = next.min(*at);
        }
        for k in 0..self.sys.model.discrete.len() {
            next = next.min(self.sample_time(k));
        }
        if stop - next <= time_eps(stop) {
            next = stop;
        }
        next
    }

    fn sample_time(&self, k: usize) -> f64 {
        let ts = self.sys.model.discrete[k].1;
        self.opts.start + ts.offset + self.sample_counts[k] as f64 * ts.period
    }

    /// Everything that happens at a time the solver lands on: modes, sample hits, images of
    /// the switches through the delays, a row. The signals are left at `t` from the right.
    fn handle_time_point(&mut self, t: f64, recorder: &mut dyn Recorder) -> Result<()> {
        self.apply_landed(t)?;
        self.settle_modes(t)?;
        let eps = time_eps(t);
        let mut hit_any = false;
        for k in 0..self.sys.model.discrete.len() {
            let hit = (self.sample_time(k) - t).abs() <= eps;
            self.hits[k] = hit;
            hit_any |= hit;
        }
        if hit_any {
            if let Some(hook) = self.hook.as_mut() {
                hook.at_sample_hit(t)
                    .map_err(|e| Error::Stopped { t, message: e.0 })?;
            }
            // Simulink's order: one pass in the sample order, every block's output computed
            // after its inputs' (so a hold reads the new value of a hold before it), a
            // discrete block's hit being its output at `t`.
            for i in 0..self.sys.model.sample_order.len() {
                let (b, k) = self.sys.model.sample_order[i];
                if k != u32::MAX && self.hits[k as usize] {
                    let k = k as usize;
                    let ni = self.sys.gather(b);
                    let (s0, s1) = (
                        self.sys.model.state_offset[b],
                        self.sys.model.state_offset[b + 1],
                    );
                    let x = &self.x[s0..s1];
                    let result =
                        self.sys.model.blocks[b].update_discrete(t, x, &self.sys.inbuf[..ni]);
                    result.map_err(|e| Error::Runtime {
                        t,
                        block: self.sys.model.info[b].path.clone(),
                        message: e.0,
                    })?;
                    self.sample_counts[k] += 1;
                    self.mark_origin(b, 0);
                }
                self.sys.block_output(b, t, &self.x, Side::Right);
            }
            // Simulink's update phase, once every output at `t` is known.
            for k in 0..self.sys.model.discrete.len() {
                if self.hits[k] {
                    let b = self.sys.model.discrete[k].0;
                    let ni = self.sys.gather(b);
                    self.sys.model.blocks[b].update_after_hit(t, &self.sys.inbuf[..ni]);
                }
            }
        }
        if hit_any {
            self.settle_modes(t)?;
        }
        // The jumps of this time point reach the delays downstream of their blocks: one image
        // each, which gives the next ones when it is landed; one order smoother where the
        // path passes a block without direct feedthrough.
        let origins = std::mem::take(&mut self.origins);
        for &b in &origins {
            self.is_origin[b] = false;
            let order = self.origin_order[b];
            for k in 0..self.sys.model.downstream_delays[b].len() {
                let d = self.sys.model.downstream_delays[b][k];
                let sharp = self.sys.model.sharp_downstream_delays[b]
                    .binary_search(&d)
                    .is_ok();
                self.queue_image(d, t, order + u8::from(!sharp));
            }
        }
        self.origins = origins;
        self.origins.clear();
        self.check_finite(t)?;
        self.row_at(t, recorder)
    }

    /// The row at the end of an accepted step: always without an output grid; with one, when
    /// `t` is the next grid point, and at `stop` when it is not on the grid.
    fn row_at(&mut self, t: f64, recorder: &mut dyn Recorder) -> Result<()> {
        let Some(dt) = self.opts.output_step else {
            return self.emit_row(t, recorder);
        };
        if self.next_output <= self.output_count {
            let grid = self.opts.start + self.next_output as f64 * dt;
            if (grid - t).abs() <= 1e-9 * dt {
                self.next_output += 1;
                return self.emit_row(t, recorder);
            }
        }
        if t >= self.opts.stop {
            return self.emit_row(t, recorder);
        }
        Ok(())
    }

    fn emit_row(&mut self, t: f64, recorder: &mut dyn Recorder) -> Result<()> {
        for (slot, (_, s)) in self.row.iter_mut().zip(&self.sys.model.record) {
            *slot = self.sys.signals[*s];
        }
        if self.stats.rows as u64 >= self.opts.max_rows {
            return Err(Error::Stopped {
                t,
                message: format!("the row budget max_rows = {} is spent (give an `output_step`, or raise `max_rows` in `simulation:` or with --max-rows)", self.opts.max_rows),
            });
        }
        self.stats.rows += 1;
        recorder.row(t, &self.row).map_err(Error::Output)
    }

    /// Settle the block modes at `t` ([`System::settle_modes`]), then take the signs of the
    /// zero-crossing functions there as the reference for the next step.
    fn settle_modes(&mut self, t: f64) -> Result<()> {
        if let Err(b) = self.sys.settle_modes(t, &mut self.x) {
            return Err(Error::Numerical {
                t,
                block: self.sys.model.info[b].path.clone(),
                message: format!(
                    "block modes do not settle after {MAX_MODE_SWEEPS} sweeps (switching blocks chatter at this time)"
                ),
            });
        }
        if !self.z0.is_empty() {
            self.sys
                .zero_crossings_on(t, &self.x, &mut self.z0, Side::Right);
            for (s, &v) in self.zsign.iter_mut().zip(&self.z0) {
                *s = sign(v);
            }
        }
        Ok(())
    }

    fn check_finite(&self, t: f64) -> Result<()> {
        if let Some((b, message)) = self.sys.non_finite_signal() {
            return Err(Error::Numerical {
                t,
                block: self.sys.model.info[b].path.clone(),
                message,
            });
        }
        if let Some(i) = self.x.iter().position(|v| !v.is_finite()) {
            let b = self.state_owner(i);
            return Err(Error::Numerical {
                t,
                block: self.sys.model.info[b].path.clone(),
                message: format!(
                    "state {} is {}",
                    i - self.sys.model.state_offset[b],
                    self.x[i]
                ),
            });
        }
        Ok(())
    }

    fn state_owner(&self, i: usize) -> usize {
        self.sys.model.state_offset.partition_point(|&o| o <= i) - 1
    }

    /// Save each delay's input at the current signals as the step's θ = 0 point.
    fn capture_delay_start(&mut self) {
        for (d, info) in self.sys.model.delays.iter().enumerate() {
            self.delay_points[d][0] = self.sys.signals[info.input];
        }
    }

    /// Fill the interior and end points of each delay's segment for the step `[t, t + θe h]`
    /// of the current trial. Leaves the signals at the segment's end.
    fn fill_delay_points(&mut self, stepper: &dyn Stepper, t: f64, h: f64, theta_end: f64) {
        for (i, &th) in SEGMENT_THETAS.iter().enumerate().skip(1) {
            let theta = th * theta_end;
            let tt = if i == SEGMENT_POINTS - 1 && theta_end == 1.0 {
                t + h
            } else {
                t + theta * h
            };
            stepper.dense(theta, &mut self.x_dense);
            let x = std::mem::take(&mut self.x_dense);
            self.sys.outputs(tt, &x, Side::Left);
            self.x_dense = x;
            for (d, info) in self.sys.model.delays.iter().enumerate() {
                self.delay_points[d][i] = self.sys.signals[info.input];
            }
        }
    }

    fn event_block(&self) -> Option<String> {
        self.sys
            .model
            .with_zc
            .first()
            .map(|&b| self.sys.model.info[b].path.clone())
    }

    fn worst_block(&self, index: usize) -> String {
        let n = self.x.len();
        let b = if index < n {
            self.state_owner(index)
        } else if index - n < self.sys.model.delays.len() {
            self.sys.model.delays[index - n].block
        } else {
            return String::from("(no state)");
        };
        self.sys.model.info[b].path.clone()
    }

    /// Hairer's starting step (Solving ODEs I, II.4).
    fn initial_step(&mut self, stepper: &mut dyn Stepper) -> f64 {
        let n = self.x.len();
        let max = self.max_step;
        if n == 0 {
            return max;
        }
        let (rtol, atol) = (self.opts.rtol, self.opts.atol);
        let mut f0 = vec![0.0; n];
        let x = std::mem::take(&mut self.x);
        self.sys.rhs(self.t, &x, &mut f0, Side::Right);
        let sc: Vec<f64> = x.iter().map(|v| atol + rtol * v.abs()).collect();
        let norm = |v: &[f64]| {
            (v.iter().zip(&sc).map(|(a, s)| (a / s).powi(2)).sum::<f64>() / n as f64).sqrt()
        };
        let d0 = norm(&x);
        let d1 = norm(&f0);
        let h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        let h0 = h0.min(max);
        let x1: Vec<f64> = x.iter().zip(&f0).map(|(a, f)| a + h0 * f).collect();
        let mut f1 = vec![0.0; n];
        self.sys.rhs(self.t + h0, &x1, &mut f1, Side::Left);
        let diff: Vec<f64> = f1.iter().zip(&f0).map(|(a, b)| a - b).collect();
        let d2 = norm(&diff) / h0;
        let order = stepper.order() as f64;
        let h1 = if d1.max(d2) <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / d1.max(d2)).powf(1.0 / order)
        };
        self.x = x;
        // Leave the signals at the start again.
        let x = std::mem::take(&mut self.x);
        self.sys.outputs(self.t, &x, Side::Right);
        self.x = x;
        (100.0 * h0).min(h1).min(max)
    }
}

fn crossed(last: i8, z: f64) -> bool {
    let s = sign(z);
    last != 0 && s != 0 && s != last
}

fn sign(v: f64) -> i8 {
    if v > 0.0 {
        1
    } else if v < 0.0 {
        -1
    } else {
        0
    }
}

/// Times closer than this count as the same time.
fn next_up(t: f64) -> f64 {
    let next = t + time_eps(t) * 1e-3;
    if next > t {
        next
    } else {
        t + f64::EPSILON * t.abs().max(1.0)
    }
}
