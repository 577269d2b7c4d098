//! `rate_limiter`, `backlash` and `discrete_pid` in running diagrams, against closed forms.
//! Both rate-dependent blocks read their input's rate from the engine (`Ports::rate_inputs`)
//! and their output before a jump (`Block::step_accepted`); every corner must be a located
//! event at the time the closed form gives.

mod support;

use blocksim_engine::run::record::MemoryRecorder;
use support::{compile, max_error, run};

/// The recorded time nearest to `at`, as a distance.
fn nearest_row(rec: &MemoryRecorder, at: f64) -> f64 {
    rec.t
        .iter()
        .map(|t| (t - at).abs())
        .fold(f64::INFINITY, f64::min)
}

/// The root of a continuous `f` with a sign change on `[lo, hi]`, by bisection to the last bit.
fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let f_lo = f(lo);
    assert!(f_lo * f(hi) < 0.0, "no sign change on [{lo}, {hi}]");
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if (f(mid) > 0.0) == (f_lo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The largest slope between neighbouring rows more than `min_dt` apart, and the smallest.
fn row_slopes(rec: &MemoryRecorder, name: &str, min_dt: f64) -> (f64, f64) {
    let y = rec.column(name).unwrap();
    let (mut hi, mut lo) = (f64::NEG_INFINITY, f64::INFINITY);
    for k in 1..y.len() {
        let dt = rec.t[k] - rec.t[k - 1];
        if dt > min_dt {
            let s = (y[k] - y[k - 1]) / dt;
            hi = hi.max(s);
            lo = lo.min(s);
        }
    }
    (hi, lo)
}

/// A step of height H = 2 at t = 1 through rate_limiter(rising 1.5): the output ramps 1.5 (t - 1)
/// from its value before the jump (0) and meets the input at t = 1 + H/1.5 = 7/3, a located
/// event; a falling step of -3 at t = 4 then ramps down at falling = -0.5 from 2 until it meets
/// -1 at t = 4 + 3/0.5 = 10.
#[test]
fn steps_ramp_at_the_limits() {
    let (rec, stats) = run("simulation: {stop: 12, rtol: 1e-10, atol: 1e-12}\n\
         blocks:\n  s: {type: step, time: 1, initial: 0, final: 2}\n  \
         d: {type: step, time: 4, initial: 0, final: -3}\n  \
         u: {type: sum, signs: \"++\", in: [s, d]}\n  \
         r: {type: rate_limiter, rising: 1.5, falling: -0.5, in: [u]}\nrecord: [r]\n");
    let corner_up = 1.0 + 2.0 / 1.5;
    let exact = |t: f64| {
        if t < 1.0 {
            0.0
        } else if t < corner_up {
            1.5 * (t - 1.0)
        } else if t < 4.0 {
            2.0
        } else if t < 10.0 {
            2.0 - 0.5 * (t - 4.0)
        } else {
            -1.0
        }
    };
    let err = max_error(&rec, "r", 0.0, 12.0, exact);
    assert!(err < 1e-12, "max error {err}");
    let near_up = nearest_row(&rec, corner_up);
    assert!(
        near_up < 1e-12,
        "the corner at 7/3 is landed {near_up} away"
    );
    let near_down = nearest_row(&rec, 10.0);
    assert!(
        near_down < 1e-12,
        "the corner at 10 is landed {near_down} away"
    );
    assert_eq!(stats.events, 2, "one event per meeting, no others");
    assert_eq!(stats.breakpoints, 3, "the two steps and stop");
}

/// u = 1 - cos 2t (amplitude A = 1, ω = 2, bias 1, phase -π/2) through rate_limiter(±1.5),
/// Aω = 2 > 1.5. The output tracks until u' = 2 sin 2t reaches 1.5, t1 = asin(0.75)/2; ramps
/// 1.5 until it meets u at t2 (the root of u(t) - u(t1) - 1.5 (t - t1) after u' falls back
/// below 1.5); tracks until u' = -1.5 at t3 = (π + asin 0.75)/2; ramps down until it meets u
/// at t4 = t2 + π/2 (u(t + π/2) = 2 - u(t)); tracks; and again from t5 = t1 + π (the period).
#[test]
fn cosine_corners_are_located() {
    let (a, w, rate) = (1.0f64, 2.0f64, 1.5f64);
    let u = |t: f64| a * (1.0 - (w * t).cos());
    let t1 = (rate / (a * w)).asin() / w;
    let u1 = u(t1);
    let t2 = bisect(
        |t| u(t) - u1 - rate * (t - t1),
        (std::f64::consts::PI - (rate / (a * w)).asin()) / w,
        std::f64::consts::PI / w,
    );
    // u(t + period/2) = 2 - u(t): the falling half mirrors the rising one.
    let period = 2.0 * std::f64::consts::PI / w;
    let t3 = (std::f64::consts::PI + (rate / (a * w)).asin()) / w;
    let t4 = t2 + 0.5 * period;
    let u3 = u(t3);
    let (t5, t6) = (t1 + period, t2 + period);
    let u5 = u(t5);
    let exact = |t: f64| {
        if t < t1 {
            u(t)
        } else if t < t2 {
            u1 + rate * (t - t1)
        } else if t < t3 {
            u(t)
        } else if t < t4 {
            u3 - rate * (t - t3)
        } else if t < t5 {
            u(t)
        } else if t < t6 {
            u5 + rate * (t - t5)
        } else {
            u(t)
        }
    };
    let (rec, stats) = run(&format!(
        "simulation: {{stop: 5, rtol: 1e-10, atol: 1e-12}}\n\
         blocks:\n  u: {{type: sine, amplitude: {a}, frequency: {w}, bias: {a}, phase: {}}}\n  \
         r: {{type: rate_limiter, rising: {rate}, falling: -{rate}, in: [u]}}\nrecord: [r, u]\n",
        -std::f64::consts::FRAC_PI_2
    ));
    let err = max_error(&rec, "r", 0.0, 5.0, exact);
    assert!(err < 1e-8, "max error {err}");
    for (name, at) in [
        ("t1", t1),
        ("t2", t2),
        ("t3", t3),
        ("t4", t4),
        ("t5", t5),
        ("t6", t6),
    ] {
        let near = nearest_row(&rec, at);
        assert!(near < 1e-9, "corner {name} = {at} is landed {near} away");
    }
    let (hi, lo) = row_slopes(&rec, "r", 1e-6);
    assert!(
        hi <= rate + 1e-9,
        "a row slope {hi} exceeds rising = {rate}"
    );
    assert!(
        lo >= -rate - 1e-9,
        "a row slope {lo} is below falling = -{rate}"
    );
    // One event per corner: the rate's formula is the same where the crossing is located and
    // where the block decides just past it, so no corner is found twice.
    assert_eq!(stats.events, 6, "six corners");
}

/// u = sin t through backlash(width 0.5, initial 0): held at 0 until u = 0.25 (t = asin 0.25),
/// then u - 0.25 up to the peak, held at 0.75 from t = π/2 (du/dt changes sign), engaged down
/// when u = 0.75 - 0.25 = 0.5 at t = 5π/6, u + 0.25 down to the
/// trough, held at -0.75 from t = 3π/2, engaged up when u = -0.5 at t = 11π/6, and so on.
#[test]
fn backlash_on_a_sine() {
    let (rec, stats) = run("simulation: {stop: 7.5, rtol: 1e-10, atol: 1e-12}\n\
         blocks:\n  u: {type: sine}\n  \
         b: {type: backlash, width: 0.5, initial: 0, in: [u]}\nrecord: [b, u]\n");
    use std::f64::consts::PI;
    let corners = [
        0.25f64.asin(),
        PI / 2.0,
        5.0 * PI / 6.0,
        1.5 * PI,
        11.0 * PI / 6.0,
    ];
    let exact = |t: f64| {
        if t < corners[0] {
            0.0
        } else if t < corners[1] {
            t.sin() - 0.25
        } else if t < corners[2] {
            0.75
        } else if t < corners[3] {
            t.sin() + 0.25
        } else if t < corners[4] {
            -0.75
        } else {
            t.sin() - 0.25
        }
    };
    let err = max_error(&rec, "b", 0.0, 7.5, exact);
    assert!(err < 1e-9, "max error {err}");
    for at in corners {
        let near = nearest_row(&rec, at);
        assert!(near < 1e-9, "corner {at} is landed {near} away");
    }
    assert_eq!(stats.events, 5, "five corners");
}

/// u = t + 0.3 H(t - 1) - 0.4 H(t - 2) through backlash(width 0.5, initial 0): held at 0 until
/// u = 0.25 (t = 0.25, an event), engaged: y = u - 0.25; the jump up at t = 1 carries the
/// output with it (1.05 just after); the jump down at t = 2 (u from 2.3 to 1.9) stays inside the
/// play (y = 2.05 held, 1.9 > 2.05 - 0.25); u = t - 0.1 reaches 2.3 at t = 2.4 (an event),
/// engaged again: y = t - 0.35.
#[test]
fn backlash_jumps_while_engaged() {
    let (rec, stats) = run("simulation: {stop: 4, rtol: 1e-10, atol: 1e-12}\n\
         blocks:\n  r: {type: ramp}\n  \
         a: {type: step, time: 1, final: 0.3}\n  \
         d: {type: step, time: 2, final: -0.4}\n  \
         u: {type: sum, signs: \"+++\", in: [r, a, d]}\n  \
         b: {type: backlash, width: 0.5, in: [u]}\nrecord: [b]\n");
    let exact = |t: f64| {
        if t < 0.25 {
            0.0
        } else if t < 1.0 {
            t - 0.25
        } else if t < 2.0 {
            t + 0.05
        } else if t < 2.4 {
            2.05
        } else {
            t - 0.35
        }
    };
    let err = max_error(&rec, "b", 0.0, 4.0, exact);
    assert!(err < 1e-12, "max error {err}");
    assert!(rec.at("b", 1.0).is_some_and(|v| (v - 1.05).abs() < 1e-12));
    assert!(nearest_row(&rec, 0.25) < 1e-12);
    assert!(nearest_row(&rec, 2.4) < 1e-12);
    assert_eq!(stats.events, 2, "engaging at 0.25 and 2.4");
}

/// A rate-limited actuator on an integrator plant: x' = a, a = rate_limiter(2 (r - x)) with
/// rising 0.5, falling -10, r a unit step at t = 0.5. With s = t - 0.5: a = 0.5 s,
/// x = s^2/4 until a meets 2 (1 - x) at s^2 + s = 4, s_m = (√17 - 1)/2; then the limiter
/// tracks (a' = -2 a > -10): x = 1 - (s_m/4) e^(-2 (s - s_m)).
#[test]
fn rate_limited_actuator_in_a_loop() {
    let s_m = (17f64.sqrt() - 1.0) / 2.0;
    let exact = |t: f64| {
        let s = t - 0.5;
        if s < 0.0 {
            0.0
        } else if s < s_m {
            0.25 * s * s
        } else {
            1.0 - 0.25 * s_m * (-2.0 * (s - s_m)).exp()
        }
    };
    for solver in ["dopri5", "rodas4"] {
        let (rec, stats) = run(&format!(
            "simulation: {{stop: 6, solver: {solver}, rtol: 1e-10, atol: 1e-12}}\n\
             blocks:\n  r: {{type: step, time: 0.5}}\n  \
             e: {{type: sum, signs: \"+-\", in: [r, x]}}\n  \
             c: {{type: gain, gain: 2, in: [e]}}\n  \
             a: {{type: rate_limiter, rising: 0.5, falling: -10, in: [c]}}\n  \
             x: {{type: integrator, in: [a]}}\nrecord: [x, a]\n"
        ));
        let err = max_error(&rec, "x", 0.0, 6.0, exact);
        assert!(err < 1e-8, "{solver}: max error {err}");
        let near = nearest_row(&rec, 0.5 + s_m);
        assert!(near < 1e-9, "{solver}: the meeting is landed {near} away");
        assert_eq!(stats.events, 1, "{solver}: the meeting only");
    }
}

/// Both blocks in one loop: x' = backlash(rate_limiter(2 (r - x))), r = sin t, run by dopri5
/// and rodas4 at rtol 1e-10 on a common output grid: the two methods agree to 1e-8 (no closed
/// form; the agreement of two unrelated methods through every located corner).
#[test]
fn both_blocks_in_a_loop_agree_across_solvers() {
    let diagram = |solver: &str| {
        format!(
            "simulation: {{stop: 10, output_step: 0.05, solver: {solver}, rtol: 1e-11, atol: 1e-13}}\n\
             blocks:\n  r: {{type: sine, amplitude: 2}}\n  \
             e: {{type: sum, signs: \"+-\", in: [r, x]}}\n  \
             c: {{type: gain, gain: 2, in: [e]}}\n  \
             a: {{type: rate_limiter, rising: 1, falling: -1, in: [c]}}\n  \
             b: {{type: backlash, width: 0.3, in: [a]}}\n  \
             x: {{type: integrator, in: [b]}}\nrecord: [x, b]\n"
        )
    };
    let (d, sd) = run(&diagram("dopri5"));
    let (r, sr) = run(&diagram("rodas4"));
    assert_eq!(d.t.len(), r.t.len());
    let (xd, xr) = (d.column("x").unwrap(), r.column("x").unwrap());
    let diff = xd
        .iter()
        .zip(xr)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(diff < 1e-8, "dopri5 and rodas4 differ by {diff}");
    assert!(
        sd.events >= 4 && sr.events >= 4,
        "corners located: {} and {}",
        sd.events,
        sr.events
    );
}

/// `discrete_pid` is `pid` with `sample_time`: as a pure forward-Euler integrator (P = 0,
/// I = 1, T = 0.1) of a constant error 1, the output over [kT, (k+1)T) is k T.
#[test]
fn discrete_pid_is_the_discrete_pid() {
    let (rec, _) = run("simulation: {stop: 1, output_step: 0.05}\n\
         blocks:\n  e: {type: constant, value: 1}\n  \
         c: {type: discrete_pid, p: 0, i: 1, sample_time: 0.1, in: [e]}\nrecord: [c]\n");
    let exact = |t: f64| 0.1 * (t / 0.1 + 1e-9).floor();
    let err = max_error(&rec, "c", 0.0, 1.0, exact);
    assert!(err < 1e-12, "max error {err}");
    let message = match compile(
        "blocks:\n  e: {type: constant, value: 1}\n  c: {type: discrete_pid, in: [e]}\nrecord: [c]\n",
    ) {
        Ok(_) => panic!("discrete_pid without sample_time compiled"),
        Err(e) => e.to_string(),
    };
    assert!(message.contains("sample_time"), "{message}");
}

/// The linear models `blocksim blocks` documents: tracking 1, ramping 0; engaged 1, held 0.
#[test]
fn linear_models_follow_the_modes() {
    use blocksim_blocks::rate_backlash::{Backlash, RateLimiter};
    use blocksim_engine::block::Block;
    let mut r = RateLimiter::new(1.0, -1.0).unwrap();
    // At the start with the input's rate 0.5: tracking.
    assert!(!r.update_mode(0.0, &mut [], &[0.0, 0.5]));
    assert_eq!(r.linear_model(0.0, &[], &[0.0]).unwrap().d, vec![1.0]);
    // Rate 2 > rising: ramping.
    assert!(r.update_mode(0.0, &mut [], &[0.0, 2.0]));
    assert_eq!(r.linear_model(0.0, &[], &[0.0]).unwrap().d, vec![0.0]);
    let mut b = Backlash::new(1.0, 0.0).unwrap();
    assert!(!b.update_mode(0.0, &mut [], &[0.2, 1.0]));
    assert_eq!(b.linear_model(0.0, &[], &[0.2]).unwrap().d, vec![0.0]);
    assert!(b.update_mode(0.0, &mut [], &[0.7, 1.0]));
    assert_eq!(b.linear_model(0.0, &[], &[0.7]).unwrap().d, vec![1.0]);
}
