//! Solver accuracy against closed forms (the engine issue, tests a–d and g).

mod support;

use proptest::prelude::*;
use support::{max_error, run};

/// a. An integrator of a unit step at t = 1 is the exact ramp max(0, t - 1).
#[test]
fn integrator_of_step_is_exact_ramp() {
    let (rec, stats) = run("simulation: {stop: 5}\n\
         blocks:\n  w: {type: step, time: 1}\n  x: {type: integrator, in: [w]}\nrecord: [x]\n");
    // dopri5 integrates a constant exactly; the only error is rounding.
    let err = max_error(&rec, "x", 0.0, 5.0, |t| (t - 1.0).max(0.0));
    assert!(err < 1e-13, "max error {err}");
    // The step time is landed on exactly.
    assert!(rec.t.contains(&1.0));
    assert!(stats.breakpoints >= 1);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, .. ProptestConfig::default() })]

    /// b. 1/(1 + T s) driven by a unit step at t = 0.5: y = 1 - exp(-(t - 0.5)/T), within 1e-8
    /// at rtol 1e-10 (the solver's local error is held to 1e-10 relative; 1e-8 leaves room for
    /// its accumulation over the run).
    #[test]
    fn first_order_lag_step_response(tc in 0.05f64..5.0) {
        let yaml = format!(
            "params: {{T: {tc}}}\nsimulation: {{stop: 10, rtol: 1e-10, atol: 1e-12}}\n\
             blocks:\n  w: {{type: step, time: 0.5}}\n  y: {{type: transfer_fcn, tf: \"1/(1 + T*s)\", in: [w]}}\nrecord: [y]\n"
        );
        let (rec, _) = run(&yaml);
        let err = max_error(&rec, "y", 0.0, 10.0, |t| if t < 0.5 { 0.0 } else { 1.0 - (-(t - 0.5) / tc).exp() });
        prop_assert!(err < 1e-8, "T = {tc}: max error {err}");
    }

    /// c. A transport delay of a sine: y(t) = sin(w (t - D)) for t >= D, 0 before, within 1e-7
    /// (the history's interpolation error is controlled at rtol = 1e-10 like a state's).
    #[test]
    fn transport_delay_of_sine(delay in 0.01f64..3.0, omega in 0.1f64..20.0) {
        let yaml = format!(
            "simulation: {{stop: 8, rtol: 1e-10, atol: 1e-12, output_step: 0.01}}\n\
             blocks:\n  u: {{type: sine, frequency: {omega}}}\n  y: {{type: transport_delay, delay: {delay}, in: [u]}}\nrecord: [y]\n"
        );
        let (rec, _) = run(&yaml);
        let err = max_error(&rec, "y", 0.0, 8.0, |t| if t < delay { 0.0 } else { (omega * (t - delay)).sin() });
        prop_assert!(err < 1e-7, "D = {delay}, w = {omega}: max error {err}");
    }
}

/// d. x'(t) = -x(t - 1), x = 1 for t <= 0, built from an integrator, a delay and a gain,
/// against the method-of-steps solution: on [k, k+1], with tau = t - k,
/// p_k(tau) = x(k) - integral_0^tau p_{k-1}(s) ds, p_{-1} = 1. Within 1e-8 on [0, 5].
#[test]
fn delay_differential_equation_method_of_steps() {
    let (rec, _) = run(
        "simulation: {stop: 5, rtol: 1e-11, atol: 1e-13, output_step: 0.01}\n\
         blocks:\n  x: {type: integrator, initial: 1, in: [neg]}\n  \
         xd: {type: transport_delay, delay: 1, initial: 1, in: [x]}\n  \
         neg: {type: gain, gain: -1, in: [xd]}\nrecord: [x]\n",
    );
    // Polynomial pieces in ascending powers of tau.
    let mut pieces: Vec<Vec<f64>> = Vec::new();
    let mut prev = vec![1.0];
    let mut x_k = 1.0;
    for _ in 0..5 {
        let mut p = vec![x_k];
        for (i, c) in prev.iter().enumerate() {
            p.push(-c / (i + 1) as f64);
        }
        x_k = p.iter().sum();
        pieces.push(p.clone());
        prev = p;
    }
    let exact = |t: f64| {
        let k = (t.floor() as usize).min(4);
        let tau = t - k as f64;
        pieces[k].iter().rev().fold(0.0, |acc, c| acc * tau + c)
    };
    // Sanity of the construction: x(1) = 0 and x(2) = -1/2 by hand.
    assert!((exact(1.0)).abs() < 1e-15 && (exact(2.0) + 0.5).abs() < 1e-15);
    let err = max_error(&rec, "x", 0.0, 5.0, exact);
    assert!(err < 1e-8, "max error {err}");
}

/// g. Order of convergence on x' = -x, x(0) = 1 (x = exp(-t)): halving the step divides the
/// error at t = 1 by about 2^4 = 16 for rk4 and 2 for euler.
#[test]
fn fixed_step_orders_of_convergence() {
    let error_at_1 = |solver: &str, step: f64| {
        let (rec, _) = run(&format!(
            "simulation: {{stop: 1, solver: {solver}, step: {step}}}\n\
             blocks:\n  x: {{type: integrator, initial: 1, in: [neg]}}\n  neg: {{type: gain, gain: -1, in: [x]}}\nrecord: [x]\n"
        ));
        let last = *rec.t.last().unwrap();
        assert!((last - 1.0).abs() < 1e-12);
        (rec.column("x").unwrap().last().unwrap() - (-1.0f64).exp()).abs()
    };
    let rk4 = error_at_1("rk4", 0.1) / error_at_1("rk4", 0.05);
    assert!((14.0..18.0).contains(&rk4), "rk4 error ratio {rk4}");
    let euler = error_at_1("euler", 0.01) / error_at_1("euler", 0.005);
    assert!((1.9..2.1).contains(&euler), "euler error ratio {euler}");
}

/// A step through a chain of delays stays a sharp jump: y2(t) = step(t - 1 - 0.3 - 0.5).
/// The solver lands on 1.3 and 1.8 (the images of the switching time 1 through the chain);
/// at 1.8 the recorded row is the right-side value; every row before is exactly 0, every row
/// from 1.8 on exactly 1. A zero delay is a wire.
#[test]
fn delayed_step_stays_sharp_through_a_chain() {
    let (rec, _) = run(
        "simulation: {stop: 3}\n\
         blocks:\n  w: {type: step, time: 1}\n  d1: {type: transport_delay, delay: 0.3, in: [w]}\n  \
         d2: {type: transport_delay, delay: 0.5, in: [d1]}\n  d0: {type: transport_delay, delay: 0, in: [d2]}\nrecord: [d1, d0]\n",
    );
    assert!(rec.t.contains(&1.3) || rec.t.iter().any(|t| (t - 1.3).abs() < 1e-12));
    let at = rec
        .t
        .iter()
        .position(|t| (t - 1.8).abs() < 1e-12)
        .expect("a row at 1.8");
    let y = rec.column("d0").unwrap();
    assert!(y[..at].iter().all(|&v| v == 0.0), "before the jump");
    assert!(y[at..].iter().all(|&v| v == 1.0), "from the jump on");
}

/// A delayed step integrated: y = ∫ step(t - 1 - 0.4) = max(0, t - 1.4). In f64 the image
/// 1 + 0.4 is 1.3999999999999999 and 1.3999999999999999 - 0.4 is 0.9999999999999999, just
/// before the jump: the first derivative after landing on the image must still see the jump
/// (the delay's right-side read snaps to it). dopri5 integrates a piecewise-constant input
/// exactly, so the only error is rounding, at any tolerance; before the snap, rtol 1e-3 gave
/// y off by the first step after 1.4 times 35/384 (7.0e-3 here).
#[test]
fn delayed_jump_is_seen_when_the_image_rounds_below_it() {
    let (jump, delay) = (std::hint::black_box(1.0f64), std::hint::black_box(0.4f64));
    assert!(
        jump + delay - delay < jump,
        "the rounding this test is about"
    );
    for rtol in ["1e-3", "1e-6"] {
        let (rec, _) = run(&format!(
            "simulation: {{stop: 3, rtol: {rtol}, output_step: 0.01}}\n\
             blocks:\n  w: {{type: step, time: 1}}\n  d: {{type: transport_delay, delay: 0.4, in: [w]}}\n  \
             y: {{type: integrator, in: [d]}}\nrecord: [y]\n"
        ));
        let err = max_error(&rec, "y", 0.0, 3.0, |t| (t - 1.4).max(0.0));
        assert!(err < 1e-12, "rtol {rtol}: max error {err}");
    }
}
