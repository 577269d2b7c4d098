//! Input rates and accepted-step notices: what the engine gives the blocks whose corners depend
//! on how fast an input moves ([`Ports::rate_inputs`](crate::block::Ports::rate_inputs)) or on
//! their own output just before a jump ([`Ports::step_accepted`](crate::block::Ports::step_accepted)).
//!
//! # How a rate is computed
//!
//! `du/dt` of an input `u = g(t, x)` (the signal as the blocks upstream compute it from the
//! time and the states, modes frozen) is the derivative along the flow, `∂g/∂t + ∇g · ẋ` with
//! `ẋ = f(t, x)` the right-hand side. It is the derivative at `ε = 0` of
//! `φ(ε) = g(t + ε, x + ε ẋ)`, which the engine differences over the blocks upstream of the rate
//! inputs only (their direct-feedthrough cone), the signals saved and restored around it: the
//! fourth-order central difference `[8 (φ(δ) - φ(-δ)) - (φ(2δ) - φ(-2δ))] / 12δ`, the same
//! formula inside a step (zero-crossing checks and location) and at a landing (the mode
//! decisions, delays read from the right). One formula matters: a located crossing of a rate's
//! function and the block's decision just past it then see the same numbers at the same point
//! (a forward difference at the landing, tried first, disagreed with the central one within
//! its rounding and made the block re-locate one corner 14 times).
//!
//! `δ = eps^(1/5) · max(τ, 1e-3 |t|)`, `τ` the run's largest step (a time scale of the
//! diagram's dynamics). The error is about `(δ/T)^4` relative for an input that varies on the
//! time scale `T`, plus rounding of `~ eps |u| / δ`: about 1e-10 relative for a sine whose
//! period is a few `τ` or more; for faster inputs give a smaller `max_step`. Blocks upstream
//! that are smooth in their frozen mode (sources, saturations, integrators) extend past the
//! point smoothly; a transport delay reads its history, so within `2δ` of the image of a corner
//! through a delay (its landing included) the rate mixes both sides' slopes. The cost is one
//! right-hand side and four evaluations of the cone per zero-crossing evaluation, only in
//! diagrams with such blocks; nothing allocates.

use crate::run::delay::Side;
use crate::run::sim::System;

/// The scratch and the layout of the input rates of one compiled model.
pub(crate) struct RateWork {
    /// `offset[b]..offset[b + 1]`: block `b`'s rates in `rates`.
    offset: Vec<usize>,
    /// The signal each rate is of.
    signals: Vec<usize>,
    /// The rates at the last evaluation.
    rates: Vec<f64>,
    /// The blocks the rate inputs are computed by, in execution order.
    cone: Vec<usize>,
    /// `ẋ` at the point, the perturbed states, the signals saved, `φ` at the difference points.
    xdot: Vec<f64>,
    x_shifted: Vec<f64>,
    saved: Vec<f64>,
    phi: Vec<[f64; 4]>,
    /// The blocks with `step_accepted`.
    observers: Vec<usize>,
}

/// `eps^(1/5)`: the step of the fourth-order differences relative to the time scale.
const STEP_FACTOR: f64 = 7.4e-4;

impl RateWork {
    /// The layout for a model: `None` when no block reads an input rate or wants accepted
    /// steps (a run then pays nothing).
    pub(crate) fn new(
        model: &crate::compile::Model,
        cone: impl Fn(Vec<usize>) -> Vec<usize>,
    ) -> Option<RateWork> {
        let nb = model.blocks.len();
        let observers: Vec<usize> = (0..nb)
            .filter(|&b| model.info[b].ports.step_accepted)
            .collect();
        let mut offset = Vec::with_capacity(nb + 1);
        let mut signals = Vec::new();
        offset.push(0);
        for b in 0..nb {
            let inputs = model.input_offset[b]..model.input_offset[b + 1];
            for &i in &model.info[b].ports.rate_inputs {
                debug_assert!(i < inputs.len(), "a rate input beyond the block's inputs");
                if let Some(k) = inputs.clone().nth(i) {
                    signals.push(model.input_signal[k]);
                }
            }
            offset.push(signals.len());
        }
        if signals.is_empty() && observers.is_empty() {
            return None;
        }
        let roots = signals.iter().map(|&s| model.signal_owner[s].0).collect();
        let n = model.num_states();
        Some(RateWork {
            rates: vec![0.0; signals.len()],
            phi: vec![[0.0; 4]; signals.len()],
            offset,
            signals,
            cone: cone(roots),
            xdot: vec![0.0; n],
            x_shifted: vec![0.0; n],
            saved: vec![0.0; model.num_signals()],
            observers,
        })
    }

    /// The most rates any block reads (the room the input buffer needs after the inputs).
    pub(crate) fn max_per_block(&self) -> usize {
        self.offset
            .windows(2)
            .map(|w| w[1] - w[0])
            .max()
            .unwrap_or(0)
    }
}

impl System<'_> {
    /// Compute every rate input's rate at `(t, x)` on `side`. Leaves every signal at `(t, x)`.
    /// Nothing to do (and no cost) without rate inputs.
    pub(crate) fn compute_input_rates(&mut self, t: f64, x: &[f64], side: Side) {
        let Some(mut work) = self.rate_work.take() else {
            return;
        };
        if work.signals.is_empty() {
            self.rate_work = Some(work);
            return;
        }
        let mut xdot = std::mem::take(&mut work.xdot);
        crate::run::solver::Problem::rhs(self, t, x, &mut xdot, side);
        work.xdot = xdot;
        work.saved.copy_from_slice(&self.signals);
        let delta = STEP_FACTOR * self.rate_time_scale.max(1e-3 * t.abs());
        // φ at t - 2δ, t - δ, t + δ, t + 2δ; the offsets taken are the differences of the
        // rounded times, so `t` and `x` move together.
        for (p, k) in [-2.0, -1.0, 1.0, 2.0].into_iter().enumerate() {
            let tk = t + k * delta;
            let step = tk - t;
            for ((xs, &x0), &d) in work.x_shifted.iter_mut().zip(x).zip(&work.xdot) {
                *xs = x0 + step * d;
            }
            let xs = std::mem::take(&mut work.x_shifted);
            self.outputs_of(&work.cone, tk, &xs, side);
            work.x_shifted = xs;
            for (phi, &s) in work.phi.iter_mut().zip(&work.signals) {
                phi[p] = self.signals[s];
            }
        }
        let h = ((t + 2.0 * delta) - (t - 2.0 * delta)) / 4.0;
        for (rate, phi) in work.rates.iter_mut().zip(&work.phi) {
            *rate = (8.0 * (phi[2] - phi[1]) - (phi[3] - phi[0])) / (12.0 * h);
        }
        self.signals.copy_from_slice(&work.saved);
        self.rate_work = Some(work);
    }

    /// Append block `b`'s input rates after its `ni` gathered inputs; returns the length of
    /// what the block is given.
    #[inline]
    pub(crate) fn append_rates(&mut self, b: usize, ni: usize) -> usize {
        let Some(work) = self.rate_work.as_ref() else {
            return ni;
        };
        let (r0, r1) = (work.offset[b], work.offset[b + 1]);
        self.inbuf[ni..ni + (r1 - r0)].copy_from_slice(&work.rates[r0..r1]);
        ni + (r1 - r0)
    }

    /// The end of an accepted step at `t`, the signals there from the left: every block that
    /// asked is told ([`Block::step_accepted`](crate::block::Block::step_accepted)).
    pub(crate) fn notify_step_accepted(&mut self, t: f64, x: &[f64]) {
        let Some(work) = self.rate_work.take() else {
            return;
        };
        for &b in &work.observers {
            let ni = self.gather(b);
            let (s0, s1) = (self.model.state_offset[b], self.model.state_offset[b + 1]);
            self.model.blocks[b].step_accepted(t, &x[s0..s1], &self.inbuf[..ni]);
        }
        self.rate_work = Some(work);
    }
}
