//! `auto`: `dopri5` while the diagram is not stiff, `rodas4` while it is, switching during the
//! run (the idea of LSODA, with other tests).
//!
//! The explicit method's step is limited by stability rather than accuracy when
//! `h·|λ| > 3.25` for the dominant eigenvalue `λ`; Hairer's DOPRI5 code estimates `h·|λ|` from
//! its last two stages at no cost ([`Dopri5::stiffness`]) and calls the problem stiff after 15
//! accepted steps above the bound (6 below it in between reset the count). Then the run goes
//! on with `rodas4` from the next step. It returns to `dopri5` when `h·‖J‖∞ ≤ 3` (an upper bound
//! of `h·|λ|`, so the explicit method would be stable at this step) for 15 accepted steps in a
//! row: a transient of fast modes that has died out no longer pays for a Jacobian and an LU
//! per step. A switch happens only between accepted steps, so every step is one method's
//! step with its own error estimate and dense output.

use crate::run::rosenbrock::Rodas4;
use crate::run::solver::{Dopri5, Problem, Stepper};

/// Stiff steps in a row that switch to `rodas4` (Hairer's DOPRI5 uses 15).
const STIFF_STEPS: usize = 15;
/// Non-stiff steps that reset the stiff count (Hairer's 6).
const NON_STIFF_RESET: usize = 6;
/// `dopri5`'s stability bound along the negative real axis, about 3.3: Hairer's test value.
const STABILITY_BOUND: f64 = 3.25;
/// Steps in a row with `h·‖J‖∞` below this that switch back to `dopri5`.
const EXPLICIT_BOUND: f64 = 3.0;

/// Which method takes the steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Active {
    Explicit,
    Implicit,
}

/// dopri5 and rodas4 behind one stepper, with the stiffness tests that switch between them.
pub(crate) struct Auto {
    explicit: Dopri5,
    implicit: Rodas4,
    /// The method of the next step, and of the last trial step.
    next: Active,
    last: Active,
    /// `h·|λ|` (explicit) or `h·‖J‖∞` (implicit) of the last trial step.
    estimate: f64,
    stiff_count: usize,
    non_stiff_count: usize,
    /// Switches so far (for the tests and benchmarks).
    pub switches: usize,
}

impl Auto {
    pub(crate) fn new(n: usize) -> Auto {
        Auto {
            explicit: Dopri5::new(n),
            implicit: Rodas4::new(n),
            next: Active::Explicit,
            last: Active::Explicit,
            estimate: 0.0,
            stiff_count: 0,
            non_stiff_count: 0,
            switches: 0,
        }
    }

    fn active(&self) -> &dyn Stepper {
        match self.last {
            Active::Explicit => &self.explicit,
            Active::Implicit => &self.implicit,
        }
    }
}

impl Stepper for Auto {
    fn adaptive(&self) -> bool {
        true
    }

    fn order(&self) -> u32 {
        match self.next {
            Active::Explicit => self.explicit.order(),
            Active::Implicit => self.implicit.order(),
        }
    }

    fn restart(&mut self) {
        self.explicit.restart();
        self.implicit.restart();
    }

    fn step(&mut self, sys: &mut dyn Problem, t: f64, h: f64, x0: &[f64], x1: &mut [f64]) {
        self.last = self.next;
        match self.next {
            Active::Explicit => {
                self.explicit.step(sys, t, h, x0, x1);
                self.estimate = self.explicit.stiffness(h, x1);
            }
            Active::Implicit => {
                self.implicit.step(sys, t, h, x0, x1);
                self.estimate = h * self.implicit.jacobian_norm();
            }
        }
    }

    fn error(&self) -> &[f64] {
        self.active().error()
    }

    fn dense(&self, theta: f64, x: &mut [f64]) {
        self.active().dense(theta, x)
    }

    fn accept(&mut self) {
        match self.last {
            Active::Explicit => {
                self.explicit.accept();
                if self.estimate > STABILITY_BOUND {
                    self.non_stiff_count = 0;
                    self.stiff_count += 1;
                    if self.stiff_count >= STIFF_STEPS {
                        self.next = Active::Implicit;
                        self.implicit.restart();
                        self.stiff_count = 0;
                        self.switches += 1;
                    }
                } else {
                    self.non_stiff_count += 1;
                    if self.non_stiff_count >= NON_STIFF_RESET {
                        self.stiff_count = 0;
                    }
                }
            }
            Active::Implicit => {
                self.implicit.accept();
                if self.estimate <= EXPLICIT_BOUND {
                    self.non_stiff_count += 1;
                    if self.non_stiff_count >= STIFF_STEPS {
                        self.next = Active::Explicit;
                        self.explicit.restart();
                        self.non_stiff_count = 0;
                        self.switches += 1;
                    }
                } else {
                    self.non_stiff_count = 0;
                }
            }
        }
    }
}
