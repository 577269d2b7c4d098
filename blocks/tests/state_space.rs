//! state_space: parsing of nested lists, shape errors, outputs, derivatives, feedthrough,
//! and agreement with the transfer function it realises.

mod common;

use blocksim_engine::block::Block;
use blocksim_engine::load::spec::Value;
use common::*;

fn ss(fields: &[(&str, Value)]) -> Box<dyn Block> {
    build("state_space", fields).unwrap_or_else(|e| panic!("{e:?}"))
}

#[test]
fn two_state_two_input_two_output() {
    let b = ss(&[
        ("a", rows(&[&[0.0, 1.0], &[-2.0, -3.0]])),
        ("b", rows(&[&[0.0, 1.0], &[1.0, 0.0]])),
        ("c", rows(&[&[1.0, 0.0], &[0.0, 2.0]])),
        ("d", rows(&[&[0.0, 0.0], &[0.0, 5.0]])),
        ("initial", list(&[1.0, -1.0])),
    ]);
    let p = b.ports();
    assert_eq!(p.inputs, vec!["in1", "in2"]);
    assert_eq!(p.outputs, vec!["out1", "out2"]);
    assert_eq!(p.states, 2);
    assert_eq!(p.feedthrough, vec![false, true]);
    let mut x0 = [0.0; 2];
    b.initial_state(&mut x0);
    assert_eq!(x0, [1.0, -1.0]);
    let (x, u) = ([0.5, 2.0], [3.0, 7.0]);
    let mut dx = [0.0; 2];
    b.derivative(0.0, &x, &u, &mut dx);
    // [x2 + u2, -2 x1 - 3 x2 + u1] = [2 + 7, -1 - 6 + 3]
    assert_eq!(dx, [9.0, -4.0]);
    // y = [x1, 2 x2 + 5 u2]; a NaN on the non-feedthrough input must not leak.
    let mut y = [0.0; 2];
    b.output(0.0, &x, &[f64::NAN, 7.0], &mut y);
    assert_eq!(y, [0.5, 39.0]);
    let lm = b.linear_model(0.0, &x, &u).unwrap();
    assert_eq!(lm.a, vec![0.0, 1.0, -2.0, -3.0]);
    assert_eq!(lm.d, vec![0.0, 0.0, 0.0, 5.0]);
}

#[test]
fn scalar_shorthand_expressions_and_defaults() {
    let b = build_with(
        "state_space",
        &[("a", s("-1/To")), ("b", n(1.0)), ("c", rows(&[&[2.0]]))],
        &[("To", 0.5)],
    )
    .unwrap();
    let lm = b.linear_model(0.0, &[0.0], &[0.0]).unwrap();
    assert_eq!(
        (lm.a, lm.b, lm.c, lm.d),
        (vec![-2.0], vec![1.0], vec![2.0], vec![0.0])
    );
    assert_eq!(b.ports().feedthrough, vec![false]);
    // 2/(s + 2) at s = j: C (sI - A)^-1 B.
    let g = siso_response(&[-2.0], &[1.0], &[2.0], 0.0, C::new(0.0, 1.0));
    let want = C::real(2.0).div(C::new(2.0, 1.0));
    assert!(g.sub(want).abs() < 1e-15);
}

#[test]
fn shape_errors_name_the_matrix_and_the_expected_shape() {
    let a2 = rows(&[&[0.0, 1.0], &[-2.0, -3.0]]);
    let col = rows(&[&[0.0], &[1.0]]);
    let c = rows(&[&[1.0, 0.0]]);
    let cases = vec![
        (
            vec![
                ("a", rows(&[&[0.0, 1.0], &[1.0]])),
                ("b", col.clone()),
                ("c", c.clone()),
            ],
            "a",
            "`a` must be 2 x 2",
        ),
        (
            vec![("a", a2.clone()), ("b", rows(&[&[1.0]])), ("c", c.clone())],
            "b",
            "`b` must be 2 x 1",
        ),
        (
            vec![
                ("a", a2.clone()),
                ("b", col.clone()),
                ("c", rows(&[&[1.0, 0.0, 0.0]])),
            ],
            "c",
            "`c` must be 1 x 2",
        ),
        (
            vec![
                ("a", a2.clone()),
                ("b", col.clone()),
                ("c", c.clone()),
                ("d", rows(&[&[1.0, 2.0]])),
            ],
            "d",
            "`d` must be 1 x 1",
        ),
        (
            vec![
                ("a", a2.clone()),
                ("b", col.clone()),
                ("c", c.clone()),
                ("initial", list(&[1.0])),
            ],
            "initial",
            "2 entries",
        ),
        (
            vec![
                ("a", a2.clone()),
                ("b", list(&[0.0, 1.0])),
                ("c", c.clone()),
            ],
            "b",
            "list of rows",
        ),
        (
            vec![
                ("a", Value::List(vec![])),
                ("b", col.clone()),
                ("c", c.clone()),
            ],
            "a",
            "non-empty",
        ),
        (vec![("b", col.clone()), ("c", c.clone())], "a", "missing"),
        (
            vec![
                ("a", a2.clone()),
                ("b", col.clone()),
                ("c", rows(&[&[f64::NAN, 0.0]])),
            ],
            "c",
            "finite",
        ),
    ];
    for (fields, param, message) in cases {
        let e = build_err("state_space", &fields);
        assert_eq!(e.param.as_deref(), Some(param), "{e:?}");
        assert!(
            e.message.contains(message),
            "{:?} lacks {message:?}",
            e.message
        );
    }
}
