//! Integration methods behind one trait: `euler`, `rk4` (fixed step) and `dopri5` (adaptive
//! Dormand–Prince 5(4) with Hairer's dense output).
//!
//! A stepper advances `x` by one step with the block modes frozen and offers a dense output
//! over that step; the run loop (`sim.rs`) does everything else (step limits, breakpoints,
//! events, recording). All buffers are allocated once, in `new`.
//!
//! The steppers see the system they integrate only through [`Problem`], which this module
//! owns and the run loop's evaluator implements, so the methods do not depend on the loop
//! (the dependency runs one way: `sim` -> `solver`).

// Index loops over the stage vectors read like the tableau; iterator zips of five slices do not.
#![allow(clippy::needless_range_loop)]

use crate::compile::options::SolverKind;
use crate::run::delay::Side;

/// What an integration method needs of the system it integrates, seen from the method's side.
///
/// The run loop's evaluator (`sim::System`) implements it over a compiled model: outputs in
/// execution order, then every stateful block's derivative; the implicit method also asks for
/// the Jacobian `∂f/∂x` at a point.
pub trait Problem {
    /// The state derivatives `dx = f(t, x)`; transport delays read their history on `side`
    /// of `t` (the right side at a step's start after a jump, the left side elsewhere).
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64], side: Side);
    /// Leave the system's signals at `(t, x)` seen from `side`, without derivatives (a step
    /// that gives up must still leave the signals where its end is).
    fn outputs(&mut self, t: f64, x: &[f64], side: Side);
    /// `∂f/∂x` at `(t, x)` from `side`, the modes frozen; `f0` is `f` there (for a
    /// forward-difference fallback). Leaves the signals at `(t, x)`. The matrix is the
    /// problem's own, valid until the next call, dense or sparse as the problem chose
    /// ([`choose_linear_algebra`]); a sparse one keeps its pattern from call to call.
    fn jacobian(
        &mut self,
        t: f64,
        x: &[f64],
        f0: &[f64],
        side: Side,
    ) -> (JacobianSource, JacobianRef<'_>);
}

/// The sparsity pattern of an `n × n` Jacobian, compressed by columns: the rows of column `j`
/// are `row_idx[col_ptr[j]..col_ptr[j + 1]]`, ascending. It always holds the diagonal (the
/// implicit method factors `I/(hγ) - J`).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SparsityPattern {
    /// The number of states: the matrix is `n × n`.
    pub n: usize,
    /// `n + 1` offsets into `row_idx`, `col_ptr[0] = 0`, non-decreasing.
    pub col_ptr: Vec<usize>,
    /// The rows of the structural entries, column after column, ascending within each.
    pub row_idx: Vec<usize>,
}

impl SparsityPattern {
    /// The entries that may be non-zero.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Does the pattern hold entry `(row, col)`?
    pub fn contains(&self, row: usize, col: usize) -> bool {
        col < self.n
            && self.row_idx[self.col_ptr[col]..self.col_ptr[col + 1]]
                .binary_search(&row)
                .is_ok()
    }

    /// The fraction of the `n²` entries that may be non-zero.
    pub(crate) fn density(&self) -> f64 {
        if self.n == 0 {
            1.0
        } else {
            self.nnz() as f64 / (self.n as f64 * self.n as f64)
        }
    }
}

/// A Jacobian as the problem keeps it.
#[derive(Clone, Copy, Debug)]
pub enum JacobianRef<'a> {
    /// Row-major `n × n`.
    Dense(&'a [f64]),
    /// The values of `pattern`'s entries, in its order.
    Sparse {
        /// Where the entries are.
        pattern: &'a SparsityPattern,
        /// One value per entry of `pattern` (`pattern.nnz()` of them).
        values: &'a [f64],
    },
}

impl JacobianRef<'_> {
    /// `‖J‖∞`, the largest absolute row sum: an upper bound of the spectral radius.
    pub(crate) fn norm_inf(&self, row_sums: &mut [f64]) -> f64 {
        match *self {
            JacobianRef::Dense(m) => {
                let n = row_sums.len();
                (0..n)
                    .map(|i| m[i * n..(i + 1) * n].iter().map(|v| v.abs()).sum::<f64>())
                    .fold(0.0, f64::max)
            }
            JacobianRef::Sparse { pattern, values } => {
                row_sums.fill(0.0);
                for (&r, v) in pattern.row_idx.iter().zip(values) {
                    row_sums[r] += v.abs();
                }
                row_sums.iter().copied().fold(0.0, f64::max)
            }
        }
    }
}

/// Which linear algebra the implicit method's Jacobian and LU use (`RunStats::jacobian`, and
/// `--stats` prints it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinearAlgebra {
    /// A row-major `n × n` matrix and an in-place LU with partial pivoting.
    Dense {
        /// The number of states.
        n: usize,
    },
    /// Compressed columns with `nnz` structural entries (the diagonal included) and a sparse LU
    /// (faer's) whose symbolic analysis is done once per run.
    Sparse {
        /// The number of states.
        n: usize,
        /// The structural non-zeros.
        nnz: usize,
    },
}

impl std::fmt::Display for LinearAlgebra {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LinearAlgebra::Dense { n } => write!(f, "dense (n={n})"),
            LinearAlgebra::Sparse { n, nnz } => write!(f, "sparse (n={n}, nnz={nnz})"),
        }
    }
}

/// Below this many states the Jacobian is dense whatever its pattern. Measured on lag chains
/// (BENCHMARKS.md, "Dense or sparse"): the two paths tie at 16 states, sparse is 1.8× faster
/// at 32 and 3.6× at 64; a chain's bidiagonal pattern is the sparse LU's best case, so the
/// bound sits at the first size where sparse clearly wins rather than at the tie.
pub const DENSE_BELOW_STATES: usize = 32;
/// Above this fraction of structural non-zeros the Jacobian is dense whatever its size: the
/// sparse LU's fill and indexing then cost more than the dense one's flops. A conventional
/// bound (a fifth of the entries), not measured here.
pub const DENSE_ABOVE_DENSITY: f64 = 0.2;

/// The rule "sparse or dense by size": dense below [`DENSE_BELOW_STATES`] states or above
/// [`DENSE_ABOVE_DENSITY`] of the entries structurally non-zero, sparse otherwise.
pub fn choose_linear_algebra(pattern: &SparsityPattern) -> LinearAlgebra {
    let n = pattern.n;
    if n < DENSE_BELOW_STATES || pattern.density() > DENSE_ABOVE_DENSITY {
        LinearAlgebra::Dense { n }
    } else {
        LinearAlgebra::Sparse {
            n,
            nnz: pattern.nnz(),
        }
    }
}

/// Where a Jacobian came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JacobianSource {
    /// Chained from the blocks' linear models, every one exact.
    LinearModels,
    /// Chained as above, with `blocks` blocks (those without a usable linear model)
    /// differenced on their own at the point: only their entries are forward differences.
    PerBlockDifferences {
        /// How many blocks were differenced.
        blocks: usize,
    },
    /// Forward differences of the whole right-hand side (a block on a path into a derivative
    /// could be neither modelled nor differenced on its own, see `jacobian.rs`).
    FiniteDifferences,
}

/// One integration method.
pub(crate) trait Stepper {
    /// Is the step size adapted to an error estimate?
    fn adaptive(&self) -> bool;
    /// The classical order (for the step-size controller).
    fn order(&self) -> u32;
    /// Forget the derivative at the step start: after an event, a breakpoint or a state reset
    /// it must be evaluated anew, from the right.
    fn restart(&mut self);
    /// Trial step from `(t, x0)` of size `h` to `x1`. Leaves `sys`'s signals at `(t + h, x1)`
    /// seen from the left. Writes each state's weighted error into `err` (adaptive only).
    fn step(&mut self, sys: &mut dyn Problem, t: f64, h: f64, x0: &[f64], x1: &mut [f64]);
    /// The local error estimate of the last trial step (not scaled).
    fn error(&self) -> &[f64];
    /// The state at `θ ∈ [0, 1]` of the last trial step.
    fn dense(&self, theta: f64, x: &mut [f64]);
    /// The last trial step is accepted: its end derivative starts the next step.
    fn accept(&mut self);
}

// Dormand–Prince 5(4) coefficients (Hairer, Nørsett & Wanner, Solving ODEs I, Table 5.2).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Dormand–Prince 5(4) with FSAL and a fourth-order continuous extension.
pub(crate) struct Dopri5 {
    k: [Vec<f64>; 7],
    tmp: Vec<f64>,
    err: Vec<f64>,
    /// Dense-output coefficients r1..r5 of the last step.
    r: [Vec<f64>; 5],
    fsal_valid: bool,
}

impl Dopri5 {
    pub(crate) fn new(n: usize) -> Dopri5 {
        Dopri5 {
            k: std::array::from_fn(|_| vec![0.0; n]),
            tmp: vec![0.0; n],
            err: vec![0.0; n],
            r: std::array::from_fn(|_| vec![0.0; n]),
            fsal_valid: false,
        }
    }
}

impl Dopri5 {
    /// Hairer's stiffness estimate of the last trial step, `h·|λ|` with
    /// `|λ| ≈ ‖f(x1) - f(s6)‖ / ‖x1 - s6‖` from the last two stages (Solving ODEs II, IV.2;
    /// his DOPRI5 code): above 3.25, dopri5's step is held by stability, not accuracy.
    /// Valid between `step` and `accept`.
    pub(crate) fn stiffness(&self, h: f64, x1: &[f64]) -> f64 {
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..x1.len() {
            num += (self.k[6][i] - self.k[5][i]).powi(2);
            den += (x1[i] - self.tmp[i]).powi(2);
        }
        if den > 0.0 {
            h * (num / den).sqrt()
        } else {
            0.0
        }
    }
}

impl Stepper for Dopri5 {
    fn adaptive(&self) -> bool {
        true
    }

    fn order(&self) -> u32 {
        5
    }

    fn restart(&mut self) {
        self.fsal_valid = false;
    }

    fn step(&mut self, sys: &mut dyn Problem, t: f64, h: f64, x0: &[f64], x1: &mut [f64]) {
        let n = x0.len();
        let [k1, k2, k3, k4, k5, k6, k7] = &mut self.k;
        if !self.fsal_valid {
            sys.rhs(t, x0, k1, Side::Right);
            self.fsal_valid = true;
        }
        let tmp = &mut self.tmp;
        for i in 0..n {
            tmp[i] = x0[i] + h * A21 * k1[i];
        }
        sys.rhs(t + C2 * h, tmp, k2, Side::Left);
        for i in 0..n {
            tmp[i] = x0[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        sys.rhs(t + C3 * h, tmp, k3, Side::Left);
        for i in 0..n {
            tmp[i] = x0[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        sys.rhs(t + C4 * h, tmp, k4, Side::Left);
        for i in 0..n {
            tmp[i] = x0[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        sys.rhs(t + C5 * h, tmp, k5, Side::Left);
        for i in 0..n {
            tmp[i] =
                x0[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        sys.rhs(t + h, tmp, k6, Side::Left);
        for i in 0..n {
            x1[i] =
                x0[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
        }
        sys.rhs(t + h, x1, k7, Side::Left);
        let [r1, r2, r3, r4, r5] = &mut self.r;
        for i in 0..n {
            self.err[i] =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let dx = x1[i] - x0[i];
            let bspl = h * k1[i] - dx;
            r1[i] = x0[i];
            r2[i] = dx;
            r3[i] = bspl;
            r4[i] = dx - h * k7[i] - bspl;
            r5[i] =
                h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
        }
    }

    fn error(&self) -> &[f64] {
        &self.err
    }

    fn dense(&self, theta: f64, x: &mut [f64]) {
        let s = 1.0 - theta;
        let [r1, r2, r3, r4, r5] = &self.r;
        for i in 0..x.len() {
            x[i] = r1[i] + theta * (r2[i] + s * (r3[i] + theta * (r4[i] + s * r5[i])));
        }
    }

    fn accept(&mut self) {
        let [k1, .., k7] = &mut self.k;
        std::mem::swap(k1, k7);
    }
}

/// Forward Euler or classical RK4, with a cubic Hermite dense output (linear for Euler).
pub(crate) struct FixedStep {
    kind: SolverKind,
    f0: Vec<f64>,
    f1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
    x0: Vec<f64>,
    x1: Vec<f64>,
    h: f64,
    zero: Vec<f64>,
    fsal_valid: bool,
}

impl FixedStep {
    pub(crate) fn new(kind: SolverKind, n: usize) -> FixedStep {
        FixedStep {
            kind,
            f0: vec![0.0; n],
            f1: vec![0.0; n],
            k2: vec![0.0; n],
            k3: vec![0.0; n],
            k4: vec![0.0; n],
            tmp: vec![0.0; n],
            x0: vec![0.0; n],
            x1: vec![0.0; n],
            h: 0.0,
            zero: vec![0.0; n],
            fsal_valid: false,
        }
    }
}

impl Stepper for FixedStep {
    fn adaptive(&self) -> bool {
        false
    }

    fn order(&self) -> u32 {
        match self.kind {
            SolverKind::Euler => 1,
            _ => 4,
        }
    }

    fn restart(&mut self) {
        self.fsal_valid = false;
    }

    fn step(&mut self, sys: &mut dyn Problem, t: f64, h: f64, x0: &[f64], x1: &mut [f64]) {
        let n = x0.len();
        if !self.fsal_valid {
            sys.rhs(t, x0, &mut self.f0, Side::Right);
            self.fsal_valid = true;
        }
        match self.kind {
            SolverKind::Euler => {
                for i in 0..n {
                    x1[i] = x0[i] + h * self.f0[i];
                }
            }
            _ => {
                for i in 0..n {
                    self.tmp[i] = x0[i] + 0.5 * h * self.f0[i];
                }
                sys.rhs(t + 0.5 * h, &self.tmp, &mut self.k2, Side::Left);
                for i in 0..n {
                    self.tmp[i] = x0[i] + 0.5 * h * self.k2[i];
                }
                sys.rhs(t + 0.5 * h, &self.tmp, &mut self.k3, Side::Left);
                for i in 0..n {
                    self.tmp[i] = x0[i] + h * self.k3[i];
                }
                sys.rhs(t + h, &self.tmp, &mut self.k4, Side::Left);
                for i in 0..n {
                    x1[i] = x0[i]
                        + h / 6.0 * (self.f0[i] + 2.0 * self.k2[i] + 2.0 * self.k3[i] + self.k4[i]);
                }
            }
        }
        sys.rhs(t + h, x1, &mut self.f1, Side::Left);
        self.x0.copy_from_slice(x0);
        self.x1.copy_from_slice(x1);
        self.h = h;
    }

    fn error(&self) -> &[f64] {
        &self.zero
    }

    fn dense(&self, theta: f64, x: &mut [f64]) {
        match self.kind {
            SolverKind::Euler => {
                for i in 0..x.len() {
                    x[i] = self.x0[i] + theta * (self.x1[i] - self.x0[i]);
                }
            }
            _ => {
                // Cubic Hermite through (x0, f0) and (x1, f1).
                let t2 = theta * theta;
                let t3 = t2 * theta;
                let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
                let h10 = t3 - 2.0 * t2 + theta;
                let h01 = -2.0 * t3 + 3.0 * t2;
                let h11 = t3 - t2;
                for i in 0..x.len() {
                    x[i] = h00 * self.x0[i]
                        + h10 * self.h * self.f0[i]
                        + h01 * self.x1[i]
                        + h11 * self.h * self.f1[i];
                }
            }
        }
    }

    fn accept(&mut self) {
        std::mem::swap(&mut self.f0, &mut self.f1);
    }
}
