//! Linear analysis on small fixtures (tests/fixtures/linear/): exact responses with delays,
//! loops against closed forms, the internal-delay state space against the direct evaluation,
//! Padé export, nonlinear blocks at their operating points, errors with near matches, and a
//! time-domain cross-check of `freq` by simulating a sine.

use std::path::PathBuf;

use blocksim_engine::compile::{compile_file, Model};
use blocksim_engine::linear::freq::{self, Complex};
use blocksim_engine::linear::{self, InputPoint, LinearError, Linearization};
use blocksim_engine::run::record::MemoryRecorder;
use blocksim_engine::run::sim::simulate;
use proptest::prelude::*;

type C = Complex<f64>;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/linear")
        .join(name)
}

fn model(name: &str, sets: &[(&str, String)]) -> Model {
    let overrides: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    compile_file(&fixture(name), &overrides, &blocksim::registry())
        .unwrap_or_else(|e| panic!("{e}"))
}

fn lin(name: &str, sets: &[(&str, String)]) -> Linearization {
    let mut m = model(name, sets);
    let op = linear::initial_operating_point(&mut m).unwrap();
    Linearization::new(&m, &op).unwrap()
}

fn jw(w: f64) -> C {
    C::new(0.0, w)
}

fn rel(a: C, b: C) -> f64 {
    (a - b).norm() / b.norm().max(1e-300)
}

/// The state-space form evaluates `C (sI - A)^-1 B + D` and closes the delays: its rounding
/// is relative to the largest of those terms (O(1) here), not to a small result.
fn close_ss(a: C, b: C) -> bool {
    (a - b).norm() <= 1e-10 * b.norm() + 1e-14
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// `K e^(-sD)/(1 + T s)`: exact at any ω, and the state space agrees.
    #[test]
    fn first_order_lag_with_delay(k in 0.1f64..10.0, t in 0.01f64..10.0, d in 0.0f64..5.0, lw in -3.0f64..3.0) {
        let l = lin("tf_delay.yaml", &[("K", k.to_string()), ("T", t.to_string()), ("D", d.to_string())]);
        let sys = l.system(&[InputPoint::additive("w")], &["y".into(), "g".into()]).unwrap();
        let w = 10f64.powf(lw) / t;
        let h = sys.eval_omega(w).unwrap();
        let exact = C::new(k, 0.0) * (-jw(w) * d).exp() / (C::new(1.0, 0.0) + jw(w) * t);
        prop_assert!(rel(h[(0, 0)], exact) < 1e-13, "{} vs {exact}", h[(0, 0)]);
        let exact_g = C::new(k, 0.0) / (C::new(1.0, 0.0) + jw(w) * t);
        prop_assert!(rel(h[(1, 0)], exact_g) < 1e-13);
        let ss = sys.state_space().unwrap();
        prop_assert_eq!(ss.delays.len(), usize::from(d > 0.0));
        let hs = ss.eval(jw(w)).unwrap();
        prop_assert!(close_ss(hs[(0, 0)], exact), "{} vs {exact}", hs[(0, 0)]);
    }

    /// A loop with a delay: `y/r = G/(1+G)`, `y/d_i = P/(1+G)`, the loop at `u` gives `L = G`.
    #[test]
    fn feedback_loop_with_delay(kp in 0.05f64..2.0, t in 0.05f64..5.0, d in 0.0f64..3.0, lw in -3.0f64..3.0) {
        let l = lin("loop_delay.yaml", &[("Kp", kp.to_string()), ("T", t.to_string()), ("D", d.to_string())]);
        let w = 10f64.powf(lw);
        let s = jw(w);
        let one = C::new(1.0, 0.0);
        let p = (-s * d).exp() / (s * (one + s * t));
        let g = p * kp;
        let sys = l.system(&[InputPoint::additive("r"), InputPoint::additive("d_i")], &["y".into(), "u".into()]).unwrap();
        let h = sys.eval(s).unwrap();
        prop_assert!(rel(h[(0, 0)], g / (one + g)) < 1e-12, "{} vs {}", h[(0, 0)], g / (one + g));
        prop_assert!(rel(h[(0, 1)], p / (one + g)) < 1e-12);
        prop_assert!(rel(h[(1, 0)], C::new(kp, 0.0) / (one + g)) < 1e-12);
        // The internal-delay state space gives the same matrix.
        let hs = sys.state_space().unwrap().eval(s).unwrap();
        for (a, b) in hs.iter().zip(h.iter()) {
            prop_assert!(close_ss(*a, *b), "{a} vs {b}");
        }
        // The loop opened at u.
        let ls = freq::loop_transfer(&l, "u").unwrap();
        prop_assert!(rel(ls.eval(w).unwrap(), g) < 1e-12);
        // Opened at the delay's input: the same loop, and the state space agrees.
        let ls = freq::loop_transfer(&l, "up").unwrap();
        prop_assert!(rel(ls.eval(w).unwrap(), g) < 1e-12);
        let hs = ls.sys.state_space().unwrap().eval(s).unwrap();
        prop_assert!(close_ss(-hs[(0, 0)], g), "{} vs {g}", -hs[(0, 0)]);
    }
}

#[test]
fn loop_measures_match_the_closed_form() {
    // L = Kp e^(-sD)/(s (1 + T s)), a gain high enough for a resonant peak of |T|.
    let (kp, t, d) = (0.8, 0.5, 0.7);
    let l = lin("loop_delay.yaml", &[("Kp", kp.to_string())]);
    let ls = freq::loop_transfer(&l, "u").unwrap();
    let grid = freq::log_space(1e-3, 1e2, 300).unwrap();
    let m = freq::loop_measures(|w| ls.eval(w), &grid).unwrap();
    let closed = |w: f64| {
        let s = jw(w);
        (-s * d).exp() * kp / (s * (C::new(1.0, 0.0) + s * t))
    };
    // Gain crossover: Kp = w sqrt(1 + (wT)^2).
    let wc = ((-1.0 + (1.0f64 + 4.0 * (kp * t).powi(2)).sqrt()) / (2.0 * t * t)).sqrt();
    let pm = m.phase_margin.unwrap();
    assert!((pm.omega - wc).abs() < 1e-10 * wc, "{} vs {wc}", pm.omega);
    let pm_exact = 180.0 - 90.0 - (wc * t).atan().to_degrees() - (wc * d).to_degrees();
    assert!(
        (pm.margin - pm_exact).abs() < 1e-8,
        "{} vs {pm_exact}",
        pm.margin
    );
    // Phase crossover: pi/2 = atan(wT) + wD.
    let gm = m.gain_margin.unwrap();
    let f = |w: f64| (w * t).atan() + w * d - std::f64::consts::FRAC_PI_2;
    assert!(f(gm.omega).abs() < 1e-10);
    assert!((gm.margin + 20.0 * closed(gm.omega).norm().log10()).abs() < 1e-9);
    // M_s, M_t: a brute-force maximum on a very fine grid around the reported peak.
    for (peak, g) in [(m.ms, 0), (m.mt, 1)] {
        let fine = freq::log_space(peak.omega * 0.9, peak.omega * 1.1, 100_001).unwrap();
        let best = fine
            .iter()
            .map(|&w| {
                let lv = closed(w);
                let den = C::new(1.0, 0.0) + lv;
                if g == 0 {
                    (C::new(1.0, 0.0) / den).norm()
                } else {
                    (lv / den).norm()
                }
            })
            .fold(0.0, f64::max);
        assert!(
            peak.value >= best * (1.0 - 1e-12),
            "{} < {best}",
            peak.value
        );
        assert!(peak.value - best < 1e-9 * best);
        assert!(!peak.at_grid_end);
    }
}

#[test]
fn margins_of_an_unstable_loop() {
    // A gain so high the loop with delay is unstable: the phase margin is negative and the gain
    // margin is negative in dB, both read off the Nyquist curve.
    let l = lin("loop_delay.yaml", &[("Kp", "3".into())]);
    let ls = freq::loop_transfer(&l, "u").unwrap();
    let grid = freq::log_space(1e-2, 1e2, 400).unwrap();
    let m = freq::loop_measures(|w| ls.eval(w), &grid).unwrap();
    assert!(m.phase_margin.unwrap().margin < 0.0);
    assert!(m.gain_margin.unwrap().margin < 0.0);
}

#[test]
fn pade_export_approximates_the_delays() {
    let l = lin("loop_delay.yaml", &[]);
    let sys = l
        .system(&[InputPoint::additive("r")], &["y".into()])
        .unwrap();
    let ss = sys.state_space().unwrap();
    assert_eq!(ss.delays.len(), 1);
    let p = ss.pade(6).unwrap();
    assert!(p.delays.is_empty());
    assert_eq!(p.states.len(), ss.states.len() + 6);
    for &w in &[0.01, 0.1, 0.5, 1.0] {
        let exact = sys.eval_omega(w).unwrap()[(0, 0)];
        let approx = p.eval(jw(w)).unwrap()[(0, 0)];
        assert!(rel(approx, exact) < 1e-8, "w {w}: {approx} vs {exact}");
    }
    let json = p.to_json();
    assert!(json.contains("\"pade\": {\"order\": 6}"));
    let json = ss.to_json();
    assert!(json.contains("\"delays\": [{\"block\": \"dly\", \"delay\": 0.7, \"input\": \"up\", \"output\": \"dly\"}]"), "{json}");
}

#[test]
fn saturation_slope_follows_the_operating_point() {
    // Inside the limits: slope 1, mode "linear"; product p = c * y has dp = y0 dc + c0 dy.
    for (c, slope, mode) in [
        (0.2, 1.0, "linear"),
        (3.0, 0.0, "at upper limit"),
        (-2.0, 0.0, "at lower limit"),
    ] {
        let l = lin("saturation.yaml", &[("c", c.to_string())]);
        let sys = l
            .system(&[InputPoint::additive("c")], &["y".into(), "p".into()])
            .unwrap();
        let sat: Vec<_> = sys.modes.iter().filter(|m| m.block == "sat").collect();
        assert_eq!(sat.len(), 1);
        assert_eq!(sat[0].mode, mode);
        assert_eq!(sat[0].kind, "saturation");
        let w = 0.7;
        let h = sys.eval_omega(w).unwrap();
        let g = C::new(slope, 0.0) / (C::new(1.0, 0.0) + jw(w));
        assert!((h[(0, 0)] - g).norm() < 1e-14, "c = {c}");
        // y0 = 0 at the initial point, so dp = c0 dy.
        assert!((h[(1, 0)] - g * c).norm() < 1e-14, "c = {c}");
    }
}

#[test]
fn unknown_names_suggest_near_matches() {
    let l = lin("loop_delay.yaml", &[]);
    let err = l
        .system(&[InputPoint::additive("d_j")], &["y".into()])
        .unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(
            err,
            LinearError::UnknownSignal {
                what: "input point",
                ..
            }
        ),
        "{msg}"
    );
    assert!(
        msg.contains("`d_j`") && msg.contains("did you mean 'd_i'"),
        "{msg}"
    );
    let err = l
        .system(&[InputPoint::additive("r")], &["dlly".into()])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("output `dlly`") && err.contains("'dly'"),
        "{err}"
    );
    let err = freq::loop_transfer(&l, "uu").unwrap_err().to_string();
    assert!(
        err.contains("loop-opening point `uu`") && err.contains("'u'"),
        "{err}"
    );
}

#[test]
fn a_block_without_linear_model_is_named_only_on_the_path() {
    let l = lin("no_model.yaml", &[]);
    let err = l
        .system(&[InputPoint::additive("w")], &["sum".into()])
        .unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, LinearError::NoLinearModel { .. }), "{msg}");
    assert!(
        msg.contains("block `h` (variable_transport_delay) has no linear model"),
        "{msg}"
    );
    // The other path does not pass through the hold.
    let sys = l
        .system(&[InputPoint::additive("v")], &["sum".into()])
        .unwrap();
    assert!((sys.eval_omega(1.0).unwrap()[(0, 0)] - C::new(3.0, 0.0)).norm() < 1e-15);
    assert!(
        sys.states.is_empty(),
        "the lag is not on the path: {:?}",
        sys.states
    );
}

#[test]
fn operating_point_at_a_later_time() {
    // The saturation's input is 3 throughout: at its upper limit; the lag has moved by t = 0.5.
    let mut m = model("saturation.yaml", &[("c", "3".into())]);
    let op = linear::operating_point_at(&mut m, 0.5).unwrap();
    assert_eq!(op.t, 0.5);
    let l = Linearization::new(&m, &op).unwrap();
    let sys = l
        .system(&[InputPoint::additive("c")], &["p".into()])
        .unwrap();
    // y(0.5) = 1 - e^-0.5 (the saturated input is 1): dp = y0 dc + c0 dy, dy = 0.
    let y0 = 1.0 - (-0.5f64).exp();
    let h = sys.eval_omega(0.3).unwrap()[(0, 0)];
    assert!((h - C::new(y0, 0.0)).norm() < 1e-6, "{h} vs {y0}");
    assert!(linear::operating_point_at(&mut m, -1.0).is_err());
}

/// Least-squares fit of `a sin(wt) + b cos(wt) + c` over the samples with `t >= t0`.
fn fit_sine(t: &[f64], y: &[f64], w: f64, t0: f64) -> C {
    let mut m = [[0.0f64; 3]; 3];
    let mut r = [0.0f64; 3];
    for (&tk, &yk) in t.iter().zip(y) {
        if tk < t0 {
            continue;
        }
        let phi = [(w * tk).sin(), (w * tk).cos(), 1.0];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += phi[i] * phi[j];
            }
            r[i] += phi[i] * yk;
        }
    }
    // Solve the 3x3 normal equations (Cramer).
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(&m);
    let mut x = [0.0; 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut mk = m;
        for i in 0..3 {
            mk[i][k] = r[i];
        }
        *xk = det(&mk) / d;
    }
    // a sin + b cos = Im((a + j b) e^(jwt)) for input sin(wt) = Im(e^(jwt)): H = a + j b.
    C::new(x[0], x[1])
}

#[test]
fn a_simulated_sine_reaches_the_predicted_amplitude_and_phase() {
    for &w in &[0.3, 1.0, 3.0] {
        let mut m = model("sine_loop.yaml", &[("W", w.to_string())]);
        let lin = {
            let op = linear::initial_operating_point(&mut m).unwrap();
            Linearization::new(&m, &op).unwrap()
        };
        let sys = lin
            .system(&[InputPoint::additive("r")], &["y".into()])
            .unwrap();
        let h = sys.eval_omega(w).unwrap()[(0, 0)];
        let mut m = model("sine_loop.yaml", &[("W", w.to_string())]);
        let mut rec = MemoryRecorder::new();
        simulate(&mut m, &mut rec).unwrap();
        let t = &rec.t;
        let y = rec.column("y").unwrap();
        // The slowest closed-loop pole decays well before the last 10 periods of 80 s.
        let periods = 10.0 * 2.0 * std::f64::consts::PI / w;
        let fit = fit_sine(t, y, w, t[t.len() - 1] - periods.min(40.0));
        let (mag_err, phase_err) = (
            (fit.norm() - h.norm()).abs() / h.norm(),
            (fit.arg() - h.arg()).abs(),
        );
        assert!(
            mag_err < 1e-7 && phase_err < 1e-7,
            "w {w}: simulated {fit} vs predicted {h} ({mag_err:e}, {phase_err:e})"
        );
    }
}
