//! Fig. 1 (diagrams/fig01_feedforward.yaml), nominal and unconstrained: both feedforward
//! variants give the closed forms of docs/paper.md,
//!   y(t') = W [1 - (1 + t'/Tc) e^(-t'/Tc)]             (Fc = 1/(1 + Tc s)^2),
//!   u(t') = W/(Km Tc^2) [1 + (am - 1/Tc) t'] e^(-t'/Tc) (step response of Fff (7)),
//! t' = t - w_time, for a = am, Ks = Km and the limits opened wide.

mod common;

use common::{max_error, num, run_diagram, Tight};
use proptest::prelude::*;

const FILE: &str = "fig01_feedforward.yaml";

fn y_exact(w: f64, tc: f64, tp: f64) -> f64 {
    if tp <= 0.0 {
        0.0
    } else {
        w * (1.0 - (1.0 + tp / tc) * (-tp / tc).exp())
    }
}

fn u_exact(w: f64, km: f64, tc: f64, am: f64, tp: f64) -> f64 {
    if tp <= 0.0 {
        0.0
    } else {
        w / (km * tc * tc) * (1.0 + (am - 1.0 / tc) * tp) * (-tp / tc).exp()
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, .. ProptestConfig::default() })]

    /// Tolerance 1e-6 relative to the signal's scale (W for y, W/(Km Tc^2) for u, the jump of
    /// u at the step): the solver runs at rtol 1e-10, so what is left is the integration error
    /// amplified by the unstable plant mode e^(-a t) (a down to -0.3 over 10 s: a factor 20).
    #[test]
    fn both_variants_match_the_closed_forms(
        tc in 0.2f64..2.0,
        ks in 0.5f64..2.0,
        a in -0.3f64..0.3,
        w in 0.2f64..3.0,
        w_time in 0.5f64..2.0,
    ) {
        let sets = [
            ("Tc", num(tc)), ("Ks", num(ks)), ("a", num(a)), ("am", "a".to_string()),
            ("Umin", "-1e9".into()), ("Umax", "1e9".into()), ("W", num(w)), ("w_time", num(w_time)),
        ];
        let (rec, _) = run_diagram(FILE, &sets, Tight::default());
        let stop = *rec.t.last().unwrap();
        let u_scale = w / (ks * tc * tc);
        for y in ["plant_tf.y", "plant_pl.y", "primary.ym"] {
            let (e, t) = max_error(&rec, y, 0.0, stop + 1.0, |t| y_exact(w, tc, t - w_time));
            prop_assert!(e <= 1e-6 * w, "{y}: error {e:e} at t = {t} (W = {w})");
        }
        for u in ["u_tf", "u_pl"] {
            // Open intervals on both sides of the step: the row at w_time may hold either side.
            let (e0, _) = max_error(&rec, u, -1.0, w_time, |_| 0.0);
            let (e, t) = max_error(&rec, u, w_time, stop + 1.0, |t| u_exact(w, ks, tc, a, t - w_time));
            prop_assert!(e0 == 0.0, "{u} before the step: {e0:e}");
            prop_assert!(e <= 1e-6 * u_scale, "{u}: error {e:e} at t = {t} (scale {u_scale})");
        }
    }
}
