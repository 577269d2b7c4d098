//! Library blocks inside running diagrams, against closed forms: a relay with hysteresis
//! closing a loop around an integrator (a relay oscillator: a triangle wave), an `fcn`
//! with a parameter and a `min` corner in a loop, `pid`'s anti-windup methods, and
//! `from_file` data integrated.

mod support;

use support::{compile_file_at, max_error, run};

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

/// `pid` as a pure integrator (P = 0, I = 1) limited to [-10, 1], error 1 until t = 2 and -1
/// after (a step: a breakpoint).
/// * none: x_i = t winds up to 2; the output is 1 until x_i = 2 - (t - 2) drops to 1 at t = 3;
/// * clamping: x_i stops at 1 (t = 1) and follows 1 - (t - 2) as soon as the error turns;
/// * back_calculation (kb = 2): from t = 1, x_i' = 1 + 2 (1 - x_i), so
///   x_i = 1.5 - 0.5 e^(-2 (t - 1)), x2 = 1.5 - 0.5 e^(-2) at t = 2; then x_i' = -1 + 2 (1 - x_i)
///   while saturated: x_i = 0.5 + (x2 - 0.5) e^(-2 (t - 2)), which reaches 1 at
///   t_out = 2 + ln(2 (x2 - 0.5))/2; after it the output is 1 - (t - t_out).
#[test]
fn pid_anti_windup_methods() {
    let x2 = 1.5 - 0.5 * (-2.0f64).exp();
    let t_out = 2.0 + (2.0 * (x2 - 0.5)).ln() / 2.0;
    /// (the anti-windup fields, the time the output leaves the limit, the closed form)
    type Case = (&'static str, f64, Box<dyn Fn(f64) -> f64>);
    let cases: [Case; 3] = [
        (
            "anti_windup: none",
            3.0,
            Box::new(|t: f64| if t <= 3.0 { t.min(1.0) } else { 4.0 - t }),
        ),
        (
            "anti_windup: clamping",
            2.0,
            Box::new(|t: f64| if t <= 2.0 { t.min(1.0) } else { 3.0 - t }),
        ),
        (
            "anti_windup: back_calculation, kb: 2",
            t_out,
            Box::new(move |t: f64| {
                if t <= t_out {
                    t.min(1.0)
                } else {
                    1.0 - (t - t_out)
                }
            }),
        ),
    ];
    for (aw, corner, exact) in cases {
        let (rec, _) = run(&format!(
            "simulation: {{stop: 4, rtol: 1e-10, atol: 1e-12}}\n\
             blocks:\n  e: {{type: step, time: 2, initial: 1, final: -1}}\n  \
             c: {{type: pid, p: 0, i: 1, upper: 1, lower: -10, {aw}, in: [e]}}\nrecord: [c]\n"
        ));
        let err = max_error(&rec, "c", 0.0, 4.0, &*exact);
        assert!(err < 1e-9, "{aw}: max error {err}");
        for t_c in [1.0, corner] {
            let nearest = rec
                .t
                .iter()
                .map(|t| (t - t_c).abs())
                .fold(f64::INFINITY, f64::min);
            assert!(nearest < 1e-10, "{aw}: corner {t_c} not located: {nearest}");
        }
    }
}

/// A CSV next to the diagram, t = 0, 1, 3 and y = 0, 2, 1, linear and held after 3, into an
/// integrator: x = t^2 on [0, 1], 1 + 2 (t - 1) - (t - 1)^2/4 on [1, 3] (x(3) = 4), then
/// 4 + (t - 3). The data times are breakpoints: the corners are landed on.
#[test]
fn from_file_data_integrated() {
    let dir = support::temp_dir();
    std::fs::write(dir.join("data.csv"), "t,y\n0,0\n1,2\n3,1\n").unwrap();
    let diagram = dir.join("d.yaml");
    std::fs::write(
        &diagram,
        "simulation: {stop: 5, rtol: 1e-10, atol: 1e-12}\n\
         blocks:\n  f: {type: from_file, file: data.csv}\n  x: {type: integrator, in: [f.y]}\n\
         record: [f.y, x]\n",
    )
    .unwrap();
    let (rec, _) = compile_file_at(&diagram);
    let exact = |t: f64| {
        if t <= 1.0 {
            t * t
        } else if t <= 3.0 {
            1.0 + 2.0 * (t - 1.0) - (t - 1.0).powi(2) / 4.0
        } else {
            4.0 + (t - 3.0)
        }
    };
    let err = max_error(&rec, "x", 0.0, 5.0, exact);
    assert!(err < 1e-9, "max error {err}");
    for corner in [1.0, 3.0] {
        assert!(rec.t.contains(&corner), "no row at the data time {corner}");
    }
}
