//! The discrete blocks (`unit_delay`, `discrete_transfer_fcn`, `discrete_state_space`,
//! `discrete_integrator`) against closed forms and difference equations written out here.
//!
//! Simulink's semantics: at a hit every block's output (in the sample order), then every
//! state update; outputs held between hits; hits at start + offset + k T from the integer k.
//! Sample times, inputs and gains are binary fractions, so the first-order closed forms are
//! exact in f64 and checked to 1e-15; recursions over a sine to 1e-12 (two orders of
//! summation of the same terms). The linear models' frequency responses against `H(z)` at
//! `z = e^(jωT)`, written out here, to 1e-12 (one LU of the diagram's complex system).

mod support;

use blocksim_engine::linear::freq::Complex;
use blocksim_engine::linear::{self, InputPoint, Linearization};
use blocksim_engine::run::record::MemoryRecorder;
use blocksim_engine::run::sim::simulate;
use support::{compile, run, run_err};

type C = Complex<f64>;

/// The value at each hit k, for the rows at the hits `t = k T` (`T` divides the output grid).
fn assert_at_hits(rec: &MemoryRecorder, name: &str, ts: f64, tol: f64, f: impl Fn(u64) -> f64) {
    let column = rec
        .column(name)
        .unwrap_or_else(|| panic!("no column {name}"));
    let mut checked = 0;
    for (&t, &v) in rec.t.iter().zip(column) {
        let k = (t / ts).floor();
        let want = f(k as u64);
        assert!(
            (v - want).abs() <= tol,
            "{name}({t}) = {v}, expected {want} (hit {k})"
        );
        checked += 1;
    }
    assert!(checked > 3, "{name}: only {checked} rows");
}

/// 0.5/(z - 0.5) driven by a unit constant: y[k] = 1 - 0.5^k (y[0] = 0: the state starts at 0
/// and the block is strictly proper). The coefficient lists give the same column.
#[test]
fn first_order_transfer_function_step_response() {
    let (rec, _) = run("simulation: {stop: 4, output_step: 0.25}\nblocks:\n  \
         one: {type: constant, value: 1}\n  \
         g: {type: discrete_transfer_fcn, tf: \"0.5/(z - 0.5)\", sample_time: 0.25, in: [one]}\n  \
         h: {type: discrete_transfer_fcn, num: [0.5], den: [1, -0.5], sample_time: 0.25, in: [one]}\n\
         record: [g, h]\n");
    assert_at_hits(&rec, "g", 0.25, 1e-15, |k| 1.0 - 0.5f64.powi(k as i32));
    assert_eq!(rec.column("g"), rec.column("h"));
    assert_eq!(rec.t.len(), 17);
}

/// With an offset the hits are at offset + k T and the output is 0 before the first one and
/// held between hits: y(t) = 1 - 0.5^k with k = floor((t - 0.125)/0.25), for t >= 0.125.
#[test]
fn an_offset_moves_the_hits_and_the_output_is_held_between_them() {
    let (rec, _) = run("simulation: {stop: 2, output_step: 0.0625}\nblocks:\n  \
         one: {type: constant, value: 1}\n  \
         g: {type: discrete_transfer_fcn, tf: \"0.5/(z - 0.5)\", sample_time: 0.25, offset: 0.125, in: [one]}\n\
         record: [g]\n");
    let g = rec.column("g").unwrap();
    for (&t, &v) in rec.t.iter().zip(g) {
        let want = if t < 0.125 {
            0.0
        } else {
            1.0 - 0.5f64.powi(((t - 0.125) / 0.25).floor() as i32)
        };
        assert!((v - want).abs() <= 1e-15, "g({t}) = {v}, expected {want}");
    }
}

/// A second-order strictly proper and a biproper transfer function on a sampled sine,
/// against their difference equations:
/// (z + 0.5)/(z - 0.5)^2:  y[k] = y[k-1] - 0.25 y[k-2] + u[k-1] + 0.5 u[k-2];
/// (2 z - 0.5)/(z - 0.25): y[k] = 0.25 y[k-1] + 2 u[k] - 0.5 u[k-1];
/// with u[k] = sin(k T), T = 0.25, and everything zero before k = 0.
#[test]
fn higher_order_and_biproper_transfer_functions_follow_their_difference_equations() {
    let (rec, _) = run("simulation: {stop: 10, output_step: 0.25}\nblocks:\n  \
         u: {type: sine}\n  \
         g2: {type: discrete_transfer_fcn, tf: \"(z + 0.5)/(z - 0.5)^2\", sample_time: 0.25, in: [u]}\n  \
         gb: {type: discrete_transfer_fcn, num: [2, -0.5], den: [1, -0.25], sample_time: 0.25, in: [u]}\n\
         record: [g2, gb]\n");
    let n = 41;
    let u: Vec<f64> = (0..n).map(|k| (k as f64 * 0.25).sin()).collect();
    let at = |v: &[f64], k: usize, back: usize| if k >= back { v[k - back] } else { 0.0 };
    let (mut y2, mut yb) = (vec![0.0; n], vec![0.0; n]);
    for k in 0..n {
        y2[k] = at(&y2, k, 1) - 0.25 * at(&y2, k, 2) + at(&u, k, 1) + 0.5 * at(&u, k, 2);
        yb[k] = 0.25 * at(&yb, k, 1) + 2.0 * u[k] - 0.5 * at(&u, k, 1);
    }
    assert_at_hits(&rec, "g2", 0.25, 1e-12, |k| y2[k as usize]);
    assert_at_hits(&rec, "gb", 0.25, 1e-12, |k| yb[k as usize]);
}

/// Two unit delays in a chain on a ramp, declared in either order: d1[k] = r((k-1) T),
/// d2[k] = r((k-2) T), `initial` (-1) before. Unlike two holds in a chain (equal at every hit,
/// tests/sample_hits.rs), each delay adds one sample: the second reads the first's output of
/// the same hit, which is the first's state from the hit before.
#[test]
fn a_unit_delay_chain_delays_one_sample_each_in_either_order() {
    let chain = [
        "  d1: {type: unit_delay, sample_time: 0.5, initial: -1, in: [r]}\n  d2: {type: unit_delay, sample_time: 0.5, initial: -1, in: [d1]}\n",
        "  d2: {type: unit_delay, sample_time: 0.5, initial: -1, in: [d1]}\n  d1: {type: unit_delay, sample_time: 0.5, initial: -1, in: [r]}\n",
    ];
    for blocks in chain {
        let (rec, _) = run(&format!(
            "simulation: {{stop: 4, output_step: 0.25}}\nblocks:\n  r: {{type: ramp, slope: 1}}\n{blocks}record: [d1, d2]\n"
        ));
        let delayed = |samples: u64| {
            move |k: u64| {
                if k >= samples {
                    (k - samples) as f64 * 0.5
                } else {
                    -1.0
                }
            }
        };
        assert_at_hits(&rec, "d1", 0.5, 0.0, delayed(1));
        assert_at_hits(&rec, "d2", 0.5, 0.0, delayed(2));
    }
}

/// A unit delay in a loop with a sum, y = delay(y + 1): Simulink's output-then-update order
/// gives y[k] = k. (Updating the state from the sum's value before the hit, as a one-pass
/// order would, gives 0, 1, 1, 1, ...)
#[test]
fn a_unit_delay_in_a_loop_updates_from_the_new_outputs() {
    let (rec, _) = run("simulation: {stop: 5, output_step: 0.5}\nblocks:\n  \
         one: {type: constant, value: 1}\n  \
         d: {type: unit_delay, sample_time: 0.5, in: [s]}\n  \
         s: {type: sum, signs: \"++\", in: [d, one]}\n\
         record: [d]\n");
    assert_at_hits(&rec, "d", 0.5, 0.0, |k| k as f64);
}

/// 10^6 samples: hits at k T (T = 1e-3) and at 5e-4 + k T up to stop = 1000, each computed
/// from the integer k. A counter (y = delay(y + 1)) at stop has counted every hit but the
/// last: 10^6 without the offset (hits k = 0..=10^6), 999999 with it (hits k = 0..=999999,
/// the next at 1000.0005 being past stop); 2·10^6 + 1 hits in all, each after the start's a
/// landing of its own. A unit delay of the clock shows the time of the hit
/// before the last, exactly as k T (+ offset) in f64: no drift from summing T.
#[test]
fn a_million_samples_land_exactly() {
    let (rec, stats) = run("simulation: {stop: 1000, output_step: 100}\nblocks:\n  \
         one: {type: constant, value: 1}\n  \
         clk: {type: clock}\n  \
         n: {type: unit_delay, sample_time: 1e-3, in: [ns]}\n  \
         ns: {type: sum, signs: \"++\", in: [n, one]}\n  \
         no: {type: unit_delay, sample_time: 1e-3, offset: 5e-4, in: [nos]}\n  \
         nos: {type: sum, signs: \"++\", in: [no, one]}\n  \
         tlast: {type: unit_delay, sample_time: 1e-3, in: [clk]}\n  \
         tlast_o: {type: unit_delay, sample_time: 1e-3, offset: 5e-4, in: [clk]}\n\
         record: [n, no, tlast, tlast_o]\n");
    let last = |name: &str| *rec.column(name).unwrap().last().unwrap();
    assert_eq!(*rec.t.last().unwrap(), 1000.0);
    assert_eq!(last("n"), 1e6);
    assert_eq!(last("no"), 999_999.0);
    assert_eq!(last("tlast"), 999_999.0 * 1e-3);
    assert_eq!(last("tlast_o"), 5e-4 + 999_998.0 * 1e-3);
    assert_eq!(stats.breakpoints, 2_000_000, "{stats:?}");
}

/// The three methods on a unit ramp, T = 0.25, gain K = 2, so u[k] = k T:
/// forward Euler  y[n] = K T^2 n (n - 1)/2 (sum of u[0..n-1]),
/// backward Euler y[n] = K T^2 n (n + 1)/2 (sum of u[1..n], y[0] = initial = 0),
/// trapezoidal    y[n] = K T^2 n^2 / 2 (exact on a ramp: K (nT)^2/2).
#[test]
fn discrete_integrator_methods_on_a_ramp() {
    let (rec, _) = run("simulation: {stop: 5, output_step: 0.25}\nblocks:\n  \
         r: {type: ramp}\n  \
         fe: {type: discrete_integrator, gain: 2, sample_time: 0.25, in: [r]}\n  \
         be: {type: discrete_integrator, method: backward_euler, gain: 2, sample_time: 0.25, in: [r]}\n  \
         tr: {type: discrete_integrator, method: trapezoidal, gain: 2, sample_time: 0.25, in: [r]}\n\
         record: [fe, be, tr]\n");
    let kt2 = 2.0 * 0.25 * 0.25;
    assert_at_hits(&rec, "fe", 0.25, 0.0, |n| {
        kt2 * (n * n.saturating_sub(1)) as f64 / 2.0
    });
    assert_at_hits(&rec, "be", 0.25, 0.0, |n| kt2 * (n * (n + 1)) as f64 / 2.0);
    assert_at_hits(&rec, "tr", 0.25, 0.0, |n| kt2 * (n * n) as f64 / 2.0);
}

/// Limits clip the output and (Simulink's state realisation) the state, so the output leaves
/// a limit as soon as the input turns: u = +1 until t = 1.5, then -1, T = 0.25, K = 1.
/// forward Euler, upper 0.6: y = min(nT, 0.6) up to the turn (0, .25, .5, .6, .6, .6, .6 at
/// n = 0..6), then x[7] = 0.6 - 0.25 = 0.35 (u[6] = -1 at the switching hit), 0.1, -0.15, ...
/// backward Euler, lower -0.6, on -u: y[n] = max(-nT, -0.6) for n <= 5, then at n = 6 (u
/// flips to +1 at the hit) -0.6 + 0.25 = -0.35, -0.1, ...
/// An initial value outside the limits is clipped (5 -> 0.6).
#[test]
fn discrete_integrator_limits_clip_and_release_at_once() {
    let (rec, _) = run("simulation: {stop: 2.5, output_step: 0.25}\nblocks:\n  \
         u: {type: step, time: 1.5, initial: 1, final: -1}\n  \
         nu: {type: gain, gain: -1, in: [u]}\n  \
         fe: {type: discrete_integrator, upper: 0.6, sample_time: 0.25, in: [u]}\n  \
         be: {type: discrete_integrator, method: backward_euler, lower: -0.6, sample_time: 0.25, in: [nu]}\n  \
         big: {type: discrete_integrator, initial: 5, upper: 0.6, sample_time: 0.25, in: [u]}\n\
         record: [fe, be, big]\n");
    let fe = [0.0, 0.25, 0.5, 0.6, 0.6, 0.6, 0.6, 0.35, 0.1, -0.15, -0.4];
    assert_at_hits(&rec, "fe", 0.25, 1e-15, |n| fe[n as usize]);
    let be = [
        0.0, -0.25, -0.5, -0.6, -0.6, -0.6, -0.35, -0.1, 0.15, 0.4, 0.65,
    ];
    assert_at_hits(&rec, "be", 0.25, 1e-15, |n| be[n as usize]);
    let big = [0.6, 0.6, 0.6, 0.6, 0.6, 0.6, 0.6, 0.35, 0.1, -0.15, -0.4];
    assert_at_hits(&rec, "big", 0.25, 1e-15, |n| big[n as usize]);
}

/// Forward Euler closes a loop without an algebraic loop: y = integral of (1 - y), T = 0.25:
/// y[k+1] = y[k] + 0.25 (1 - y[k]), so y[k] = 1 - 0.75^k. Backward Euler has direct
/// feedthrough, so the same loop is refused as an algebraic loop, as in Simulink.
#[test]
fn forward_euler_in_a_loop_and_backward_euler_refused() {
    let diagram = |method: &str| {
        format!(
            "simulation: {{stop: 5, output_step: 0.25}}\nblocks:\n  \
             one: {{type: constant, value: 1}}\n  \
             e: {{type: sum, signs: \"+-\", in: [one, y]}}\n  \
             y: {{type: discrete_integrator, method: {method}, sample_time: 0.25, in: [e]}}\n\
             record: [y]\n"
        )
    };
    let (rec, _) = run(&diagram("forward_euler"));
    assert_at_hits(&rec, "y", 0.25, 1e-15, |k| 1.0 - 0.75f64.powi(k as i32));
    let err = run_err(&diagram("backward_euler"));
    assert!(err.contains("algebraic loop"), "{err}");
}

/// A Jordan block A = [[0.5, 0.25], [0, 0.5]], no input path (B = 0), x[0] = [0, 1]:
/// A^k = [[0.5^k, 0.25 k 0.5^(k-1)], [0, 0.5^k]], so x1[k] = 0.25 k 0.5^(k-1),
/// x2[k] = 0.5^k; out1 = x1 + 2 u (D = 2) with u = 1, out2 = x2.
#[test]
fn discrete_state_space_free_response_and_feedthrough() {
    let (rec, _) = run("simulation: {stop: 4, output_step: 0.5}\nblocks:\n  \
         one: {type: constant, value: 1}\n  \
         ss: {type: discrete_state_space, a: [[0.5, 0.25], [0, 0.5]], b: [[0], [0]], c: [[1, 0], [0, 1]], d: [[2], [0]], initial: [0, 1], sample_time: 0.5, in: [one]}\n\
         record: [ss.out1, ss.out2]\n");
    assert_at_hits(&rec, "ss.out1", 0.5, 1e-15, |k| {
        let k = k as i32;
        0.25 * f64::from(k) * 0.5f64.powi(k - 1) + 2.0
    });
    assert_at_hits(&rec, "ss.out2", 0.5, 1e-15, |k| 0.5f64.powi(k as i32));
}

/// The same compiled model runs twice to the same rows: every discrete state returns to its
/// initial value at the start of a run.
#[test]
fn a_rerun_starts_from_the_initial_states() {
    let mut model = compile("simulation: {stop: 2, output_step: 0.25}\nblocks:\n  \
         r: {type: ramp}\n  \
         g: {type: discrete_transfer_fcn, tf: \"0.5/(z - 0.5)\", sample_time: 0.25, in: [r]}\n  \
         d: {type: unit_delay, initial: 3, sample_time: 0.25, in: [g]}\n  \
         i: {type: discrete_integrator, method: trapezoidal, initial: 1, sample_time: 0.25, in: [d]}\n  \
         ss: {type: discrete_state_space, a: 0.5, b: 1, c: 1, initial: [2], sample_time: 0.25, in: [i]}\n  \
         c: {type: pid, p: 0, i: 1, d: 0.5, n: 2, sample_time: 0.25, in: [ss]}\n\
         record: [g, d, i, ss.out1, c]\n")
    .unwrap();
    let mut first = MemoryRecorder::new();
    simulate(&mut model, &mut first).unwrap();
    let mut second = MemoryRecorder::new();
    simulate(&mut model, &mut second).unwrap();
    assert_eq!(first.columns, second.columns);
    // Each starts at its initial value: 0, 3, 1, 2; the PID (P = 0) at its derivative term
    // D N e[0] = 0.5 * 2 * 2 (forward Euler: the integral term starts at 0).
    assert_eq!(
        first.columns.iter().map(|c| c[0]).collect::<Vec<_>>(),
        [0.0, 3.0, 1.0, 2.0, 2.0]
    );
}

/// The response of `k` from `w` to `g = k` at `ω`, linearised at the start (`fields`: the
/// block's own, `inputs`: its `in:` list).
fn response_of(kind: &str, fields: &str, omegas: &[f64]) -> Vec<C> {
    let mut model = compile(&format!(
        "simulation: {{stop: 1}}\nblocks:\n  w: {{type: constant, value: 0}}\n  \
         k: {{type: {kind}{fields}, in: [w]}}\n  \
         g: {{type: gain, gain: 1, in: [k]}}\nrecord: [g]\n"
    ))
    .unwrap();
    let op = linear::initial_operating_point(&mut model).unwrap();
    let l = Linearization::new(&model, &op).unwrap();
    let sys = l
        .system(&[InputPoint::additive("w")], &["g".into()])
        .unwrap();
    omegas
        .iter()
        .map(|&w| sys.eval_omega(w).unwrap()[(0, 0)])
        .collect()
}

/// Frequencies over and beyond the Nyquist frequency π/T of T = 0.25 (4π), avoiding the
/// integrators' poles at ω = 2πm/T.
const OMEGAS: [f64; 6] = [0.01, 0.3, 1.0, 3.0, 10.0, 30.0];
const TS: f64 = 0.25;

fn z_at(w: f64) -> C {
    C::new(0.0, w * TS).exp()
}

fn assert_close(kind: &str, got: &[C], want: impl Fn(C) -> C, tol: f64) {
    for (&w, &g) in OMEGAS.iter().zip(got) {
        let h = want(z_at(w));
        assert!(
            (g - h).norm() <= tol * h.norm().max(1.0),
            "{kind} at ω = {w}: {g}, expected H(e^(jωT)) = {h}"
        );
    }
}

/// With z = e^(sT) the delay z^-1 is the exact e^(-sT): a linear discrete block's response at
/// s = jω is its H(z) at z = e^(jωT), to rounding.
#[test]
fn discrete_blocks_respond_as_their_transfer_function_at_z_equal_e_to_the_jwt() {
    let st = format!(", sample_time: {TS}");
    let one = C::new(1.0, 0.0);
    let got = response_of(
        "discrete_transfer_fcn",
        &format!("{st}, tf: \"0.5/(z - 0.5)\""),
        &OMEGAS,
    );
    assert_close("0.5/(z - 0.5)", &got, |z| 0.5 / (z - 0.5), 1e-12);
    let got = response_of("unit_delay", &format!("{st}, initial: 3"), &OMEGAS);
    assert_close("unit_delay", &got, |z| one / z, 1e-12);
    // Forward Euler with gain K: K T/(z - 1); backward K T z/(z - 1); trapezoidal
    // (K T/2)(z + 1)/(z - 1).
    let k = 3.0;
    for (method, h) in [
        (
            "forward_euler",
            Box::new(move |z: C| k * TS / (z - 1.0)) as Box<dyn Fn(C) -> C>,
        ),
        (
            "backward_euler",
            Box::new(move |z: C| k * TS * z / (z - 1.0)),
        ),
        (
            "trapezoidal",
            Box::new(move |z: C| 0.5 * k * TS * (z + 1.0) / (z - 1.0)),
        ),
    ] {
        let got = response_of(
            "discrete_integrator",
            &format!("{st}, gain: {k}, method: {method}, lower: -10, upper: 10"),
            &OMEGAS,
        );
        assert_close(method, &got, h, 1e-12);
    }
    // A 2-state example: C (zI - A)^-1 B + D with A = [[0.5, 0.25], [-0.125, 0.75]],
    // B = [1, 2]', C = [1, -1], D = 0.5. The inverse of the 2 x 2 written out:
    // (zI - A)^-1 = [[z - 0.75, 0.25], [-0.125, z - 0.5]] / ((z - 0.5)(z - 0.75) + 0.03125).
    let got = response_of(
        "discrete_state_space",
        &format!("{st}, a: [[0.5, 0.25], [-0.125, 0.75]], b: [[1], [2]], c: [[1, -1]], d: [[0.5]]"),
        &OMEGAS,
    );
    assert_close(
        "discrete_state_space",
        &got,
        |z| {
            let det = (z - 0.5) * (z - 0.75) + 0.03125;
            let x1 = ((z - 0.75) * 1.0 + 0.25 * 2.0) / det;
            let x2 = (-0.125 * 1.0 + (z - 0.5) * 2.0) / det;
            x1 - x2 + 0.5
        },
        1e-12,
    );
}

/// An integrator on its limit with its input driving into it has no sensitivity (as
/// `saturation`); the analysis reports the mode.
#[test]
fn a_discrete_integrator_on_its_limit_has_zero_sensitivity() {
    let mut model = compile(
        "simulation: {stop: 1}\nblocks:\n  w: {type: constant, value: 1}\n  \
         k: {type: discrete_integrator, sample_time: 0.25, initial: 2, upper: 2, in: [w]}\n  \
         g: {type: gain, gain: 1, in: [k]}\nrecord: [g]\n",
    )
    .unwrap();
    let op = linear::initial_operating_point(&mut model).unwrap();
    let l = Linearization::new(&model, &op).unwrap();
    let sys = l
        .system(&[InputPoint::additive("w")], &["g".into()])
        .unwrap();
    assert_eq!(sys.eval_omega(1.0).unwrap()[(0, 0)], C::new(0.0, 0.0));
    assert_eq!(sys.modes[0].mode, "at upper limit");
}

/// The discrete PID (parallel, P = 2, I = 1, D = 0.25, N = 4, T = 0.25) is
/// H(z) = P + I F_i(z) + D N/(1 + N F_d(z)) at z = e^(jωT), F = T/(z - 1) (forward Euler),
/// T z/(z - 1) (backward Euler) or (T/2)(z + 1)/(z - 1) (trapezoidal); in the 2DOF form the
/// response from r is P b + I F_i + D N c/(1 + N F_d) and from y its negative with b = c = 1.
#[test]
fn a_discrete_pid_responds_as_its_z_domain_formula() {
    let (p, i, d, n) = (2.0, 1.0, 0.25, 4.0);
    let f = |method: &str, z: C| -> C {
        match method {
            "forward_euler" => TS / (z - 1.0),
            "backward_euler" => TS * z / (z - 1.0),
            _ => 0.5 * TS * (z + 1.0) / (z - 1.0),
        }
    };
    for (mi, md) in [
        ("forward_euler", "forward_euler"),
        ("backward_euler", "trapezoidal"),
        ("trapezoidal", "backward_euler"),
    ] {
        let got = response_of(
            "pid",
            &format!(
                ", sample_time: {TS}, p: {p}, i: {i}, d: {d}, n: {n}, \
                 integrator_method: {mi}, filter_method: {md}"
            ),
            &OMEGAS,
        );
        assert_close(
            "pid",
            &got,
            |z| p + i * f(mi, z) + d * n / (1.0 + n * f(md, z)),
            1e-12,
        );
    }
    // 2DOF, b = 0.5, c = 0: from r, P b + I F_i(z); from y, -(P + I F_i + D N/(1 + N F_d)).
    let mut model = compile(&format!(
        "simulation: {{stop: 1}}\nblocks:\n  r: {{type: constant, value: 0}}\n  \
         y: {{type: constant, value: 0}}\n  \
         k: {{type: pid, dof: 2, b: 0.5, c: 0, sample_time: {TS}, p: {p}, i: {i}, d: {d}, n: {n}, in: [r, y]}}\n\
         record: [k]\n"
    ))
    .unwrap();
    let op = linear::initial_operating_point(&mut model).unwrap();
    let l = Linearization::new(&model, &op).unwrap();
    let sys = l
        .system(
            &[InputPoint::additive("r"), InputPoint::additive("y")],
            &["k".into()],
        )
        .unwrap();
    for &w in &OMEGAS {
        let z = z_at(w);
        let h = sys.eval_omega(w).unwrap();
        let fe = f("forward_euler", z);
        let from_r = p * 0.5 + i * fe;
        let from_y = -(p + i * fe + d * n / (1.0 + n * fe));
        assert!(
            (h[(0, 0)] - from_r).norm() <= 1e-12 * from_r.norm().max(1.0),
            "r at {w}"
        );
        assert!(
            (h[(0, 1)] - from_y).norm() <= 1e-12 * from_y.norm().max(1.0),
            "y at {w}"
        );
    }
}

/// The hold's describing approximation: (1 - e^(-jωT))/(jωT), the gain from a sine to the
/// staircase's component at its own frequency.
#[test]
fn the_zero_order_hold_reports_its_describing_approximation() {
    let got = response_of("zero_order_hold", &format!(", sample_time: {TS}"), &OMEGAS);
    for (&w, &g) in OMEGAS.iter().zip(&got) {
        let jwt = C::new(0.0, w * TS);
        let h = (1.0 - (-jwt).exp()) / jwt;
        assert!((g - h).norm() <= 1e-12, "ω = {w}: {g}, expected {h}");
    }
}

/// A discrete PID (P = 2, I = 1, D = 0.25, N = 4, T = 0.125, so N T = 0.5) around a
/// continuous integrator plant y' = u, r = 1: the controller's output is held between hits, so
/// the plant is exactly y[k+1] = y[k] + T u[k]. The controller's three terms, with
/// e[k] = 1 - y[k] and everything zero before k = 0, are the difference equations of their
/// transfer functions in z (Simulink's discrete PID):
/// integral, I F(z) e: forward Euler i[k] = i[k-1] + I T e[k-1]; backward Euler
///   i[k] = i[k-1] + I T e[k]; trapezoidal i[k] = i[k-1] + I T (e[k] + e[k-1])/2;
/// derivative, D N/(1 + N F(z)) e = D N (z - 1)/((z - 1) + N F'(z)) e:
///   forward Euler d[k] = (1 - N T) d[k-1] + D N (e[k] - e[k-1]);
///   backward Euler (1 + N T) d[k] = d[k-1] + D N (e[k] - e[k-1]);
///   trapezoidal (1 + N T/2) d[k] = (1 - N T/2) d[k-1] + D N (e[k] - e[k-1]);
/// u[k] = P e[k] + i[k] + d[k]. Checked to 1e-12 (the same sums, in another order).
#[test]
fn discrete_pid_around_an_integrator_follows_its_difference_equations() {
    let (p, i, d, n, ts) = (2.0, 1.0, 0.25, 4.0, 0.125);
    let methods = ["forward_euler", "backward_euler", "trapezoidal"];
    for (mi, md) in [(0, 0), (1, 2), (2, 1), (1, 1)] {
        let (rec, _) = run(&format!(
            "simulation: {{stop: 4, output_step: 0.125}}\nblocks:\n  \
             r: {{type: constant, value: 1}}\n  \
             e: {{type: sum, signs: \"+-\", in: [r, y]}}\n  \
             c: {{type: pid, p: {p}, i: {i}, d: {d}, n: {n}, sample_time: {ts}, integrator_method: {}, filter_method: {}, in: [e]}}\n  \
             y: {{type: integrator, in: [c]}}\n\
             record: [c, y]\n",
            methods[mi], methods[md]
        ));
        let steps = 33;
        let (mut y, mut e_prev, mut i_prev, mut d_prev) = (0.0, 0.0, 0.0, 0.0);
        let mut u = Vec::with_capacity(steps);
        let mut ys = Vec::with_capacity(steps);
        for _ in 0..steps {
            let e = 1.0 - y;
            let ik = match mi {
                0 => i_prev + i * ts * e_prev,
                1 => i_prev + i * ts * e,
                _ => i_prev + i * ts * (e + e_prev) / 2.0,
            };
            let dk = match md {
                0 => (1.0 - n * ts) * d_prev + d * n * (e - e_prev),
                1 => (d_prev + d * n * (e - e_prev)) / (1.0 + n * ts),
                _ => ((1.0 - n * ts / 2.0) * d_prev + d * n * (e - e_prev)) / (1.0 + n * ts / 2.0),
            };
            let uk = p * e + ik + dk;
            u.push(uk);
            ys.push(y);
            y += ts * uk;
            (e_prev, i_prev, d_prev) = (e, ik, dk);
        }
        let label = format!("{} / {}", methods[mi], methods[md]);
        let (c, yc) = (rec.column("c").unwrap(), rec.column("y").unwrap());
        for (row, &t) in rec.t.iter().enumerate() {
            let k = (t / ts).round() as usize;
            assert!(
                (c[row] - u[k]).abs() <= 1e-12,
                "{label}: u({t}) = {}, expected {}",
                c[row],
                u[k]
            );
            assert!(
                (yc[row] - ys[k]).abs() <= 1e-12,
                "{label}: y({t}) = {}, expected {}",
                yc[row],
                ys[k]
            );
        }
    }
}

/// Saturation and anti-windup of the discrete PID (I only, forward Euler, T = 0.125,
/// upper 0.3): e = 1 until t = 1, then -1. The output is min(x_i, 0.3) with x_i[k+1] = x_i[k] +
/// T q[k]: without anti-windup q = e, so x_i reaches 8 T = 1 at k = 8 and the output stays
/// at 0.3 until x_i falls below it, x_i[k] = 1 - (k - 8) T, i.e. 0.25 at k = 14; with clamping
/// q = 0 while the output is saturated and e > 0, so x_i stops at 3 T = 0.375 and the output
/// leaves the limit at once when e turns: 0.25 at k = 9; with back-calculation (kb = 2)
/// q = e + kb (u - v), written out below.
#[test]
fn discrete_pid_anti_windup() {
    let run_with = |aw: &str| {
        let (rec, _) = run(&format!(
            "simulation: {{stop: 2.5, output_step: 0.125}}\nblocks:\n  \
             e: {{type: step, time: 1, initial: 1, final: -1}}\n  \
             c: {{type: pid, p: 0, i: 1, upper: 0.3, sample_time: 0.125, {aw}in: [e]}}\n\
             record: [c]\n"
        ));
        rec.column("c").unwrap().to_vec()
    };
    let ts = 0.125;
    let expected = |q: &dyn Fn(f64, f64, f64) -> f64| {
        let mut x: f64 = 0.0;
        (0..=20)
            .map(|k| {
                let e = if k < 8 { 1.0 } else { -1.0 };
                let u = x.min(0.3);
                x += ts * q(e, u, x);
                u
            })
            .collect::<Vec<f64>>()
    };
    let none = run_with("");
    assert_eq!(none, expected(&|e, _, _| e));
    assert_eq!(none[14], 0.25);
    assert_eq!(none[13], 0.3);
    let clamping = run_with("anti_windup: clamping, ");
    assert_eq!(
        clamping,
        expected(&|e, _, v| if v > 0.3 && e > 0.0 { 0.0 } else { e })
    );
    assert_eq!((clamping[8], clamping[9]), (0.3, 0.25));
    let back = run_with("anti_windup: back_calculation, kb: 2, ");
    let want = expected(&|e, u, v| e + 2.0 * (u - v));
    for (k, (got, want)) in back.iter().zip(&want).enumerate() {
        assert!((got - want).abs() <= 1e-15, "k = {k}: {got} vs {want}");
    }
}
