//! blocksim-paper: controller tuning by multiple real dominant poles (paper Sec. III eq. (27),
//! Sec. IV eqs. (32)–(42), Sec. V eq. (49)), as functions diagram expressions can call.
//!
//! Why a crate of its own: these rules belong to one paper, not to simulation, so the engine
//! does not carry them (it knows only the math functions and what a host registers with
//! `Registry::register_function`), and they are not blocks, so the block library does not
//! either. The `blocksim` crate's `registry()` calls [`register`], so every diagram, sweep, the
//! view and the Python package see them; a host with other design rules registers its own.
//!
//! Why these functions exist: the paper's diagrams use gains that it prints rounded to three
//! digits (`0.079`, `0.461`, `0.125`, `10.324`, `4.043`, `0.150`, `1/e`). Rather than typing
//! those in, the diagrams call the functions here (directly, or from diagram expressions once
//! [`register`] has added [`FUNCTIONS`] to the registry), which solve the multiple-pole
//! conditions numerically to full precision.
//!
//! # The common problem
//! All three designs are the same problem in normalised time `p = s T` (`T` the loop dead
//! time): the characteristic quasi-polynomial has the form
//!
//! `Q_n(p) = p^n e^p + c_{n-1} p^{n-1} + ... + c_1 p + c_0`
//!
//! (`n` = order of the integrating plant plus the controller's integrator) with `n` free
//! coefficients, and we want a real root `p_o` of multiplicity `n + 1`:
//! `Q_n = Q_n' = ... = Q_n^(n) = 0` at `p_o`. Write `d^j/dp^j (p^n e^p) = e^p D_j(p)`,
//! `D_j(p) = Σ_{i=0}^{min(j,n)} C(j,i) n!/(n-i)! p^(n-i)`. The polynomial part has degree
//! `n - 1`, so the `n`-th condition does not contain the `c_k`: it is the **scalar equation**
//! `D_n(p_o) = 0`, i.e. `Σ_k C(n,k) p^k / k! = L_n(-p) = 0` (Laguerre polynomial; all its roots
//! are real and negative). The dominant pole is the rightmost root, found by Newton from
//! `p = 0` (monotone convergence for a real-rooted polynomial started right of its roots).
//! The remaining conditions are triangular in the `c_k` and are back-substituted,
//! `j = n-1, ..., 0`: `c_j = -(e^p D_j(p) + Σ_{k>j} c_k k!/(k-j)! p^(k-j)) / j!`.
//!
//! - `n = 1`: IPDT + P (49): `p e^p + Ks Kp Td`: `p_o = -1`, `Kp Ks Td = 1/e`.
//! - `n = 2`: DIPDT + PD (27): `s^2 e^(Td s) + Km (Kp + Kd s)` times `Td^2`:
//!   `p_o = -2 + sqrt 2`, `Kp Km Td^2 = c_0 = e^p_o (10 sqrt 2 - 14) = 0.079122`,
//!   `Kd Km Td = c_1 = e^p_o (2 sqrt 2 - 2) = 0.461159` (paper: 0.079, 0.461; to four digits
//!   these are 0.0791 and 0.4612, as docs/paper.md says; an earlier reading had 0.0792).
//! - `n = 3`: DIPDT + ideal PID (33): `Ti s^3 e^(T s) + Kc Ks (1 + Ti s + Ti TD s^2)` times
//!   `T^2/Ti`: `c_0 = κ/τ_i`, `c_1 = κ`, `c_2 = κ τ_D` with `κ = Kc Ks T^2`, `τ_i = Ti/T`,
//!   `τ_D = TD/T`.
//!
//! Accuracy: the Newton iteration stops at a step below `1e-15 |p|`; results agree with an
//! independent Newton solve of the four original PID conditions to ~1e-12 (tests).

#![warn(missing_docs)]

use std::sync::OnceLock;

use blocksim_engine::{Arity, Function, Registry};

pub mod niy;

/// Errors of the tuning functions.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TuningError {
    /// A plant parameter outside the rule's domain (a gain of zero, a negative dead time).
    #[error("`{name}` = {value} is invalid: {reason}")]
    InvalidParameter {
        /// The parameter's name in the paper (`Ks`, `T`).
        name: &'static str,
        /// The value given.
        value: f64,
        /// What it must be.
        reason: &'static str,
    },
    /// Newton's iteration on the multiple-pole equation did not settle.
    #[error("the multiple-pole equation of order {order} did not converge")]
    NoConvergence {
        /// The order `n` of the quasi-polynomial.
        order: usize,
    },
}

/// Ratio `T1 / Te` of the PID series filter `Q = 1/(T1 s + 1)` (42) to its equivalent dead time
/// `Te`, **as printed** (`T1 = 0.271 Te`).
///
/// The paper gives no derivation; it refers to ref. 39 (Huba & Vrančič, "Delay equivalences in
/// tuning PID control for the double integrator plus dead-time", Mathematics 9, 2021) and ref. 51.
/// We tried the natural equivalence conditions and none reproduces 0.271: requiring the
/// filtered loop with delay `Td = T - Te` to keep the root `s_o` of the QRDP design gives
/// `T1/Te = (e^(Te s_o) - 1)/(Te s_o)` (-> 1 for small `Te`, 0.818 for `Td = 0`); matching
/// the delay-free quadruple-pole PID with filter `(s + α)^4`, `α = 1/(4 T1)`, to the QRDP
/// design with `T = Te` gives 0.601 (same pole), 0.645 (same `Ti`), 0.674 (same `TD`) or
/// 0.708 (same `Kc`). So the constant is used as printed.
pub const SERIES_FILTER_T1_PER_TE: f64 = 0.271;

/// A real root of multiplicity `n + 1` of `p^n e^p + Σ_{k<n} c_k p^k` (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct MultiplePole {
    /// The pole `p_o = s_o T` (normalised).
    pub p: f64,
    /// `c_0 ... c_{n-1}`.
    pub coeffs: Vec<f64>,
}

fn binom(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// `n! / (n - i)!`.
fn falling(n: usize, i: usize) -> f64 {
    (0..i).fold(1.0, |acc, k| acc * (n - k) as f64)
}

/// `D_j(p) = e^-p d^j/dp^j (p^n e^p)` and its derivative in `p`.
fn d_j(n: usize, j: usize, p: f64) -> (f64, f64) {
    let mut v = 0.0;
    let mut dv = 0.0;
    for i in 0..=j.min(n) {
        let c = binom(j, i) * falling(n, i);
        let e = n - i;
        v += c * p.powi(e as i32);
        if e > 0 {
            dv += c * e as f64 * p.powi(e as i32 - 1);
        }
    }
    (v, dv)
}

/// Solve the `(n+1)`-fold dominant real pole of `p^n e^p + Σ_{k<n} c_k p^k`, `1 <= n <= 8`.
pub fn multiple_dominant_pole(n: usize) -> Result<MultiplePole, TuningError> {
    if !(1..=8).contains(&n) {
        return Err(TuningError::InvalidParameter {
            name: "n",
            value: n as f64,
            reason: "the order must be in 1..=8",
        });
    }
    // Newton on D_n(p) = 0 from p = 0 (D_n(0) = n! > 0, all roots real negative).
    let mut p = 0.0_f64;
    let mut converged = false;
    for _ in 0..200 {
        let (v, dv) = d_j(n, n, p);
        if dv == 0.0 || !v.is_finite() {
            break;
        }
        let step = v / dv;
        p -= step;
        if step.abs() <= 1e-15 * p.abs().max(1e-300) {
            converged = true;
            break;
        }
    }
    if !converged || !p.is_finite() || p >= 0.0 {
        return Err(TuningError::NoConvergence { order: n });
    }
    let ep = p.exp();
    let mut c = vec![0.0; n];
    for j in (0..n).rev() {
        let mut s = ep * d_j(n, j, p).0;
        for (k, ck) in c.iter().enumerate().skip(j + 1) {
            s += ck * falling(k, j) * p.powi((k - j) as i32);
        }
        c[j] = -s / falling(j, j);
    }
    Ok(MultiplePole { p, coeffs: c })
}

/// Normalised QRDP PID tuning (35): `κ = Kc Ks T^2`, `τ_i = Ti/T`, `τ_D = TD/T`, and the
/// quadruple pole `s_o T`. Computed: κ = 0.124785, τ_i = 10.32317, τ_D = 4.043285,
/// s_o T = -0.4157746 (`s_o T` is the rightmost root of `p^3 + 9 p^2 + 18 p + 6`). The paper
/// prints 0.125, 10.324, 4.043, -0.416; its τ_i is one unit high in the last digit (10.323).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Qrdp {
    /// `κ = Kc Ks T^2`.
    pub kappa: f64,
    /// `τ_i = Ti/T`.
    pub tau_i: f64,
    /// `τ_D = TD/T`.
    pub tau_d: f64,
    /// The quadruple pole `s_o T`.
    pub so_t: f64,
}

impl Qrdp {
    /// Prefilter (37)–(39), cancelling one closed-loop pole: `b_1 = -1/(τ_i s_o T)` (0.2330;
    /// printed 0.233), `c_1 = 0`.
    pub fn prefilter_1(&self) -> Prefilter {
        Prefilter {
            b: -1.0 / (self.tau_i * self.so_t),
            c: 0.0,
        }
    }

    /// Prefilter (40)–(41): numerator `c Ti TD s^2 + b Ti s + 1 ∝ (s - s_o)^2`, i.e.
    /// `b_2 = -2/(Ti s_o) = -2/(τ_i s_o T)` (0.4660; printed 0.466) and
    /// `c_2 = 1/(Ti TD s_o^2) = 1/(τ_i τ_D (s_o T)^2)` = **0.1386**. The paper prints 0.150,
    /// which is not consistent with its own (41) and (35) (`1/(10.324·4.043·0.416^2) = 0.1384`);
    /// it is what `|s_o T| = 0.4` would give (0.1497). We use the value from (41): 0.1386.
    pub fn prefilter_2(&self) -> Prefilter {
        Prefilter {
            b: -2.0 / (self.tau_i * self.so_t),
            c: 1.0 / (self.tau_i * self.tau_d * self.so_t * self.so_t),
        }
    }

    /// The three prefilters of Sec. IV: (38) `b = c = 0`, (39), (41).
    pub fn prefilters(&self) -> [Prefilter; 3] {
        [
            Prefilter { b: 0.0, c: 0.0 },
            self.prefilter_1(),
            self.prefilter_2(),
        ]
    }

    /// The PID of (32) for a loop `Ks e^(-T s)/s^2` (`T` = total loop delay incl. `Te`).
    pub fn scale(&self, ks: f64, t: f64) -> Result<PidTuning, TuningError> {
        check_gain_delay("Ks", ks, t)?;
        Ok(PidTuning {
            kc: self.kappa / (ks * t * t),
            ti: self.tau_i * t,
            td: self.tau_d * t,
            so: self.so_t / t,
        })
    }
}

/// Setpoint weights of the prefilter (37) `Fp = (c Ti TD s^2 + b Ti s + 1)/(Ti TD s^2 + Ti s + 1)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prefilter {
    /// The proportional setpoint weight `b`.
    pub b: f64,
    /// The derivative setpoint weight `c`.
    pub c: f64,
}

impl Prefilter {
    /// `(num, den)` of (37), ascending powers of `s`: `[1, b Ti, c Ti TD]`, `[1, Ti, Ti TD]`.
    pub fn coefficients(&self, ti: f64, td: f64) -> ([f64; 3], [f64; 3]) {
        ([1.0, self.b * ti, self.c * ti * td], [1.0, ti, ti * td])
    }
}

/// Dimensional PID parameters of (32): `C = Kc (1 + 1/(s Ti) + s TD)`, closed-loop pole `so`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidTuning {
    /// The gain `Kc`.
    pub kc: f64,
    /// The integral time `Ti`.
    pub ti: f64,
    /// The derivative time `TD`.
    pub td: f64,
    /// The closed loop's quadruple pole `s_o` (1/time).
    pub so: f64,
}

fn check_gain_delay(gain_name: &'static str, k: f64, t: f64) -> Result<(), TuningError> {
    if !k.is_finite() || k == 0.0 {
        return Err(TuningError::InvalidParameter {
            name: gain_name,
            value: k,
            reason: "the plant gain must be finite and non-zero",
        });
    }
    if !(t.is_finite() && t > 0.0) {
        return Err(TuningError::InvalidParameter {
            name: "T",
            value: t,
            reason: "the dead time must be finite and positive",
        });
    }
    Ok(())
}

/// The normalised QRDP PID tuning (33)–(35), solved once and cached.
pub fn qrdp() -> Result<Qrdp, TuningError> {
    static CACHE: OnceLock<Result<Qrdp, TuningError>> = OnceLock::new();
    CACHE
        .get_or_init(|| {
            let m = multiple_dominant_pole(3)?;
            let (c0, c1, c2) = (m.coeffs[0], m.coeffs[1], m.coeffs[2]);
            Ok(Qrdp {
                kappa: c1,
                tau_i: c1 / c0,
                tau_d: c2 / c1,
                so_t: m.p,
            })
        })
        .clone()
}

/// QRDP PID (32)–(35) for the loop `Ks e^(-T s)/s^2`: `Kc = κ/(Ks T^2)`, `Ti = τ_i T`,
/// `TD = τ_D T`, `s_o = (s_o T)/T`. `T` is the total loop delay `Td + Te` (Sec. IV uses
/// `Te = 0.4`). Errors for `Ks` zero/non-finite or `T <= 0`.
pub fn qrdp_pid(ks: f64, t: f64) -> Result<PidTuning, TuningError> {
    qrdp()?.scale(ks, t)
}

/// Residuals `[P, P', P'', P''']` of the normalised PID quasi-polynomial
/// `P(p) = τ_i p^3 e^p + κ (1 + τ_i p + τ_i τ_D p^2)` at `p = s_o T` — all zero for the QRDP.
pub fn qrdp_residuals(q: &Qrdp) -> [f64; 4] {
    let (k, ti, td, p) = (q.kappa, q.tau_i, q.tau_d, q.so_t);
    let e = p.exp();
    [
        ti * p.powi(3) * e + k * (1.0 + ti * p + ti * td * p * p),
        ti * e * (p.powi(3) + 3.0 * p * p) + k * (ti + 2.0 * ti * td * p),
        ti * e * (p.powi(3) + 6.0 * p * p + 6.0 * p) + 2.0 * k * ti * td,
        ti * e * (p.powi(3) + 9.0 * p * p + 18.0 * p + 6.0),
    ]
}

/// Stabilising PD (27) for the DIPDT model `Km e^(-Td s)/s^2`: triple real dominant pole of
/// `s^2 e^(Td s) + Km (Kp + Kd s)`. Returns `(Kp, Kd, s_o)` with
/// `Kp Km Td^2 = e^(sqrt 2 - 2) (10 sqrt 2 - 14) = 0.079122`,
/// `Kd Km Td = e^(sqrt 2 - 2) (2 sqrt 2 - 2) = 0.461159`, `s_o Td = -2 + sqrt 2`
/// (paper: 0.079, 0.461).
pub fn dipdt_pd_triple_pole(km: f64, td: f64) -> Result<(f64, f64, f64), TuningError> {
    check_gain_delay("Km", km, td)?;
    let m = multiple_dominant_pole(2)?;
    Ok((
        m.coeffs[0] / (km * td * td),
        m.coeffs[1] / (km * td),
        m.p / td,
    ))
}

/// P controller for the IPDT model `Ks e^(-Td s)/s` with a double real dominant pole (49):
/// `s e^(Td s) + Ks Kp` has a double root at `s_o = -1/Td` for `Kp = 1/(e Ks Td)`. Returns
/// `(Kp, s_o)`.
pub fn ipdt_p_double_pole(ks: f64, td: f64) -> Result<(f64, f64), TuningError> {
    check_gain_delay("Ks", ks, td)?;
    let m = multiple_dominant_pole(1)?;
    Ok((m.coeffs[0] / (ks * td), m.p / td))
}

fn tuned(name: &str, value: Result<f64, TuningError>) -> Result<f64, String> {
    value.map_err(|e| format!("`{name}`: {e}"))
}

/// The tuning rules as functions of diagram expressions, in the order `blocksim blocks` lists
/// them; [`register`] adds them to a registry. Their arguments are the plant's gain and dead
/// time (the loop's `T`, the filter's `Te`); the prefilter weights take none.
pub static FUNCTIONS: &[Function] = &[
    Function {
        name: "qrdp_kc",
        arity: Arity::Exactly(2),
        args: "Ks, T",
        doc: "QRDP PID gain κ/(Ks T^2), eq. (35)",
        f: |a| tuned("qrdp_kc", qrdp_pid(a[0], a[1]).map(|t| t.kc)),
    },
    Function {
        name: "qrdp_ti",
        arity: Arity::Exactly(1),
        args: "T",
        doc: "QRDP PID integral time τ_i T, eq. (35)",
        f: |a| tuned("qrdp_ti", qrdp_pid(1.0, a[0]).map(|t| t.ti)),
    },
    Function {
        name: "qrdp_td",
        arity: Arity::Exactly(1),
        args: "T",
        doc: "QRDP PID derivative time τ_D T, eq. (35)",
        f: |a| tuned("qrdp_td", qrdp_pid(1.0, a[0]).map(|t| t.td)),
    },
    Function {
        name: "qrdp_so",
        arity: Arity::Exactly(1),
        args: "T",
        doc: "the QRDP loop's quadruple pole s_o = (s_o T)/T, eq. (34)",
        f: |a| tuned("qrdp_so", qrdp_pid(1.0, a[0]).map(|t| t.so)),
    },
    Function {
        name: "qrdp_b1",
        arity: Arity::Exactly(0),
        args: "",
        doc: "setpoint weight b of prefilter 1, eq. (39) (dimensionless)",
        f: |_| tuned("qrdp_b1", qrdp().map(|q| q.prefilter_1().b)),
    },
    Function {
        name: "qrdp_b2",
        arity: Arity::Exactly(0),
        args: "",
        doc: "setpoint weight b of prefilter 2, eq. (41) (dimensionless)",
        f: |_| tuned("qrdp_b2", qrdp().map(|q| q.prefilter_2().b)),
    },
    Function {
        name: "qrdp_c2",
        arity: Arity::Exactly(0),
        args: "",
        doc: "derivative weight c of prefilter 2, eq. (41) (dimensionless)",
        f: |_| tuned("qrdp_c2", qrdp().map(|q| q.prefilter_2().c)),
    },
    Function {
        name: "qrdp_t1",
        arity: Arity::Exactly(1),
        args: "Te",
        doc: "series filter time constant T1 = 0.271 Te, eq. (42)",
        f: |a| {
            let te = a[0];
            if te.is_finite() && te >= 0.0 {
                Ok(SERIES_FILTER_T1_PER_TE * te)
            } else {
                Err(format!("`qrdp_t1`: Te = {te} must be finite and >= 0"))
            }
        },
    },
    Function {
        name: "pd3_kp",
        arity: Arity::Exactly(2),
        args: "Km, Td",
        doc: "triple-pole PD stabiliser's Kp, eq. (27)",
        f: |a| tuned("pd3_kp", dipdt_pd_triple_pole(a[0], a[1]).map(|r| r.0)),
    },
    Function {
        name: "pd3_kd",
        arity: Arity::Exactly(2),
        args: "Km, Td",
        doc: "triple-pole PD stabiliser's Kd, eq. (27)",
        f: |a| tuned("pd3_kd", dipdt_pd_triple_pole(a[0], a[1]).map(|r| r.1)),
    },
    Function {
        name: "pd3_so",
        arity: Arity::Exactly(1),
        args: "Td",
        doc: "the PD loop's triple pole (-2 + sqrt 2)/Td, eq. (27)",
        f: |a| tuned("pd3_so", dipdt_pd_triple_pole(1.0, a[0]).map(|r| r.2)),
    },
    Function {
        name: "p2_kp",
        arity: Arity::Exactly(2),
        args: "Ks, Td",
        doc: "IPDT double-pole P gain 1/(e Ks Td), eq. (49)",
        f: |a| tuned("p2_kp", ipdt_p_double_pole(a[0], a[1]).map(|r| r.0)),
    },
];

/// Register the tuning rules ([`FUNCTIONS`]) as functions of diagram expressions, and
/// [`niy::NIY`] (`Niy(n, To, Td)`, the polynomial N_iy of eq. (64)) as a polynomial-valued
/// function of transfer functions.
pub fn register(registry: &mut Registry) {
    for function in FUNCTIONS {
        registry.register_function(*function);
    }
    registry.register_polynomial(niy::NIY);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, digits_after_point: i32) -> bool {
        (a - b).abs() <= 0.5 * 10f64.powi(-digits_after_point) + 1e-15
    }

    /// Independent check: plain Newton on the four original conditions in the unknowns
    /// (κ, τ_i, τ_D, s_o T), numerical Jacobian, from a rough start.
    fn newton_qrdp(mut x: [f64; 4]) -> Qrdp {
        let res = |x: &[f64; 4]| {
            qrdp_residuals(&Qrdp {
                kappa: x[0],
                tau_i: x[1],
                tau_d: x[2],
                so_t: x[3],
            })
        };
        for _ in 0..100 {
            let f = res(&x);
            let mut jac = nalgebra::Matrix4::<f64>::zeros();
            for (j, &xj) in x.iter().enumerate() {
                let mut xh = x;
                let h = 1e-7 * xj.abs().max(1e-3);
                xh[j] += h;
                let fh = res(&xh);
                for (i, (a, b)) in fh.iter().zip(f.iter()).enumerate() {
                    jac[(i, j)] = (a - b) / h;
                }
            }
            let rhs = nalgebra::Vector4::new(-f[0], -f[1], -f[2], -f[3]);
            let dx = jac.lu().solve(&rhs).expect("regular Jacobian");
            for (xi, di) in x.iter_mut().zip(dx.iter()) {
                *xi += di;
            }
            if dx.norm() < 1e-14 {
                break;
            }
        }
        Qrdp {
            kappa: x[0],
            tau_i: x[1],
            tau_d: x[2],
            so_t: x[3],
        }
    }

    #[test]
    fn qrdp_matches_notes_and_paper() {
        let q = qrdp().unwrap();
        // docs/paper.md, to the digits given there.
        assert!(close(q.kappa, 0.12479, 5), "{q:?}");
        assert!(close(q.tau_i, 10.3232, 4), "{q:?}");
        assert!(close(q.tau_d, 4.0433, 4), "{q:?}");
        assert!(close(q.so_t, -0.41577, 5), "{q:?}");
        // Paper (34)-(35), printed with three decimals: all agree to within one unit of the
        // last digit; τ_i = 10.32317 rounds to 10.323 (the paper prints 10.324).
        assert!(close(q.kappa, 0.125, 3) && close(q.tau_d, 4.043, 3) && close(q.so_t, -0.416, 3));
        assert!((q.tau_i - 10.324).abs() < 1e-3 && close(q.tau_i, 10.323, 3));
        for r in qrdp_residuals(&q) {
            assert!(r.abs() < 1e-12, "{r}");
        }
        let n = newton_qrdp([0.1, 8.0, 3.0, -0.5]);
        assert!((n.kappa - q.kappa).abs() < 1e-10, "{n:?}");
        assert!((n.tau_i - q.tau_i).abs() < 1e-8);
        assert!((n.tau_d - q.tau_d).abs() < 1e-9);
        assert!((n.so_t - q.so_t).abs() < 1e-10);
    }

    #[test]
    fn prefilter_weights() {
        let q = qrdp().unwrap();
        let [f0, f1, f2] = q.prefilters();
        assert_eq!((f0.b, f0.c), (0.0, 0.0));
        assert!(close(f1.b, 0.233, 3) && f1.c == 0.0);
        assert!(close(f2.b, 0.466, 3));
        assert!(close(f2.c, 0.1386, 4), "{f2:?}"); // paper prints 0.150, see prefilter_2
                                                   // (40): the numerator of (37) with (41) is ∝ (s - s_o)^2, for any T.
        let p = qrdp_pid(2.0, 0.8).unwrap();
        let (num, _) = f2.coefficients(p.ti, p.td);
        let at = |s: f64| num[0] + num[1] * s + num[2] * s * s;
        let ds = |s: f64| num[1] + 2.0 * num[2] * s;
        assert!(at(p.so).abs() < 1e-12 && ds(p.so).abs() < 1e-12);
        // (39): b_1 cancels one pole: the numerator 1 + b Ti s vanishes at s_o.
        let (num1, _) = f1.coefficients(p.ti, p.td);
        assert!((num1[0] + num1[1] * p.so).abs() < 1e-12);
    }

    #[test]
    fn scaled_pid() {
        let p = qrdp_pid(1.0, 0.8).unwrap();
        let q = qrdp().unwrap();
        assert!((p.kc - q.kappa / 0.64).abs() < 1e-14);
        assert!((p.ti - q.tau_i * 0.8).abs() < 1e-13);
        assert!((p.td - q.tau_d * 0.8).abs() < 1e-13);
        assert!((p.so - q.so_t / 0.8).abs() < 1e-14);
        assert!(qrdp_pid(0.0, 1.0).is_err());
        assert!(qrdp_pid(1.0, 0.0).is_err());
        assert!(qrdp_pid(f64::NAN, 1.0).is_err());
        assert!(qrdp_pid(1.0, f64::INFINITY).is_err());
    }

    #[test]
    fn stabiliser_triple_pole() {
        // Closed form (p = sqrt 2 - 2): Kd Km Td = -e^p (p^2 + 2p) = e^p (2 sqrt 2 - 2),
        // Kp Km Td^2 = e^p p^2 (p + 1) = e^p (10 sqrt 2 - 14): 0.461159 and 0.079122.
        // Four digits give 0.0791 (docs/paper.md), not the 0.0792 of an earlier reading.
        let (kp, kd, so) = dipdt_pd_triple_pole(1.0, 1.0).unwrap();
        let r2 = 2f64.sqrt();
        let ep = (r2 - 2.0).exp();
        assert!((kd - ep * (2.0 * r2 - 2.0)).abs() < 1e-14, "{kd}");
        assert!((kp - ep * (10.0 * r2 - 14.0)).abs() < 1e-14, "{kp}");
        assert!(close(kp, 0.0791, 4) && close(kd, 0.4612, 4), "{kp} {kd}");
        assert!(close(kp, 0.079, 3) && close(kd, 0.461, 3));
        assert!((so - (-2.0 + 2f64.sqrt())).abs() < 1e-14);
        // Scaling and the triple-root conditions of s^2 e^(Td s) + Km (Kp + Kd s).
        let (km, td) = (1.2, 0.4);
        let (kp, kd, s) = dipdt_pd_triple_pole(km, td).unwrap();
        let e = (td * s).exp();
        let f0 = s * s * e + km * (kp + kd * s);
        let f1 = e * (2.0 * s + td * s * s) + km * kd;
        let f2 = e * (2.0 + 4.0 * td * s + td * td * s * s);
        assert!(f0.abs() < 1e-12 && f1.abs() < 1e-12 && f2.abs() < 1e-12);
        assert!(dipdt_pd_triple_pole(1.0, -1.0).is_err());
    }

    #[test]
    fn ipdt_double_pole_is_one_over_e() {
        let (kp, so) = ipdt_p_double_pole(1.0, 1.0).unwrap();
        assert!((kp - (-1.0f64).exp()).abs() < 1e-15);
        assert!((so + 1.0).abs() < 1e-15);
        let (kp, _) = ipdt_p_double_pole(0.01, 0.3).unwrap();
        assert!((kp - 1.0 / (std::f64::consts::E * 0.01 * 0.3)).abs() < 1e-10);
    }

    #[test]
    fn general_order_conditions_hold() {
        for n in 1..=6 {
            let m = multiple_dominant_pole(n).unwrap();
            // All derivatives 0..=n of p^n e^p + Σ c_k p^k vanish at p.
            for j in 0..=n {
                let mut v = m.p.exp() * d_j(n, j, m.p).0;
                for (k, ck) in m.coeffs.iter().enumerate().skip(j) {
                    v += ck * falling(k, j) * m.p.powi((k - j) as i32);
                }
                assert!(v.abs() < 1e-12, "n={n} j={j} {v}");
            }
        }
        assert!(multiple_dominant_pole(0).is_err());
        assert!(multiple_dominant_pole(99).is_err());
    }

    /// Call a tuning rule as an expression does: through a registry (arity checked first).
    fn call(name: &str, args: &[f64]) -> Option<Result<f64, String>> {
        let mut registry = Registry::new();
        register(&mut registry);
        registry.functions().call(name, args)
    }

    #[test]
    fn registered_functions() {
        let q = qrdp().unwrap();
        let v = |n: &str, a: &[f64]| call(n, a).unwrap().unwrap();
        assert!((v("qrdp_kc", &[1.0, 0.8]) - q.kappa / 0.64).abs() < 1e-14);
        assert!((v("qrdp_ti", &[0.8]) - q.tau_i * 0.8).abs() < 1e-13);
        assert!((v("qrdp_td", &[0.8]) - q.tau_d * 0.8).abs() < 1e-13);
        assert!((v("qrdp_so", &[0.8]) - q.so_t / 0.8).abs() < 1e-14);
        assert!(close(v("qrdp_b1", &[]), 0.233, 3));
        assert!(close(v("qrdp_b2", &[]), 0.466, 3));
        assert!(close(v("qrdp_c2", &[]), 0.1386, 4));
        assert!((v("qrdp_t1", &[0.4]) - 0.1084).abs() < 1e-14);
        assert!(close(v("pd3_kp", &[1.0, 1.0]), 0.0791, 4));
        assert!(close(v("pd3_kd", &[1.0, 1.0]), 0.4612, 4));
        assert!((v("pd3_so", &[1.0]) - (2f64.sqrt() - 2.0)).abs() < 1e-14);
        assert!((v("p2_kp", &[1.0, 1.0]) - (-1.0f64).exp()).abs() < 1e-15);
        // The built-in math functions stay the engine's.
        assert_eq!(call("sin", &[0.0]), Some(Ok(0.0)));
        assert_eq!(call("nope", &[]), None);
        assert_eq!(
            call("qrdp_kc", &[1.0]),
            Some(Err(
                "wrong number of arguments to 'qrdp_kc': expected 2, got 1".to_string()
            ))
        );
        let e = call("qrdp_kc", &[0.0, 1.0]).unwrap().unwrap_err();
        assert!(e.starts_with("`qrdp_kc`: `Ks` = 0 is invalid"), "{e}");
        assert!(call("qrdp_t1", &[f64::NAN]).unwrap().is_err());
        for f in FUNCTIONS {
            assert!(
                !f.doc.is_empty()
                    && f.args.split(", ").filter(|a| !a.is_empty()).count()
                        == match f.arity {
                            Arity::Exactly(k) => k,
                            _ => usize::MAX,
                        },
                "{}",
                f.name
            );
        }
    }
}
