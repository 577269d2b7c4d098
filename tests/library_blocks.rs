//! Library blocks inside running diagrams, against closed forms: a relay with hysteresis
//! closing a loop around an integrator (a relay oscillator: a triangle wave), and an `fcn`
//! with a parameter and a `min` corner in a loop.

mod support;

use support::{max_error, run};

/// x' = -relay(x), relay on above 0.25, off below -0.25, values ±1, x(0) = 0. The relay starts
/// off (x between the points): x' = 1 until x reaches 0.25 at t = 0.25, then x' = -1 until
/// x = -0.25 at t = 0.75, and so on: a triangle wave of period 1 with corners at
/// t = 0.25 + 0.5 k, each a located event (not a breakpoint known in advance).
#[test]
fn relay_oscillator_is_a_triangle_wave() {
    let (rec, stats) = run("simulation: {stop: 10, rtol: 1e-10, atol: 1e-12}\n\
         blocks:\n  r: {type: relay, on_point: 0.25, off_point: -0.25, on_value: 1, off_value: -1, in: [x]}\n  \
         g: {type: gain, gain: -1, in: [r]}\n  x: {type: integrator, in: [g]}\nrecord: [x, r]\n");
    let triangle = |t: f64| {
        if t <= 0.25 {
            return t;
        }
        let s = (t - 0.25) % 1.0;
        if s < 0.5 {
            0.25 - s
        } else {
            s - 0.75
        }
    };
    let err = max_error(&rec, "x", 0.0, 10.0, triangle);
    assert!(err < 1e-9, "max error {err}");
    for k in 0..20 {
        let corner = 0.25 + 0.5 * k as f64;
        let nearest = rec
            .t
            .iter()
            .map(|t| (t - corner).abs())
            .fold(f64::INFINITY, f64::min);
        assert!(nearest < 1e-10, "corner {corner} not located: {nearest}");
    }
    assert_eq!(stats.events, 20, "one event per switch, no others");
}

/// x' = fcn(x) = -a min(x, 0.5), x(0) = 1, a = 2: x = 1 - t until x = 0.5 at t = 0.5 (the
/// `min` corner, a located event), then x = 0.5 exp(-2 (t - 0.5)).
#[test]
fn fcn_with_a_corner_in_a_loop() {
    let (rec, stats) = run("params: {a: 2}\n\
         simulation: {stop: 3, rtol: 1e-10, atol: 1e-12}\n\
         blocks:\n  f: {type: fcn, expr: \"-a*min(u1, 0.5)\", in: [x]}\n  \
         x: {type: integrator, initial: 1, in: [f]}\nrecord: [x]\n");
    let exact = |t: f64| {
        if t <= 0.5 {
            1.0 - t
        } else {
            0.5 * (-2.0 * (t - 0.5)).exp()
        }
    };
    let err = max_error(&rec, "x", 0.0, 3.0, exact);
    assert!(err < 1e-9, "max error {err}");
    let nearest = rec
        .t
        .iter()
        .map(|t| (t - 0.5).abs())
        .fold(f64::INFINITY, f64::min);
    assert!(nearest < 1e-10, "corner not located: {nearest}");
    assert_eq!(stats.events, 1);
}
