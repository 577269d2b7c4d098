//! fcn: values and exact derivatives against hand-differentiated closed forms, its corners
//! (abs, sign, min, max, nested) located where the closed form puts them, and its errors.

mod common;

use std::f64::consts::PI;

use blocksim_engine::block::Block;
use common::*;

fn fcn(expr: &str, inputs: f64, params: &[(&str, f64)]) -> Box<dyn Block> {
    build_with("fcn", &[("expr", s(expr)), ("inputs", n(inputs))], params)
        .unwrap_or_else(|e| panic!("{e:?}"))
}

fn out(b: &dyn Block, u: &[f64]) -> f64 {
    let mut y = [f64::NAN];
    b.output(0.0, &[], u, &mut y);
    y[0]
}

#[test]
fn the_issue_example_with_a_parameter() {
    let mut b = fcn("Kp*u1 - sin(u2)", 2.0, &[("Kp", 2.0)]);
    let p = b.ports();
    assert_eq!(
        (p.inputs.clone(), p.feedthrough.clone(), p.zero_crossings),
        (
            vec!["u1".to_string(), "u2".to_string()],
            vec![true, true],
            0
        )
    );
    let u = [1.5, 0.3];
    b.update_mode(0.0, &mut [], &u);
    assert_eq!(out(&*b, &u), 2.0 * 1.5 - 0.3f64.sin());
    // d/du1 = Kp, d/du2 = -cos u2.
    let lm = b.linear_model(0.0, &[], &u).unwrap();
    assert_eq!(lm.d, vec![2.0, -(0.3f64.cos())]);
}

/// f = u1^3/u2 + exp(u1 u2) + ln(u2) + sqrt(u1) + tan(u1) + log10(u2) + cos(u2) + 2^u1 at
/// (0.7, 1.3):
/// df/du1 = 3 u1²/u2 + u2 exp(u1 u2) + 1/(2 √u1) + 1 + tan² u1 + 2^u1 ln 2,
/// df/du2 = -u1³/u2² + u1 exp(u1 u2) + 1/u2 + 1/(u2 ln 10) - sin u2.
#[test]
fn exact_derivatives_by_dual_numbers() {
    let mut b = fcn(
        "u1^3/u2 + exp(u1*u2) + ln(u2) + sqrt(u1) + tan(u1) + log10(u2) + cos(u2) + 2^u1",
        2.0,
        &[],
    );
    let (x, y) = (0.7f64, 1.3f64);
    let u = [x, y];
    b.update_mode(0.0, &mut [], &u);
    let f = x.powi(3) / y
        + (x * y).exp()
        + y.ln()
        + x.sqrt()
        + x.tan()
        + y.log10()
        + y.cos()
        + 2f64.powf(x);
    assert!((out(&*b, &u) - f).abs() < 1e-14);
    let d1 = 3.0 * x * x / y
        + y * (x * y).exp()
        + 0.5 / x.sqrt()
        + 1.0
        + x.tan().powi(2)
        + 2f64.powf(x) * 2f64.ln();
    let d2 = -x.powi(3) / (y * y) + x * (x * y).exp() + 1.0 / y + 1.0 / (y * 10f64.ln()) - y.sin();
    let lm = b.linear_model(0.0, &[], &u).unwrap();
    assert!((lm.d[0] - d1).abs() < 1e-13, "{} vs {d1}", lm.d[0]);
    assert!((lm.d[1] - d2).abs() < 1e-13, "{} vs {d2}", lm.d[1]);
}

/// abs(u1) with u1 = sin t - 0.5: corners where sin t = 1/2 (π/6, 5π/6); slope ±1.
#[test]
fn abs_is_located() {
    let mut b = fcn("abs(u1)", 1.0, &[]);
    assert_eq!(b.ports().zero_crossings, 1);
    let corners = [PI / 6.0, 5.0 * PI / 6.0];
    let (trace, events) = drive(&mut *b, &|t| vec![t.sin() - 0.5], 2.0 * PI, 0.05);
    assert_events(&events, &corners);
    assert_trace(&trace, &corners, &|t| (t.sin() - 0.5).abs());
    b.update_mode(0.0, &mut [], &[-2.0]);
    assert_eq!(b.linear_model(0.0, &[], &[-2.0]).unwrap().d, vec![-1.0]);
}

/// max(u1, 0.3, -u1) = max(|u1|, 0.3) with u1 = sin t: corners only where |sin t| = 0.3
/// (u1 and -u1 trade places at sin t = 0 below 0.3, which is no corner of the max).
#[test]
fn max_of_three_is_located() {
    let mut b = fcn("max(u1, 0.3, -u1)", 1.0, &[]);
    assert_eq!(b.ports().zero_crossings, 2);
    let a = 0.3f64.asin();
    let corners = [a, PI - a, PI + a, 2.0 * PI - a];
    let (trace, events) = drive(&mut *b, &|t| vec![t.sin()], 2.0 * PI - 0.05, 0.05);
    assert_events(&events, &corners);
    assert_trace(&trace, &corners, &|t| t.sin().abs().max(0.3));
    // min with a parameter, sign, at a point: min(u1, c) slope 1 below c.
    let mut b = fcn("min(u1, c) + sign(u1 - 0.25)", 1.0, &[("c", 0.5)]);
    b.update_mode(0.0, &mut [], &[0.1]);
    assert_eq!(out(&*b, &[0.1]), 0.1 - 1.0);
    assert_eq!(b.linear_model(0.0, &[], &[0.1]).unwrap().d, vec![1.0]);
}

/// sign(u1 - 0.25) with u1 = sin t: jumps at asin(1/4) and π - asin(1/4).
#[test]
fn sign_is_located() {
    let mut b = fcn("sign(u1 - 0.25)", 1.0, &[]);
    let a = 0.25f64.asin();
    let corners = [a, PI - a];
    let (trace, events) = drive(&mut *b, &|t| vec![t.sin()], 2.0 * PI - 0.05, 0.05);
    assert_events(&events, &corners);
    assert_trace(&trace, &corners, &|t| (t.sin() - 0.25).signum());
}

/// abs(abs(u1) - 0.5) with u1 = sin t, starting at the inner corner (u1 = 0, a tie): corners
/// where sin t = 0 (π) and |sin t| = 1/2 (π/6, 5π/6, 7π/6, 11π/6).
#[test]
fn nested_corners_and_a_tie_at_the_start() {
    let mut b = fcn("abs(abs(u1) - 0.5)", 1.0, &[]);
    let corners = [
        PI / 6.0,
        5.0 * PI / 6.0,
        PI,
        7.0 * PI / 6.0,
        11.0 * PI / 6.0,
    ];
    let (trace, events) = drive(&mut *b, &|t| vec![-t.sin()], 2.0 * PI - 0.05, 0.05);
    assert_events(&events, &corners);
    assert_trace(&trace, &corners, &|t| (t.sin().abs() - 0.5).abs());
}

#[test]
fn errors_name_the_expression_and_column() {
    let e = build_err("fcn", &[("expr", s("u1 + u3")), ("inputs", n(2.0))]);
    assert_eq!(e.param.as_deref(), Some("expr"));
    assert_eq!(
        e.message,
        "'u3' is not an input: this fcn has inputs u1..u2 (set `inputs`) in \"u1 + u3\" at column 6"
    );
    let e = build_err("fcn", &[("expr", s("2*Kx*u1"))]);
    assert!(
        e.message
            .starts_with("unknown name 'Kx': an fcn expression may use its inputs u1..u1"),
        "{}",
        e.message
    );
    let e = build_err("fcn", &[("expr", s("u1 +"))]);
    assert_eq!(e.param.as_deref(), Some("expr"));
    // The paper's tuning rules are registered by the blocksim crate, not here: unknown.
    let e = build_err("fcn", &[("expr", s("qrdp_kc(u1, 2)"))]);
    assert_eq!(
        e.message,
        "unknown function 'qrdp_kc' in \"qrdp_kc(u1, 2)\" at column 1"
    );
    let e = build_err("fcn", &[("expr", s("u1")), ("inputs", n(0.0))]);
    assert_eq!(e.param.as_deref(), Some("inputs"));
    let e = build_err("fcn", &[]);
    assert_eq!(e.param.as_deref(), Some("expr"));
    // Calls of numbers only are evaluated once at build time (no corner left).
    let b = fcn("u1 * abs(-2) + max(1, 3)", 1.0, &[]);
    assert_eq!(b.ports().zero_crossings, 0);
    assert_eq!(out(&*b, &[1.5]), 6.0);
}

/// A function a host registers: the hypotenuse `sqrt(a^2 + b^2)`, refusing negative lengths.
const HYPOT: blocksim_engine::Function = blocksim_engine::Function {
    name: "hypot",
    arity: blocksim_engine::Arity::Exactly(2),
    args: "a, b",
    doc: "sqrt(a^2 + b^2)",
    f: |a| {
        if a.iter().any(|x| *x < 0.0) {
            return Err("`hypot`: lengths must be >= 0".into());
        }
        Ok((a[0] * a[0] + a[1] * a[1]).sqrt())
    },
};

fn registry_with_hypot() -> blocksim_engine::Registry {
    let mut registry = blocksim_blocks::standard_registry();
    registry.register_function(HYPOT);
    registry
}

/// An fcn built through `registry`, its expressions in a scope with the registry's functions.
fn fcn_in(
    registry: &blocksim_engine::Registry,
    expr: &str,
    inputs: f64,
) -> Result<Box<dyn Block>, blocksim_engine::registry::BuildError> {
    use blocksim_engine::load::spec::{BlockSpec, Inputs};
    let scope = blocksim_engine::load::expr::Scope::with_functions(registry.functions().clone());
    let mut spec = BlockSpec {
        kind: "fcn".to_string(),
        inputs: Inputs::None,
        fields: Default::default(),
    };
    spec.fields.insert("expr".to_string(), s(expr));
    spec.fields.insert("inputs".to_string(), n(inputs));
    let bt = registry.get("fcn").expect("fcn is registered");
    let mut args = blocksim_engine::registry::BlockArgs::new(bt, &spec.fields, &scope);
    (bt.build)(&mut args)
}

/// The registry the diagram is compiled with decides what an fcn may call: a host-registered
/// function of the inputs, compiled from a string. 3-4-5 and 5-12-13 triangles: every square,
/// sum and root is exact in f64, so y = hypot(3, 4) + 1 = 6 and the nested call gives 13.
#[test]
fn a_host_registered_function_of_the_inputs() {
    let yaml = "simulation: {stop: 1}
blocks:
  a: {type: constant, value: 3}
  b: {type: constant, value: 4}
  y: {type: fcn, inputs: 2, expr: 'hypot(u1, u2) + 1', in: [a, b]}
  nested: {type: fcn, inputs: 2, expr: 'hypot(hypot(u1, u2), 12*u2/u2)', in: [a, b]}
record: [y, nested]
";
    let mut sim = blocksim_engine::Simulation::from_str(yaml, &registry_with_hypot()).unwrap();
    sim.run().unwrap();
    assert_eq!(sim.value("y"), Some(6.0));
    assert_eq!(sim.value("nested"), Some(13.0));
    // Without the registration the same text is an unknown function, located.
    let e = blocksim_engine::Simulation::from_str(yaml, &blocksim_blocks::standard_registry())
        .err()
        .expect("hypot is not registered");
    let message = e.to_string();
    assert!(
        message.contains("unknown function 'hypot' in \"hypot(u1, u2) + 1\" at column 1"),
        "{message}"
    );
    // Located: the file, the line of block `y` (5), the block and the field.
    assert!(
        message.starts_with("diagram.yaml:5: block `y`, parameter `expr`:"),
        "{message}"
    );
}

/// Built directly in a scope with the registered function: the value, the zero crossings (a
/// registered function has none), its refusal at run time as NaN, and its linear model:
/// d hypot/du1 = u1/hypot = 3/5, d/du2 = 4/5, by central differences to about eps^(2/3).
#[test]
fn a_registered_function_value_and_slopes() {
    let registry = registry_with_hypot();
    let mut b = fcn_in(&registry, "2*hypot(u1, u2)", 2.0).unwrap();
    assert_eq!(b.ports().zero_crossings, 0);
    let u = [3.0, 4.0];
    b.update_mode(0.0, &mut [], &u);
    assert_eq!(out(&*b, &u), 10.0);
    assert!(out(&*b, &[-3.0, 4.0]).is_nan());
    let lm = b.linear_model(0.0, &[], &u).unwrap();
    let expected = [2.0 * 3.0 / 5.0, 2.0 * 4.0 / 5.0];
    for (got, want) in lm.d.iter().zip(expected) {
        assert!((got - want).abs() <= 1e-9, "{:?} vs {expected:?}", lm.d);
    }
    // Of numbers only it is evaluated once, and a refusal is then a build error.
    let e = fcn_in(&registry, "u1 + hypot(-1, 2)", 1.0).err().unwrap();
    assert_eq!(
        e.message,
        "`hypot`: lengths must be >= 0 in \"u1 + hypot(-1, 2)\" at column 6"
    );
}

/// A polynomial-valued function (the paper's Niy is one) belongs in transfer functions only.
#[test]
fn a_polynomial_function_is_refused_with_the_reason() {
    let mut registry = blocksim_blocks::standard_registry();
    registry.register_polynomial(blocksim_engine::PolynomialFunction {
        name: "quad",
        arity: blocksim_engine::Arity::Exactly(3),
        args: "a, b, c",
        doc: "a + b s + c s^2",
        f: |a| Ok(a.to_vec()),
    });
    let e = fcn_in(&registry, "u1*quad(1, 2, 3)", 1.0).err().unwrap();
    assert_eq!(
        e.message,
        "quad() gives a polynomial in s: it is only allowed in a transfer function in \"u1*quad(1, 2, 3)\" at column 4"
    );
}
