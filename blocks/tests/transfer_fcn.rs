//! transfer_fcn: the realisation reproduces num/den exactly (C (sI - A)^-1 B + D at complex
//! points), is well scaled, and simulates to the closed-form step response.

mod common;

use blocksim_blocks::continuous::TransferFcn;
use blocksim_engine::block::Block;
use blocksim_engine::load::tf::{Poly, TransferFunction};
use common::*;
use proptest::prelude::*;

fn tf(num: &[f64], den: &[f64]) -> TransferFunction {
    TransferFunction {
        num: Poly(num.to_vec()),
        den: Poly(den.to_vec()),
    }
}

/// Relative error of the realisation against num/den at `s`.
fn mismatch(t: &TransferFcn, num: &[f64], den: &[f64], s: C) -> f64 {
    let m = t.matrices();
    let got = siso_response(&m.a, &m.b, &m.c, m.d[0], s);
    let want = poly_eval(num, s).div(poly_eval(den, s));
    got.sub(want).abs() / want.abs().max(1e-300)
}

/// `(a + b s)^k`, ascending.
fn binomial_power(a: f64, b: f64, k: usize) -> Vec<f64> {
    let mut p = vec![1.0];
    for _ in 0..k {
        let mut q = vec![0.0; p.len() + 1];
        for (i, c) in p.iter().enumerate() {
            q[i] += a * c;
            q[i + 1] += b * c;
        }
        p = q;
    }
    p
}

fn points() -> Vec<C> {
    vec![
        C::new(0.3, 0.7),
        C::new(-0.2, 2.0),
        C::new(1.5, -0.4),
        C::new(0.0, 10.0),
        C::new(0.05, 0.01),
    ]
}

#[test]
fn paper_style_denominators() {
    // (1 + 0.8 s)^4 with a cubic numerator, and the paper's Ks/s^2 double integrator.
    let den = binomial_power(1.0, 0.8, 4);
    let num = [1.0, 3.6, 2.5, -0.7];
    let t = TransferFcn::new(&tf(&num, &den)).unwrap();
    assert_eq!(t.states(), 4);
    assert_eq!(t.ports().feedthrough, vec![false]);
    for s in points() {
        assert!(mismatch(&t, &num, &den, s) < 1e-12, "at {s:?}");
    }
    // Monic: α_i = C(4, i) / 0.8^(4-i); ω = 2^round(log2 1.25) = 1, so A is the plain
    // companion matrix: ones above the diagonal, last row -α.
    let m = t.matrices();
    let binom = [1.0, 4.0, 6.0, 4.0];
    for (i, b) in binom.iter().enumerate() {
        let alpha = b / 0.8f64.powi(4 - i as i32);
        assert!((m.a[12 + i] + alpha).abs() < 1e-14 * alpha, "{:?}", m.a);
        if i < 3 {
            assert_eq!(m.a[i * 4 + i + 1], 1.0);
        }
    }
    assert_eq!(m.b, vec![0.0, 0.0, 0.0, 1.0]);

    let t = TransferFcn::new(&tf(&[1.0], &[0.0, 0.0, 1.0])).unwrap();
    assert_eq!(t.states(), 2);
    for s in points() {
        assert!(mismatch(&t, &[1.0], &[0.0, 0.0, 1.0], s) < 1e-14);
    }
}

#[test]
fn fast_poles_are_scaled() {
    // (1 + 0.01 s)^3: poles at -100. At DC, only the first state is non-zero, and with the
    // scaling it is within a factor 2^1.5 of the input (unscaled it would be 1e-6 of it).
    let den = binomial_power(1.0, 0.01, 3);
    let t = TransferFcn::new(&tf(&[1.0], &den)).unwrap();
    let m = t.matrices();
    // DC state: A x = -B u with u = 1; A's last row gives x_0 = -B_last / A[n-1][0].
    let x0 = -m.b[2] / m.a[6];
    assert!(
        (2f64.powf(-1.5)..=2f64.powf(1.5)).contains(&x0.abs()),
        "{x0}"
    );
    for s in [C::new(10.0, 50.0), C::new(-30.0, 200.0), C::new(0.0, 1.0)] {
        assert!(mismatch(&t, &[1.0], &den, s) < 1e-12);
    }
}

#[test]
fn biproper_and_pure_gain() {
    // (2 + 3 s)/(4 + 2 s): D = 3/2, feedthrough.
    let t = TransferFcn::new(&tf(&[2.0, 3.0], &[4.0, 2.0])).unwrap();
    assert_eq!(t.ports().feedthrough, vec![true]);
    assert_eq!(t.matrices().d, vec![1.5]);
    for s in points() {
        assert!(mismatch(&t, &[2.0, 3.0], &[4.0, 2.0], s) < 1e-14);
    }
    // 3/2: no states, feedthrough, y = 1.5 u.
    let g = TransferFcn::new(&tf(&[3.0], &[2.0])).unwrap();
    let p = g.ports();
    assert_eq!((p.states, p.feedthrough), (0, vec![true]));
    let mut y = [0.0];
    g.output(0.0, &[], &[4.0], &mut y);
    assert_eq!(y, [6.0]);
    // Zero numerator: the zero transfer function, no feedthrough.
    let z = TransferFcn::new(&tf(&[0.0], &[1.0, 1.0])).unwrap();
    assert_eq!(z.ports().feedthrough, vec![false]);
}

#[test]
fn rejects_malformed_values() {
    assert!(TransferFcn::new(&tf(&[1.0, 1.0, 1.0], &[1.0, 1.0])).is_err());
    assert!(TransferFcn::new(&tf(&[1.0], &[1.0, 0.0])).is_err());
    assert!(TransferFcn::new(&tf(&[1.0], &[])).is_err());
    assert!(TransferFcn::new(&tf(&[f64::NAN], &[1.0, 1.0])).is_err());
}

/// 1/(1 + τ s)^2 step response: y = 1 - (1 + t/τ) e^{-t/τ}.
#[test]
fn step_response_matches_closed_form() {
    let tau = 0.8;
    let mut t = TransferFcn::new(&tf(&[1.0], &binomial_power(1.0, tau, 2))).unwrap();
    let (trace, _) = drive(&mut t, &|_| vec![1.0], 8.0, 0.005);
    for (t, y) in trace {
        let exact = 1.0 - (1.0 + t / tau) * (-t / tau).exp();
        assert!((y - exact).abs() < 1e-9, "y({t}) = {y}, expected {exact}");
    }
}

#[test]
fn through_block_args() {
    // (1 + b1 s)/(1 + To s)^2 with parameters, as a diagram writes it.
    let b = build_with(
        "transfer_fcn",
        &[("tf", s("(1 + b1*s)/(1 + To*s)^2"))],
        &[("b1", 2.0), ("To", 0.8)],
    )
    .unwrap();
    let lm = b.linear_model(0.0, &[0.0, 0.0], &[0.0]).unwrap();
    let (num, den) = ([1.0, 2.0], binomial_power(1.0, 0.8, 2));
    for s in points() {
        let got = siso_response(&lm.a, &lm.b, &lm.c, lm.d[0], s);
        let want = poly_eval(&num, s).div(poly_eval(&den, s));
        assert!(got.sub(want).abs() < 1e-12 * want.abs());
    }
    // num/den, highest power first: (s + 2)/(s^2 + 3 s + 2).
    let b = build(
        "transfer_fcn",
        &[("num", list(&[1.0, 2.0])), ("den", list(&[1.0, 3.0, 2.0]))],
    )
    .unwrap();
    assert_eq!(b.ports().states, 2);
    let lm = b.linear_model(0.0, &[0.0, 0.0], &[0.0]).unwrap();
    let g = siso_response(&lm.a, &lm.b, &lm.c, lm.d[0], C::new(0.0, 0.0));
    assert!((g.re - 1.0).abs() < 1e-14 && g.im.abs() < 1e-14);

    let e = build_err("transfer_fcn", &[("tf", s("s^2/(1 + s)"))]);
    assert_eq!(e.param.as_deref(), Some("tf"));
    assert!(e.message.contains("improper"), "{}", e.message);
    let e = build_err("transfer_fcn", &[]);
    assert_eq!(e.param.as_deref(), Some("tf"));
    let e = build_err("transfer_fcn", &[("tf", s("1/s")), ("num", list(&[1.0]))]);
    assert!(e.message.contains("not both"), "{}", e.message);
}

fn proper_rational() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (0usize..=6).prop_flat_map(|n| {
        let den = (
            prop::collection::vec(-2.0..2.0f64, n),
            prop_oneof![0.2..2.0f64, -2.0..-0.2f64],
        )
            .prop_map(|(mut low, lead)| {
                low.push(lead);
                low
            });
        let num = (0..=n).prop_flat_map(|m| prop::collection::vec(-2.0..2.0f64, m + 1));
        (num, den)
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    #[test]
    fn realisation_equals_num_over_den(
        (num, den) in proper_rational(),
        re in -2.0..2.0f64,
        im in 0.1..3.0f64,
    ) {
        let t = TransferFcn::new(&tf(&num, &den)).unwrap();
        prop_assert_eq!(t.states(), den.len() - 1);
        let s = C::new(re, im);
        // Skip points too close to a pole, where both sides are ill-conditioned.
        let scale: f64 = den.iter().enumerate().map(|(i, c)| c.abs() * s.abs().powi(i as i32)).sum();
        prop_assume!(poly_eval(&den, s).abs() > 1e-2 * scale);
        let err = mismatch(&t, &num, &den, s);
        prop_assert!(err < 1e-8, "relative error {} at {:?}", err, s);
        // Feedthrough exactly when the numerator reaches the denominator's degree.
        let biproper = num.len() == den.len() && *num.last().unwrap() != 0.0;
        prop_assert_eq!(t.ports().feedthrough, vec![biproper]);
    }
}
