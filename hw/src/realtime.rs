//! Real-time pacing: hold a simulation to the wall clock (or `speed` times faster).
//!
//! The run loop calls [`Pacer::wait_until`] at every sample hit with the simulation time. The
//! first call anchors simulation time to `Instant::now()` (monotonic); later calls sleep until
//! `anchor + (t − t0)/speed`, waking [`SPIN`] early and spinning the rest, then record how late
//! they returned (jitter). A hit already later than the overrun threshold is an overrun; with
//! [`OverrunPolicy::Abort`] too many in a row is an error.
//!
//! The sleep is cut in slices of at most [`STOP_POLL`] with a look at the stop request
//! between them: one solver step of a diagram without sample times may be many seconds of
//! wall time, and Ctrl-C must not wait for its end.

use std::fmt;
use std::time::{Duration, Instant};

use crate::console;
use crate::error::{HwError, Result};
use crate::signals::{stop_cause, stop_requested};

/// How long before a deadline the pacer stops sleeping and spins.
pub const SPIN: Duration = Duration::from_micros(1500);

/// The longest the pacer sleeps without looking at the stop request.
pub const STOP_POLL: Duration = Duration::from_millis(5);

/// What to do about deadline overruns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OverrunPolicy {
    /// Count them, print one warning on the first, go on.
    Warn,
    /// Fail after this many overruns in a row (0 or 1: the first one).
    Abort(u32),
}

/// Counts and jitter statistics of a paced run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PacerReport {
    /// Paced sample hits.
    pub samples: u64,
    /// Hits that were later than the overrun threshold.
    pub overruns: u64,
    /// Longest run of consecutive overruns.
    pub max_consecutive: u32,
    /// Worst lateness, s.
    pub max_jitter: f64,
    /// Mean lateness, s.
    pub mean_jitter: f64,
    /// The speed factor.
    pub speed: f64,
}

impl fmt::Display for PacerReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "real time x{}: {} samples, jitter mean {:.3} ms, max {:.3} ms, {} overruns (at most {} in a row)",
            self.speed,
            self.samples,
            self.mean_jitter * 1e3,
            self.max_jitter * 1e3,
            self.overruns,
            self.max_consecutive
        )
    }
}

/// Paces a run against the monotonic clock.
#[derive(Clone, Debug)]
pub struct Pacer {
    speed: f64,
    anchor: Option<(Instant, f64)>,
    threshold: Duration,
    policy: OverrunPolicy,
    consecutive: u32,
    warned: bool,
    sum_jitter: f64,
    report: PacerReport,
}

impl Pacer {
    /// A pacer at `speed` × real time (1 = real time; must be positive and finite), policy
    /// [`OverrunPolicy::Warn`], overrun threshold 5 ms.
    pub fn new(speed: f64) -> Result<Pacer> {
        if !(speed.is_finite() && speed > 0.0) {
            return Err(HwError::Config(format!(
                "real-time speed must be a positive finite factor, got {speed}"
            )));
        }
        Ok(Pacer {
            speed,
            anchor: None,
            threshold: Duration::from_millis(5),
            policy: OverrunPolicy::Warn,
            consecutive: 0,
            warned: false,
            sum_jitter: 0.0,
            report: PacerReport {
                speed,
                ..PacerReport::default()
            },
        })
    }

    /// Builder: the overrun policy.
    pub fn with_policy(mut self, policy: OverrunPolicy) -> Pacer {
        self.policy = policy;
        self
    }

    /// Builder: lateness above which a hit counts as an overrun.
    pub fn with_threshold(mut self, threshold: Duration) -> Pacer {
        self.threshold = threshold;
        self
    }

    /// Wait until simulation time `t_sim` is due. The first call only anchors the clock.
    /// Returns the error of [`OverrunPolicy::Abort`] when too many overruns came in a row,
    /// and [`HwError::Stopped`] within [`STOP_POLL`] of a stop signal.
    pub fn wait_until(&mut self, t_sim: f64) -> Result<()> {
        let now = Instant::now();
        let (anchor, t0) = *self.anchor.get_or_insert((now, t_sim));
        let offset = ((t_sim - t0) / self.speed).max(0.0);
        let offset = if offset.is_finite() {
            Duration::from_secs_f64(offset.min(1e9))
        } else {
            Duration::ZERO
        };
        let deadline = anchor + offset;
        let mut now = Instant::now();
        if deadline > now {
            while deadline.saturating_duration_since(now) > SPIN {
                if stop_requested() {
                    return Err(HwError::Stopped { by: stop_cause() });
                }
                let left = deadline - now - SPIN;
                std::thread::sleep(left.min(STOP_POLL));
                now = Instant::now();
            }
            loop {
                now = Instant::now();
                if now >= deadline {
                    break;
                }
                std::hint::spin_loop();
            }
        }
        let late = now.saturating_duration_since(deadline);
        let r = &mut self.report;
        r.samples += 1;
        let j = late.as_secs_f64();
        self.sum_jitter += j;
        r.max_jitter = r.max_jitter.max(j);
        r.mean_jitter = self.sum_jitter / r.samples as f64;
        if late > self.threshold {
            r.overruns += 1;
            self.consecutive += 1;
            r.max_consecutive = r.max_consecutive.max(self.consecutive);
            match self.policy {
                OverrunPolicy::Abort(n) if self.consecutive >= n.max(1) => {
                    return Err(HwError::Overrun {
                        consecutive: self.consecutive,
                        t: t_sim,
                        late,
                    });
                }
                _ => {
                    if !self.warned {
                        self.warned = true;
                        console::line(&format!(
                            "warning: real-time deadline missed by {:.3} ms at t = {t_sim} s (further overruns are only counted)",
                            j * 1e3
                        ));
                    }
                }
            }
        } else {
            self.consecutive = 0;
        }
        Ok(())
    }

    /// The statistics so far.
    pub fn report(&self) -> PacerReport {
        self.report
    }
}

/// The speed of the paced run in this process (`f64` bits; 0: not paced), declared by the
/// command line before the run, so that a `tom1a` block can refuse a rig that runs at another
/// speed (its physics would be wrong and nothing else would tell).
static RUN_SPEED: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// Declare the speed the run is paced at (`None`: not paced).
pub fn declare_run_speed(speed: Option<f64>) {
    RUN_SPEED.store(
        speed.unwrap_or(0.0).to_bits(),
        std::sync::atomic::Ordering::SeqCst,
    );
}

/// The speed declared by [`declare_run_speed`], if the run is paced.
pub fn declared_run_speed() -> Option<f64> {
    let v = f64::from_bits(RUN_SPEED.load(std::sync::atomic::Ordering::SeqCst));
    (v > 0.0).then_some(v)
}

/// The speed a rig reports after the last `speed ` in its identity (`... speed 20`).
pub fn reported_speed(identity: &str) -> Option<f64> {
    let (_, rest) = identity.rsplit_once("speed ")?;
    let token = rest
        .split(|c: char| c.is_whitespace() || c == ')' || c == ',')
        .next()?;
    token
        .parse()
        .ok()
        .filter(|v: &f64| v.is_finite() && *v > 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_speed_is_read_from_an_identity_or_a_banner() {
        let id = "TOM1A virtual rig (blocksim-hw 0.1.0), speed 20";
        assert_eq!(reported_speed(id), Some(20.0));
        assert_eq!(
            reported_speed("udaq28lt dialect; blocksim virtual uDAQ28/LT rig, speed 0.5"),
            Some(0.5)
        );
        assert_eq!(reported_speed("TOM1A rev 3"), None);
        assert_eq!(reported_speed("speed 0"), None);
        assert_eq!(reported_speed("speed x"), None);
    }

    #[test]
    fn paces_and_counts() {
        let mut p = Pacer::new(10.0).unwrap();
        let start = Instant::now();
        for k in 0..=20 {
            p.wait_until(k as f64 * 0.01).unwrap();
        }
        let el = start.elapsed().as_secs_f64();
        assert!((0.019..0.2).contains(&el), "{el}");
        let r = p.report();
        assert_eq!(r.samples, 21);
        assert!(r.to_string().contains("21 samples"));
    }

    #[test]
    fn aborts_after_n_overruns() {
        let mut p = Pacer::new(1000.0)
            .unwrap()
            .with_policy(OverrunPolicy::Abort(3))
            .with_threshold(Duration::from_micros(100));
        p.wait_until(0.0).unwrap();
        std::thread::sleep(Duration::from_millis(20));
        // t = 1 s is due after 1 ms: we are ~19 ms late, three times in a row.
        p.wait_until(1.0).unwrap();
        p.wait_until(1.001).unwrap();
        let e = p.wait_until(1.002).unwrap_err().to_string();
        assert!(e.contains("3 deadline overruns in a row"), "{e}");
        assert!(Pacer::new(0.0).is_err());
        assert!(Pacer::new(f64::NAN).is_err());
    }
}
