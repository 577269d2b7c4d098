//! lookup_1d and lookup_2d against closed forms: each interpolation and extrapolation written
//! out by hand for a small table, driven through every region by a sine, with the switch
//! points located where the closed form puts them.

mod common;

use std::f64::consts::PI;

use blocksim_engine::block::Block;
use common::*;

/// Breakpoints [0, 1, 3], table [0, 2, 1].
fn table_1d(interpolation: &str, extrapolation: &str) -> Box<dyn Block> {
    build(
        "lookup_1d",
        &[
            ("breakpoints", list(&[0.0, 1.0, 3.0])),
            ("table", list(&[0.0, 2.0, 1.0])),
            ("interpolation", s(interpolation)),
            ("extrapolation", s(extrapolation)),
        ],
    )
    .unwrap_or_else(|e| panic!("{e:?}"))
}

/// u = 4 sin t - 0.5 sweeps [-4.5, 3.5]: below, both segments and above the table.
fn u(t: f64) -> f64 {
    4.0 * t.sin() - 0.5
}

/// The times in [0, 2π) where u crosses the level `v`: sin t = (v + 0.5) / 4.
fn crossings(levels: &[f64]) -> Vec<f64> {
    let mut ts = Vec::new();
    for &v in levels {
        let a = ((v + 0.5) / 4.0).asin();
        ts.extend([a, PI - a]);
    }
    ts
}

fn check_1d(
    interpolation: &str,
    extrapolation: &str,
    switches: &[f64],
    exact: &dyn Fn(f64) -> f64,
) {
    let mut b = table_1d(interpolation, extrapolation);
    let stop = 2.0 * PI - 0.05;
    let (trace, events) = drive(&mut *b, &|t| vec![u(t)], stop, 0.05);
    let corners = crossings(switches);
    assert_events(&events, &corners);
    assert_trace(&trace, &corners, &|t| exact(u(t)));
}

#[test]
fn linear_clip_and_linear_extrapolation() {
    // Segments: 2u on [0, 1], 2 - (u - 1)/2 on [1, 3].
    let inside = |u: f64| {
        if u < 1.0 {
            2.0 * u
        } else {
            2.0 - 0.5 * (u - 1.0)
        }
    };
    check_1d("linear", "clip", &[0.0, 1.0, 3.0], &|u| {
        inside(u.clamp(0.0, 3.0))
    });
    check_1d("linear", "linear", &[0.0, 1.0, 3.0], &inside);
    // Local slope as the linear model: on the second segment -1/2, clipped 0.
    let mut b = table_1d("linear", "clip");
    b.update_mode(0.0, &mut [], &[2.0]);
    let lm = b.linear_model(0.0, &[], &[2.0]).unwrap();
    assert_eq!(lm.d, vec![-0.5]);
    b.update_mode(0.0, &mut [], &[5.0]);
    assert_eq!(b.linear_model(0.0, &[], &[5.0]).unwrap().d, vec![0.0]);
    let mut b = table_1d("linear", "linear");
    b.update_mode(0.0, &mut [], &[-2.0]);
    assert_eq!(b.linear_model(0.0, &[], &[-2.0]).unwrap().d, vec![2.0]);
}

#[test]
fn nearest_and_flat() {
    // Nearest: halfway points 0.5 and 2 (halfway goes to the higher breakpoint).
    check_1d("nearest", "clip", &[0.5, 2.0], &|u| {
        if u < 0.5 {
            0.0
        } else if u < 2.0 {
            2.0
        } else {
            1.0
        }
    });
    // Flat: the value of the breakpoint at or below u.
    check_1d("flat", "clip", &[0.0, 1.0, 3.0], &|u| {
        if u < 1.0 {
            0.0
        } else if u < 3.0 {
            2.0
        } else {
            1.0
        }
    });
    let b = table_1d("flat", "clip");
    assert_eq!(b.linear_model(0.0, &[], &[2.0]).unwrap().d, vec![0.0]);
}

/// The natural spline through (0, 0), (1, 2), (3, 1): with h = [1, 2] the one interior
/// equation is 2 (1 + 2) M1 = 6 ((1 - 2)/2 - (2 - 0)/1), so M1 = -5/2, M0 = M2 = 0, and
/// S(u) = 2u - (5/12)(u^3 - u) on [0, 1];
/// S(u) = 2a + b - (5/3)(a^3 - a), a = (3 - u)/2, b = (u - 1)/2 on [1, 3].
/// End slopes S'(0) = 29/12, S'(3) = -4/3. Only the ends are events: the spline is smooth
/// across u = 1.
#[test]
fn cubic_spline_natural() {
    let spline = |u: f64| {
        if u < 1.0 {
            2.0 * u - 5.0 / 12.0 * (u * u * u - u)
        } else {
            let (a, b) = ((3.0 - u) / 2.0, (u - 1.0) / 2.0);
            2.0 * a + b - 5.0 / 3.0 * (a * a * a - a)
        }
    };
    check_1d("cubic_spline", "clip", &[0.0, 3.0], &|u| {
        spline(u.clamp(0.0, 3.0))
    });
    check_1d("cubic_spline", "linear", &[0.0, 3.0], &|u| {
        if u < 0.0 {
            29.0 / 12.0 * u
        } else if u > 3.0 {
            1.0 - 4.0 / 3.0 * (u - 3.0)
        } else {
            spline(u)
        }
    });
    // Linear model: the spline's slope, S'(1) = 2 - 5/6 = 7/6 from either side.
    let mut b = table_1d("cubic_spline", "clip");
    b.update_mode(0.0, &mut [], &[1.0]);
    let d = b.linear_model(0.0, &[], &[1.0]).unwrap().d[0];
    assert!((d - 7.0 / 6.0).abs() < 1e-15, "{d}");
}

/// u = 1 - sin t starts exactly on the breakpoint 1 (flat: value 2 there) and leaves it
/// downward at once, which no zero-crossing function reports: the tie gives 0 right away.
#[test]
fn tie_on_a_breakpoint_at_the_start() {
    let mut b = table_1d("flat", "clip");
    let (trace, events) = drive(&mut *b, &|t| vec![1.0 - t.sin()], 2.0 * PI + 0.5, 0.05);
    assert_eq!(trace[0].1, 2.0);
    assert_eq!(trace[1].1, 0.0);
    assert_events(&events, &[PI, 2.0 * PI]);
    assert_trace(&trace, &[0.0, PI, 2.0 * PI], &|t| {
        if 1.0 - t.sin() >= 1.0 {
            2.0
        } else {
            0.0
        }
    });
}

/// Rows [0, 1] (u1), columns [0, 2] (u2), table [[0, 1], [2, 5]]: with w1 = u1, w2 = u2 / 2,
/// f = (1 - w1) w2 + 2 w1 (1 - w2) + 5 w1 w2, clipped to the table's box. u1 = 0.5 + 0.8 sin t
/// crosses 0 and 1 where sin t = ∓0.625; u2 = 1 + 1.5 cos t crosses 0 and 2 where
/// cos t = ∓2/3.
#[test]
fn lookup_2d_bilinear_clipped() {
    let mut b = build(
        "lookup_2d",
        &[
            ("row_breakpoints", list(&[0.0, 1.0])),
            ("column_breakpoints", list(&[0.0, 2.0])),
            ("table", rows(&[&[0.0, 1.0], &[2.0, 5.0]])),
        ],
    )
    .unwrap();
    assert_eq!(b.ports().inputs, vec!["u1", "u2"]);
    let f = |u1: f64, u2: f64| {
        let (w1, w2) = (u1.clamp(0.0, 1.0), u2.clamp(0.0, 2.0) / 2.0);
        (1.0 - w1) * w2 + 2.0 * w1 * (1.0 - w2) + 5.0 * w1 * w2
    };
    let inputs = |t: f64| vec![0.5 + 0.8 * t.sin(), 1.0 + 1.5 * t.cos()];
    let (a, c) = (0.625f64.asin(), (2.0f64 / 3.0).acos());
    let corners = [
        a,
        PI - a,
        PI + a,
        2.0 * PI - a,
        c,
        2.0 * PI - c,
        PI - c,
        PI + c,
    ];
    let (trace, events) = drive(&mut *b, &inputs, 2.0 * PI - 0.05, 0.05);
    assert_events(&events, &corners);
    assert_trace(&trace, &corners, &|t| {
        let v = inputs(t);
        f(v[0], v[1])
    });
    // Partial derivatives inside the cell at (0.25, 0.5): w2 = 1/4, w1 = 1/4:
    // df/du1 = -w2 + 2 (1 - w2) + 5 w2 = 2 + 2 w2 = 2.5; df/du2 = (1 - w1 - 2 w1 + 5 w1)/2 = 0.75.
    b.update_mode(0.0, &mut [], &[0.25, 0.5]);
    let lm = b.linear_model(0.0, &[], &[0.25, 0.5]).unwrap();
    assert!(
        (lm.d[0] - 2.5).abs() < 1e-15 && (lm.d[1] - 0.75).abs() < 1e-15,
        "{:?}",
        lm.d
    );
}

#[test]
fn lookup_2d_nearest_and_linear_extrapolation() {
    let fields = |interp: &str, extrap: &str| {
        vec![
            ("row_breakpoints", list(&[0.0, 1.0])),
            ("column_breakpoints", list(&[0.0, 2.0])),
            ("table", rows(&[&[0.0, 1.0], &[2.0, 5.0]])),
            ("interpolation", s(interp)),
            ("extrapolation", s(extrap)),
        ]
    };
    let mut y = [0.0];
    let mut b = build("lookup_2d", &fields("nearest", "clip")).unwrap();
    b.update_mode(0.0, &mut [], &[0.6, 0.9]);
    b.output(0.0, &[], &[0.6, 0.9], &mut y);
    assert_eq!(y, [2.0], "nearest row 1 (u1 = 0.6), column 0 (u2 = 0.9)");
    // Linear extrapolation continues the bilinear formula: at (2, 3), w1 = 2, w2 = 1.5:
    // f = (1 - 2) 1.5 + 2*2*(1 - 1.5) + 5*2*1.5 = -1.5 - 2 + 15 = 11.5.
    let mut b = build("lookup_2d", &fields("linear", "linear")).unwrap();
    b.update_mode(0.0, &mut [], &[2.0, 3.0]);
    b.output(0.0, &[], &[2.0, 3.0], &mut y);
    assert!((y[0] - 11.5).abs() < 1e-14, "{y:?}");
}

#[test]
fn bad_settings() {
    let bp = |v: &[f64]| ("breakpoints", list(v));
    let table = |v: &[f64]| ("table", list(v));
    let e = build_err(
        "lookup_1d",
        &[bp(&[0.0, 2.0, 2.0]), table(&[1.0, 2.0, 3.0])],
    );
    assert_eq!(
        (e.param.as_deref(), e.message.as_str()),
        (
            Some("breakpoints"),
            "`breakpoints` must be strictly increasing: element 3 (2) is not above element 2 (2)"
        )
    );
    let e = build_err("lookup_1d", &[bp(&[0.0]), table(&[1.0])]);
    assert_eq!(e.message, "`breakpoints` needs at least 2 values, got 1");
    let e = build_err("lookup_1d", &[bp(&[0.0, 1.0]), table(&[1.0, 2.0, 3.0])]);
    assert_eq!(e.param.as_deref(), Some("table"));
    let e = build_err("lookup_1d", &[bp(&[0.0, f64::NAN]), table(&[1.0, 2.0])]);
    assert_eq!(
        e.message,
        "`breakpoints` element 2 must be a finite number, got NaN"
    );
    let e = build_err(
        "lookup_1d",
        &[
            bp(&[0.0, 1.0]),
            table(&[1.0, 2.0]),
            ("interpolation", s("akima")),
        ],
    );
    assert_eq!(e.param.as_deref(), Some("interpolation"));
    let e = build_err(
        "lookup_1d",
        &[
            bp(&[0.0, 1.0]),
            table(&[1.0, 2.0]),
            ("interpolation", s("flat")),
            ("extrapolation", s("linear")),
        ],
    );
    assert_eq!(e.param.as_deref(), Some("extrapolation"));
    let e = build_err(
        "lookup_2d",
        &[
            ("row_breakpoints", list(&[0.0, 1.0])),
            ("column_breakpoints", list(&[0.0, 2.0])),
            ("table", rows(&[&[0.0, 1.0], &[2.0]])),
        ],
    );
    assert_eq!(
        e.message,
        "`table` row 2 has 1 values but `column_breakpoints` has 2"
    );
    let e = build_err(
        "lookup_2d",
        &[
            ("row_breakpoints", list(&[0.0, 1.0])),
            ("column_breakpoints", list(&[0.0, 2.0])),
            ("table", list(&[0.0, 1.0])),
        ],
    );
    assert_eq!(e.param.as_deref(), Some("table"));
}

/// The same natural spline as `cubic_spline_natural` on both axes (breakpoints [0, 1, 3], data
/// f = g = [0, 2, 1]) with the separable table T_ij = f_i g_j: the tensor-product spline is
/// S(u1) S(u2), S the hand-solved 1-D spline; clipped outside. Also a plane, which a natural
/// spline reproduces exactly: T_ij = 1 + 2 r_i - c_j gives 1 + 2 u1 - u2, with linear
/// extrapolation beyond the table too.
#[test]
fn lookup_2d_bicubic_spline() {
    let spline = |u: f64| {
        let u = u.clamp(0.0, 3.0);
        if u < 1.0 {
            2.0 * u - 5.0 / 12.0 * (u * u * u - u)
        } else {
            let (a, b) = ((3.0 - u) / 2.0, (u - 1.0) / 2.0);
            2.0 * a + b - 5.0 / 3.0 * (a * a * a - a)
        }
    };
    let f = [0.0, 2.0, 1.0];
    let table: Vec<Vec<f64>> = f
        .iter()
        .map(|a| f.iter().map(|b| a * b).collect())
        .collect();
    let table_rows: Vec<&[f64]> = table.iter().map(|r| r.as_slice()).collect();
    let mut b = build(
        "lookup_2d",
        &[
            ("row_breakpoints", list(&[0.0, 1.0, 3.0])),
            ("column_breakpoints", list(&[0.0, 1.0, 3.0])),
            ("table", rows(&table_rows)),
            ("interpolation", s("cubic_spline")),
        ],
    )
    .unwrap();
    // u1 = 1.5 + 2 sin t sweeps [-0.5, 3.5]; u2 = 1.5 + 2 cos t too: the ends 0 and 3 are the
    // only events (sin t = -3/4, 3/4; cos t = -3/4, 3/4).
    let inputs = |t: f64| vec![1.5 + 2.0 * t.sin(), 1.5 + 2.0 * t.cos()];
    let (a, c) = (0.75f64.asin(), 0.75f64.acos());
    let corners = [
        a,
        PI - a,
        PI + a,
        2.0 * PI - a,
        c,
        2.0 * PI - c,
        PI - c,
        PI + c,
    ];
    let (trace, events) = drive(&mut *b, &inputs, 2.0 * PI - 0.05, 0.05);
    assert_events(&events, &corners);
    assert_trace(&trace, &corners, &|t| {
        let v = inputs(t);
        spline(v[0]) * spline(v[1])
    });

    let bp = [0.0, 1.0, 3.0];
    let plane: Vec<Vec<f64>> = bp
        .iter()
        .map(|r| bp.iter().map(|c| 1.0 + 2.0 * r - c).collect())
        .collect();
    let plane_rows: Vec<&[f64]> = plane.iter().map(|r| r.as_slice()).collect();
    let mut b = build(
        "lookup_2d",
        &[
            ("row_breakpoints", list(&bp)),
            ("column_breakpoints", list(&bp)),
            ("table", rows(&plane_rows)),
            ("interpolation", s("cubic_spline")),
            ("extrapolation", s("linear")),
        ],
    )
    .unwrap();
    for u in [[0.3, 2.2], [2.9, 0.1], [-1.0, 4.0], [5.0, -2.0]] {
        b.update_mode(0.0, &mut [], &u);
        let mut y = [0.0];
        b.output(0.0, &[], &u, &mut y);
        assert!(
            (y[0] - (1.0 + 2.0 * u[0] - u[1])).abs() < 1e-13,
            "{u:?}: {y:?}"
        );
        let lm = b.linear_model(0.0, &[], &u).unwrap();
        assert!(
            (lm.d[0] - 2.0).abs() < 1e-13 && (lm.d[1] + 1.0).abs() < 1e-13,
            "{:?}",
            lm.d
        );
    }
}
