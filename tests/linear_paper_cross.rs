//! More of the linear-analysis identities on the shipped files: both Fig. 1 variants give
//! F_c and F_ff; with Km != Ks the setpoint leaks into d_f (Remark 3); and a sine simulated
//! through the shipped Fig. 3 file reaches the amplitude and phase the exact frequency
//! response predicts.

use blocksim_engine::compile::compile_file_with;
use blocksim_engine::compile::options::OptionOverrides;
use blocksim_engine::linear::freq::Complex;
use blocksim_engine::linear::InputPoint;
use blocksim_engine::load::spec::{BlockSpec, Inputs, Value};
use blocksim_engine::run::record::MemoryRecorder;
use blocksim_engine::run::sim::simulate;
use proptest::prelude::*;

mod common;
use common::{diagram, lin};

type C = Complex<f64>;

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, .. ProptestConfig::default() })]

    /// Fig. 1, nominal (a = am, Ks = Km) and with the limits out of reach (the saturations
    /// linearize to slope 1): both variants give y/w = F_c = 1/(1 + Tc s)^2 and
    /// u/w = F_ff = (s^2 + am s)/(Km (1 + Tc s)^2) (7). Relative 1e-9: the responses are sums
    /// of a few terms of their own size, rounding is ~1e-15.
    #[test]
    fn fig01_both_variants(tc in 0.2f64..2.0, ks in 0.5f64..2.0, am in -0.3f64..0.3, lw in -3.0f64..3.0) {
        let l = lin("fig01_feedforward.yaml", &[
            ("Tc", tc.to_string()), ("Ks", ks.to_string()), ("a", am.to_string()), ("am", am.to_string()),
            ("Umin", "-1e9".into()), ("Umax", "1e9".into()),
        ]);
        let outs: Vec<String> = ["plant_tf.y", "u_tf", "plant_pl.y", "u_pl"].iter().map(|s| s.to_string()).collect();
        let sys = l.system(&[InputPoint::additive("w")], &outs).unwrap();
        let omega = 10f64.powf(lw) / tc;
        let s = C::new(0.0, omega);
        let h = sys.eval(s).unwrap();
        let lag = C::new(1.0, 0.0) + s * tc;
        let fc = C::new(1.0, 0.0) / (lag * lag);
        let fff = (s * s + s * am) / (lag * lag * ks);
        for (i, exact) in [(0, fc), (1, fff), (2, fc), (3, fff)] {
            let err = (h[(i, 0)] - exact).norm();
            prop_assert!(err <= 1e-9 * exact.norm() + 1e-14, "{}: {} vs {} at w = {omega}", outs[i], h[(i, 0)], exact);
        }
    }

    /// Remark 3 in the frequency domain: nominally w -> d_f is zero (to rounding, N2); with
    /// Km != Ks it is not. The bound 1e-6 is far above the nominal rounding level (measured
    /// below 1e-12 of the loop's terms) and far below the leak (|1 - Ks/Km| of order 0.1 times
    /// a response of order 1 near the bandwidth).
    #[test]
    fn fig03_gain_error_leaks_the_setpoint_into_d_f(km in prop_oneof![0.6f64..0.9, 1.1f64..1.5], lw in -1.0f64..0.5) {
        let omega = 10f64.powf(lw);
        let s = C::new(0.0, omega);
        let nominal = lin("fig03_rm_dtc_dipdt.yaml", &[]);
        let sys = nominal.system(&[InputPoint::additive("w")], &["ctrl.d_f".to_string()]).unwrap();
        let h0 = sys.eval(s).unwrap()[(0, 0)].norm();
        prop_assert!(h0 < 1e-9, "nominal w -> d_f = {h0} at w = {omega}");
        let off = lin("fig03_rm_dtc_dipdt.yaml", &[("Km", km.to_string())]);
        let sys = off.system(&[InputPoint::additive("w")], &["ctrl.d_f".to_string()]).unwrap();
        let h = sys.eval(s).unwrap()[(0, 0)].norm();
        prop_assert!(h > 1e-6, "Km = {km}: w -> d_f = {h} at w = {omega}");
    }
}

/// The shipped Fig. 3 file with its `d_i` step replaced by a unit sine (the same file, one
/// source swapped through the loader's spec edit) is simulated for long enough that the
/// transient is gone (the loop's slowest pole ~ 1/Tc = 1.25/s: after 60 s it is below
/// e^-60); a least-squares fit of a sin + b cos over the last whole periods gives the
/// amplitude and phase of y, against |H| and arg H of `d_i -> plant.y` from the linear
/// analysis. Within 1e-4 (the simulation runs at rtol 1e-10).
#[test]
fn fig03_sine_matches_the_frequency_response() {
    for omega in [0.3, 1.0, 3.0] {
        let l = lin("fig03_rm_dtc_dipdt.yaml", &[]);
        let sys = l
            .system(&[InputPoint::additive("d_i")], &["plant.y".to_string()])
            .unwrap();
        let h = sys.eval(C::new(0.0, omega)).unwrap()[(0, 0)];

        let edit = |spec: &mut blocksim_engine::load::spec::DiagramSpec| {
            // Only the figure file's `d_i` step (the plant subsystem has an inport of that name).
            if let Some(b) = spec.blocks.get_mut("d_i").filter(|b| b.kind == "step") {
                let mut sine = BlockSpec {
                    kind: "sine".into(),
                    inputs: Inputs::None,
                    fields: Default::default(),
                };
                sine.fields
                    .insert("frequency".to_string(), Value::Number(omega));
                *b = sine;
            }
        };
        let sets = [
            ("W".to_string(), "0".to_string()),
            ("Do".to_string(), "0".to_string()),
            ("stop".to_string(), "120".to_string()),
        ];
        let mut m = compile_file_with(
            &diagram("fig03_rm_dtc_dipdt.yaml"),
            &sets,
            &blocksim::registry(),
            &edit,
        )
        .unwrap();
        let tight = OptionOverrides {
            rtol: Some(1e-10),
            atol: Some(1e-12),
            output_step: Some(0.01),
            ..Default::default()
        };
        m.apply_overrides(&tight).unwrap();
        let mut rec = MemoryRecorder::new();
        simulate(&mut m, &mut rec).unwrap();
        let y = rec.column("plant.y").unwrap();
        let period = 2.0 * std::f64::consts::PI / omega;
        let t_end = 120.0;
        let t0 = t_end - (40.0 / period).floor().max(1.0) * period;
        // Normal equations of y = a sin(wt) + b cos(wt).
        let (mut ss, mut sc, mut cc, mut ys, mut yc) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (t, v) in rec.t.iter().zip(y) {
            if *t >= t0 {
                let (sn, cs) = (omega * t).sin_cos();
                ss += sn * sn;
                sc += sn * cs;
                cc += cs * cs;
                ys += v * sn;
                yc += v * cs;
            }
        }
        let det = ss * cc - sc * sc;
        let a = (ys * cc - yc * sc) / det;
        let b = (yc * ss - ys * sc) / det;
        // y = |H| sin(wt + arg H) = |H| cos(arg H) sin(wt) + |H| sin(arg H) cos(wt).
        let fitted = C::new(a, b);
        let err = (fitted - h).norm();
        assert!(
            err <= 1e-4 * h.norm().max(1e-3),
            "w = {omega}: simulated {fitted}, predicted {h}, error {err:e}"
        );
    }
}
