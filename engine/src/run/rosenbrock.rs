//! `rodas4`: a Rosenbrock method for stiff diagrams.
//!
//! The method is RODAS of Hairer & Wanner (Solving Ordinary Differential Equations II,
//! Section IV.7, coefficients of their code `rodas.f`, method 1, with its dense output): six
//! stages, order 4 with an embedded order-3 solution for the error estimate, L-stable
//! (`R(∞) = 0`) and stiffly accurate, so a mode a million times faster than the step is
//! damped out in one step instead of forcing the step down as it does `dopri5`. Each stage
//! solves one linear system with the same matrix `E = I/(hγ) - J`, `γ = 1/4`: one LU per
//! step, no Newton iteration. `J = ∂f/∂x` is chained from the blocks' own linear models
//! ([`crate::run::jacobian`]), computed once per step start and kept while a rejected step is
//! retried from the same point; `∂f/∂t` is a forward difference (time-varying sources).
//!
//! Dense output: Hairer's continuous extension of order 3 (`x(θ)` within `O(h^4)` of the
//! solution), against dopri5's order 4. The delay histories, the zero-crossing location and
//! the output grid all read it. A history segment's interpolation error is still part of the
//! step's error (the run loop's quartic-versus-cubic test), so the histories stay within the
//! tolerance; they take somewhat smaller steps than the states alone would need where a
//! delayed signal moves fast.
//!
//! The run loop (`sim.rs`) does everything else exactly as for `dopri5`: breakpoint landing,
//! zero-crossing location, mode freezing between events, the step-size controller. With the
//! error estimate of an order-3 solution the controller's exponent is `1/4` ([`Stepper::order`]
//! returns 4). All buffers are sized in `new`, and the matrices at the first Jacobian, by how
//! the problem stores it: a dense Jacobian gets the in-place dense LU below, a sparse one
//! (large and sparse by [`crate::run::solver::choose_linear_algebra`]) the sparse LU of
//! [`crate::run::sparse_lu`], its symbolic analysis done then, once. A step allocates only what
//! the blocks' `linear_model` returns.

// Index loops over the stage vectors read like the tableau.
#![allow(clippy::needless_range_loop)]

use crate::run::delay::Side;
use crate::run::solver::{JacobianRef, JacobianSource, Problem, Stepper};
use crate::run::sparse_lu::SparseLu;

// RODAS (Hairer & Wanner, rodas.f, METH = 1): the transformed coefficients a_ij = α Γ^-1,
// C_ij = diag(γ^-1) - Γ^-1 (divided by h in the step), the stage times c_i, the time-derivative
// weights d_i = Σ_j γ_ij, and the dense-output weights h_ij.
const GAMMA: f64 = 0.25;
const C2: f64 = 0.386;
const C3: f64 = 0.21;
const C4: f64 = 0.63;
const D1: f64 = 0.25;
const D2: f64 = -0.1043;
const D3: f64 = 0.1035;
const D4: f64 = -0.362e-1;
const A21: f64 = 0.1544e1;
const A31: f64 = 0.9466785280815826;
const A32: f64 = 0.2557011698983284;
const A41: f64 = 0.3314825187068521e1;
const A42: f64 = 0.2896124015972201e1;
const A43: f64 = 0.9986419139977817;
const A51: f64 = 0.1221224509226641e1;
const A52: f64 = 0.6019134481288629e1;
const A53: f64 = 0.1253708332932087e2;
const A54: f64 = -0.687886036105895;
const C21: f64 = -0.56688e1;
const C31: f64 = -0.2430093356833875e1;
const C32: f64 = -0.2063599157091915;
const C41: f64 = -0.1073529058151375;
const C42: f64 = -0.9594562251023355e1;
const C43: f64 = -0.2047028614809616e2;
const C51: f64 = 0.7496443313967647e1;
const C52: f64 = -0.1024680431464352e2;
const C53: f64 = -0.3399990352819905e2;
const C54: f64 = 0.117089089320616e2;
const C61: f64 = 0.8083246795921522e1;
const C62: f64 = -0.7981132988064893e1;
const C63: f64 = -0.3152159432874371e2;
const C64: f64 = 0.1631930543123136e2;
const C65: f64 = -0.6058818238834054e1;
const H21: f64 = 0.1012623508344586e2;
const H22: f64 = -0.7487995877610167e1;
const H23: f64 = -0.3480091861555747e2;
const H24: f64 = -0.7992771707568823e1;
const H25: f64 = 0.1025137723295662e1;
const H31: f64 = -0.6762803392801253;
const H32: f64 = 0.6087714651680015e1;
const H33: f64 = 0.1643084320892478e2;
const H34: f64 = 0.2476722511418386e2;
const H35: f64 = -0.6594389125716872e1;

/// RODAS, order 4(3), L-stable, with a third-order dense output.
pub(crate) struct Rodas4 {
    n: usize,
    /// The derivative at the step start, and at the end of the last trial step.
    f0: Vec<f64>,
    f1: Vec<f64>,
    /// `∂f/∂t` at the step start, and the time increment it was taken with.
    ft: Vec<f64>,
    ft_delta: f64,
    /// `∂f/∂x` at the step start: a copy of the problem's, row-major `n × n` when dense, its
    /// pattern's values when sparse (sized at the first Jacobian).
    jac: Vec<f64>,
    /// `E = I/(hγ) - J` factorized, and the `h` it was built for.
    lu: StageLu,
    lu_h: f64,
    /// Row sums for `‖J‖∞` of a sparse Jacobian.
    row_sums: Vec<f64>,
    k: [Vec<f64>; 6],
    stage: Vec<f64>,
    dy: Vec<f64>,
    err: Vec<f64>,
    /// Dense output of the last trial step: `x0`, `x1` and Hairer's two correction terms.
    x0: Vec<f64>,
    x1: Vec<f64>,
    r2: Vec<f64>,
    r3: Vec<f64>,
    start_valid: bool,
    jac_valid: bool,
    /// How the Jacobians were obtained (for the tests and benchmarks).
    pub(crate) jacobians: usize,
    pub(crate) last_source: Option<JacobianSource>,
}

impl Rodas4 {
    pub(crate) fn new(n: usize) -> Rodas4 {
        let v = || vec![0.0; n];
        Rodas4 {
            n,
            f0: v(),
            f1: v(),
            ft: v(),
            ft_delta: 0.0,
            jac: Vec::new(),
            lu: StageLu::None,
            lu_h: f64::NAN,
            row_sums: v(),
            k: std::array::from_fn(|_| v()),
            stage: v(),
            dy: v(),
            err: v(),
            x0: v(),
            x1: v(),
            r2: v(),
            r3: v(),
            start_valid: false,
            jac_valid: false,
            jacobians: 0,
            last_source: None,
        }
    }

    /// `∂f/∂t` at the step start by a forward difference no longer than a tenth of the step
    /// (so it never reaches past the step's end, where a breakpoint may switch a source).
    fn time_derivative(&mut self, sys: &mut dyn Problem, t: f64, h: f64, x0: &[f64]) {
        let delta = (f64::EPSILON * t.abs().max(1e-5)).sqrt().min(0.1 * h);
        sys.rhs(t + delta, x0, &mut self.dy, Side::Left);
        for i in 0..self.n {
            self.ft[i] = (self.dy[i] - self.f0[i]) / delta;
        }
        self.ft_delta = delta;
    }

    /// `‖J‖∞` of the last Jacobian: an upper bound of its spectral radius.
    pub(crate) fn jacobian_norm(&mut self) -> f64 {
        match &self.lu {
            StageLu::Sparse(lu) => {
                self.row_sums.fill(0.0);
                for (&r, v) in lu.row_idx().iter().zip(&self.jac) {
                    self.row_sums[r] += v.abs();
                }
                self.row_sums.iter().copied().fold(0.0, f64::max)
            }
            _ if self.jac.len() == self.n * self.n => {
                JacobianRef::Dense(&self.jac).norm_inf(&mut self.row_sums)
            }
            _ => f64::NAN,
        }
    }

    /// Keep a copy of the problem's Jacobian, and the LU that suits its storage (made at the
    /// first Jacobian, or if the storage changed).
    fn take_jacobian(&mut self, jac: JacobianRef<'_>) {
        let n = self.n;
        match jac {
            JacobianRef::Dense(m) => {
                if !matches!(self.lu, StageLu::Dense { .. }) {
                    self.lu = StageLu::Dense {
                        lu: vec![0.0; n * n],
                        pivots: vec![0; n],
                    };
                }
                self.jac.resize(m.len(), 0.0);
                self.jac.copy_from_slice(m);
            }
            JacobianRef::Sparse { pattern, values } => {
                if !matches!(&self.lu, StageLu::Sparse(lu) if lu.is_for(pattern)) {
                    self.lu = SparseLu::new(pattern)
                        .map_or(StageLu::None, |lu| StageLu::Sparse(Box::new(lu)));
                }
                self.jac.resize(values.len(), 0.0);
                self.jac.copy_from_slice(values);
            }
        }
    }

    /// Build and factorize `E = I/(hγ) - J`; false when it is singular.
    fn factorize(&mut self, h: f64) -> bool {
        let n = self.n;
        let diag = 1.0 / (h * GAMMA);
        self.lu_h = h;
        match &mut self.lu {
            StageLu::None => false,
            StageLu::Dense { lu, pivots } => {
                for (e, j) in lu.iter_mut().zip(&self.jac) {
                    *e = -j;
                }
                for i in 0..n {
                    lu[i * n + i] += diag;
                }
                lu_factor(lu, pivots, n)
            }
            StageLu::Sparse(lu) => lu.factorize(&self.jac, diag),
        }
    }

    /// No step of this size: `I/(hγ)` is (numerically) an eigenvalue of J. An error estimate
    /// far above any tolerance (a thousand times the state, which keeps its square finite in
    /// the run loop's norm) makes the run loop retry smaller, where E is regular.
    fn refuse(&mut self, sys: &mut dyn Problem, t: f64, h: f64, x0: &[f64], x1: &mut [f64]) {
        x1.copy_from_slice(x0);
        for (e, x) in self.err.iter_mut().zip(x0) {
            *e = 1e3 * (1.0 + x.abs());
        }
        self.lu_h = f64::NAN;
        sys.outputs(t + h, x1, Side::Left);
    }
}

/// The factorized stage matrix, dense or sparse as the Jacobian is stored.
enum StageLu {
    /// No Jacobian yet (or the sparse analysis failed: every step is refused).
    None,
    /// Factorized in place (L below the diagonal, U on and above), and its row pivots.
    Dense { lu: Vec<f64>, pivots: Vec<usize> },
    /// Boxed: the analysis and factors are a few hundred bytes of handles.
    Sparse(Box<SparseLu>),
}

impl StageLu {
    /// Solve `E x = b` in place; false when the solution is not finite.
    fn solve(&mut self, b: &mut [f64]) -> bool {
        match self {
            StageLu::None => false,
            StageLu::Dense { lu, pivots } => {
                lu_solve(lu, pivots, b.len(), b);
                true
            }
            StageLu::Sparse(lu) => lu.solve(b),
        }
    }
}

impl Stepper for Rodas4 {
    fn adaptive(&self) -> bool {
        true
    }

    fn order(&self) -> u32 {
        4
    }

    fn restart(&mut self) {
        self.start_valid = false;
        self.jac_valid = false;
    }

    fn step(&mut self, sys: &mut dyn Problem, t: f64, h: f64, x0: &[f64], x1: &mut [f64]) {
        let n = self.n;
        if !self.start_valid {
            sys.rhs(t, x0, &mut self.f0, Side::Right);
            self.start_valid = true;
        }
        if !self.jac_valid {
            let (source, jac) = sys.jacobian(t, x0, &self.f0, Side::Right);
            self.take_jacobian(jac);
            self.last_source = Some(source);
            self.jacobians += 1;
            self.jac_valid = true;
            self.time_derivative(sys, t, h, x0);
            self.lu_h = f64::NAN;
        } else if self.ft_delta > 0.1 * h {
            self.time_derivative(sys, t, h, x0);
        }
        if self.lu_h != h && !self.factorize(h) {
            self.refuse(sys, t, h, x0, x1);
            return;
        }
        for i in 0..n {
            self.k[0][i] = self.f0[i] + h * D1 * self.ft[i];
        }
        // A sparse LU shows a zero pivot only here (see `SparseLu::solve`); the later stages
        // solve with the same factors.
        if !self.lu.solve(&mut self.k[0]) {
            self.refuse(sys, t, h, x0, x1);
            return;
        }
        let inv_h = 1.0 / h;
        let [k1, k2, k3, k4, k5, k6] = &mut self.k;
        let lu = &mut self.lu;
        let (ft, stage, dy) = (&self.ft, &mut self.stage, &mut self.dy);

        for i in 0..n {
            stage[i] = x0[i] + A21 * k1[i];
        }
        sys.rhs(t + C2 * h, stage, dy, Side::Left);
        for i in 0..n {
            k2[i] = dy[i] + h * D2 * ft[i] + inv_h * C21 * k1[i];
        }
        lu.solve(k2);

        for i in 0..n {
            stage[i] = x0[i] + A31 * k1[i] + A32 * k2[i];
        }
        sys.rhs(t + C3 * h, stage, dy, Side::Left);
        for i in 0..n {
            k3[i] = dy[i] + h * D3 * ft[i] + inv_h * (C31 * k1[i] + C32 * k2[i]);
        }
        lu.solve(k3);

        for i in 0..n {
            stage[i] = x0[i] + A41 * k1[i] + A42 * k2[i] + A43 * k3[i];
        }
        sys.rhs(t + C4 * h, stage, dy, Side::Left);
        for i in 0..n {
            k4[i] = dy[i] + h * D4 * ft[i] + inv_h * (C41 * k1[i] + C42 * k2[i] + C43 * k3[i]);
        }
        lu.solve(k4);

        for i in 0..n {
            stage[i] = x0[i] + A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i];
        }
        sys.rhs(t + h, stage, dy, Side::Left);
        for i in 0..n {
            k5[i] = dy[i] + inv_h * (C51 * k1[i] + C52 * k2[i] + C53 * k3[i] + C54 * k4[i]);
        }
        lu.solve(k5);

        // The embedded (order 3) solution, then the last stage from it.
        for i in 0..n {
            stage[i] += k5[i];
        }
        sys.rhs(t + h, stage, dy, Side::Left);
        for i in 0..n {
            k6[i] = dy[i]
                + inv_h * (C61 * k1[i] + C62 * k2[i] + C63 * k3[i] + C64 * k4[i] + C65 * k5[i]);
        }
        lu.solve(k6);

        for i in 0..n {
            x1[i] = stage[i] + k6[i];
            self.err[i] = k6[i];
            self.x0[i] = x0[i];
            self.x1[i] = x1[i];
            self.r2[i] = H21 * k1[i] + H22 * k2[i] + H23 * k3[i] + H24 * k4[i] + H25 * k5[i];
            self.r3[i] = H31 * k1[i] + H32 * k2[i] + H33 * k3[i] + H34 * k4[i] + H35 * k5[i];
        }
        // The end derivative: the next step's start, and the signals at the end.
        sys.rhs(t + h, x1, &mut self.f1, Side::Left);
    }

    fn error(&self) -> &[f64] {
        &self.err
    }

    fn dense(&self, theta: f64, x: &mut [f64]) {
        let s = 1.0 - theta;
        for i in 0..x.len() {
            x[i] = s * self.x0[i] + theta * (self.x1[i] + s * (self.r2[i] + theta * self.r3[i]));
        }
    }

    fn accept(&mut self) {
        std::mem::swap(&mut self.f0, &mut self.f1);
        self.jac_valid = false;
    }
}

/// LU factorization with partial pivoting of the row-major `n × n` matrix `a`, in place (L
/// below the diagonal with a unit diagonal, U on and above it); `pivots[k]` is the row swapped
/// with row `k` at step `k`. False when a pivot is zero or not finite. Written here rather
/// than taken from nalgebra, whose `LU::new` consumes its matrix and allocates its
/// permutation on every call: this one runs once per step on buffers sized once.
fn lu_factor(a: &mut [f64], pivots: &mut [usize], n: usize) -> bool {
    for k in 0..n {
        let mut p = k;
        let mut best = a[k * n + k].abs();
        for r in k + 1..n {
            let v = a[r * n + k].abs();
            if v > best {
                best = v;
                p = r;
            }
        }
        if !(best > 0.0 && best.is_finite()) {
            return false;
        }
        pivots[k] = p;
        if p != k {
            for c in 0..n {
                a.swap(k * n + c, p * n + c);
            }
        }
        let pivot = a[k * n + k];
        for r in k + 1..n {
            let l = a[r * n + k] / pivot;
            a[r * n + k] = l;
            if l != 0.0 {
                for c in k + 1..n {
                    a[r * n + c] -= l * a[k * n + c];
                }
            }
        }
    }
    true
}

/// Solve `A x = b` in place with the factors of [`lu_factor`].
fn lu_solve(lu: &[f64], pivots: &[usize], n: usize, b: &mut [f64]) {
    for k in 0..n {
        b.swap(k, pivots[k]);
    }
    for r in 0..n {
        let mut v = b[r];
        for c in 0..r {
            v -= lu[r * n + c] * b[c];
        }
        b[r] = v;
    }
    for r in (0..n).rev() {
        let mut v = b[r];
        for c in r + 1..n {
            v -= lu[r * n + c] * b[c];
        }
        b[r] = v / lu[r * n + r];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_solves_a_system_that_needs_pivoting() {
        // [[0, 2, 1], [1, 1, 0], [3, 0, 1]] x = [5, 3, 6] has x = [1, 2, 1]... checked by hand:
        // 0 + 4 + 1 = 5, 1 + 2 = 3, 3 + 1 = 4 -> use b = [5, 3, 4].
        let mut a = vec![0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0];
        let mut piv = vec![0; 3];
        assert!(lu_factor(&mut a, &mut piv, 3));
        let mut b = vec![5.0, 3.0, 4.0];
        lu_solve(&a, &piv, 3, &mut b);
        for (got, want) in b.iter().zip([1.0, 2.0, 1.0]) {
            assert!((got - want).abs() < 1e-15, "{b:?}");
        }
    }

    #[test]
    fn lu_reports_a_singular_matrix() {
        let mut a = vec![1.0, 2.0, 2.0, 4.0];
        let mut piv = vec![0; 2];
        assert!(!lu_factor(&mut a, &mut piv, 2));
    }
}
