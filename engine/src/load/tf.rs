//! Polynomials and rational transfer functions in `s` (or in `z`: the variable is a parameter,
//! so the discrete blocks read `0.5/(z - 0.5)` with the same rules).
//!
//! Diagrams write transfer functions the way the paper does, e.g.
//! `tf: "(1 + b1*s + b2*s^2)/(1 + To*s)^2"` or `"Km*s*Niy(n, To, Td)/(1 + To*s)^(n-1)"`. This
//! module evaluates the same [`Expr`] tree as [`crate::load::expr`], but over rational functions:
//! every subexpression is a pair of polynomials (numerator, denominator).
//!
//! Rules inside a transfer function:
//! - `s` is the Laplace variable; a scope value named `s` is ignored here.
//! - numbers, scope names and `pi`, `e` are constants; `+ - * /` are exact rational arithmetic
//!   (denominators are multiplied, except that equal denominators are added over once);
//! - `^` needs a constant exponent; a base containing `s` needs an integer exponent (a negative
//!   one gives the reciprocal), limited to [`MAX_POWER`];
//! - scalar functions (`exp`, `sqrt`, ...) only of constant subexpressions;
//! - a polynomial-valued function the host registered
//!   ([`crate::Registry::register_polynomial`], e.g. the paper's `Niy(n, To, Td)`, N_iy of
//!   eq. (64), from the `blocksim-paper` crate) of constant arguments is that polynomial.
//!
//! The result is *normalised*: numerator and denominator are divided by the denominator's
//! highest coefficient, so the denominator is monic (a realisation can read the state-space
//! matrices off directly, and equal transfer functions compare equal). Exact-zero top
//! coefficients are trimmed (`(1+s)^2 - s^2` has degree 1); coefficients that are merely tiny
//! from rounding are kept. Common roots are **not** cancelled: a pole-zero pair written by the
//! user stays (it may be intended, e.g. to keep a state observable, and numerical cancellation
//! would need a tolerance nobody asked for). An improper result is an error.

use nalgebra::Complex;

use crate::load::expr::{self, BinOp, EvalFail, Expr, ExprError, Scope};
use crate::suggest::did_you_mean;

/// Largest integer exponent accepted on an expression containing `s` (degrees beyond this are
/// certainly a typo, and would be numerically meaningless anyway).
pub const MAX_POWER: u32 = 64;

/// Largest polynomial degree any intermediate result may reach (nested powers such as
/// `((1+s)^64)^64)^64` would otherwise take hours to expand).
pub const MAX_DEGREE: usize = 1024;

fn check_degree(r: Rat) -> Result<Rat, EvalFail> {
    let d = r.num.degree().max(r.den.degree());
    if d > MAX_DEGREE {
        return Err(EvalFail::new(
            format!("the expression expands to a polynomial of degree {d}, more than {MAX_DEGREE}"),
            None,
        ));
    }
    Ok(r)
}

/// A polynomial, coefficients in ascending powers: `c[0] + c[1] s + ...`.
///
/// An empty vector and all-zero vectors are the zero polynomial; operations return trimmed
/// polynomials with at least one coefficient (the zero polynomial is `[0.0]`).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Poly(pub Vec<f64>);

impl Poly {
    /// The zero polynomial `[0.0]`.
    pub fn zero() -> Poly {
        Poly(vec![0.0])
    }

    /// The constant polynomial `c`.
    pub fn constant(c: f64) -> Poly {
        Poly(vec![c])
    }

    /// The polynomial `s`.
    pub fn s() -> Poly {
        Poly(vec![0.0, 1.0])
    }

    /// Without exact-zero top coefficients, keeping at least one coefficient.
    pub fn trimmed(mut self) -> Poly {
        while self.0.len() > 1 && self.0.last() == Some(&0.0) {
            self.0.pop();
        }
        if self.0.is_empty() {
            self.0.push(0.0);
        }
        self
    }

    /// Whether every coefficient is exactly zero.
    pub fn is_zero(&self) -> bool {
        self.0.iter().all(|&c| c == 0.0)
    }

    /// The highest power with a non-zero coefficient; 0 for constants and the zero polynomial.
    pub fn degree(&self) -> usize {
        self.0.iter().rposition(|&c| c != 0.0).unwrap_or(0)
    }

    /// The coefficient of the highest non-zero power (0 for the zero polynomial).
    pub fn leading(&self) -> f64 {
        self.0.get(self.degree()).copied().unwrap_or(0.0)
    }

    /// `self + other`.
    pub fn add(&self, other: &Poly) -> Poly {
        let n = self.0.len().max(other.0.len());
        let get = |p: &Poly, i: usize| p.0.get(i).copied().unwrap_or(0.0);
        Poly((0..n).map(|i| get(self, i) + get(other, i)).collect()).trimmed()
    }

    /// `self - other`.
    pub fn sub(&self, other: &Poly) -> Poly {
        self.add(&other.scale(-1.0))
    }

    /// `k * self`.
    pub fn scale(&self, k: f64) -> Poly {
        Poly(self.0.iter().map(|c| c * k).collect()).trimmed()
    }

    /// `self * other` (full product, no truncation).
    pub fn mul(&self, other: &Poly) -> Poly {
        if self.0.is_empty() || other.0.is_empty() {
            return Poly::zero();
        }
        let mut c = vec![0.0; self.0.len() + other.0.len() - 1];
        for (i, a) in self.0.iter().enumerate() {
            for (j, b) in other.0.iter().enumerate() {
                c[i + j] += a * b;
            }
        }
        Poly(c).trimmed()
    }

    /// `self^n` by repeated multiplication, so `(1 + T s)^n` gets each binomial coefficient
    /// `C(n, k) T^k` exact to rounding (the sums involved have no cancellation).
    pub fn pow(&self, n: u32) -> Poly {
        let mut r = Poly::constant(1.0);
        for _ in 0..n {
            r = r.mul(self);
        }
        r
    }

    /// Value at a real `s` (Horner).
    pub fn eval(&self, s: f64) -> f64 {
        self.0.iter().rev().fold(0.0, |acc, &c| acc * s + c)
    }

    /// Value at a complex `s` (Horner).
    pub fn eval_complex(&self, s: Complex<f64>) -> Complex<f64> {
        self.0
            .iter()
            .rev()
            .fold(Complex::new(0.0, 0.0), |acc, &c| acc * s + c)
    }
}

/// A proper rational transfer function `num(s)/den(s)`, ascending coefficients, trimmed so
/// that the highest denominator coefficient is non-zero and `num.len() <= den.len()`.
///
/// Constructed by [`from_expr`], [`from_text`] or [`from_coefficients`], it is also normalised:
/// the denominator is monic (highest coefficient exactly 1), and `num` has at least one
/// coefficient (`[0.0]` for the zero transfer function).
#[derive(Clone, Debug, PartialEq)]
pub struct TransferFunction {
    /// Numerator, ascending powers of `s`.
    pub num: Poly,
    /// Denominator, ascending powers of `s`, monic.
    pub den: Poly,
}

impl TransferFunction {
    /// The frequency response / value at complex `s`.
    pub fn eval(&self, s: Complex<f64>) -> Complex<f64> {
        self.num.eval_complex(s) / self.den.eval_complex(s)
    }

    /// Number of states of a minimal-looking realisation: the denominator degree.
    pub fn order(&self) -> usize {
        self.den.degree()
    }

    /// Whether numerator and denominator have the same degree (direct feedthrough).
    pub fn is_biproper(&self) -> bool {
        !self.num.is_zero() && self.num.degree() == self.den.degree()
    }

    /// The direct feedthrough `D = lim_{s->inf} G(s)`: the ratio of the `s^order` coefficients
    /// (0 for a strictly proper function).
    pub fn feedthrough(&self) -> f64 {
        let n = self.den.degree();
        self.num.0.get(n).copied().unwrap_or(0.0) / self.den.leading()
    }

    /// `G(0)`, or `None` when the denominator vanishes at `s = 0` (a pole at the origin).
    pub fn dc_gain(&self) -> Option<f64> {
        let d0 = self.den.0.first().copied().unwrap_or(0.0);
        if d0 == 0.0 {
            None
        } else {
            Some(self.num.0.first().copied().unwrap_or(0.0) / d0)
        }
    }
}

/// A rational function during evaluation.
#[derive(Clone, Debug)]
struct Rat {
    num: Poly,
    den: Poly,
}

impl Rat {
    fn constant(c: f64) -> Rat {
        Rat {
            num: Poly::constant(c),
            den: Poly::constant(1.0),
        }
    }

    /// The value if this does not depend on `s`.
    fn as_constant(&self) -> Option<f64> {
        (self.num.degree() == 0 && self.den.degree() == 0).then(|| self.num.0[0] / self.den.0[0])
    }
}

fn contains_var(what: &str, var: &str) -> String {
    format!("{what} of an expression containing {var}")
}

/// `var` is the transfer function's variable (`s`, or `z` for a discrete one).
fn eval_rat(e: &Expr, scope: &Scope, var: &str, depth: usize) -> Result<Rat, EvalFail> {
    // Parsed trees are depth-limited; this guards hand-built ones.
    if depth > 1000 {
        return Err(EvalFail::new("expression nested too deeply", None));
    }
    let sub = |x: &Expr| eval_rat(x, scope, var, depth + 1);
    Ok(match e {
        Expr::Num(v) => Rat::constant(*v),
        Expr::Name(n) if n == var => Rat {
            num: Poly::s(),
            den: Poly::constant(1.0),
        },
        // The other transfer-function variable, most likely a slip between s and z.
        Expr::Name(n) if matches!(n.as_str(), "s" | "z") && scope.get(n).is_none() => {
            return Err(EvalFail::new(
                format!("'{n}' is not the variable here (this transfer function is in {var})"),
                Some(n),
            ));
        }
        Expr::Name(n) => match expr::constant(n).or_else(|| scope.get(n)) {
            Some(v) => Rat::constant(v),
            None => {
                let cands = scope.values.keys().map(String::as_str).chain([var]);
                return Err(EvalFail::new(
                    format!("unknown name '{n}'{}", did_you_mean(n, cands)),
                    Some(n),
                ));
            }
        },
        Expr::Neg(a) => {
            let r = sub(a)?;
            Rat {
                num: r.num.scale(-1.0),
                den: r.den,
            }
        }
        Expr::Binary(op, a, b) => {
            let (x, y) = (sub(a)?, sub(b)?);
            check_degree(match op {
                BinOp::Add | BinOp::Sub => {
                    let y_num = if *op == BinOp::Sub {
                        y.num.scale(-1.0)
                    } else {
                        y.num
                    };
                    if x.den == y.den {
                        // Same denominator (e.g. two terms over (1+To s)^2): do not square it.
                        Rat {
                            num: x.num.add(&y_num),
                            den: x.den,
                        }
                    } else {
                        Rat {
                            num: x.num.mul(&y.den).add(&y_num.mul(&x.den)),
                            den: x.den.mul(&y.den),
                        }
                    }
                }
                BinOp::Mul => Rat {
                    num: x.num.mul(&y.num),
                    den: x.den.mul(&y.den),
                },
                BinOp::Div => {
                    if y.num.is_zero() {
                        return Err(EvalFail::new(
                            "zero denominator: division by an expression that is identically zero",
                            None,
                        ));
                    }
                    Rat {
                        num: x.num.mul(&y.den),
                        den: x.den.mul(&y.num),
                    }
                }
                BinOp::Pow => power(x, y, var)?,
            })?
        }
        Expr::Call(name, args) => {
            let vals = args.iter().map(sub).collect::<Result<Vec<_>, _>>()?;
            let mut consts = Vec::with_capacity(vals.len());
            for v in &vals {
                match v.as_constant() {
                    Some(c) => consts.push(c),
                    None => {
                        return Err(EvalFail::new(
                            contains_var(&format!("{name}()"), var),
                            Some(name),
                        ))
                    }
                }
            }
            if let Some(r) = scope.functions().call_polynomial(name, &consts) {
                // Ascending coefficients (`PolynomialFunction::f`); the degree is checked as
                // any intermediate result's, the finiteness with the final coefficients.
                let coefficients = r.map_err(|m| EvalFail::new(m, Some(name)))?;
                check_degree(Rat {
                    num: Poly(coefficients).trimmed(),
                    den: Poly::constant(1.0),
                })?
            } else {
                match scope.functions().call(name, &consts) {
                    Some(r) => Rat::constant(r.map_err(|m| EvalFail::new(m, Some(name)))?),
                    None => {
                        return Err(EvalFail::new(
                            scope.functions().unknown_message(name),
                            Some(name),
                        ));
                    }
                }
            }
        }
    })
}

fn power(base: Rat, exp: Rat, var: &str) -> Result<Rat, EvalFail> {
    let Some(k) = exp.as_constant() else {
        return Err(EvalFail::new(
            format!("the exponent of '^' contains {var}: only constant exponents are allowed"),
            None,
        ));
    };
    if let Some(b) = base.as_constant() {
        return Ok(Rat::constant(b.powf(k)));
    }
    if !k.is_finite() || k.fract() != 0.0 {
        return Err(EvalFail::new(
            format!("non-integer exponent {k} of an expression containing {var} (only integers are allowed)"),
            None,
        ));
    }
    if k.abs() > f64::from(MAX_POWER) {
        return Err(EvalFail::new(
            format!("exponent {k} is too large for a transfer function (at most {MAX_POWER})"),
            None,
        ));
    }
    // |k| <= MAX_POWER and k is an integer, so the conversion is exact.
    let n = k.abs() as u32;
    let degree = base.num.degree().max(base.den.degree()) * n as usize;
    if degree > MAX_DEGREE {
        return Err(EvalFail::new(
            format!("the power expands to a polynomial of degree {degree}, more than {MAX_DEGREE}"),
            None,
        ));
    }
    let (num, den) = (base.num.pow(n), base.den.pow(n));
    Ok(if k < 0.0 {
        // The base is not constant, so its numerator is not the zero polynomial.
        Rat { num: den, den: num }
    } else {
        Rat { num, den }
    })
}

/// Evaluate a rational expression in `s` to (numerator, denominator), ascending, trimmed of
/// exact-zero top coefficients, not normalised and not checked for properness or finiteness.
/// Errors have no column (see [`from_text`]).
pub fn rational_from_expr(expr: &Expr, scope: &Scope) -> Result<(Poly, Poly), ExprError> {
    let r = eval_rat(expr, scope, "s", 0).map_err(|f| f.into_error(None))?;
    Ok((r.num, r.den))
}

/// Evaluate a rational expression in `s` against the scope and check it is proper.
///
/// Errors have no column, since there is no source text here; use [`from_text`] when you
/// have it.
pub fn from_expr(expr: &Expr, scope: &Scope) -> Result<TransferFunction, ExprError> {
    from_expr_in(expr, scope, "s")
}

/// [`from_expr`] with another variable: `var` is what the expression names its transfer
/// function's variable (`z` for a discrete transfer function). A scope value of that name is
/// ignored here, as `s` is in [`from_expr`].
pub fn from_expr_in(expr: &Expr, scope: &Scope, var: &str) -> Result<TransferFunction, ExprError> {
    let r = eval_rat(expr, scope, var, 0).map_err(|f| f.into_error(None))?;
    finish(r.num, r.den, var)
}

/// Parse and evaluate a transfer-function expression; errors carry a column where possible.
pub fn from_text(src: &str, scope: &Scope) -> Result<TransferFunction, ExprError> {
    from_text_in(src, scope, "s")
}

/// [`from_text`] in the variable `var` (see [`from_expr_in`]).
pub fn from_text_in(src: &str, scope: &Scope, var: &str) -> Result<TransferFunction, ExprError> {
    let e = expr::parse(src, scope.functions())?;
    let r = eval_rat(&e, scope, var, 0).map_err(|f| f.into_error(Some(src)))?;
    finish(r.num, r.den, var)
}

fn plain(message: String) -> ExprError {
    ExprError {
        message,
        column: None,
    }
}

fn check_finite(p: &Poly, which: &str, var: &str) -> Result<(), ExprError> {
    match p.0.iter().position(|c| !c.is_finite()) {
        Some(k) => Err(plain(format!(
            "the coefficient of {var}^{k} in the {which} is {} (not finite): check the parameters it uses",
            p.0[k]
        ))),
        None => Ok(()),
    }
}

/// Trim, check and normalise a rational function.
fn finish(num: Poly, den: Poly, var: &str) -> Result<TransferFunction, ExprError> {
    let (num, den) = (num.trimmed(), den.trimmed());
    check_finite(&num, "numerator", var)?;
    check_finite(&den, "denominator", var)?;
    if den.is_zero() {
        return Err(plain(
            "zero denominator: the denominator is identically zero".into(),
        ));
    }
    if !num.is_zero() && num.degree() > den.degree() {
        return Err(plain(format!(
            "improper transfer function: numerator degree {} > denominator degree {} \
             (a realisable block needs the numerator degree at most the denominator degree)",
            num.degree(),
            den.degree()
        )));
    }
    let lead = den.leading();
    let num = num.scale(1.0 / lead);
    let mut den = den.scale(1.0 / lead);
    // Make "monic" exact even where 1/lead * lead rounds.
    let d = den.degree();
    den.0[d] = 1.0;
    check_finite(&num, "numerator", var)?;
    check_finite(&den, "denominator", var)?;
    Ok(TransferFunction { num, den })
}

/// From MATLAB-style coefficient lists (highest power first), e.g. `num = [1, 2]`,
/// `den = [1, 3, 2]` for `(s + 2)/(s^2 + 3 s + 2)`.
///
/// Errors: an empty list; a non-finite coefficient; an all-zero denominator; a leading zero in
/// either list (except the single-coefficient numerator `[0]`, the zero transfer function);
/// an improper result. The result is normalised (monic denominator), as in [`from_expr`].
pub fn from_coefficients(num: &[f64], den: &[f64]) -> Result<TransferFunction, ExprError> {
    for (which, list) in [("num", num), ("den", den)] {
        if list.is_empty() {
            return Err(plain(format!(
                "{which} is empty: give at least one coefficient"
            )));
        }
        if let Some(i) = list.iter().position(|c| !c.is_finite()) {
            return Err(plain(format!("{which}[{i}] = {} is not finite", list[i])));
        }
    }
    if den.iter().all(|&c| c == 0.0) {
        return Err(plain(
            "zero denominator: every coefficient of den is 0".into(),
        ));
    }
    for (which, list) in [("num", num), ("den", den)] {
        if list.len() > 1 && list[0] == 0.0 {
            return Err(plain(format!(
                "leading coefficient of {which} is 0: drop it or give the intended highest \
                 coefficient (lists are highest power first, like MATLAB's tf)"
            )));
        }
    }
    let asc = |l: &[f64]| Poly(l.iter().rev().copied().collect());
    // Lists name no variable; "s" only words the (unreachable) non-finite message.
    finish(asc(num), asc(den), "s")
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn scope(pairs: &[(&str, f64)]) -> Scope {
        let mut scope = Scope::default();
        scope.values = pairs.iter().map(|(k, v)| (k.to_string(), *v)).collect();
        scope
    }

    fn tf(src: &str, sc: &Scope) -> TransferFunction {
        from_text(src, sc).unwrap_or_else(|e| panic!("{src}: {e}"))
    }

    fn tf_err(src: &str, sc: &Scope) -> ExprError {
        match from_text(src, sc) {
            Ok(t) => panic!("{src} gave {t:?}"),
            Err(e) => e,
        }
    }

    fn c(re: f64, im: f64) -> Complex<f64> {
        Complex::new(re, im)
    }

    #[test]
    fn poly_helpers() {
        let p = Poly(vec![1.0, 2.0]);
        assert_eq!(p.mul(&p).0, vec![1.0, 4.0, 4.0]);
        assert_eq!(p.add(&Poly(vec![0.0, -2.0])).0, vec![1.0]);
        assert_eq!(p.sub(&p), Poly::zero());
        assert_eq!(p.pow(0).0, vec![1.0]);
        assert_eq!(p.pow(3).0, vec![1.0, 6.0, 12.0, 8.0]);
        assert_eq!(Poly(vec![3.0, 0.0, 0.0]).degree(), 0);
        assert_eq!(Poly(vec![]).degree(), 0);
        assert!(Poly(vec![]).is_zero());
        assert_eq!(Poly(vec![1.0, 0.0, 5.0]).leading(), 5.0);
        assert_eq!(p.eval(2.0), 5.0);
        // 1 + 2s at s = i: 1 + 2i
        assert_eq!(p.eval_complex(c(0.0, 1.0)), c(1.0, 2.0));
    }

    #[test]
    fn paper_transfer_functions() {
        let sc = scope(&[
            ("To", 0.8),
            ("Td", 0.4),
            ("Km", 1.2),
            ("b1", 3.6),
            ("b2", 7.2),
        ]);
        // C_i of (11): (1 + b1 s + b2 s^2)/(1 + To s)^2, normalised by To^2.
        let ci = tf("(1 + b1*s + b2*s^2)/(1 + To*s)^2", &sc);
        let k = 1.0 / 0.64;
        let expect_num = [k, 3.6 * k, 7.2 * k];
        let expect_den = [k, 1.6 * k, 1.0];
        for i in 0..3 {
            assert!((ci.num.0[i] - expect_num[i]).abs() <= 1e-14 * expect_num[i].abs());
            assert!((ci.den.0[i] - expect_den[i]).abs() <= 1e-14 * expect_den[i].abs());
        }
        assert!(ci.is_biproper());
        assert_eq!(ci.dc_gain(), Some(1.0));
        // Q_i s^2/Km: biproper, DC gain 0.
        let q = tf("s^2/(Km*(1 + To*s)^2)", &sc);
        assert!(q.is_biproper());
        assert_eq!(q.dc_gain(), Some(0.0));
        // An integrator: no DC gain.
        assert_eq!(tf("Km/s", &sc).dc_gain(), None);
        // A scope value named s is ignored: s stays the Laplace variable.
        let with_s = scope(&[("s", 5.0)]);
        assert_eq!(tf("1/(1+s)", &with_s).den.0, vec![1.0, 1.0]);
        // Equal denominators are not multiplied.
        assert_eq!(tf("1/(1+s) + 2/(1+s)", &sc).den.0, vec![1.0, 1.0]);
        // Exact-zero top coefficients are trimmed: ((1+s)^2 - s^2)/(1+s) = (1 + 2s)/(1 + s).
        assert_eq!(tf("((1+s)^2 - s^2)/(1+s)", &sc).num.0, vec![1.0, 2.0]);
        // No cancellation of common roots.
        assert_eq!(tf("(1+s)/(1+s)", &sc).den.degree(), 1);
        // Constant subexpressions may use any function and real exponents.
        let g = tf("sqrt(4)*2^0.5/(1 + exp(0)*s)", &sc);
        assert!((g.num.0[0] - 2.0 * 2f64.sqrt()).abs() < 1e-15);
        // Negative integer exponents give the reciprocal.
        assert_eq!(tf("(1+s)^-2", &sc).den.0, vec![1.0, 2.0, 1.0]);
        // The zero transfer function.
        assert_eq!(tf("0*s/(1+s)", &sc).num.0, vec![0.0]);
    }

    /// A polynomial a host might register: `poly(c0, c1, ...)` is `c0 + c1 s + ...` (its
    /// arguments are the ascending coefficients), at most 5 of them.
    const POLY: expr::PolynomialFunction = expr::PolynomialFunction {
        name: "poly",
        arity: expr::Arity::AtLeast(1),
        args: "c0, c1, ...",
        doc: "c0 + c1 s + ...",
        f: |a| {
            if a.len() > 5 {
                return Err(format!("`poly`: at most 5 coefficients, got {}", a.len()));
            }
            Ok(a.to_vec())
        },
    };

    fn with_poly(pairs: &[(&str, f64)]) -> Scope {
        let mut functions = expr::Functions::default();
        functions.register_polynomial(POLY);
        let mut sc = Scope::with_functions(functions);
        sc.values = pairs.iter().map(|(k, v)| (k.to_string(), *v)).collect();
        sc
    }

    #[test]
    fn registered_polynomials_in_a_transfer_function() {
        let sc = with_poly(&[("a", 3.0)]);
        // (1 + 2 s)/(4 + 2 s^2), normalised by the leading 2: (0.5 + s)/(2 + s^2).
        let g = tf("poly(1, 2)/poly(4, 0, 2)", &sc);
        assert_eq!(g.num.0, vec![0.5, 1.0]);
        assert_eq!(g.den.0, vec![2.0, 0.0, 1.0]);
        // Combined with the rest of the algebra: a s poly(1, 1) / (1 + s)^2 = (3 s + 3 s^2)/(1 + s)^2.
        let g = tf("a*s*poly(1, 1)/(1 + s)^2", &sc);
        assert_eq!(g.num.0, vec![0.0, 3.0, 3.0]);
        assert_eq!(g.den.0, vec![1.0, 2.0, 1.0]);
        // Exact-zero top coefficients are dropped; all zeros is the zero polynomial.
        assert_eq!(tf("poly(2, 0, 0)/(1 + s)", &sc).num.0, vec![2.0]);
        assert_eq!(tf("poly(0)/(1 + s)", &sc).num.0, vec![0.0]);
        // The function's refusal, at its column.
        let e = tf_err("1/(1 + poly(1, 2, 3, 4, 5, 6))", &sc);
        assert_eq!(
            (e.message.as_str(), e.column),
            ("`poly`: at most 5 coefficients, got 6", Some(8))
        );
        // Its arguments are constants.
        let e = tf_err("poly(s, 1)/(1 + s)^2", &sc);
        assert_eq!(
            (e.message.as_str(), e.column),
            ("poly() of an expression containing s", Some(1))
        );
        // A non-finite coefficient names its power.
        let e = tf_err("poly(1, exp(1000))/(1 + s)^2", &sc);
        assert!(
            e.message
                .starts_with("the coefficient of s^1 in the numerator is inf (not finite)"),
            "{}",
            e.message
        );
        // Not a number outside a transfer function.
        let e = expr::eval_str("poly(1)", &sc).unwrap_err();
        assert_eq!(
            e.message,
            "poly() gives a polynomial in s: it is only allowed in a transfer function"
        );
        // Without the registration the engine does not know it.
        let e = tf_err("poly(1, 2)/(1 + s)^2", &scope(&[]));
        assert_eq!(
            (e.message.as_str(), e.column),
            ("unknown function 'poly'", Some(1))
        );
    }

    #[test]
    fn errors() {
        let sc = scope(&[("Km", 1.0), ("To", 0.8)]);
        let e = tf_err("exp(s)/(1+s)", &sc);
        assert_eq!(e.message, "exp() of an expression containing s");
        assert_eq!(e.column, Some(1));
        let e = tf_err("1/(1+s)^0.5", &sc);
        assert!(
            e.message.contains("non-integer exponent 0.5"),
            "{}",
            e.message
        );
        let e = tf_err("1/(1+s)^s", &sc);
        assert!(
            e.message.contains("exponent of '^' contains s"),
            "{}",
            e.message
        );
        let e = tf_err("s^2/(1+s)", &sc);
        assert!(
            e.message
                .contains("numerator degree 2 > denominator degree 1"),
            "{}",
            e.message
        );
        let e = tf_err("1/(s-s)", &sc);
        assert!(e.message.contains("zero denominator"), "{}", e.message);
        let e = tf_err("1/(1+s)^1000", &sc);
        assert!(e.message.contains("too large"), "{}", e.message);
        // Nested powers used to expand for hours.
        let e = tf_err("1/(((1+s)^64)^64)^64", &sc);
        assert!(e.message.contains("more than 1024"), "{}", e.message);
        let e = tf_err("1/((1+s)^40*(1+s)^40)^20", &sc);
        assert!(e.message.contains("more than 1024"), "{}", e.message);
        let e = tf_err("Kx/(1 + To*s)", &sc);
        assert_eq!(e.message, "unknown name 'Kx' (did you mean 'Km'?)");
        assert_eq!(e.column, Some(1));
        let e = tf_err("ln(0)/(1+s)", &sc);
        assert!(e.message.contains("not finite"), "{}", e.message);
        assert!(from_expr(&Expr::Num(1.0), &sc).is_ok());
    }

    #[test]
    fn the_variable_is_a_parameter() {
        // 0.5/(z - 0.5): monic denominator z - 0.5, numerator 0.5; `s` is then an unknown name.
        let sc = scope(&[("a", 0.5)]);
        let g = from_text_in("a/(z - a)", &sc, "z").unwrap();
        assert_eq!(g.num.0, vec![0.5]);
        assert_eq!(g.den.0, vec![-0.5, 1.0]);
        let e = from_text_in("1/(s - a)", &sc, "z").unwrap_err();
        assert_eq!(
            e.message,
            "'s' is not the variable here (this transfer function is in z)"
        );
        assert_eq!(e.column, Some(4));
        let e = from_text("1/(z - a)", &sc).unwrap_err();
        assert_eq!(
            e.message,
            "'z' is not the variable here (this transfer function is in s)"
        );
        let e = from_text_in("z^2/(z - a)", &sc, "z").unwrap_err();
        assert!(
            e.message
                .contains("numerator degree 2 > denominator degree 1"),
            "{}",
            e.message
        );
        let e = from_text_in("1/(z - a)^z", &sc, "z").unwrap_err();
        assert!(
            e.message.contains("exponent of '^' contains z"),
            "{}",
            e.message
        );
    }

    #[test]
    fn coefficients_matlab_order() {
        let g = from_coefficients(&[1.0, 2.0], &[2.0, 6.0, 4.0]).unwrap();
        assert_eq!(g.num.0, vec![1.0, 0.5]);
        assert_eq!(g.den.0, vec![2.0, 3.0, 1.0]);
        assert_eq!(
            from_coefficients(&[0.0], &[1.0, 1.0]).unwrap().num.0,
            vec![0.0]
        );
        let msg = |n: &[f64], d: &[f64]| from_coefficients(n, d).unwrap_err().message;
        assert!(msg(&[0.0, 1.0], &[1.0, 1.0]).starts_with("leading coefficient of num is 0"));
        assert!(msg(&[1.0], &[0.0, 1.0]).starts_with("leading coefficient of den is 0"));
        assert!(msg(&[1.0], &[0.0, 0.0]).contains("zero denominator"));
        assert!(msg(&[], &[1.0]).contains("num is empty"));
        assert!(msg(&[1.0], &[]).contains("den is empty"));
        assert!(msg(&[f64::NAN], &[1.0]).contains("not finite"));
        assert!(msg(&[1.0, 0.0, 0.0], &[1.0, 1.0])
            .contains("numerator degree 2 > denominator degree 1"));
    }

    fn binomial(n: u64, k: u64) -> f64 {
        (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
    }

    proptest! {
        #[test]
        fn binomial_expansion(t in 0.01..10.0f64, k in 0u32..=12) {
            let sc = scope(&[("T", t)]);
            let (num, den) = rational_from_expr(&expr::parse("(1+T*s)^k".replace('k', &k.to_string()).as_str(), sc.functions()).unwrap(), &sc).unwrap();
            prop_assert_eq!(den.0, vec![1.0]);
            prop_assert_eq!(num.0.len(), k as usize + 1);
            for (j, cj) in num.0.iter().enumerate() {
                // C(k, j) T^j; repeated multiplication adds positive terms only, so each
                // coefficient is within ~k roundings: 1e-13 relative is rounding only.
                let want = binomial(u64::from(k), j as u64) * t.powi(j as i32);
                prop_assert!((cj - want).abs() <= 1e-13 * want, "j = {}: {} vs {}", j, cj, want);
            }
        }

        #[test]
        fn random_rational_matches_direct_evaluation(
            k1 in -3.0..3.0f64, k2 in -3.0..3.0f64,
            zeros in proptest::collection::vec(0.1..2.0f64, 0..3),
            poles in proptest::collection::vec(0.1..2.0f64, 3..5),
            q in 0.1..2.0f64, m in 1u32..3,
            re in 0.5..2.0f64, im in -2.0..2.0f64,
        ) {
            // F(s) = K1 prod(z_i + s)/prod(p_j + s) + K2/(q + s)^m, with #zeros < #poles.
            let mut src = String::from("K1");
            for z in &zeros { src += &format!("*({z:?} + s)"); }
            src += "/(";
            let ps: Vec<String> = poles.iter().map(|p| format!("({p:?} + s)")).collect();
            src += &ps.join("*");
            src += &format!(") + K2/(q + s)^{m}");
            let sc = scope(&[("K1", k1), ("K2", k2), ("q", q)]);
            let g = tf(&src, &sc);
            let s = c(re, im);
            let a = zeros.iter().fold(c(k1, 0.0), |acc, z| acc * (s + z))
                / poles.iter().fold(c(1.0, 0.0), |acc, p| acc * (s + p));
            let b = c(k2, 0.0) / (s + q).powu(m);
            let want = a + b;
            let got = g.eval(s);
            // Re s >= 0.5 keeps s at least 0.5 from every root (all on the negative real axis),
            // so expanded-polynomial evaluation loses at most ~1e4 ulps; the bound is relative to
            // |a| + |b| because a + b may cancel.
            prop_assert!((got - want).norm() <= 1e-9 * (a.norm() + b.norm()), "{} at {}: {} vs {}", src, s, got, want);
        }
    }
}
