//! The Jacobian `∂f/∂x` of the flat model at the current point, for the implicit solver.
//!
//! Every block already reports its linear model for the frequency analysis
//! ([`Block::linear_model`]); at the current `(t, x)` and
//! in the current (frozen) modes those models are exactly the partial derivatives the
//! solver needs. They are chained through the wiring one state at a time: column `j` of the
//! Jacobian is the response of every signal, in execution order, to a unit change of state
//! `j` (`dy = C dx + D du`), and then of every derivative (`d(dx/dt) = A dx + B du`). This is
//! the algebra of [`crate::linear`]'s `(I - D S)^-1`, done by forward substitution in the
//! execution order (which the compile step guarantees is free of algebraic loops) instead of
//! an LU of the signal system, and at the run's own point rather than an analysis point.
//!
//! What the run loop sees differs from the analysis in three places, and the Jacobian follows
//! the run loop:
//! * a transport delay's output is a lookup in its stored history (every step is at most the
//!   smallest delay), so it does not move with the current state: zero sensitivity; a zero
//!   delay is a wire;
//! * a discrete block without continuous states holds its output between sample hits: zero
//!   sensitivity, whatever its model says about the hardware or the hold behind it;
//! * a block's extra model states and internal delays are not states of the run: ignored, an
//!   internal delay's output counting as held (a zero internal delay makes the Jacobian fall
//!   back, below).
//!
//! A block that gives no model (or one of the wrong shape) is differenced on its own: its
//! local sensitivities `∂y/∂u`, `∂y/∂x_b`, `∂ẋ_b/∂u`, `∂ẋ_b/∂x_b` by forward differences of
//! its `output` and `derivative` at the current point (Hairer's increments,
//! `sqrt(eps · max(1e-5, |v|))`), one evaluation of the block per input and state, then
//! chained like a model. So only the nonlinear block's own entries carry the difference's
//! `O(sqrt(eps))` relative error; the linear part stays exact. The scratch for it is sized in
//! [`JacobianWork::new`] for every block that could need it: `Σ (n_b + p_b)(n_b + m_b)`
//! numbers, in the order of the dense matrix's `n²` when the states dominate.
//!
//! The whole Jacobian falls back to forward differences of the right-hand side, one
//! evaluation per state, only where a block cannot be differenced on its own: its model has a
//! zero internal delay (its output then follows a buffer within the step, which its
//! `output(t, x, u)` alone does not show), or its differences are not finite at the point
//! (e.g. on the edge of its domain).
//!
//! Sparsity from structure: which derivatives can move with state `j` is fixed when the model
//! is compiled. State `j` moves its block's outputs (unless the block holds them: a positive
//! delay, a stateless discrete block), those move the outputs of every block that reads them
//! through a direct-feedthrough input (a zero delay is a wire), transitively, and a stateful
//! block's derivative moves when it reads any moved signal or owns `j`. [`JacobianWork::new`]
//! walks that once per state from the readers of each signal: the pattern of `J` (its diagonal
//! always included), and for each column the blocks to chain, in execution order, so that a
//! column costs its own reach rather than the whole diagram. The forward-difference fallback
//! fills the same pattern (an entry outside it is zero by the blocks' feedthrough contract).
//!
//! The matrix is stored dense (`n × n`, row-major) or sparse (the pattern's compressed
//! columns) by [`choose_linear_algebra`]: dense below a size or above a density, where a dense
//! LU beats sparse bookkeeping. The blocks' models are `Vec`s, so asking for them allocates:
//! a model is kept between Jacobians, and a block that names what its model depends on
//! ([`Block::linear_model_key`]) is asked again only when that changes; the others are asked
//! at every Jacobian (once per step).

use crate::block::{Block, LinearModel};
use crate::compile::Model;
use crate::run::delay::Side;
use crate::run::sim::System;
use crate::run::solver::{
    choose_linear_algebra, JacobianRef, LinearAlgebra, Problem, SparsityPattern,
};
use std::cell::Cell;

pub use crate::run::solver::JacobianSource;

/// How a Jacobian is stored (and so which LU the implicit method runs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Storage {
    /// A dense `n x n` matrix, factored in place by partial-pivoting LU.
    Dense,
    /// Compressed columns on the structural pattern, factored by faer's sparse LU.
    Sparse,
}

thread_local! {
    static FORCED_STORAGE: Cell<Option<Storage>> = const { Cell::new(None) };
}

/// Run `f` with every [`JacobianWork::new`] on this thread storing its matrix as `storage`
/// instead of by the size rule: the hook the tests and benchmarks compare the two paths with
/// (a run, its `simulate`, stays on the calling thread). Not a user setting.
#[doc(hidden)]
pub fn with_forced_storage<R>(storage: Storage, f: impl FnOnce() -> R) -> R {
    struct Restore(Option<Storage>);
    impl Drop for Restore {
        fn drop(&mut self) {
            FORCED_STORAGE.with(|c| c.set(self.0));
        }
    }
    let _restore = Restore(FORCED_STORAGE.with(|c| c.replace(Some(storage))));
    f()
}

/// The Jacobian and the scratch of [`System::jacobian`], sized once.
pub struct JacobianWork {
    /// How the matrix is stored, chosen once.
    storage: LinearAlgebra,
    /// The structural pattern of `∂f/∂x` (diagonal included).
    pattern: SparsityPattern,
    /// `∂f/∂x`: row-major `n × n` when dense, else the values of `pattern`'s entries.
    matrix: Vec<f64>,
    /// For each state `j`, the blocks whose outputs move with it, in execution order
    /// (`reach_blocks[reach_ptr[j]..reach_ptr[j + 1]]`), and the stateful blocks whose
    /// derivatives do.
    reach_ptr: Vec<usize>,
    reach_blocks: Vec<usize>,
    deriv_ptr: Vec<usize>,
    deriv_blocks: Vec<usize>,
    /// One column of the chain, scattered into `matrix` by the pattern (zero between columns).
    column: Vec<f64>,
    /// Each block's model at the current point (None: none, or not used), kept from one
    /// Jacobian to the next; `keys[b]` is the [`Block::linear_model_key`] it was asked under
    /// (None: ask again).
    models: Vec<Option<LinearModel>>,
    keys: Vec<Option<u64>>,
    /// A model in `models` differs from the one the matrix was last chained with.
    models_changed: bool,
    /// The matrix holds a chain of the models (not a forward difference).
    matrix_chained: bool,
    /// How many times the chain was skipped because no block's model had changed.
    pub reused: usize,
    /// What each block is to the Jacobian.
    roles: Vec<Role>,
    /// A discrete block without continuous states: its output is held between hits.
    held: Vec<bool>,
    /// The sensitivity of every signal to the state of the current column.
    ds: Vec<f64>,
    /// A block's inputs at the current point, and their sensitivities.
    u: Vec<f64>,
    du: Vec<f64>,
    /// Per-block differences: each block's local sensitivities (`a`, `b`, `c`, `d` as a model
    /// without extra states or delays; empty for blocks that never need it), the block's
    /// perturbed states and inputs, its outputs and derivatives at the point and perturbed.
    local: Vec<LinearModel>,
    xb: Vec<f64>,
    ub: Vec<f64>,
    y0: Vec<f64>,
    y1: Vec<f64>,
    g0: Vec<f64>,
    g1: Vec<f64>,
    /// The chain in `matrix` used no differenced block (else it cannot be reused as exact).
    chained_exact: bool,
    /// Whole-system forward differences: the perturbed state, its derivative, the signals to
    /// restore.
    xp: Vec<f64>,
    fp: Vec<f64>,
    signals: Vec<f64>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    /// Outputs from the linear model in `models`.
    Model,
    /// Outputs held over a step (a positive delay, a stateless discrete block).
    Held,
    /// A zero delay: the output is the input.
    Wire,
    /// No usable model: local sensitivities by forward differences, in `local`.
    Differenced,
    /// Cannot be differenced on its own either: sensitivities unknown (NaN).
    Unknown,
}

impl JacobianWork {
    /// The scratch of `model`'s Jacobian, stored as [`choose_linear_algebra`] says for its
    /// structural pattern (or as [`with_forced_storage`] says).
    pub fn new(model: &Model) -> JacobianWork {
        let forced = FORCED_STORAGE.with(Cell::get);
        JacobianWork::build(model, forced)
    }

    fn build(model: &Model, storage: Option<Storage>) -> JacobianWork {
        let nb = model.blocks.len();
        let max_inputs = (0..nb)
            .map(|b| model.input_offset[b + 1] - model.input_offset[b])
            .max()
            .unwrap_or(0);
        let width = |offsets: &[usize]| {
            (0..nb)
                .map(|b| offsets[b + 1] - offsets[b])
                .max()
                .unwrap_or(0)
        };
        let (max_states, max_outputs) = (width(&model.state_offset), width(&model.output_offset));
        let n = model.num_states();
        let held: Vec<bool> = (0..nb)
            .map(|b| model.info[b].ports.states == 0 && model.discrete.iter().any(|&(d, _)| d == b))
            .collect();
        // Delays and held blocks are never differenced: no scratch for them.
        let differencable = |b: usize| model.delay_of[b].is_none() && !held[b];
        let local = (0..nb)
            .map(|b| {
                let (ns, p) = (
                    model.state_offset[b + 1] - model.state_offset[b],
                    model.output_offset[b + 1] - model.output_offset[b],
                );
                let m = model.input_offset[b + 1] - model.input_offset[b];
                let k = usize::from(differencable(b));
                LinearModel {
                    a: vec![0.0; k * ns * ns],
                    b: vec![0.0; k * ns * m],
                    c: vec![0.0; k * p * ns],
                    d: vec![0.0; k * p * m],
                    mode: None,
                    extra_states: Vec::new(),
                    delays: Vec::new(),
                }
            })
            .collect();
        let structure = Structure::of(model, &held);
        let pattern = structure.pattern;
        let storage = match storage {
            None => choose_linear_algebra(&pattern),
            Some(Storage::Dense) => LinearAlgebra::Dense { n },
            Some(Storage::Sparse) => LinearAlgebra::Sparse {
                n,
                nnz: pattern.nnz(),
            },
        };
        let entries = match storage {
            LinearAlgebra::Dense { .. } => n * n,
            LinearAlgebra::Sparse { nnz, .. } => nnz,
        };
        JacobianWork {
            storage,
            pattern,
            matrix: vec![0.0; entries],
            reach_ptr: structure.reach_ptr,
            reach_blocks: structure.reach_blocks,
            deriv_ptr: structure.deriv_ptr,
            deriv_blocks: structure.deriv_blocks,
            column: vec![0.0; n],
            models: (0..nb).map(|_| None).collect(),
            keys: vec![None; nb],
            models_changed: false,
            matrix_chained: false,
            reused: 0,
            roles: vec![Role::Unknown; nb],
            held,
            ds: vec![0.0; model.num_signals()],
            u: Vec::with_capacity(max_inputs),
            du: vec![0.0; max_inputs],
            local,
            xb: vec![0.0; max_states],
            ub: vec![0.0; max_inputs],
            y0: vec![0.0; max_outputs],
            y1: vec![0.0; max_outputs],
            g0: vec![0.0; max_states],
            g1: vec![0.0; max_states],
            chained_exact: false,
            xp: vec![0.0; n],
            fp: vec![0.0; n],
            signals: vec![0.0; model.num_signals()],
        }
    }
}

impl JacobianWork {
    /// The last Jacobian, as it is stored.
    pub fn matrix(&self) -> JacobianRef<'_> {
        match self.storage {
            LinearAlgebra::Dense { .. } => JacobianRef::Dense(&self.matrix),
            LinearAlgebra::Sparse { .. } => JacobianRef::Sparse {
                pattern: &self.pattern,
                values: &self.matrix,
            },
        }
    }

    /// The last Jacobian, row-major `n × n` whatever its storage (allocates: for tests and
    /// diagnostics).
    pub fn to_dense(&self) -> Vec<f64> {
        let n = self.pattern.n;
        match self.storage {
            LinearAlgebra::Dense { .. } => self.matrix.clone(),
            LinearAlgebra::Sparse { .. } => {
                let mut dense = vec![0.0; n * n];
                for j in 0..n {
                    for p in self.pattern.col_ptr[j]..self.pattern.col_ptr[j + 1] {
                        dense[self.pattern.row_idx[p] * n + j] = self.matrix[p];
                    }
                }
                dense
            }
        }
    }

    /// The structural pattern of the Jacobian (fixed for the model).
    pub fn pattern(&self) -> &SparsityPattern {
        &self.pattern
    }

    /// How the matrix is stored.
    pub(crate) fn linear_algebra(&self) -> LinearAlgebra {
        self.storage
    }

    /// Store column `j` from `column` (its pattern's rows), and clear them there.
    fn scatter_column(&mut self, j: usize) {
        let n = self.pattern.n;
        let rows = self.pattern.col_ptr[j]..self.pattern.col_ptr[j + 1];
        match self.storage {
            LinearAlgebra::Dense { .. } => {
                for &r in &self.pattern.row_idx[rows] {
                    self.matrix[r * n + j] = std::mem::take(&mut self.column[r]);
                }
            }
            LinearAlgebra::Sparse { .. } => {
                for p in rows {
                    let r = self.pattern.row_idx[p];
                    self.matrix[p] = std::mem::take(&mut self.column[r]);
                }
            }
        }
    }
}

/// The structure of a model's Jacobian: see the module documentation.
struct Structure {
    pattern: SparsityPattern,
    reach_ptr: Vec<usize>,
    reach_blocks: Vec<usize>,
    deriv_ptr: Vec<usize>,
    deriv_blocks: Vec<usize>,
}

impl Structure {
    fn of(model: &Model, held: &[bool]) -> Structure {
        let nb = model.blocks.len();
        let n = model.num_states();
        // The blocks reading each signal, and through which input.
        let mut readers: Vec<Vec<(usize, usize)>> = vec![Vec::new(); model.num_signals()];
        for b in 0..nb {
            for (q, k) in (model.input_offset[b]..model.input_offset[b + 1]).enumerate() {
                readers[model.input_signal[k]].push((b, q));
            }
        }
        let mut position = vec![0; nb];
        for (i, &b) in model.order.iter().enumerate() {
            position[b] = i;
        }
        // Does a moved input `q` move block `b`'s outputs?
        let passes = |b: usize, q: usize| match model.delay_of[b] {
            Some(d) => model.delays[d].delay <= 0.0,
            None => {
                !held[b]
                    && model.info[b]
                        .ports
                        .feedthrough
                        .get(q)
                        .copied()
                        .unwrap_or(true)
            }
        };
        let stateful = {
            let mut v = vec![false; nb];
            for &b in &model.stateful {
                v[b] = true;
            }
            v
        };
        let mut reached = vec![usize::MAX; nb];
        let mut deriv_seen = vec![usize::MAX; nb];
        let (mut reach_ptr, mut reach_blocks) = (vec![0], Vec::new());
        let (mut deriv_ptr, mut deriv_blocks) = (vec![0], Vec::new());
        let (mut col_ptr, mut row_idx) = (vec![0], Vec::new());
        let mut stack = Vec::new();
        let mut rows = Vec::new();
        for j in 0..n {
            let owner = model.state_offset.partition_point(|&o| o <= j) - 1;
            let start = reach_blocks.len();
            let dstart = deriv_blocks.len();
            if !held[owner] && model.delay_of[owner].is_none() {
                reached[owner] = j;
                stack.push(owner);
            }
            deriv_seen[owner] = j;
            deriv_blocks.push(owner);
            while let Some(b) = stack.pop() {
                reach_blocks.push(b);
                for readers_of in &readers[model.output_offset[b]..model.output_offset[b + 1]] {
                    for &(r, q) in readers_of {
                        if stateful[r] && deriv_seen[r] != j {
                            deriv_seen[r] = j;
                            deriv_blocks.push(r);
                        }
                        if reached[r] != j && passes(r, q) {
                            reached[r] = j;
                            stack.push(r);
                        }
                    }
                }
            }
            reach_blocks[start..].sort_unstable_by_key(|&b| position[b]);
            reach_ptr.push(reach_blocks.len());
            deriv_ptr.push(deriv_blocks.len());
            rows.clear();
            for &b in &deriv_blocks[dstart..] {
                rows.extend(model.state_offset[b]..model.state_offset[b + 1]);
            }
            rows.sort_unstable();
            row_idx.extend_from_slice(&rows);
            col_ptr.push(row_idx.len());
        }
        Structure {
            pattern: SparsityPattern {
                n,
                col_ptr,
                row_idx,
            },
            reach_ptr,
            reach_blocks,
            deriv_ptr,
            deriv_blocks,
        }
    }
}

impl System<'_> {
    /// Compute `∂f/∂x` at `(t, x)` into `work` ([`JacobianWork::matrix`]), the modes frozen,
    /// seen from `side`; `f0` is the derivative there (for the forward-difference fallback).
    /// When every block's model is the one the matrix was chained from (a linear diagram, or
    /// one whose nonlinear blocks sit still), the chain is skipped: the matrix is exact as it
    /// is. Leaves the signals at `(t, x)` from `side`.
    pub fn jacobian(
        &mut self,
        t: f64,
        x: &[f64],
        f0: &[f64],
        side: Side,
        work: &mut JacobianWork,
    ) -> JacobianSource {
        self.outputs(t, x, side);
        let chained = self.jacobian_from_models(t, x, work);
        work.matrix_chained = chained.is_some();
        work.chained_exact = chained == Some(0);
        match chained {
            Some(0) => return JacobianSource::LinearModels,
            Some(blocks) => return JacobianSource::PerBlockDifferences { blocks },
            None => {}
        }
        // Forward differences, column by column, into the pattern.
        work.signals.copy_from_slice(&self.signals);
        work.xp.copy_from_slice(x);
        work.matrix.fill(0.0);
        for (j, &xj) in x.iter().enumerate() {
            let delta = (f64::EPSILON * xj.abs().max(1e-5)).sqrt();
            work.xp[j] = xj + delta;
            let mut fp = std::mem::take(&mut work.fp);
            self.rhs(t, &work.xp, &mut fp, side);
            for p in work.pattern.col_ptr[j]..work.pattern.col_ptr[j + 1] {
                let i = work.pattern.row_idx[p];
                work.column[i] = (fp[i] - f0[i]) / delta;
            }
            work.scatter_column(j);
            work.fp = fp;
            work.xp[j] = xj;
        }
        self.signals.copy_from_slice(&work.signals);
        JacobianSource::FiniteDifferences
    }

    /// The Jacobian chained from the blocks' models and the differenced blocks' local
    /// sensitivities (or left as it is when every model is the one it was chained from, none
    /// differenced): the number of blocks differenced, None when a derivative depends on a
    /// block that can be neither. The signals must be at `(t, x)`.
    fn jacobian_from_models(
        &mut self,
        t: f64,
        x: &[f64],
        work: &mut JacobianWork,
    ) -> Option<usize> {
        let model = &*self.model;
        let n = x.len();
        let nb = model.blocks.len();
        let mut differenced = 0;
        for b in 0..nb {
            work.roles[b] = if let Some(d) = model.delay_of[b] {
                if model.delays[d].delay > 0.0 {
                    Role::Held
                } else {
                    Role::Wire
                }
            } else if work.held[b] {
                Role::Held
            } else {
                let key = model.blocks[b].linear_model_key();
                if key.is_some() && work.keys[b] == key {
                    // The model asked under this key, the same by the block's promise.
                    debug_assert!(work.models[b].is_some(), "block {b}'s model kept");
                    Role::Model
                } else {
                    let role = ask_block(model, &self.signals, t, x, b, key, work);
                    differenced += usize::from(role == Role::Differenced);
                    role
                }
            };
        }
        if work.matrix_chained && work.chained_exact && differenced == 0 && !work.models_changed {
            work.reused += 1;
            return Some(0);
        }
        // A derivative that depends on a block neither modelled nor differenced.
        if model
            .stateful
            .iter()
            .any(|&b| !matches!(work.roles[b], Role::Model | Role::Differenced))
        {
            return None;
        }
        // Every signal's sensitivity is zero outside the current column's reach.
        work.ds.fill(0.0);
        work.matrix.fill(0.0);
        for j in 0..n {
            // Signals that move with state j, in execution order.
            for k in work.reach_ptr[j]..work.reach_ptr[j + 1] {
                let b = work.reach_blocks[k];
                let (o0, o1) = (model.output_offset[b], model.output_offset[b + 1]);
                let ins = &model.input_signal[model.input_offset[b]..model.input_offset[b + 1]];
                match work.roles[b] {
                    Role::Held => work.ds[o0..o1].fill(0.0),
                    Role::Wire => work.ds[o0] = work.ds[ins[0]],
                    Role::Unknown => work.ds[o0..o1].fill(f64::NAN),
                    Role::Model | Role::Differenced => {
                        let lm = model_of(work.roles[b], &work.models[b], &work.local[b])
                            .expect("a model for Role::Model");
                        let (s0, s1) = (model.state_offset[b], model.state_offset[b + 1]);
                        let nl = lm_states(lm, s1 - s0);
                        let m = ins.len() + lm.delays.len();
                        for (r, out) in (o0..o1).enumerate() {
                            let mut v = if (s0..s1).contains(&j) {
                                lm.c[r * nl + (j - s0)]
                            } else {
                                0.0
                            };
                            for (q, &s) in ins.iter().enumerate() {
                                let coef = lm.d[r * m + q];
                                if coef != 0.0 {
                                    v += coef * work.ds[s];
                                }
                            }
                            work.ds[out] = v;
                        }
                    }
                }
            }
            // Derivatives that move with state j.
            for k in work.deriv_ptr[j]..work.deriv_ptr[j + 1] {
                let b = work.deriv_blocks[k];
                let (s0, s1) = (model.state_offset[b], model.state_offset[b + 1]);
                let ins = &model.input_signal[model.input_offset[b]..model.input_offset[b + 1]];
                let lm = model_of(work.roles[b], &work.models[b], &work.local[b])?;
                let nl = lm_states(lm, s1 - s0);
                let m = ins.len() + lm.delays.len();
                for (q, &s) in ins.iter().enumerate() {
                    work.du[q] = work.ds[s];
                }
                for (i, row) in (s0..s1).enumerate() {
                    let mut v = if (s0..s1).contains(&j) {
                        lm.a[i * nl + (j - s0)]
                    } else {
                        0.0
                    };
                    for q in 0..ins.len() {
                        let coef = lm.b[i * m + q];
                        if coef != 0.0 {
                            v += coef * work.du[q];
                        }
                    }
                    if !v.is_finite() {
                        work.column.fill(0.0);
                        return None;
                    }
                    work.column[row] = v;
                }
            }
            work.scatter_column(j);
            for k in work.reach_ptr[j]..work.reach_ptr[j + 1] {
                let b = work.reach_blocks[k];
                work.ds[model.output_offset[b]..model.output_offset[b + 1]].fill(0.0);
            }
        }
        work.models_changed = false;
        Some(differenced)
    }
}

/// Block `b`'s role at `(t, x)` and the signals, from the model it gives now (kept in
/// `work.models[b]`, under `key`, and `work.models_changed` set when it is not the one kept),
/// or from its local differences when it has no usable model.
fn ask_block(
    model: &Model,
    signals: &[f64],
    t: f64,
    x: &[f64],
    b: usize,
    key: Option<u64>,
    work: &mut JacobianWork,
) -> Role {
    let ins = &model.input_signal[model.input_offset[b]..model.input_offset[b + 1]];
    work.u.clear();
    work.u.extend(ins.iter().map(|&s| signals[s]));
    let (s0, s1) = (model.state_offset[b], model.state_offset[b + 1]);
    let ports = &model.info[b].ports;
    let asked = model.blocks[b].linear_model(t, &x[s0..s1], &work.u);
    let role = match &asked {
        Some(lm) if usable(lm, ports.states, ins.len(), ports.outputs.len()) => Role::Model,
        // A zero internal delay: the run's output is not `output(t, x, u)` alone.
        Some(lm) if lm.delays.iter().any(|d| d.delay <= 0.0) => Role::Unknown,
        // Nothing to chain: no outputs, no states.
        _ if s0 == s1 && ports.outputs.is_empty() => Role::Held,
        _ if difference_block(
            model.blocks[b].as_ref(),
            t,
            &x[s0..s1],
            b,
            ports.outputs.len(),
            work,
        ) =>
        {
            Role::Differenced
        }
        _ => Role::Unknown,
    };
    let kept = asked.filter(|_| role == Role::Model);
    work.keys[b] = key.filter(|_| kept.is_some());
    if work.models[b] != kept {
        work.models[b] = kept;
        work.models_changed = true;
    }
    role
}

/// The model a block is chained with: its own, or its differenced local sensitivities.
fn model_of<'a>(
    role: Role,
    model: &'a Option<LinearModel>,
    local: &'a LinearModel,
) -> Option<&'a LinearModel> {
    match role {
        Role::Model => model.as_ref(),
        Role::Differenced => Some(local),
        _ => None,
    }
}

/// Hairer's forward-difference increment for a value `v`: `sqrt(eps · max(1e-5, |v|))`
/// balances the truncation error `|f''| δ / 2` against the rounding error `eps |f| / δ`.
fn increment(v: f64) -> f64 {
    (f64::EPSILON * v.abs().max(1e-5)).sqrt()
}

/// Block `b`'s local sensitivities at `(t, xb, work.u)` by forward differences of its own
/// `output` and `derivative`, into `work.local[b]` (a model with `xb.len()` states and the
/// block's inputs and `p` outputs, no extra states or delays); false when one is not finite. No allocation:
/// the scratch is `work`'s.
fn difference_block(
    block: &dyn Block,
    t: f64,
    x: &[f64],
    b: usize,
    p: usize,
    work: &mut JacobianWork,
) -> bool {
    let (ns, m) = (x.len(), work.u.len());
    let lm = &mut work.local[b];
    debug_assert!(
        lm.a.len() == ns * ns && lm.d.len() == p * m,
        "local scratch of block {b}"
    );
    let xb = &mut work.xb[..ns];
    let ub = &mut work.ub[..m];
    let (y0, y1) = (&mut work.y0[..p], &mut work.y1[..p]);
    let (g0, g1) = (&mut work.g0[..ns], &mut work.g1[..ns]);
    xb.copy_from_slice(x);
    ub.copy_from_slice(&work.u);
    block.output(t, xb, ub, y0);
    if ns > 0 {
        block.derivative(t, xb, ub, g0);
    }
    for k in 0..ns {
        let v = xb[k];
        // The step as represented, so that the quotient divides by what was added.
        let delta = (v + increment(v)) - v;
        xb[k] = v + delta;
        block.output(t, xb, ub, y1);
        block.derivative(t, xb, ub, g1);
        xb[k] = v;
        for r in 0..p {
            lm.c[r * ns + k] = (y1[r] - y0[r]) / delta;
        }
        for i in 0..ns {
            lm.a[i * ns + k] = (g1[i] - g0[i]) / delta;
        }
    }
    for q in 0..m {
        let v = ub[q];
        let delta = (v + increment(v)) - v;
        ub[q] = v + delta;
        block.output(t, xb, ub, y1);
        if ns > 0 {
            block.derivative(t, xb, ub, g1);
        }
        ub[q] = v;
        for r in 0..p {
            lm.d[r * m + q] = (y1[r] - y0[r]) / delta;
        }
        for i in 0..ns {
            lm.b[i * m + q] = (g1[i] - g0[i]) / delta;
        }
    }
    [&lm.a, &lm.b, &lm.c, &lm.d]
        .iter()
        .all(|v| v.iter().all(|e| e.is_finite()))
}

/// The number of states of a block's model (its continuous states and the extra ones).
fn lm_states(lm: &LinearModel, states: usize) -> usize {
    states + lm.extra_states.len()
}

/// Does the model have the shape [`LinearModel`] documents, finite entries, and no zero
/// internal delay (whose output would follow its input within the step)?
fn usable(lm: &LinearModel, states: usize, inputs: usize, outputs: usize) -> bool {
    let nd = lm.delays.len();
    let (n, m, p) = (states + lm.extra_states.len(), inputs + nd, outputs + nd);
    lm.a.len() == n * n
        && lm.b.len() == n * m
        && lm.c.len() == p * n
        && lm.d.len() == p * m
        && lm.delays.iter().all(|d| d.delay > 0.0)
        && [&lm.a, &lm.b, &lm.c, &lm.d]
            .iter()
            .all(|v| v.iter().all(|e| e.is_finite()))
}
