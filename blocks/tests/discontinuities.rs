//! dead_zone, relay, quantizer, coulomb_viscous_friction and switch against closed forms:
//! driven by known inputs with the event-locating driver of `common`, so every corner must be
//! located where the closed form puts it and the output must be the exact characteristic on
//! both sides, including the exact ties at the start and the relay's hysteresis.

mod common;

use std::f64::consts::PI;

use blocksim_engine::block::Block;
use common::*;

fn lin_d(b: &dyn Block) -> (Vec<f64>, String) {
    let lm = b.linear_model(0.0, &[], &[]).unwrap();
    (lm.d, lm.mode.unwrap())
}

// ---------------------------------------------------------------------------------------------
// dead_zone

/// u = 2 sin t through a dead zone [-0.5, 1]: the exact characteristic, with corners where
/// 2 sin t = 1 (t = π/6, 5π/6) and 2 sin t = -0.5 (t = π + asin(1/4), 2π - asin(1/4)).
#[test]
fn dead_zone_follows_its_characteristic_and_locates_both_ends() {
    let mut b = build("dead_zone", &[("start", n(-0.5)), ("end", n(1.0))]).unwrap();
    let exact = |t: f64| {
        let u = 2.0 * t.sin();
        if u > 1.0 {
            u - 1.0
        } else if u < -0.5 {
            u + 0.5
        } else {
            0.0
        }
    };
    let a = 0.25f64.asin();
    let corners = [PI / 6.0, 5.0 * PI / 6.0, PI + a, 2.0 * PI - a];
    let (trace, events) = drive(&mut *b, &|t| vec![2.0 * t.sin()], 2.0 * PI - 0.1, 0.05);
    assert_events(&events, &corners);
    assert_trace(&trace, &corners, &exact);
    // Linear model: the local slope of the mode (ended below the zone: slope 1).
    b.update_mode(0.0, &mut [], &[0.2]);
    assert_eq!(lin_d(&*b), (vec![0.0], "inside the dead zone".to_string()));
    b.update_mode(0.0, &mut [], &[1.5]);
    assert_eq!(lin_d(&*b), (vec![1.0], "above the dead zone".to_string()));
}

/// Simulink's defaults [-0.5, 0.5], and a tie: the zone starting at 0 with u = -sin t leaving
/// 0 downward at once, which no zero-crossing function reports.
#[test]
fn dead_zone_defaults_and_tie_at_start() {
    let b = build("dead_zone", &[]).unwrap();
    let mut y = [0.0];
    b.output(0.0, &[], &[0.7], &mut y); // Inside mode until an event: 0.
    assert_eq!(y, [0.0]);
    let mut b = build("dead_zone", &[("start", n(0.0)), ("end", n(0.5))]).unwrap();
    let exact = |t: f64| {
        let u = -t.sin();
        if u < 0.0 {
            u
        } else if u > 0.5 {
            u - 0.5
        } else {
            0.0
        }
    };
    let corners = [PI, 7.0 * PI / 6.0, 11.0 * PI / 6.0, 2.0 * PI];
    let (trace, events) = drive(&mut *b, &|t| vec![-t.sin()], 2.0 * PI + 0.5, 0.05);
    assert_events(&events, &corners);
    assert_trace(&trace, &corners, &exact);
}

#[test]
fn dead_zone_bad_settings() {
    let e = build_err("dead_zone", &[("start", n(1.0)), ("end", n(0.0))]);
    assert_eq!(
        (e.param.as_deref(), e.message.as_str()),
        (Some("end"), "`end` (0) must be >= `start` (1)")
    );
    let e = build_err("dead_zone", &[("start", n(f64::NAN))]);
    assert_eq!(e.param.as_deref(), Some("start"));
    let e = build_err("dead_zone", &[("start", n(f64::INFINITY))]);
    assert_eq!(e.param.as_deref(), Some("start"));
    // An infinite end is allowed: no upper part.
    assert!(build("dead_zone", &[("end", n(f64::INFINITY))]).is_ok());
}

// ---------------------------------------------------------------------------------------------
// relay

/// u = sin t, on at 0.5, off at -0.5, values 2 / -1. The input starts between the points:
/// off (Simulink's rule). On when sin t exceeds 0.5 (t = π/6), off when it drops below -0.5
/// (t = 7π/6), on again at 13π/6. The crossings that do not switch (0.5 downward while on at
/// 5π/6, -0.5 upward while off at 11π/6) are not events: the relay watches only the point
/// that would switch it.
#[test]
fn relay_hysteresis_cycle() {
    let mut b = build(
        "relay",
        &[
            ("on_point", n(0.5)),
            ("off_point", n(-0.5)),
            ("on_value", n(2.0)),
            ("off_value", n(-1.0)),
        ],
    )
    .unwrap();
    let switches = [PI / 6.0, 7.0 * PI / 6.0, 13.0 * PI / 6.0];
    let exact = |t: f64| {
        if (switches[0]..switches[1]).contains(&t) || t >= switches[2] {
            2.0
        } else {
            -1.0
        }
    };
    let (trace, events) = drive(&mut *b, &|t| vec![t.sin()], 2.5 * PI, 0.05);
    assert_events(&events, &switches);
    assert_trace(&trace, &switches, &exact);
    // Inside the band the output is the history's: u = sin 0.3 ≈ 0.30 has not reached the
    // on point yet (off), u = sin 3 ≈ 0.14 comes after it (on). Rows nearest those times:
    let at = |t0: f64| {
        trace
            .iter()
            .min_by(|a, b| (a.0 - t0).abs().total_cmp(&(b.0 - t0).abs()))
            .unwrap()
            .1
    };
    assert_eq!((at(0.3), at(3.0)), (-1.0, 2.0));
    b.update_mode(0.0, &mut [], &[0.0]);
    assert_eq!(lin_d(&*b), (vec![0.0], "on".to_string()));
}

/// A threshold relay (on = off = 0) with the input starting exactly on it: -sin t leaves 0
/// downward at once (the relay must stay off, not be fooled by the unreported leave), and
/// sin t leaves upward (the relay must be on right after the start).
#[test]
fn relay_ties_at_the_start() {
    let fields = [
        ("on_point", n(0.0)),
        ("off_point", n(0.0)),
        ("on_value", n(1.0)),
        ("off_value", n(-1.0)),
    ];
    let mut b = build("relay", &fields).unwrap();
    let exact = |t: f64| if (-t.sin()) > 0.0 { 1.0 } else { -1.0 };
    let (trace, events) = drive(&mut *b, &|t| vec![-t.sin()], 2.5 * PI, 0.05);
    assert_events(&events, &[PI, 2.0 * PI]);
    assert_trace(&trace, &[0.0, PI, 2.0 * PI], &exact);

    let mut b = build("relay", &fields).unwrap();
    let exact = |t: f64| if t.sin() > 0.0 { 1.0 } else { -1.0 };
    let (trace, events) = drive(&mut *b, &|t| vec![t.sin()], 2.5 * PI, 0.05);
    assert_events(&events, &[PI, 2.0 * PI]);
    assert_trace(&trace, &[0.0, PI, 2.0 * PI], &exact);
    assert_eq!(trace[1].1, 1.0, "on just after the start");
}

#[test]
fn relay_defaults_and_bad_settings() {
    // Simulink's defaults: points at eps, values 1 / 0; u = 0 at the start: off.
    let mut b = build("relay", &[]).unwrap();
    let mut y = [f64::NAN];
    b.update_mode(0.0, &mut [], &[0.0]);
    b.output(0.0, &[], &[0.0], &mut y);
    assert_eq!(y, [0.0]);
    b.update_mode(0.0, &mut [], &[1e-15]);
    b.output(0.0, &[], &[1e-15], &mut y);
    assert_eq!(y, [1.0]);
    let e = build_err("relay", &[("on_point", n(-1.0)), ("off_point", n(1.0))]);
    assert_eq!(
        (e.param.as_deref(), e.message.as_str()),
        (
            Some("on_point"),
            "`on_point` (-1) must be >= `off_point` (1)"
        )
    );
    for p in ["on_point", "off_point", "on_value", "off_value"] {
        let e = build_err("relay", &[(p, n(f64::INFINITY))]);
        assert_eq!(e.param.as_deref(), Some(p));
    }
}

// ---------------------------------------------------------------------------------------------
// quantizer

/// u = 1.6 sin t with interval 0.5: y = 0.5 round(2 u), halves away from zero. Boundaries at
/// u = ±0.25, ±0.75, ±1.25: t = asin(b/1.6) and its mirror images.
#[test]
fn quantizer_levels_and_boundaries() {
    let mut b = build("quantizer", &[("interval", n(0.5))]).unwrap();
    let exact = |t: f64| 0.5 * (2.0 * 1.6 * t.sin()).round();
    let mut corners = Vec::new();
    for bnd in [0.25f64, 0.75, 1.25] {
        let a = (bnd / 1.6).asin();
        corners.extend([a, PI - a, PI + a, 2.0 * PI - a]);
    }
    let (trace, events) = drive(&mut *b, &|t| vec![1.6 * t.sin()], 2.0 * PI - 0.05, 0.05);
    assert_events(&events, &corners);
    assert_trace(&trace, &corners, &exact);
    assert_eq!(
        lin_d(&*b),
        (vec![0.0], "on a level (zero slope)".to_string())
    );
}

/// The input starting exactly on a boundary (u = 0.25 + 0.3 sin(-t), interval 0.5): rounded
/// away from zero it is level 1 at t = 0, but it leaves downward at once to level 0.
#[test]
fn quantizer_tie_on_a_boundary() {
    let mut b = build("quantizer", &[("interval", n(0.5))]).unwrap();
    let u = |t: f64| 0.25 - 0.3 * t.sin();
    let exact = |t: f64| 0.5 * (2.0 * u(t)).round();
    let mut y = [0.0];
    b.update_mode(0.0, &mut [], &[0.25]);
    b.output(0.0, &[], &[0.25], &mut y);
    assert_eq!(y, [0.5], "a half rounds away from zero");
    let mut b = build("quantizer", &[("interval", n(0.5))]).unwrap();
    // u = 0.25 again at π, 2π; -0.25 never reached (min -0.05); 0.75 never (max 0.55).
    let corners = [PI, 2.0 * PI];
    let (trace, events) = drive(&mut *b, &|t| vec![u(t)], 2.0 * PI + 0.5, 0.05);
    assert_events(&events, &corners);
    assert_trace(&trace, &[0.0, PI, 2.0 * PI], &exact);
    assert_eq!(trace[1].1, 0.0, "left the boundary downward: level 0");
}

#[test]
fn quantizer_bad_interval() {
    for q in [0.0, -1.0, f64::INFINITY, f64::NAN] {
        let e = build_err("quantizer", &[("interval", n(q))]);
        assert_eq!(e.param.as_deref(), Some("interval"), "{q}");
        assert!(e.message.contains("must be > 0"), "{}", e.message);
    }
}

// ---------------------------------------------------------------------------------------------
// coulomb_viscous_friction

/// u = sin t, offset 0.3, gain 2: y = 2 sin t + 0.3 sign(sin t), a jump at t = π; starting at
/// u = 0 exactly (a tie): y = 0 there and 2 u + 0.3 just after.
#[test]
fn coulomb_viscous_friction_characteristic() {
    let mut b = build(
        "coulomb_viscous_friction",
        &[("offset", n(0.3)), ("gain", n(2.0))],
    )
    .unwrap();
    let exact = |t: f64| {
        let u = t.sin();
        2.0 * u + 0.3 * u.signum() * f64::from(u != 0.0)
    };
    let (trace, events) = drive(&mut *b, &|t| vec![t.sin()], 1.5 * PI, 0.05);
    assert_events(&events, &[PI]);
    assert_eq!(trace[0].1, 0.0, "y(0) = 0 at u = 0, as Simulink's");
    assert_trace(&trace, &[PI], &exact);
    b.update_mode(0.0, &mut [], &[-0.1]);
    assert_eq!(lin_d(&*b), (vec![2.0], "u < 0".to_string()));
    let e = build_err("coulomb_viscous_friction", &[("gain", n(f64::NAN))]);
    assert_eq!(e.param.as_deref(), Some("gain"));
    let e = build_err("coulomb_viscous_friction", &[("offset", s("1/0"))]);
    assert_eq!(e.param.as_deref(), Some("offset"));
}

// ---------------------------------------------------------------------------------------------
// switch

/// in1 = 10, ctrl = sin t, in2 = -10, each criterion. `u2 >= 0` and `u2 > 0` differ only at
/// ctrl = 0 exactly (the start, a tie): `>=` passes in1 at t = 0 and `>` does not.
#[test]
fn switch_criteria() {
    let u = |t: f64| vec![10.0, t.sin(), -10.0];
    for (criterion, y0) in [("u2 >= threshold", 10.0), ("u2 > threshold", -10.0)] {
        let mut b = build("switch", &[("criterion", s(criterion))]).unwrap();
        let (trace, events) = drive(&mut *b, &u, 2.5 * PI, 0.05);
        assert_eq!(trace[0].1, y0, "{criterion} at ctrl = 0");
        assert_events(&events, &[PI, 2.0 * PI]);
        assert_trace(&trace, &[0.0, PI, 2.0 * PI], &|t| {
            if t.sin() > 0.0 {
                10.0
            } else {
                -10.0
            }
        });
    }
    // Threshold 0.5: switches at π/6 and 5π/6.
    let mut b = build("switch", &[("threshold", n(0.5))]).unwrap();
    let (trace, events) = drive(&mut *b, &u, 2.0, 0.05);
    assert_events(&events, &[PI / 6.0]);
    assert_trace(&trace, &[PI / 6.0], &|t| {
        if t.sin() >= 0.5 {
            10.0
        } else {
            -10.0
        }
    });
    assert_eq!(lin_d(&*b), (vec![1.0, 0.0, 0.0], "in1 passes".to_string()));
    // u2 != 0: in1 except at ctrl = 0 exactly; the crossings are events.
    let mut b = build("switch", &[("criterion", s("u2 ~= 0"))]).unwrap();
    let (trace, events) = drive(&mut *b, &u, 2.5 * PI, 0.05);
    assert_eq!(trace[0].1, -10.0, "ctrl = 0: in2");
    assert_events(&events, &[PI, 2.0 * PI]);
    assert_trace(&trace, &[0.0, PI, 2.0 * PI], &|_| 10.0);
    assert_eq!(b.ports().inputs, vec!["in1", "ctrl", "in2"]);
}

#[test]
fn switch_bad_settings() {
    let e = build_err("switch", &[("criterion", s("u2 < threshold"))]);
    assert_eq!(e.param.as_deref(), Some("criterion"));
    assert_eq!(
        e.message,
        "`criterion` must be \"u2 >= threshold\", \"u2 > threshold\" or \"u2 != 0\", got \"u2 < threshold\""
    );
    let e = build_err("switch", &[("threshold", n(f64::NAN))]);
    assert_eq!(e.param.as_deref(), Some("threshold"));
}
