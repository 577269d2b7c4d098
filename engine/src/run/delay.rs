//! Transport-delay history: what the engine keeps so that a delay's output is a lookup.
//!
//! Each accepted step `[t0, t1]` appends one segment holding the delay's input at
//! `θ = 0, 1/4, 1/2, 3/4, 1` of the step (from the solver's dense output). Inside a segment the
//! history is the quartic through those five points (error `O(h^5)`); the solver controls the
//! cubic-versus-quartic difference at `θ = 1/2` like a state's error, so the history is as
//! accurate as the states. Steps end on every breakpoint, so a jump in the delayed signal falls
//! on a segment boundary: the segment that ends there keeps the left value and the one that
//! starts there the right value, and [`Side`] picks one. The buffer is pruned to the delay's
//! span, so memory is bounded for any run length.

use std::cell::Cell;
use std::collections::VecDeque;

/// Which one-sided value to take at a jump.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The limit from the left: the value at the end of the step that ends here.
    Left,
    /// The limit from the right: the value at the start of the step that starts here.
    Right,
}

/// Points per segment.
pub(crate) const SEGMENT_POINTS: usize = 5;
/// Where in the step they are taken.
pub(crate) const SEGMENT_THETAS: [f64; SEGMENT_POINTS] = [0.0, 0.25, 0.5, 0.75, 1.0];

/// The run loop's tolerance for "the same time" at `t`: two breakpoints closer than this are
/// landed on once, and a right-side read looks this far ahead for a jump.
pub fn time_eps(t: f64) -> f64 {
    1e-12 * t.abs().max(1.0)
}

/// How far (at time `t`) a left-side read looks back for a jump: a few dozen ulps, more than
/// the rounding of `t_b + D1 + ... + D4 - D4 - ... - D1`, far less than any step the solver
/// takes except the shortest steps after an event.
pub(crate) fn snap_left(t: f64) -> f64 {
    64.0 * f64::EPSILON * t.abs().max(1.0)
}

#[derive(Clone, Copy, Debug)]
struct Segment {
    t0: f64,
    t1: f64,
    v: [f64; SEGMENT_POINTS],
}

impl Segment {
    /// The quartic through the five equispaced points, in barycentric form.
    fn eval(&self, t: f64) -> f64 {
        let h = self.t1 - self.t0;
        let theta = if h > 0.0 { (t - self.t0) / h } else { 0.0 };
        const W: [f64; SEGMENT_POINTS] = [1.0, -4.0, 6.0, -4.0, 1.0];
        let mut num = 0.0;
        let mut den = 0.0;
        for i in 0..SEGMENT_POINTS {
            let d = theta - SEGMENT_THETAS[i];
            if d == 0.0 {
                return self.v[i];
            }
            let w = W[i] / d;
            num += w * self.v[i];
            den += w;
        }
        num / den
    }
}

/// The difference between the quartic and the cubic through `θ = 0, 1/4, 3/4, 1`, at `θ = 1/2`:
/// an estimate (on the safe side) of the interpolation error of a segment.
pub(crate) fn interpolation_error(v: &[f64; SEGMENT_POINTS]) -> f64 {
    // Cubic Lagrange weights at 1/2 for nodes 0, 1/4, 3/4, 1: -1/6, 2/3, 2/3, -1/6.
    let cubic = (-v[0] + 4.0 * v[1] + 4.0 * v[3] - v[4]) / 6.0;
    v[2] - cubic
}

/// The history of one transport delay's input.
#[derive(Clone, Debug)]
pub(crate) struct DelayLine {
    /// The delay `D`, in the diagram's time unit, `>= 0`.
    pub(crate) delay: f64,
    /// The output before the input's history begins (`t - D` before the start).
    pub(crate) initial: f64,
    segments: VecDeque<Segment>,
    /// The segment the last lookup found: lookups move slowly forward, so the next one is
    /// almost always this one or a neighbour, and the binary search is rarely needed.
    cursor: Cell<usize>,
}

impl DelayLine {
    pub(crate) fn new(delay: f64, initial: f64) -> DelayLine {
        DelayLine {
            delay,
            initial,
            segments: VecDeque::with_capacity(64),
            cursor: Cell::new(0),
        }
    }

    /// Append the input over the accepted step `[t0, t1]`.
    pub(crate) fn push(&mut self, t0: f64, t1: f64, v: [f64; SEGMENT_POINTS]) {
        if t1 > t0 {
            self.segments.push_back(Segment { t0, t1, v });
        }
    }

    /// Drop what no query at `t >= now` can reach (`t - delay` only grows).
    pub(crate) fn prune(&mut self, now: f64) {
        let oldest_needed = now - self.delay;
        while self.segments.len() > 1 && self.segments[0].t1 < oldest_needed {
            self.segments.pop_front();
            self.cursor.set(self.cursor.get().saturating_sub(1));
        }
    }

    /// The delayed output at `t`: the input at `t - delay`, or the initial output before the
    /// history starts. Never extrapolates: past the newest point it holds the newest value (the
    /// solver limits its step so that this does not happen beyond rounding).
    ///
    /// `t - delay` is rounded, and so is the image `t_b + delay` of a jump at `t_b` that the
    /// solver lands on: landing exactly on the image can read just before the jump. So a
    /// right-side read snaps up to a segment start within [`time_eps`] (the tolerance within
    /// which the run loop treats two breakpoints as one; right-side reads happen only where
    /// the solver has landed), and a left-side read snaps down to a segment end within a few
    /// ulps ([`snap_left`], small, because left-side reads are also made inside steps).
    pub(crate) fn output(&self, t: f64, side: Side) -> f64 {
        self.output_at(t, self.delay, side)
    }

    /// [`DelayLine::output`] at another lag, `0 <= lag <= delay` (a variable transport delay,
    /// whose history spans its largest delay): the input at `t - lag`.
    pub(crate) fn output_at(&self, t: f64, lag: f64, side: Side) -> f64 {
        let tau = t - lag;
        let (Some(first), Some(last)) = (self.segments.front(), self.segments.back()) else {
            return self.initial;
        };
        // Where the segment is looked for; the value is taken at `tau` clamped into it.
        let probe = match side {
            Side::Right => tau + time_eps(t),
            Side::Left => tau - snap_left(t),
        };
        if probe < first.t0 || (probe <= first.t0 && side == Side::Left) {
            return self.initial;
        }
        if tau >= last.t1 {
            return last.v[SEGMENT_POINTS - 1];
        }
        // Right: the last segment starting at or before probe; Left: the first ending at or after.
        let fits = |i: usize| {
            let s = &self.segments[i];
            match side {
                Side::Right => s.t0 <= probe && (probe < s.t1 || i + 1 == self.segments.len()),
                Side::Left => probe <= s.t1 && (s.t0 < probe || i == 0),
            }
        };
        let hint = self.cursor.get().min(self.segments.len() - 1);
        let i = if fits(hint) {
            hint
        } else if hint + 1 < self.segments.len() && fits(hint + 1) {
            hint + 1
        } else {
            match side {
                Side::Right => self.segments.partition_point(|s| s.t0 <= probe) - 1,
                Side::Left => self
                    .segments
                    .partition_point(|s| s.t1 < probe)
                    .min(self.segments.len() - 1),
            }
        };
        self.cursor.set(i);
        let s = &self.segments[i];
        s.eval(tau.clamp(s.t0, s.t1))
    }

    /// Number of stored segments (for memory checks).
    pub(crate) fn len(&self) -> usize {
        self.segments.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quartic_is_exact_for_quartics() {
        // p(t) = 1 - 2t + 3t^2 - t^3 + 0.5 t^4 on [1, 3]
        let p = |t: f64| 1.0 - 2.0 * t + 3.0 * t * t - t.powi(3) + 0.5 * t.powi(4);
        let mut line = DelayLine::new(0.0, 0.0);
        let v = SEGMENT_THETAS.map(|th| p(1.0 + 2.0 * th));
        line.push(1.0, 3.0, v);
        for k in 0..=20 {
            let t = 1.0 + 0.1 * k as f64;
            // At the very start of the history the left limit is the initial output.
            let side = if k == 0 { Side::Right } else { Side::Left };
            assert!((line.output(t, side) - p(t)).abs() < 1e-12);
        }
        // A cubic has no quartic part: the estimate is zero to rounding.
        let c = SEGMENT_THETAS.map(|th: f64| th.powi(3) - th);
        assert!(interpolation_error(&c).abs() < 1e-15);
    }

    #[test]
    fn jump_keeps_both_sides_and_initial_before_history() {
        let mut line = DelayLine::new(1.0, -7.0);
        line.push(0.0, 1.0, [0.0; 5]);
        line.push(1.0, 2.0, [1.0; 5]);
        assert_eq!(line.output(0.5, Side::Right), -7.0);
        assert_eq!(line.output(1.0, Side::Left), -7.0);
        assert_eq!(line.output(1.0, Side::Right), 0.0);
        assert_eq!(line.output(2.0, Side::Left), 0.0);
        assert_eq!(line.output(2.0, Side::Right), 1.0);
        // At t = 1.5 a query reaches back to 0.5: both segments are needed.
        line.prune(1.5);
        assert_eq!(line.len(), 2);
        // At t = 2.5 it reaches back to 1.5 only; the newest segment always stays.
        line.prune(2.5);
        assert_eq!(line.len(), 1);
        assert_eq!(line.output(2.5, Side::Left), 1.0);
    }

    #[test]
    fn reads_snap_to_a_jump_across_rounding() {
        // A jump at 1.0 seen through a delay of 0.4: in f64, 1.0 + 0.4 - 0.4 < 1.0.
        let mut line = DelayLine::new(0.4, 0.0);
        line.push(0.0, 1.0, [0.0; 5]);
        line.push(1.0, 2.0, [1.0; 5]);
        let image = std::hint::black_box(1.0f64) + 0.4;
        assert!(image - 0.4 < 1.0);
        assert_eq!(line.output(image, Side::Right), 1.0);
        assert_eq!(line.output(image, Side::Left), 0.0);
        // Rounding the other way: a left read just past the jump still gets the left value,
        // a read well past it (a step inside the segment) the right one.
        assert_eq!(line.output(1.4 + 4.0 * f64::EPSILON, Side::Left), 0.0);
        assert_eq!(line.output(1.4 + 1e-9, Side::Left), 1.0);
        // The start of the history: the initial value up to rounding below start + delay.
        assert_eq!(line.output(0.4 - 1e-9, Side::Right), 0.0);
        let mut from_one = DelayLine::new(0.4, -3.0);
        from_one.push(1.0, 2.0, [5.0; 5]);
        assert_eq!(from_one.output(image, Side::Right), 5.0);
        assert_eq!(from_one.output(image, Side::Left), -3.0);
    }
}
