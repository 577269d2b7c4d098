//! Fig. 3 (diagrams/fig03_rm_dtc_dipdt.yaml), nominal case (Km = Ks, Tm = Tm1 = Tm2 = Td, a = 0,
//! limits inactive), against the exact identities N1-N3 and Remark 3 of docs/paper.md.

mod common;

use common::{col, max_abs, max_error, num, run_diagram, Tight};
use proptest::prelude::*;

const FILE: &str = "fig03_rm_dtc_dipdt.yaml";

/// The overrides of one nominal run. The stabilizer is (27) for Td >= 0.1; below that (27)
/// grows like 1/Td^2 and the loop gets stiff for no benefit, so there it is the primary loop's
/// PD (Fig. 4, (21)): N1 and N2 hold whatever the stabilizer is.
fn nominal(ks: f64, td: f64, tc: f64, to: f64) -> Vec<(&'static str, String)> {
    let mut sets = vec![
        ("Ks", num(ks)),
        ("Td", num(td)),
        ("Tc", num(tc)),
        ("To", num(to)),
    ];
    if td < 0.1 {
        sets.extend([
            ("Kp", "KP".into()),
            ("Kd", "KD".into()),
            ("Tfd", "0.2".into()),
        ]);
    }
    sets
}

/// Double-pole step response 1 - (1 + t/T) e^(-t/T), zero for t <= 0.
fn double_pole_step(t: f64, tc: f64) -> f64 {
    if t <= 0.0 {
        0.0
    } else {
        1.0 - (1.0 + t / tc) * (-t / tc).exp()
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, .. ProptestConfig::default() })]

    /// N1, the observer identity: with a setpoint step at 1 and an input disturbance step D at
    /// di_time, d_f = Q_i e^(-Td s) d_i exactly, whatever w and u_s do:
    /// d_f(t) = D [1 - (1 + t'/To) e^(-t'/To)], t' = t - di_time - Td.
    /// Tolerance 1e-7 max(|D|, W/(Ks Tc^2)): d_f is the difference of two filtered signals of the
    /// size of u (up to W/(Ks Tc^2) = 50 here), each integrated at rtol 1e-10 (measured: ~1e-10).
    #[test]
    fn n1_observer_reconstructs_the_delayed_filtered_input_disturbance(
        ks in 0.5f64..2.0, td in 0.0f64..1.0, tc in 0.2f64..2.0, to in 0.2f64..2.0,
        w in -2.0f64..2.0, d in -1.0f64..1.0, di_time in 5.0f64..10.0,
    ) {
        let mut sets = nominal(ks, td, tc, to);
        sets.extend([("W", num(w)), ("Di", num(d)), ("di_time", num(di_time)), ("Do", "0".into()),
                     ("stop", "25".into())]);
        let (rec, _) = run_diagram(FILE, &sets, Tight::default());
        let exact = |t: f64| d * double_pole_step(t - di_time - td, to);
        let (e, t) = max_error(&rec, "ctrl.d_f", 0.0, 26.0, exact);
        let tol = 1e-7 * d.abs().max(w.abs() / (ks * tc * tc)).max(1e-3);
        prop_assert!(e <= tol, "d_f error {e:e} at t = {t} (tolerance {tol:e})");
    }

    /// N2, setpoint decoupling: y/w = e^(-Td s)/(1 + Tc s)^2 and u_s = d_f = 0 identically:
    /// y(t) = W [1 - (1 + t'/Tc) e^(-t'/Tc)], t' = t - w_time - Td.
    /// Tolerances: y 1e-8 |W| (rtol 1e-10 plus the delay history's interpolation; measured
    /// ~1e-11); u_s and d_f below 1e-8 max(1, |W|/(Ks Tc^2)) (they are exact zeros computed as
    /// differences of signals of the size of u).
    #[test]
    fn n2_setpoint_step_is_the_delayed_reference_model(
        ks in 0.5f64..2.0, td in 0.0f64..1.0, tc in 0.2f64..2.0, to in 0.2f64..2.0,
        w in -2.0f64..2.0, w_time in 0.5f64..3.0,
    ) {
        let mut sets = nominal(ks, td, tc, to);
        sets.extend([("W", num(w)), ("w_time", num(w_time)), ("Di", "0".into()), ("Do", "0".into()),
                     ("stop", "20".into())]);
        let (rec, _) = run_diagram(FILE, &sets, Tight::default());
        let (e, t) = max_error(&rec, "plant.y", 0.0, 21.0, |t| w * double_pole_step(t - w_time - td, tc));
        prop_assert!(e <= 1e-8 * w.abs().max(1e-3), "y error {e:e} at t = {t}");
        let (e, t) = max_error(&rec, "ctrl.y_w", 0.0, 21.0, |t| w * double_pole_step(t - w_time - td, tc));
        prop_assert!(e <= 1e-8 * w.abs().max(1e-3), "y_w error {e:e} at t = {t}");
        let zero_tol = 1e-8 * (w.abs() / (ks * tc * tc)).max(1.0);
        let us = max_abs(&rec, "ctrl.u_s", 0.0, 21.0);
        let df = max_abs(&rec, "ctrl.d_f", 0.0, 21.0);
        prop_assert!(us <= zero_tol && df <= zero_tol, "u_s {us:e}, d_f {df:e} (tolerance {zero_tol:e})");
    }

    /// N3, no dead time (Fig. 4, (21)): y/d_i = Ks To^3 s (To s + 4)/(1 + To s)^4 (19) and
    /// u_s = 0 for d_i too: after a step D at di_time (and a setpoint step W at 1),
    /// y(t) = W [1 - (1 + t1/Tc) e^(-t1/Tc)] + D Ks [t'^2/2 + t'^3/(2 To)] e^(-t'/To).
    /// Tolerances: y 1e-8 (|W| + |D| Ks To^2) (the size of either response; rtol 1e-10),
    /// u_s 1e-7 max(1, |W|/(Ks Tc^2), |D|) (an exact zero from signals of the size of u).
    #[test]
    fn n3_no_dead_time_disturbance_response_is_fiy0(
        ks in 0.5f64..2.0, tc in 0.2f64..2.0, to in 0.2f64..2.0,
        w in -2.0f64..2.0, d in -1.0f64..1.0, di_time in 5.0f64..10.0,
    ) {
        let sets = [
            ("Ks", num(ks)), ("Td", "0".into()), ("Tm", "0".into()), ("Kp", "KP".into()),
            ("Kd", "KD".into()), ("Tfd", "0.2".into()), ("Tc", num(tc)), ("To", num(to)),
            ("W", num(w)), ("Di", num(d)), ("di_time", num(di_time)), ("Do", "0".into()),
            ("stop", "30".into()),
        ];
        let (rec, _) = run_diagram(FILE, &sets, Tight::default());
        let exact = |t: f64| {
            let tp = t - di_time;
            let yd = if tp <= 0.0 { 0.0 } else {
                d * ks * (tp * tp / 2.0 + tp.powi(3) / (2.0 * to)) * (-tp / to).exp()
            };
            w * double_pole_step(t - 1.0, tc) + yd
        };
        let (e, t) = max_error(&rec, "plant.y", 0.0, 31.0, exact);
        let tol = 1e-8 * (w.abs() + d.abs() * ks * to * to).max(1e-3);
        prop_assert!(e <= tol, "y error {e:e} at t = {t} (tolerance {tol:e})");
        let us = max_abs(&rec, "ctrl.u_s", 0.0, 31.0);
        let us_tol = 1e-7 * (w.abs() / (ks * tc * tc)).max(d.abs()).max(1.0);
        prop_assert!(us <= us_tol, "u_s {us:e} (tolerance {us_tol:e})");
    }

    /// Remark 3: with Km != Ks and no external disturbance, the reconstructed d_f is non-zero
    /// during a setpoint step, with the sign of (Ks - Km) at its first excursion (the plant
    /// accelerates Ks/Km times as fast as the model believes): opposite signs for Km < Ks and
    /// Km > Ks. The first excursion is the first row where |d_f| exceeds 1 % of its maximum
    /// (a margin far above the solver's ~1e-10).
    #[test]
    fn remark3_df_sign_flips_with_the_model_gain_error(
        ks in 0.5f64..2.0, td in 0.1f64..1.0, tc in 0.5f64..2.0, to in 0.5f64..2.0,
        low in 0.6f64..0.95, high in 1.05f64..1.5, w in 0.5f64..2.0,
    ) {
        let mut first = Vec::new();
        for ratio in [low, high] {
            let sets = [
                ("Ks", num(ks)), ("Km", num(ratio * ks)), ("Td", num(td)), ("Tc", num(tc)),
                ("To", num(to)), ("W", num(w)), ("Di", "0".into()), ("Do", "0".into()),
                ("stop", "20".into()),
            ];
            let (rec, _) = run_diagram(FILE, &sets, Tight::default());
            let df = col(&rec, "ctrl.d_f");
            let peak = df.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            prop_assert!(peak > 1e-4 * w, "Km/Ks = {ratio}: d_f stays at zero ({peak:e})");
            let i = df.iter().position(|v| v.abs() > 0.01 * peak).unwrap();
            first.push(df[i]);
        }
        prop_assert!(first[0] > 0.0 && first[1] < 0.0,
            "first excursions of d_f: {first:?} for Km/Ks = {low}, {high}");
    }
}
