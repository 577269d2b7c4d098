//! Fig. 15 (diagrams/fig15_dipdt_integrator_limited.yaml): the Integrator Limited [0, 100] in
//! front of the TOM1A plant, driven by the Fig. 3 controller tuned as in Sec. V-D. The bulb input
//! u never leaves [0, 100]; at a limit it does not wind up: it leaves the limit as soon as the
//! controller output u2 changes sign, and then u = L + integral of u2 from that instant.

mod common;

use common::{col, num, run_diagram, Tight};
use proptest::prelude::*;

const FILE: &str = "fig15_dipdt_integrator_limited.yaml";

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, .. ProptestConfig::default() })]

    /// Over the whole experiment (start-up from T_amb with the bulb off, setpoint step at 150,
    /// fan step at 250), recorded every 1 ms:
    /// - u in [0, 100] exactly (the state is clamped at the limit, not approximately);
    /// - no row has u at a limit while u2 has pointed inward since the row before (that would
    ///   be a winding-up integrator, stuck while pushed back);
    /// - after each departure from a limit L at the sign change t* of u2 (located by linear
    ///   interpolation between rows), u(t) = L + integral_{t*}^{t} u2 (trapezoid rule on the 1 ms
    ///   rows) for the next 50 ms, to 1e-4 %: the trapezoid and t* interpolation errors
    ///   (h^2 |u2''| / 12 per unit time, u2'' up to ~1e4 %/s^3 here) are below 1e-5.
    ///   This check is made for the departures of the experiment proper (t > 100 s): in the
    ///   start-up from T_amb, u2 is a pulse of thousands of %/s that 1 ms rows do not resolve.
    /// At least one such departure must happen, so the property is never vacuous.
    ///
    /// The setpoint must stay reachable, or u rests at 100 for good and never departs: at
    /// steady state y = T_amb + Ks/a (u + Dfan) with Ks/a = 0.01/0.05 = 0.2 °C/%, so the rise
    /// w1 - T_amb needs u = 5 (w1 - T_amb) - Dfan <= 100. The cases keep 1 °C of margin:
    /// rise in [max(35 - T_amb, 5), min(40 - T_amb, 17)] and Dfan down to
    /// max(-40, 5 (rise + 1) - 100). And the step must be large enough to drive u to a limit:
    /// w1 >= 35 (a 4 °C step from w0 = 31; at 33 with T_amb = 28, To = 1, Td = 0.4 u stays
    /// inside).
    #[test]
    fn integrator_limited_stays_inside_and_leaves_as_soon_as_u2_turns(
        td in 0.2f64..0.4, to in 0.3f64..1.0, rise_frac in 0.0f64..1.0, dfan_frac in 0.0f64..1.0,
        t_amb in 20.0f64..28.0,
    ) {
        let (rise_lo, rise_hi) = ((35.0 - t_amb).max(5.0), (40.0 - t_amb).min(17.0));
        let rise = rise_lo + rise_frac * (rise_hi - rise_lo);
        let w1 = t_amb + rise;
        let dfan = dfan_frac * (5.0 * (rise + 1.0) - 100.0).max(-40.0);
        let sets = [
            ("Td", num(td)), ("To", num(to)), ("w1", num(w1)), ("Dfan", num(dfan)),
            ("T_amb", num(t_amb)),
        ];
        let tight = Tight { rtol: 1e-9, atol: 1e-9, output_step: 1e-3 };
        let (rec, _) = run_diagram(FILE, &sets, tight);
        let (t, u, u2) = (&rec.t, col(&rec, "u"), col(&rec, "ctrl.u"));
        let (umin, umax) = u.iter().fold((f64::MAX, f64::MIN), |m, &v| (m.0.min(v), m.1.max(v)));
        prop_assert!(umin >= 0.0 && umax <= 100.0, "u in [{umin}, {umax}]");

        // Inward direction at each limit: +1 at the lower limit, -1 at the upper.
        let at_limit = |v: f64| if v <= 1e-12 { Some((0.0, 1.0)) } else if v >= 100.0 - 1e-12 { Some((100.0, -1.0)) } else { None };
        let mut departures = 0;
        let mut worst: f64 = 0.0;
        for i in 1..t.len() {
            if let Some((_, inward)) = at_limit(u[i]) {
                prop_assert!(!(u2[i - 1] * inward > 1e-9 && u2[i] * inward > 1e-9),
                    "u stuck at {} at t = {} while u2 = {} pushes it back", u[i], t[i], u2[i]);
            }
            // A departure: at a limit at row i - 1 with u2 pointing outward, inward at row i.
            if let Some((limit, inward)) = at_limit(u[i - 1]) {
                if t[i] > 100.0 && u2[i - 1] * inward <= 0.0 && u2[i] * inward > 0.0 {
                    departures += 1;
                    let ts = t[i - 1] + (t[i] - t[i - 1]) * u2[i - 1] / (u2[i - 1] - u2[i]);
                    // The integral from ts to t[i] of the linear interpolant, then trapezoids.
                    let mut integral = 0.5 * u2[i] * (t[i] - ts);
                    let mut k = i;
                    while k + 1 < t.len() && t[k] < ts + 0.05 {
                        let e = (u[k] - (limit + integral)).abs();
                        worst = worst.max(e);
                        prop_assert!(e <= 1e-4, "after leaving {limit} at t = {ts}: u({}) = {} but L + int u2 = {}",
                            t[k], u[k], limit + integral);
                        if at_limit(u[k + 1]).is_some() { break; }
                        integral += 0.5 * (u2[k] + u2[k + 1]) * (t[k + 1] - t[k]);
                        k += 1;
                    }
                }
            }
        }
        prop_assert!(departures > 0, "u never left a limit");
        prop_assert!(worst <= 1e-4);
    }
}
