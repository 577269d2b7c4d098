//! One step of the run loop, phase by phase: [`Run::integrate`] calls them in the order a step
//! goes through them (the module docs of `sim` say what each step does and why). A phase owns
//! one decision; the state the phases share across steps is the run's ([`Run`]) and the step
//! size controller's ([`StepControl`]).

use super::*;

/// What the step size control carries from one step to the next.
pub(super) struct StepControl {
    /// The step the controller proposes for the next trial (the fixed step of euler and rk4,
    /// which never changes).
    h: f64,
    /// An error-controlled solver (dopri5, rodas4, auto): trials are rejected and `h` adapts.
    adaptive: bool,
    /// The last trial was rejected: the step after the next accepted one may not grow.
    last_reject: bool,
    /// Accepted steps in a row that did not advance time measurably.
    stalled: usize,
    /// `min_step`, or 0.
    min_step: f64,
}

/// Where the trial step goes: `[t, t1]`, `t1` being a landing time or not.
#[derive(Clone, Copy)]
pub(super) struct TrialStep {
    t: f64,
    t1: f64,
    h_step: f64,
    landing: bool,
}

impl Run<'_, '_> {
    /// The loop from the current time to `stop`: each step planned, tried, measured, rejected
    /// or cut at a zero crossing, then accepted with its rows, its time point and the next
    /// step size.
    pub(super) fn integrate(
        &mut self,
        stepper: &mut dyn Stepper,
        recorder: &mut dyn Recorder,
    ) -> Result<()> {
        let mut control = self.start_step_control(stepper);
        self.capture_delay_start();
        while self.t < self.opts.stop {
            let trial = self.choose_step(&control)?;
            self.check_step_budget(trial.t)?;
            self.trial_step(stepper, &trial);
            let (err, worst) = self.error_norm(stepper, control.adaptive);
            if !err.is_finite() {
                return Err(self.non_finite_error(&trial, worst));
            }
            if control.adaptive && err > 1.0 {
                self.reject(stepper, &mut control, &trial, err, worst)?;
                continue;
            }
            let event = self.find_event(stepper, &trial)?;
            let (t_end, h_step) = match event {
                Some(theta) => self.step_to_event(stepper, &trial, theta),
                None => (trial.t1, trial.h_step),
            };
            self.dense_rows(stepper, trial.t, t_end, h_step, recorder)?;
            self.accept_step(trial.t, t_end, &mut control)?;
            let at_landing = trial.landing && event.is_none();
            self.handle_step_end(stepper, event.is_some(), at_landing, t_end, recorder)?;
            self.after_step(t_end)?;
            self.next_step_size(
                stepper,
                &mut control,
                err,
                h_step,
                event.is_some() || at_landing,
            );
        }
        Ok(())
    }

    /// The first step: the options' `initial_step` or Hairer's estimate for an adaptive
    /// solver, the options' `step` (or `max_step`) for a fixed-step one.
    fn start_step_control(&mut self, stepper: &mut dyn Stepper) -> StepControl {
        let adaptive = stepper.adaptive();
        let h = if adaptive {
            self.opts
                .initial_step
                .unwrap_or_else(|| self.initial_step(stepper))
        } else {
            self.opts.step.unwrap_or(self.max_step)
        };
        StepControl {
            h,
            adaptive,
            last_reject: false,
            stalled: 0,
            min_step: self.opts.min_step.unwrap_or(0.0),
        }
    }

    /// Where the next trial ends: the proposed step within `max_step`, stretched or cut to
    /// land on the next landing time when it is within about one step, halved towards it (an
    /// adaptive solver) when it is within two, so the step before a landing is not a sliver.
    fn choose_step(&mut self, control: &StepControl) -> Result<TrialStep> {
        let t = self.t;
        let landing_at = self.next_landing();
        let mut hh = control.h.min(self.max_step);
        let dist = landing_at - t;
        let landing = dist <= hh * 1.01 && dist <= self.max_step;
        if landing {
            hh = dist;
        } else if control.adaptive && dist < 2.0 * hh {
            hh = 0.5 * dist;
        }
        let t1 = if landing { landing_at } else { t + hh };
        let h_step = t1 - t;
        if h_step <= 0.0 {
            return Err(Error::Numerical {
                t,
                block: self
                    .sys
                    .model
                    .info
                    .first()
                    .map(|i| i.path.clone())
                    .unwrap_or_default(),
                message: "time cannot advance (step below the resolution of f64 at this time)"
                    .into(),
            });
        }
        Ok(TrialStep {
            t,
            t1,
            h_step,
            landing,
        })
    }

    /// `max_steps` bounds the trials, accepted and rejected.
    fn check_step_budget(&self, t: f64) -> Result<()> {
        let budget = self.opts.max_steps;
        if (self.stats.accepted_steps + self.stats.rejected_steps) as u64 >= budget {
            return Err(Error::Stopped {
                t,
                message: format!("the step budget max_steps = {budget} is spent (raise `max_steps` in `simulation:` or with --max-steps, or loosen rtol/atol)"),
            });
        }
        Ok(())
    }

    /// The stepper's trial from `x` into `x1`, modes frozen; the signals are left at the
    /// trial's end. Then each delay's input over the trial at the history points (what its
    /// interpolation error and, once accepted, its history segment are made of).
    fn trial_step(&mut self, stepper: &mut dyn Stepper, trial: &TrialStep) {
        let x0 = std::mem::take(&mut self.x);
        let mut x1 = std::mem::take(&mut self.x1);
        stepper.step(&mut self.sys, trial.t, trial.h_step, &x0, &mut x1);
        self.x = x0;
        self.x1 = x1;
        if !self.sys.model.delays.is_empty() {
            self.signals_end.copy_from_slice(&self.sys.signals);
            for (d, info) in self.sys.model.delays.iter().enumerate() {
                self.delay_points[d][SEGMENT_POINTS - 1] = self.sys.signals[info.input];
            }
            self.fill_delay_points(stepper, trial.t, trial.h_step, 1.0);
            self.sys.signals.copy_from_slice(&self.signals_end);
        }
    }

    /// The trial's error norm (0 for a fixed-step solver): the RMS, as Hairer's, of the scaled
    /// state errors and of each delay history's interpolation error; and the index of the
    /// worst term (a state, or `n + d` for delay `d`), which names the block in an error.
    fn error_norm(&self, stepper: &dyn Stepper, adaptive: bool) -> (f64, usize) {
        if !adaptive {
            return (0.0, usize::MAX);
        }
        let (rtol, atol) = (self.opts.rtol, self.opts.atol);
        let n = self.x.len();
        let nd = self.sys.model.delays.len();
        let mut worst = (0.0, usize::MAX);
        let mut sum = 0.0;
        for (i, e) in stepper.error().iter().enumerate() {
            let sc = atol + rtol * self.x[i].abs().max(self.x1[i].abs());
            let r = e / sc;
            if r * r > worst.0 || r.is_nan() {
                worst = (r * r, i);
            }
            sum += r * r;
        }
        let mut err = sum;
        for d in 0..nd {
            let p = &self.delay_points[d];
            // Relative to the largest magnitude the delayed signal has had so far (as
            // Simulink's automatic tolerance does): a signal that is an exact cancellation
            // near zero carries rounding noise that no step size removes, and a purely local
            // scale would chase it forever.
            let scale = p.iter().fold(self.delay_peak[d], |m, v| m.max(v.abs()));
            let r = interpolation_error(p) / (atol + rtol * scale);
            if r * r > worst.0 || r.is_nan() {
                worst = (r * r, n + d);
            }
            err += r * r;
        }
        ((err / (n + nd).max(1) as f64).sqrt(), worst.1)
    }

    /// The error of a trial whose error estimate is not finite: the first non-finite signal or
    /// state at the trial's end when there is one, else the block of the worst term.
    fn non_finite_error(&mut self, trial: &TrialStep, worst: usize) -> Error {
        let x1 = std::mem::take(&mut self.x1);
        let xsave = std::mem::replace(&mut self.x, x1);
        let diagnosis = self.check_finite(trial.t1);
        self.x1 = std::mem::replace(&mut self.x, xsave);
        if let Err(e) = diagnosis {
            return e;
        }
        Error::Numerical {
            t: trial.t,
            block: self.worst_block(worst),
            message: "the error estimate is not finite".into(),
        }
    }

    /// A trial whose error norm is above 1: counted, the step shrunk by the usual controller
    /// (at most fivefold), and an error below the smallest step (`min_step`, or what f64
    /// resolves at this time), naming the worst block.
    fn reject(
        &mut self,
        stepper: &dyn Stepper,
        control: &mut StepControl,
        trial: &TrialStep,
        err: f64,
        worst: usize,
    ) -> Result<()> {
        let t = trial.t;
        self.stats.rejected_steps += 1;
        let fac = (0.9 * err.powf(-1.0 / stepper.order() as f64)).clamp(0.2, 1.0);
        control.h = trial.h_step * fac;
        control.last_reject = true;
        let h = control.h;
        let min_step = control.min_step;
        let floor = min_step.max(16.0 * f64::EPSILON * t.abs().max(1.0));
        if h < floor {
            return Err(Error::Numerical {
                t,
                block: self.worst_block(worst),
                message: format!(
                    "step size {h:.3e} is below {} {floor:.3e}; the error is largest in this block (a discontinuity the solver cannot see, or a stiff or diverging system; for a stiff one, `solver: rodas4`)",
                    if min_step > 0.0 { "min_step" } else { "the resolution of f64 at this time," }
                ),
            });
        }
        Ok(())
    }

    /// The zero-crossing functions at the trial's end and at its interior points: θ just past
    /// the first sign change, located on the dense output ([`Run::scan_crossings`],
    /// [`Run::locate`]), or `None`. The signals are left at the trial's end.
    fn find_event(&mut self, stepper: &dyn Stepper, trial: &TrialStep) -> Result<Option<f64>> {
        if self.z0.is_empty() {
            return Ok(None);
        }
        let x1 = std::mem::take(&mut self.x1);
        let mut z1 = std::mem::take(&mut self.z1);
        self.sys.zero_crossings(trial.t1, &x1, &mut z1);
        self.x1 = x1;
        self.z1 = z1;
        self.signals_end.copy_from_slice(&self.sys.signals);
        let bracket = self.scan_crossings(stepper, trial.t, trial.h_step);
        self.sys.signals.copy_from_slice(&self.signals_end);
        match bracket {
            Some((lo, hi)) => self
                .locate(stepper, trial.t, trial.h_step, lo, hi)
                .map(Some),
            None => Ok(None),
        }
    }

    /// A real step to just past the crossing at `theta` of the trial, rather than the states
    /// of the dense output, which is an order lower: every state, related to the event or not,
    /// keeps the solver's order (with the interpolant's states, 168 events of an unrelated
    /// `sign` raised an oscillator's error from 7.6e-7 to 9.5e-6 at rtol 1e-6). With the delay
    /// points over that step; the signals are left at its end. Returns its end and length.
    fn step_to_event(
        &mut self,
        stepper: &mut dyn Stepper,
        trial: &TrialStep,
        theta: f64,
    ) -> (f64, f64) {
        let t = trial.t;
        let t_end = (t + theta * trial.h_step).max(next_up(t));
        let h_step = t_end - t;
        let x0 = std::mem::take(&mut self.x);
        let mut x1 = std::mem::take(&mut self.x1);
        stepper.step(&mut self.sys, t, h_step, &x0, &mut x1);
        self.x = x0;
        self.x1 = x1;
        if !self.sys.model.delays.is_empty() {
            self.fill_delay_points(stepper, t, h_step, 1.0);
        }
        let x1 = std::mem::take(&mut self.x1);
        self.sys.outputs(t_end, &x1, Side::Left);
        self.x1 = x1;
        (t_end, h_step)
    }

    /// The rows of the output grid strictly inside the step `[t, t_end]`, from the dense output
    /// (only the recorded signals' cone evaluated); the signals are left as they were.
    fn dense_rows(
        &mut self,
        stepper: &dyn Stepper,
        t: f64,
        t_end: f64,
        h_step: f64,
        recorder: &mut dyn Recorder,
    ) -> Result<()> {
        let Some(dt) = self.opts.output_step else {
            return Ok(());
        };
        while self.next_output <= self.output_count {
            let grid = self.opts.start + self.next_output as f64 * dt;
            if grid >= t_end - 1e-9 * dt {
                break;
            }
            if grid > t {
                stepper.dense((grid - t) / h_step, &mut self.x_dense);
                self.signals_end.copy_from_slice(&self.sys.signals);
                let x = std::mem::take(&mut self.x_dense);
                let cone = std::mem::take(&mut self.record_cone);
                self.sys.outputs_of(&cone, grid, &x, Side::Left);
                self.record_cone = cone;
                self.x_dense = x;
                self.emit_row(grid, recorder)?;
                self.sys.signals.copy_from_slice(&self.signals_end);
            }
            self.next_output += 1;
        }
        Ok(())
    }

    /// The step `[t, t_end]` becomes the run's: each delay's segment appended to its history
    /// (older segments pruned), the states and the time advanced, counted; a run of steps
    /// that do not advance time (a switching block chattering) is an error.
    fn accept_step(&mut self, t: f64, t_end: f64, control: &mut StepControl) -> Result<()> {
        for d in 0..self.sys.model.delays.len() {
            let p = self.delay_points[d];
            self.delay_peak[d] = p.iter().fold(self.delay_peak[d], |m, v| m.max(v.abs()));
            self.sys.lines[d].push(t, t_end, p);
            self.sys.lines[d].prune(t_end);
            self.stats.max_history_segments =
                self.stats.max_history_segments.max(self.sys.lines[d].len());
        }
        std::mem::swap(&mut self.x, &mut self.x1);
        self.t = t_end;
        self.stats.accepted_steps += 1;
        self.sys.notify_step_accepted(t_end, &self.x);
        if t_end - t <= time_eps(t) {
            control.stalled += 1;
            if control.stalled > MAX_STALLED_EVENTS {
                return Err(Error::Numerical {
                    t,
                    block: self.event_block().unwrap_or_else(|| "(none)".into()),
                    message: format!("{MAX_STALLED_EVENTS} steps without time advancing (Zeno behaviour: a switching block chatters)"),
                });
            }
        } else {
            control.stalled = 0;
        }
        Ok(())
    }

    /// The accepted step's end: at an event (the blocks whose functions crossed marked as
    /// origins of images) or a landing, the time point ([`Run::handle_time_point`]) and a
    /// restarted stepper; elsewhere the stepper's `accept`, the crossing functions' signs,
    /// the finiteness check and the row.
    fn handle_step_end(
        &mut self,
        stepper: &mut dyn Stepper,
        event: bool,
        at_landing: bool,
        t_end: f64,
        recorder: &mut dyn Recorder,
    ) -> Result<()> {
        if event || at_landing {
            if event {
                self.stats.events += 1;
                // The blocks whose functions crossed: their corners reach the delays too.
                for k in 0..self.sys.model.with_zc.len() {
                    let b = self.sys.model.with_zc[k];
                    let (z0, z1) = (self.sys.model.zc_offset[b], self.sys.model.zc_offset[b + 1]);
                    if (z0..z1).any(|j| crossed(self.zsign[j], self.z1[j])) {
                        self.mark_origin(b, 0);
                    }
                }
            } else {
                self.stats.breakpoints += 1;
            }
            self.handle_time_point(t_end, recorder)?;
            stepper.restart();
        } else {
            stepper.accept();
            for j in 0..self.z1.len() {
                let s = sign(self.z1[j]);
                if s != 0 {
                    self.zsign[j] = s;
                }
            }
            std::mem::swap(&mut self.z0, &mut self.z1);
            self.check_finite(t_end)?;
            self.row_at(t_end, recorder)?;
        }
        Ok(())
    }

    /// After every accepted step: the next step's delay points start at the current signals,
    /// and the run hook's `after_step` (pacing, a stop request).
    fn after_step(&mut self, t_end: f64) -> Result<()> {
        self.capture_delay_start();
        if let Some(hook) = self.hook.as_mut() {
            hook.after_step(t_end).map_err(|e| Error::Stopped {
                t: t_end,
                message: e.0,
            })?;
        }
        Ok(())
    }

    /// The proposal for the next trial (adaptive solvers): the usual controller on the
    /// accepted step's error (at most fivefold, not growing right after a rejection); a step
    /// cut short by an event or a landing keeps the previous proposal unless it was longer.
    fn next_step_size(
        &mut self,
        stepper: &dyn Stepper,
        control: &mut StepControl,
        err: f64,
        h_step: f64,
        cut_short: bool,
    ) {
        if !control.adaptive {
            return;
        }
        let mut fac = if err == 0.0 {
            5.0
        } else {
            (0.9 * err.powf(-1.0 / stepper.order() as f64)).clamp(0.2, 5.0)
        };
        if control.last_reject {
            fac = fac.min(1.0);
        }
        control.last_reject = false;
        if !cut_short || h_step >= control.h {
            control.h = h_step * fac;
        }
    }
}
