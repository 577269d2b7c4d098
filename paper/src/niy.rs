//! `Niy(n, To, Td)`: the numerator polynomial N_iy of the paper's eq. (64), and the dead-time
//! identities of eqs. (25)-(26), from truncated power series.
//!
//! The disturbance filters of the paper are tuned so that numerators such as
//! `(1 + To s)^4 - (1 + b1 s + b2 s^2) e^(-Td s)` vanish to a given order at `s = 0`, and the
//! reference-model numerator N_iy of eq. (64) is defined by the Taylor coefficients of
//! `e^(-Td s) [(1 + To s)^n - (1 + b s) e^(-Td s)]`. The paper prints these only for n <= 5 (with
//! typos, see `docs/paper.md`); computing them from series (the engine's
//! [`blocksim_engine::load::series`]) works for any n and is exact to rounding, since only sums
//! and products of a few terms are involved.
//!
//! [`NIY`] is the polynomial-valued function diagrams call in a transfer function
//! (`tf: "Km*s*Niy(n, To, Td)/(1 + To*s)^(n-1)"`, `diagrams/lib/ipdt_disturbance_ff.yaml`);
//! [`crate::register`] adds it to a registry.

use blocksim_engine::load::series::{exp_series, Series};
use blocksim_engine::{Arity, PolynomialFunction};

/// Largest observer order accepted by `Niy(n, ...)`: orders beyond it are certainly a typo,
/// and the polynomial's coefficients would be numerically meaningless anyway.
pub const MAX_NIY_ORDER: usize = 64;

/// `Niy(n, To, Td)` for transfer functions: the coefficients of [`niy_coefficients`], ascending
/// powers of `s` as [`PolynomialFunction::f`] wants, `n` an integer from 2 to
/// [`MAX_NIY_ORDER`].
pub const NIY: PolynomialFunction = PolynomialFunction {
    name: "Niy",
    arity: Arity::Exactly(3),
    args: "n, To, Td",
    doc: "the numerator polynomial N_iy of eq. (64), degree n - 2, for the observer order n",
    f: niy,
};

/// `Niy(n, To, Td)`'s coefficients, validating `n`.
fn niy(args: &[f64]) -> Result<Vec<f64>, String> {
    let (n, to, td) = match args {
        [n, to, td] => (*n, *to, *td),
        _ => {
            return Err(format!(
                "wrong number of arguments to 'Niy': expected 3, got {}",
                args.len()
            ))
        }
    };
    if !(n.is_finite() && n.fract() == 0.0 && n >= 2.0) {
        return Err(format!(
            "Niy(n, To, Td) needs an integer observer order n >= 2, got n = {n}"
        ));
    }
    if n > MAX_NIY_ORDER as f64 {
        return Err(format!(
            "Niy(n, To, Td): n = {n} is too large (at most {MAX_NIY_ORDER})"
        ));
    }
    // n is an integer in 2..=MAX_NIY_ORDER, so the conversion is exact.
    niy_coefficients(n as usize, to, td)
}

/// The full series `e^(-Td s) [(1 + To s)^n - (1 + b s) e^(-Td s)]` up to `s^n`, with
/// `b = n To + Td` (63). Its `s^0` and `s^1` coefficients are zero up to rounding.
pub fn niy_series(n: usize, to: f64, td: f64) -> Result<Series, String> {
    if n < 2 {
        return Err(format!("Niy needs an observer order n >= 2, got n = {n}"));
    }
    let b = n as f64 * to + td;
    let delay = exp_series(-td, n);
    let lag = Series::new(&[1.0, to], n).pow(n);
    let ff = Series::new(&[1.0, b], n).mul(&delay);
    Ok(delay.mul(&lag.sub(&ff)))
}

/// The coefficients `[c2, c3, ..., cn]` of N_iy (64): `N_iy(s) = c2 + c3 s + ... + cn s^(n-2)`,
/// where `e^(-Td s) [(1 + To s)^n - (1 + b s) e^(-Td s)] = c2 s^2 + c3 s^3 + ...`,
/// `b = n To + Td`. Errors (no panic) for `n < 2`.
pub fn niy_coefficients(n: usize, to: f64, td: f64) -> Result<Vec<f64>, String> {
    Ok(niy_series(n, to, td)?.coeffs[2..].to_vec())
}

/// Coefficients of `s^0 ..= s^3` of `(1 + To s)^4 - (1 + b1 s + b2 s^2) e^(-Td s)` with
/// `b1 = 4 To + Td`, `b2 = 6 To^2 + 4 To Td + Td^2/2` (26). The first three are zero (the triple
/// zero at `s = 0` that makes `F_iy(0) = 0`); the last divided by `To^3` is `alpha0` of (25).
pub fn dipdt_series_check(to: f64, td: f64) -> [f64; 4] {
    let b1 = 4.0 * to + td;
    let b2 = 6.0 * to * to + 4.0 * to * td + td * td / 2.0;
    let lag = Series::new(&[1.0, to], 3).pow(4);
    let ff = Series::new(&[1.0, b1, b2], 3).mul(&exp_series(-td, 3));
    let d = lag.sub(&ff);
    [d.coeff(0), d.coeff(1), d.coeff(2), d.coeff(3)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Tolerance: the series sums O(n^2) products, each exact to one rounding, so the error is a
    /// few hundred ulps of the *magnitude* of the terms (the sum of their absolute values), not of
    /// the possibly cancelled result. 1e-12 relative to that magnitude is rounding only.
    fn assert_close(got: f64, terms: &[f64], what: &str) {
        let want: f64 = terms.iter().sum();
        let mag: f64 = terms
            .iter()
            .map(|t| t.abs())
            .sum::<f64>()
            .max(f64::MIN_POSITIVE);
        assert!(
            (got - want).abs() <= 1e-12 * mag,
            "{what}: got {got}, closed form {want} (magnitude {mag})"
        );
    }

    /// Closed forms of eq. (64) of the paper (and the corrected A53 of docs/paper.md), as lists of
    /// terms, ascending powers of s: [A_n0, A_n1, ...].
    fn printed_niy(n: usize, to: f64, td: f64) -> Vec<Vec<f64>> {
        let (o, d) = (to, td);
        match n {
            // (64) n = 2: N_iy^2 = To^2 + 2 To Td + Td^2/2
            2 => vec![vec![o * o, 2.0 * o * d, d * d / 2.0]],
            // (64) n = 3: A30 = 3 To^2 + 3 To Td + Td^2/2;
            //             A31 = To^3 - 3 To^2 Td - (9/2) To Td^2 - (5/6) Td^3
            3 => vec![
                vec![3.0 * o * o, 3.0 * o * d, d * d / 2.0],
                vec![
                    o.powi(3),
                    -3.0 * o * o * d,
                    -4.5 * o * d * d,
                    -5.0 / 6.0 * d.powi(3),
                ],
            ],
            // (64) n = 4: A40 = 6 To^2 + 4 To Td + Td^2/2;
            //             A41 = 4 To^3 - 6 To^2 Td - 6 To Td^2 - (5/6) Td^3;
            //             A42 = To^4 - 4 To^3 Td + 3 To^2 Td^2 + (14/3) To Td^3 + (17/24) Td^4
            4 => vec![
                vec![6.0 * o * o, 4.0 * o * d, d * d / 2.0],
                vec![
                    4.0 * o.powi(3),
                    -6.0 * o * o * d,
                    -6.0 * o * d * d,
                    -5.0 / 6.0 * d.powi(3),
                ],
                vec![
                    o.powi(4),
                    -4.0 * o.powi(3) * d,
                    3.0 * o * o * d * d,
                    14.0 / 3.0 * o * d.powi(3),
                    17.0 / 24.0 * d.powi(4),
                ],
            ],
            // (64) n = 5: A50 = 10 To^2 + 5 To Td + Td^2/2;
            //             A51 = 10 To^3 - 10 To^2 Td - (15/2) To Td^2 - (5/6) Td^3;
            //             A52 = 5 To^4 - 10 To^3 Td + 5 To^2 Td^2 + (35/6) To Td^3 + (17/24) Td^4;
            //   docs/paper.md: A53 = To^5 - 5 To^4 Td + 5 To^3 Td^2 - (5/3) To^2 Td^3
            //                   - (25/8) To Td^4 - (49/120) Td^5   (printed A53 has two typos)
            5 => vec![
                vec![10.0 * o * o, 5.0 * o * d, d * d / 2.0],
                vec![
                    10.0 * o.powi(3),
                    -10.0 * o * o * d,
                    -7.5 * o * d * d,
                    -5.0 / 6.0 * d.powi(3),
                ],
                vec![
                    5.0 * o.powi(4),
                    -10.0 * o.powi(3) * d,
                    5.0 * o * o * d * d,
                    35.0 / 6.0 * o * d.powi(3),
                    17.0 / 24.0 * d.powi(4),
                ],
                vec![
                    o.powi(5),
                    -5.0 * o.powi(4) * d,
                    5.0 * o.powi(3) * d * d,
                    -5.0 / 3.0 * o * o * d.powi(3),
                    -25.0 / 8.0 * o * d.powi(4),
                    -49.0 / 120.0 * d.powi(5),
                ],
            ],
            _ => unreachable!("the paper prints n = 2..5 only"),
        }
    }

    fn check_niy(n: usize, to: f64, td: f64) {
        let full = niy_series(n, to, td).unwrap();
        // The s^0 and s^1 coefficients vanish: s^0 is 1 - 1, s^1 is n To - (b - Td) with
        // b = n To + Td; rounding of b is all that can remain.
        let mag = 1.0 + n as f64 * to + td;
        assert!(full.coeff(0).abs() <= 1e-12 * mag, "c0 = {}", full.coeff(0));
        assert!(full.coeff(1).abs() <= 1e-12 * mag, "c1 = {}", full.coeff(1));
        let c = niy_coefficients(n, to, td).unwrap();
        let printed = printed_niy(n, to, td);
        assert_eq!(c.len(), printed.len());
        for (k, (got, terms)) in c.iter().zip(&printed).enumerate() {
            assert_close(
                *got,
                terms,
                &format!("n = {n}, A{n}{k}, To = {to}, Td = {td}"),
            );
        }
    }

    #[test]
    fn niy_matches_eq_64() {
        for &(to, td) in &[(0.25, 0.3), (0.3, 0.3), (1.0, 0.0), (0.8, 0.4), (2.0, 1.7)] {
            for n in 2..=5 {
                check_niy(n, to, td);
            }
        }
    }

    #[test]
    fn printed_a53_has_typos() {
        // The printed A53 reads "- (5/3)5 To^2 Td^3 ... + (49/120) Td^5". At To = 0, Td = 1
        // (b = 1) the series is e^(-s) - (1 + s) e^(-2s), whose s^5 coefficient is, by hand,
        // -1/120 - [(-2)^5/120 + (-2)^4/24] = -1/120 - 48/120 = -49/120: the printed sign of
        // the Td^5 term is wrong, as docs/paper.md says.
        let c = niy_coefficients(5, 0.0, 1.0).unwrap();
        assert_close(c[3], &[-49.0 / 120.0], "A53 at To = 0, Td = 1");
    }

    #[test]
    fn niy_rejects_small_n() {
        assert!(niy_coefficients(1, 1.0, 1.0)
            .unwrap_err()
            .contains("n >= 2"));
        assert!(niy_coefficients(0, 1.0, 1.0).is_err());
    }

    #[test]
    fn niy_in_a_transfer_function() {
        use blocksim_engine::load::expr::Scope;
        use blocksim_engine::load::tf::from_text;
        let mut registry = blocksim_engine::Registry::new();
        crate::register(&mut registry);
        let scope = |pairs: &[(&str, f64)]| {
            let mut sc = Scope::with_functions(registry.functions().clone());
            sc.values = pairs.iter().map(|(k, v)| (k.to_string(), *v)).collect();
            sc
        };
        // F_i of Fig. 10: Km s N_iy(s)/(1 + To s)^(n-1); N_iy^2 = To^2 + 2 To Td + Td^2/2 (64),
        // so for n = 2, after normalising by To: (Km N_iy^2/To) s/(1/To + s).
        let (to, td, km) = (0.25, 0.3, 0.01);
        let sc = scope(&[("To", to), ("Td", td), ("Km", km), ("n", 2.0)]);
        let f = from_text("Km*s*Niy(n, To, Td)/(1 + To*s)^(n-1)", &sc).unwrap();
        let n2 = to * to + 2.0 * to * td + td * td / 2.0;
        assert_eq!(f.num.0.len(), 2);
        assert!((f.num.0[1] - km * n2 / to).abs() <= 1e-14 * km * n2 / to);
        assert!(f.is_biproper());
        // N_iy has degree n - 2, so s N_iy/(1 + To s)^(n-1) is biproper of order n - 1.
        for n in 2..=5 {
            let sc = scope(&[("To", to), ("Td", td), ("Km", km), ("n", n as f64)]);
            let f = from_text("Km*s*Niy(n, To, Td)/(1 + To*s)^(n-1)", &sc).unwrap();
            assert_eq!(f.den.degree(), n - 1);
            assert!(f.is_biproper(), "n = {n}");
        }
        let err = |src: &str| from_text(src, &sc).unwrap_err();
        let e = err("Niy(1.5, To, Td)/(1+s)");
        assert_eq!(
            (e.message.as_str(), e.column),
            (
                "Niy(n, To, Td) needs an integer observer order n >= 2, got n = 1.5",
                Some(1)
            )
        );
        let e = err("Niy(1, To, Td)/(1+s)");
        assert!(e.message.contains("n >= 2, got n = 1"), "{}", e.message);
        let e = err("Niy(65, To, Td)/(1+s)");
        assert_eq!(
            e.message,
            "Niy(n, To, Td): n = 65 is too large (at most 64)"
        );
        let e = err("Niy(s, To, Td)/(1+s)");
        assert_eq!(e.message, "Niy() of an expression containing s");
        let e = err("Niy(2, To)/(1+s)");
        assert_eq!(
            (e.message.as_str(), e.column),
            (
                "wrong number of arguments to 'Niy': expected 3, got 2",
                Some(1)
            )
        );
    }

    #[test]
    fn dipdt_triple_zero_and_alpha0() {
        check_dipdt(0.8, 0.4);
        check_dipdt(0.5, 0.3);
        // Td = 0: (19), alpha0 = 4.
        let c = dipdt_series_check(0.8, 0.0);
        assert_close(c[3] / 0.8f64.powi(3), &[4.0], "alpha0 without dead time");
    }

    fn check_dipdt(to: f64, td: f64) {
        let c = dipdt_series_check(to, td);
        // Magnitude of the terms that cancel in s^0..s^2: those of b2 and To^2 (s^2 is the
        // largest); rounding only.
        let mag = 1.0 + 4.0 * to + td + 6.0 * to * to + 4.0 * to * td + td * td;
        for (k, ck) in c.iter().take(3).enumerate() {
            assert!(ck.abs() <= 1e-12 * mag, "s^{k} coefficient {ck} not zero");
        }
        // (25): alpha0 = 4 + 6 tau + 2 tau^2 + tau^3/6, tau = Td/To.
        let tau = td / to;
        assert_close(
            c[3] / to.powi(3),
            &[4.0, 6.0 * tau, 2.0 * tau * tau, tau.powi(3) / 6.0],
            &format!("alpha0 at To = {to}, Td = {td}"),
        );
    }

    proptest! {
        #[test]
        fn dipdt_identity_random(to in 0.2..2.0f64, td in 0.0..1.0f64) {
            check_dipdt(to, td);
        }

        #[test]
        fn niy_random(to in 0.2..2.0f64, td in 0.0..1.0f64, n in 2usize..=5) {
            check_niy(n, to, td);
        }
    }
}
