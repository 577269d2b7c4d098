//! fcn: values and exact derivatives against hand-differentiated closed forms, its corners
//! (abs, sign, min, max, nested) located where the closed form puts them, and its errors.

mod common;

use std::f64::consts::PI;

use blocksim_engine::block::Block;
use common::*;

fn fcn(expr: &str, inputs: f64, params: &[(&str, f64)]) -> Box<dyn Block> {
    build_with("fcn", &[("expr", s(expr)), ("inputs", n(inputs))], params)
        .unwrap_or_else(|e| panic!("{e:?}"))
}

fn out(b: &dyn Block, u: &[f64]) -> f64 {
    let mut y = [f64::NAN];
    b.output(0.0, &[], u, &mut y);
    y[0]
}

#[test]
fn the_issue_example_with_a_parameter() {
    let mut b = fcn("Kp*u1 - sin(u2)", 2.0, &[("Kp", 2.0)]);
    let p = b.ports();
    assert_eq!(
        (p.inputs.clone(), p.feedthrough.clone(), p.zero_crossings),
        (
            vec!["u1".to_string(), "u2".to_string()],
            vec![true, true],
            0
        )
    );
    let u = [1.5, 0.3];
    b.update_mode(0.0, &mut [], &u);
    assert_eq!(out(&*b, &u), 2.0 * 1.5 - 0.3f64.sin());
    // d/du1 = Kp, d/du2 = -cos u2.
    let lm = b.linear_model(0.0, &[], &u).unwrap();
    assert_eq!(lm.d, vec![2.0, -(0.3f64.cos())]);
}

/// f = u1^3/u2 + exp(u1 u2) + ln(u2) + sqrt(u1) + tan(u1) + log10(u2) + cos(u2) + 2^u1 at
/// (0.7, 1.3):
/// df/du1 = 3 u1²/u2 + u2 exp(u1 u2) + 1/(2 √u1) + 1 + tan² u1 + 2^u1 ln 2,
/// df/du2 = -u1³/u2² + u1 exp(u1 u2) + 1/u2 + 1/(u2 ln 10) - sin u2.
#[test]
fn exact_derivatives_by_dual_numbers() {
    let mut b = fcn(
        "u1^3/u2 + exp(u1*u2) + ln(u2) + sqrt(u1) + tan(u1) + log10(u2) + cos(u2) + 2^u1",
        2.0,
        &[],
    );
    let (x, y) = (0.7f64, 1.3f64);
    let u = [x, y];
    b.update_mode(0.0, &mut [], &u);
    let f = x.powi(3) / y
        + (x * y).exp()
        + y.ln()
        + x.sqrt()
        + x.tan()
        + y.log10()
        + y.cos()
        + 2f64.powf(x);
    assert!((out(&*b, &u) - f).abs() < 1e-14);
    let d1 = 3.0 * x * x / y
        + y * (x * y).exp()
        + 0.5 / x.sqrt()
        + 1.0
        + x.tan().powi(2)
        + 2f64.powf(x) * 2f64.ln();
    let d2 = -x.powi(3) / (y * y) + x * (x * y).exp() + 1.0 / y + 1.0 / (y * 10f64.ln()) - y.sin();
    let lm = b.linear_model(0.0, &[], &u).unwrap();
    assert!((lm.d[0] - d1).abs() < 1e-13, "{} vs {d1}", lm.d[0]);
    assert!((lm.d[1] - d2).abs() < 1e-13, "{} vs {d2}", lm.d[1]);
}

/// abs(u1) with u1 = sin t - 0.5: corners where sin t = 1/2 (π/6, 5π/6); slope ±1.
#[test]
fn abs_is_located() {
    let mut b = fcn("abs(u1)", 1.0, &[]);
    assert_eq!(b.ports().zero_crossings, 1);
    let corners = [PI / 6.0, 5.0 * PI / 6.0];
    let (trace, events) = drive(&mut *b, &|t| vec![t.sin() - 0.5], 2.0 * PI, 0.05);
    assert_events(&events, &corners);
    assert_trace(&trace, &corners, &|t| (t.sin() - 0.5).abs());
    b.update_mode(0.0, &mut [], &[-2.0]);
    assert_eq!(b.linear_model(0.0, &[], &[-2.0]).unwrap().d, vec![-1.0]);
}

/// max(u1, 0.3, -u1) = max(|u1|, 0.3) with u1 = sin t: corners only where |sin t| = 0.3
/// (u1 and -u1 trade places at sin t = 0 below 0.3, which is no corner of the max).
#[test]
fn max_of_three_is_located() {
    let mut b = fcn("max(u1, 0.3, -u1)", 1.0, &[]);
    assert_eq!(b.ports().zero_crossings, 2);
    let a = 0.3f64.asin();
    let corners = [a, PI - a, PI + a, 2.0 * PI - a];
    let (trace, events) = drive(&mut *b, &|t| vec![t.sin()], 2.0 * PI - 0.05, 0.05);
    assert_events(&events, &corners);
    assert_trace(&trace, &corners, &|t| t.sin().abs().max(0.3));
    // min with a parameter, sign, at a point: min(u1, c) slope 1 below c.
    let mut b = fcn("min(u1, c) + sign(u1 - 0.25)", 1.0, &[("c", 0.5)]);
    b.update_mode(0.0, &mut [], &[0.1]);
    assert_eq!(out(&*b, &[0.1]), 0.1 - 1.0);
    assert_eq!(b.linear_model(0.0, &[], &[0.1]).unwrap().d, vec![1.0]);
}

/// sign(u1 - 0.25) with u1 = sin t: jumps at asin(1/4) and π - asin(1/4).
#[test]
fn sign_is_located() {
    let mut b = fcn("sign(u1 - 0.25)", 1.0, &[]);
    let a = 0.25f64.asin();
    let corners = [a, PI - a];
    let (trace, events) = drive(&mut *b, &|t| vec![t.sin()], 2.0 * PI - 0.05, 0.05);
    assert_events(&events, &corners);
    assert_trace(&trace, &corners, &|t| (t.sin() - 0.25).signum());
}

/// abs(abs(u1) - 0.5) with u1 = sin t, starting at the inner corner (u1 = 0, a tie): corners
/// where sin t = 0 (π) and |sin t| = 1/2 (π/6, 5π/6, 7π/6, 11π/6).
#[test]
fn nested_corners_and_a_tie_at_the_start() {
    let mut b = fcn("abs(abs(u1) - 0.5)", 1.0, &[]);
    let corners = [
        PI / 6.0,
        5.0 * PI / 6.0,
        PI,
        7.0 * PI / 6.0,
        11.0 * PI / 6.0,
    ];
    let (trace, events) = drive(&mut *b, &|t| vec![-t.sin()], 2.0 * PI - 0.05, 0.05);
    assert_events(&events, &corners);
    assert_trace(&trace, &corners, &|t| (t.sin().abs() - 0.5).abs());
}

#[test]
fn errors_name_the_expression_and_column() {
    let e = build_err("fcn", &[("expr", s("u1 + u3")), ("inputs", n(2.0))]);
    assert_eq!(e.param.as_deref(), Some("expr"));
    assert_eq!(
        e.message,
        "'u3' is not an input: this fcn has inputs u1..u2 (set `inputs`) in \"u1 + u3\" at column 6"
    );
    let e = build_err("fcn", &[("expr", s("2*Kx*u1"))]);
    assert!(
        e.message
            .starts_with("unknown name 'Kx': an fcn expression may use its inputs u1..u1"),
        "{}",
        e.message
    );
    let e = build_err("fcn", &[("expr", s("u1 +"))]);
    assert_eq!(e.param.as_deref(), Some("expr"));
    // The paper's tuning rules are registered by the blocksim crate, not here: unknown.
    let e = build_err("fcn", &[("expr", s("qrdp_kc(u1, 2)"))]);
    assert_eq!(
        e.message,
        "unknown function 'qrdp_kc' in \"qrdp_kc(u1, 2)\" at column 1"
    );
    let e = build_err("fcn", &[("expr", s("u1")), ("inputs", n(0.0))]);
    assert_eq!(e.param.as_deref(), Some("inputs"));
    let e = build_err("fcn", &[]);
    assert_eq!(e.param.as_deref(), Some("expr"));
    // Calls of numbers only are evaluated once at build time (no corner left).
    let b = fcn("u1 * abs(-2) + max(1, 3)", 1.0, &[]);
    assert_eq!(b.ports().zero_crossings, 0);
    assert_eq!(out(&*b, &[1.5]), 6.0);
}
