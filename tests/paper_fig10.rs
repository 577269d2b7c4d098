//! Fig. 10 (diagrams/fig10_rm_dtc_ipdt.yaml), the IPDT RM-DTC with n-th order filters and the
//! dynamic-saturation priority scheme, against docs/paper.md; and its contrast with Fig. 9
//! (diagrams/fig09_ipdt_saturated.yaml, the same controller with a plain output saturation).

mod common;

use common::{col, max_abs, max_error, num, run_diagram, tv0, window, Tight};
use proptest::prelude::*;

const FIG10: &str = "fig10_rm_dtc_ipdt.yaml";
const FIG09: &str = "fig09_ipdt_saturated.yaml";

/// rtol 1e-10 with atol 1e-8: the signals are y ~ 10 degC and u ~ 1e3 %, so atol is far below
/// them. (A smaller atol once made dopri5 chase the rounding noise of the exact cancellations
/// d_f, u_s through the delay history for n = 5; the history's error is now measured against
/// the signal's peak, and atol 1e-12 runs too, but 1e-8 is all these checks need.)
const NOMINAL: Tight = Tight {
    rtol: 1e-10,
    atol: 1e-8,
    output_step: 0.01,
};

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, .. ProptestConfig::default() })]

    /// Nominal (a = 0, no ambient offset, the plant at rest at w = 0, limits opened wide),
    /// setpoint step W at t = 1 and input disturbance step D at t = 40:
    /// - observer identity: d_f = Q_1 e^(-Td s) d_i exactly, d_f(t) = D (1 - e^(-t'/To)),
    ///   t' = t - 40 - Td, over the whole run (whatever w and u_s do);
    /// - setpoint decoupling: y/w = e^(-Td s)/(1 + Tc s), y = W (1 - e^(-(t - 1 - Td)/Tc)), and
    ///   u_s = 0 until the disturbance reaches the plant;
    /// - F_iy(0) = 0: y is back at W at the end (80 s after the step, many times the slowest
    ///   closed-loop time constant max(To, Td, Tc) <= e).
    /// To = ratio Td with ratio in [0.5, 2] (the paper: To = Td, 0.25/0.3): for To << Td and n = 5
    /// the truncated N_iy makes the loop so fragile that a 1 % gain error destabilises it.
    /// Tolerances (rtol 1e-10, atol 1e-8, see NOMINAL): 1e-8 of the size of the signals the identity is computed from
    /// (u ~ |W| KP and |D| for d_f and u_s; |W| for y), plus 1e-8 absolute for atol; the final
    /// error 1e-7 |D| Ks (To + Td) (the size of the disturbance response) plus 1e-8.
    #[test]
    fn nominal_identities(
        ks in 0.005f64..0.02, td in 0.1f64..1.0, ratio in 0.5f64..2.0, n in 2usize..=5,
        w in -10.0f64..10.0, d in -30.0f64..30.0,
    ) {
        let to = ratio * td;
        let sets = [
            ("Ks", num(ks)), ("Td", num(td)), ("To", num(to)), ("n", n.to_string()),
            ("a", "0".into()), ("T_amb", "0".into()), ("w0", "0".into()), ("w1", num(w)),
            ("w_time", "1".into()), ("di_time", "40".into()), ("Dfan", num(d)),
            ("Umin", "-1e9".into()), ("Umax", "1e9".into()), ("stop", "120".into()),
        ];
        let (rec, _) = run_diagram(FIG10, &sets, NOMINAL);
        let tc = std::f64::consts::E * td;
        let kp = 1.0 / (tc * ks);
        let scale = (w.abs() * kp).max(d.abs()).max(1.0);

        let df = |t: f64| { let tp = t - 40.0 - td; if tp <= 0.0 { 0.0 } else { d * (1.0 - (-tp / to).exp()) } };
        let (e, t) = max_error(&rec, "ctrl.d_f", 0.0, 121.0, df);
        prop_assert!(e <= 1e-8 * scale, "d_f error {e:e} at t = {t} (scale {scale:e})");

        let y = |t: f64| { let tp = t - 1.0 - td; if tp <= 0.0 { 0.0 } else { w * (1.0 - (-tp / tc).exp()) } };
        let (e, t) = max_error(&rec, "plant.y", 0.0, 40.0 + td, y);
        prop_assert!(e <= 1e-8 * (w.abs() + 1.0), "y error {e:e} at t = {t}");
        // u_s = Kp e_s, e_s a difference of y-sized signals: 1e-7 (|W| + 1) on e_s.
        let us = max_abs(&rec, "ctrl.u_s", 0.0, 40.0 + td);
        let us_tol = 1e-7 * kp * (w.abs() + 1.0);
        prop_assert!(us <= us_tol, "u_s {us:e} during the setpoint step (tolerance {us_tol:e})");

        let y_end = *col(&rec, "plant.y").last().unwrap();
        let tol = 1e-7 * d.abs() * ks * (to + td) + 1e-8;
        prop_assert!((y_end - w).abs() <= tol, "y(120) - W = {:e} (tolerance {tol:e})", y_end - w);
    }

    /// With the limits [0, 100] active (the default experiment: TOM1A plant with a != 0 and the
    /// ambient offset, start-up from T_amb, w from 31 to w1 at t = 150, fan step at 250): the
    /// loop is at rest at 31 before the step, the bulb saturates at 100 during the rise, u never
    /// leaves [0, 100] (1e-9: rounding of u_s + (Umax - u_s)), and y rises monotonically from
    /// 150 to 250: TV0(y) <= 1e-6 degC and max y - w1 <= 1e-6 degC (measured ~1e-12 and
    /// ~1e-13: rounding noise of y ~ 37 integrated at rtol 1e-9; a real wobble would be 1e-2 or
    /// more).
    #[test]
    fn fig10_rises_monotonically_inside_the_limits(
        td in 0.2f64..0.4, to in 0.15f64..0.5, n in 2usize..=5, a in 0.02f64..0.06,
        t_amb in 22.0f64..27.0, w1 in 34.0f64..38.0, dfan in -25.0f64..-5.0,
    ) {
        let sets = [
            ("Td", num(td)), ("To", num(to)), ("n", n.to_string()), ("a", num(a)),
            ("T_amb", num(t_amb)), ("w1", num(w1)), ("Dfan", num(dfan)),
        ];
        let tight = Tight { rtol: 1e-9, atol: 1e-9, output_step: 0.01 };
        let (rec, _) = run_diagram(FIG10, &sets, tight);
        let y0 = rec.at("plant.y", 149.99).unwrap();
        prop_assert!((y0 - 31.0).abs() < 1e-6, "not at rest before the step: y = {y0}");
        let u = col(&rec, "ctrl.u");
        let (umin, umax) = u.iter().fold((f64::MAX, f64::MIN), |m, &v| (m.0.min(v), m.1.max(v)));
        prop_assert!(umin >= -1e-9 && umax <= 100.0 + 1e-9, "u in [{umin}, {umax}]");
        let hits = window(&rec, "ctrl.u", 150.0, 250.0).iter().filter(|p| p.1 >= 100.0 - 1e-9).count();
        prop_assert!(hits > 10, "the upper limit was not active during the rise");
        let y: Vec<f64> = window(&rec, "plant.y", 150.0, 250.0).iter().map(|p| p.1).collect();
        let over = y.iter().fold(f64::MIN, |m, &v| m.max(v)) - w1;
        let tv = tv0(&y);
        prop_assert!(tv <= 1e-6, "TV0(y) = {tv:e}");
        prop_assert!(over <= 1e-6, "overshoot {over:e}");
    }

    /// The contrast of Fig. 9 against Fig. 11 (To = Td, n = 2, as in both captions): on the same
    /// plant and experiment, the plain output saturation overshoots the new setpoint by more
    /// than 1 degC (measured 2.4 to 4.7 degC over these ranges), the priority scheme not at all
    /// (1e-6 as above). (With n > 2 or To < Td the linear controller of Fig. 9 can go unstable
    /// while the saturation holds the loop open, so the contrast is checked where the paper
    /// shows it.)
    #[test]
    fn fig09_overshoots_where_fig10_does_not(
        td in 0.25f64..0.35, a in 0.03f64..0.06, t_amb in 22.0f64..27.0,
        w1 in 35.0f64..38.0, dfan in -25.0f64..-10.0,
    ) {
        let sets = [
            ("Td", num(td)), ("To", "Td".into()), ("n", "2".into()), ("a", num(a)),
            ("T_amb", num(t_amb)), ("w1", num(w1)), ("Dfan", num(dfan)),
        ];
        let tight = Tight { rtol: 1e-9, atol: 1e-9, output_step: 0.01 };
        let peak = |file: &str| {
            let (rec, _) = run_diagram(file, &sets, tight);
            window(&rec, "plant.y", 150.0, 250.0).iter().fold(f64::MIN, |m, p| m.max(p.1)) - w1
        };
        let over9 = peak(FIG09);
        let over10 = peak(FIG10);
        prop_assert!(over9 > 1.0, "Fig. 9 overshoot only {over9}");
        prop_assert!(over10 <= 1e-6, "Fig. 10 overshoot {over10:e}");
    }
}
