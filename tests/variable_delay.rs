//! `variable_transport_delay`: y(t) = u(t - τ(t)) from the engine's history, against closed
//! forms: a sine delayed by a constant, by a lag growing with time, by a clamped lag, and a
//! delay differential equation solved by the method of steps.

mod support;

use blocksim_engine::linear::{self, InputPoint, Linearization};
use support::{compile, run};

fn check(
    rec: &blocksim_engine::run::record::MemoryRecorder,
    name: &str,
    tol: f64,
    f: impl Fn(f64) -> f64,
) {
    let column = rec
        .column(name)
        .unwrap_or_else(|| panic!("no column {name}"));
    assert!(column.len() > 5);
    for (&t, &v) in rec.t.iter().zip(column) {
        let want = f(t);
        assert!(
            (v - want).abs() <= tol,
            "{name}({t}) = {v}, expected {want}"
        );
    }
}

/// u = sin t through τ = 0.5 (initial -1), τ(t) = t/4 and τ = 2 clamped to max_delay = 1:
/// sin(t - 0.5) after t = 0.5, sin(3t/4), sin(t - 1) after t = 1 (0 before). The history is the
/// solver's, error-controlled at the default tolerances: 1e-8 is well above its error.
/// (Rows avoid t = 0.5 and t = 1, where the output jumps: that jump is not landed on.)
#[test]
fn a_sine_through_constant_growing_and_clamped_lags() {
    let (rec, _) = run("simulation: {stop: 6, output_step: 0.3}\nblocks:\n  \
         u: {type: sine}\n  \
         half: {type: constant, value: 0.5}\n  \
         clk: {type: clock}\n  \
         quarter_t: {type: gain, gain: 0.25, in: [clk]}\n  \
         two: {type: constant, value: 2}\n  \
         fixed: {type: variable_transport_delay, max_delay: 1, initial: -1, in: [u, half]}\n  \
         growing: {type: variable_transport_delay, max_delay: 2, in: [u, quarter_t]}\n  \
         clamped: {type: variable_transport_delay, max_delay: 1, in: [u, two]}\n\
         record: [fixed, growing, clamped]\n");
    check(&rec, "fixed", 1e-8, |t| {
        if t < 0.5 {
            -1.0
        } else {
            (t - 0.5).sin()
        }
    });
    check(&rec, "growing", 1e-8, |t| (0.75 * t).sin());
    check(&rec, "clamped", 1e-8, |t| {
        if t < 1.0 {
            0.0
        } else {
            (t - 1.0).sin()
        }
    });
}

/// A negative τ is clamped to 0; the output is then the newest history point, the input at
/// the start of the current step: within max_step × |u'| of u(t) (u = t, max_step = 0.01).
#[test]
fn a_negative_lag_is_zero_and_lags_by_at_most_one_step() {
    let (rec, _) = run(
        "simulation: {stop: 2, output_step: 0.1, max_step: 0.01}\nblocks:\n  \
         u: {type: ramp}\n  \
         minus: {type: constant, value: -1}\n  \
         d: {type: variable_transport_delay, max_delay: 1, in: [u, minus]}\n\
         record: [d]\n",
    );
    check(&rec, "d", 0.01 + 1e-12, |t| t);
}

/// y' = -y(t - 1), y = 1 for t <= 0 (the delay's `initial` and the integrator's), through a
/// variable delay with τ = 1 in the loop (u has no direct feedthrough, so this is no algebraic
/// loop). Method of steps: y = 1 - t on [0, 1]; on [1, 2] y' = -(2 - t), so
/// y = -(2 (t - 1) - (t^2 - 1)/2), y(2) = -1/2. The corner of y(t - 1) at t = 1 is not landed
/// on (error control finds it), hence 1e-6.
#[test]
fn a_delay_differential_equation_by_the_method_of_steps() {
    let (rec, _) = run("simulation: {stop: 2, output_step: 0.125}\nblocks:\n  \
         one: {type: constant, value: 1}\n  \
         d: {type: variable_transport_delay, max_delay: 1.5, initial: 1, in: [y, one]}\n  \
         minus: {type: gain, gain: -1, in: [d]}\n  \
         y: {type: integrator, initial: 1, in: [minus]}\n\
         record: [y]\n");
    check(&rec, "y", 1e-6, |t| {
        if t <= 1.0 {
            1.0 - t
        } else {
            -(2.0 * (t - 1.0) - (t * t - 1.0) / 2.0)
        }
    });
    assert_eq!(rec.at("y", 2.0).map(|v| (v + 0.5).abs() < 1e-6), Some(true));
}

/// No linear model: the lag is a signal, not a fixed e^(-sD); a path through the block is
/// refused naming it.
#[test]
fn linearising_through_it_names_the_block() {
    let mut model = compile(
        "simulation: {stop: 1}\nblocks:\n  w: {type: step}\n  \
         tau: {type: constant, value: 0.5}\n  \
         k: {type: variable_transport_delay, max_delay: 1, in: [w, tau]}\n  \
         g: {type: gain, gain: 2, in: [k]}\nrecord: [g]\n",
    )
    .unwrap();
    let op = linear::initial_operating_point(&mut model).unwrap();
    let l = Linearization::new(&model, &op).unwrap();
    let err = l
        .system(&[InputPoint::additive("w")], &["g".into()])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("block `k` (variable_transport_delay) has no linear model"),
        "{err}"
    );
}
