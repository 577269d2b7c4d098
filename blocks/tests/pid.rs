//! pid: step responses and the linear model against closed forms, and its bad settings (the
//! anti-windup methods run through the engine in tests/library_blocks.rs, where the input's
//! step is a breakpoint).

mod common;

use blocksim_engine::block::Block;
use common::*;

fn pid(fields: &[(&str, blocksim_engine::load::spec::Value)]) -> Box<dyn Block> {
    build("pid", fields).unwrap_or_else(|e| panic!("{e:?}"))
}

/// dof 1, parallel, error e = 1 from t = 0: P + I t + D N e^(-N t) (the filter state
/// x_f = 1 - e^(-N t)). P = 2, I = 3, D = 0.5, N = 10.
#[test]
fn parallel_step_response() {
    let mut b = pid(&[("p", n(2.0)), ("i", n(3.0)), ("d", n(0.5)), ("n", n(10.0))]);
    assert_eq!(b.ports().inputs, vec!["u"]);
    let (trace, events) = drive(&mut *b, &|_| vec![1.0], 1.0, 1e-3);
    assert!(events.is_empty());
    for &(t, y) in &trace {
        let exact = 2.0 + 3.0 * t + 0.5 * 10.0 * (-10.0 * t).exp();
        assert!((y - exact).abs() < 1e-9, "y({t}) = {y}, expected {exact}");
    }
}

/// dof 2, ideal form, r = 1, y = 0.25 held: P [(b r - y) + I t (r - y) + D N e^(-N t) (c r - y)]
/// with P = 2, I = 0.5, D = 0.1, N = 20, b = 0.6, c = 0.3.
#[test]
fn ideal_two_dof_step_response() {
    let mut b = pid(&[
        ("dof", n(2.0)),
        ("form", s("ideal")),
        ("p", n(2.0)),
        ("i", n(0.5)),
        ("d", n(0.1)),
        ("n", n(20.0)),
        ("b", n(0.6)),
        ("c", n(0.3)),
    ]);
    assert_eq!(b.ports().inputs, vec!["r", "y"]);
    let (trace, _) = drive(&mut *b, &|_| vec![1.0, 0.25], 1.0, 1e-3);
    for &(t, y) in &trace {
        let exact =
            2.0 * ((0.6 - 0.25) + 0.5 * t * 0.75 + 0.1 * 20.0 * (-20.0 * t).exp() * (0.3 - 0.25));
        assert!((y - exact).abs() < 1e-9, "y({t}) = {y}, expected {exact}");
    }
}

/// The linear model of the 2DOF parallel PID in its linear mode is the transfer functions
/// r -> u: P b + I/s + D N c s/(s + N) and y -> u: -(P + I/s + D N s/(s + N)), compared at
/// s = 0.7j; at the upper limit with clamping the output and the integrator are frozen.
#[test]
fn linear_model_is_the_pid_transfer_function() {
    let (p, i, d, nn, bw, cw) = (1.5, 0.8, 0.3, 12.0, 0.4, 0.2);
    let mut b = pid(&[
        ("dof", n(2.0)),
        ("p", n(p)),
        ("i", n(i)),
        ("d", n(d)),
        ("n", n(nn)),
        ("b", n(bw)),
        ("c", n(cw)),
        ("upper", n(5.0)),
        ("anti_windup", s("clamping")),
    ]);
    let x = [0.0, 0.0];
    b.update_mode(0.0, &mut x.clone(), &[0.0, 0.0]);
    let lm = b.linear_model(0.0, &x, &[0.0, 0.0]).unwrap();
    assert_eq!(lm.mode.as_deref(), Some("linear"));
    let sj = C::new(0.0, 0.7);
    let column = |k: usize| vec![lm.b[k], lm.b[2 + k]];
    for (k, expected) in [
        (
            0,
            C::real(p * bw)
                .add(C::real(i).div(sj))
                .add(C::real(d * nn * cw).mul(sj).div(sj.add(C::real(nn)))),
        ),
        (
            1,
            C::real(-p)
                .sub(C::real(i).div(sj))
                .sub(C::real(d * nn).mul(sj).div(sj.add(C::real(nn)))),
        ),
    ] {
        let h = siso_response(&lm.a, &column(k), &lm.c, lm.d[k], sj);
        assert!(
            h.sub(expected).abs() < 1e-14,
            "input {k}: {h:?} vs {expected:?}"
        );
    }
    // Saturated at 5 with r - y > 0: clamped; nothing passes.
    let mut xs = [10.0, 0.0];
    b.update_mode(0.0, &mut xs, &[1.0, 0.0]);
    let lm = b.linear_model(0.0, &xs, &[1.0, 0.0]).unwrap();
    assert_eq!(
        lm.mode.as_deref(),
        Some("at upper limit, integrator clamped")
    );
    assert_eq!((lm.c, lm.d), (vec![0.0, 0.0], vec![0.0, 0.0]));
    assert_eq!(&lm.b[..2], &[0.0, 0.0]);
}

#[test]
fn bad_settings() {
    for (fields, param) in [
        (vec![("b", n(0.5))], "b"),
        (vec![("dof", n(3.0))], "dof"),
        (vec![("form", s("series"))], "form"),
        (vec![("n", n(0.0))], "n"),
        (vec![("upper", n(-1.0)), ("lower", n(1.0))], "upper"),
        (vec![("anti_windup", s("conditional"))], "anti_windup"),
        (vec![("kb", n(2.0))], "kb"),
        (
            vec![("anti_windup", s("back_calculation")), ("kb", n(-1.0))],
            "kb",
        ),
        (vec![("p", n(f64::NAN))], "p"),
    ] {
        let e = build_err("pid", &fields);
        assert_eq!(e.param.as_deref(), Some(param), "{fields:?}: {}", e.message);
    }
}
