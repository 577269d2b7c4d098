//! The registry: what it lists, that its documentation is complete, and that every builder
//! accepts its documented defaults and rejects bad values with a message naming the parameter.

mod common;

use std::collections::HashSet;

use blocksim_blocks::standard_registry;
use blocksim_engine::block::{Block, TransportDelay};
use blocksim_engine::load::spec::Value;
use common::*;

const NAMES: [&str; 43] = [
    "constant",
    "step",
    "ramp",
    "sine",
    "pulse",
    "clock",
    "uniform_noise",
    "gaussian_noise",
    "chirp",
    "gain",
    "sum",
    "product",
    "abs",
    "sign",
    "min_max",
    "integrator",
    "integrator_limited",
    "transfer_fcn",
    "state_space",
    "transport_delay",
    "variable_transport_delay",
    "saturation",
    "saturation_dynamic",
    "dead_zone",
    "relay",
    "quantizer",
    "coulomb_viscous_friction",
    "rate_limiter",
    "backlash",
    "switch",
    "lookup_1d",
    "lookup_2d",
    "fcn",
    "pid",
    "discrete_pid",
    "from_file",
    "zero_order_hold",
    "unit_delay",
    "discrete_transfer_fcn",
    "discrete_state_space",
    "discrete_integrator",
    "inport",
    "outport",
];

#[test]
fn lists_every_type_in_order() {
    let r = standard_registry();
    let names: Vec<&str> = r.names().collect();
    assert_eq!(names, NAMES.to_vec());
    assert!(
        r.get("subsystem").is_none(),
        "the engine's loader registers subsystem"
    );
}

#[test]
fn documentation_is_complete() {
    for t in standard_registry().types() {
        assert!(!t.summary.is_empty() && !t.inputs.is_empty() && !t.outputs.is_empty());
        let mut seen = HashSet::new();
        for p in t.params {
            assert!(
                seen.insert(p.name),
                "{}: `{}` documented twice",
                t.name,
                p.name
            );
            assert!(!p.doc.is_empty(), "{}: `{}` has no doc", t.name, p.name);
            assert!(
                p.name != "type" && p.name != "in",
                "{}: reserved field",
                t.name
            );
        }
    }
}

/// Minimal valid fields for each type; every other parameter takes its default.
fn minimal(ty: &str) -> Vec<(&'static str, Value)> {
    match ty {
        "constant" => vec![("value", n(2.0))],
        "pulse" => vec![("period", n(1.0))],
        "uniform_noise"
        | "gaussian_noise"
        | "zero_order_hold"
        | "unit_delay"
        | "discrete_integrator"
        | "discrete_pid" => vec![("sample_time", n(0.1))],
        "discrete_transfer_fcn" => vec![("tf", s("0.5/(z - 0.5)")), ("sample_time", n(0.1))],
        "discrete_state_space" => vec![
            ("a", rows(&[&[0.5]])),
            ("b", rows(&[&[1.0]])),
            ("c", rows(&[&[1.0]])),
            ("sample_time", n(0.1)),
        ],
        "variable_transport_delay" => vec![("max_delay", n(1.0))],
        "gain" => vec![("gain", n(3.0))],
        "min_max" => vec![("function", s("max"))],
        "integrator_limited" | "saturation" => vec![("lower", n(-1.0)), ("upper", n(1.0))],
        "transfer_fcn" => vec![("tf", s("1/(1 + s)"))],
        "state_space" => vec![
            ("a", rows(&[&[-1.0]])),
            ("b", rows(&[&[1.0]])),
            ("c", rows(&[&[1.0]])),
        ],
        "transport_delay" => vec![("delay", n(0.5))],
        "fcn" => vec![("expr", s("2*u1"))],
        "from_file" => vec![("file", s("tests/fixtures/from_file.csv"))],
        "lookup_1d" => vec![
            ("breakpoints", list(&[0.0, 1.0])),
            ("table", list(&[1.0, 3.0])),
        ],
        "lookup_2d" => vec![
            ("row_breakpoints", list(&[0.0, 1.0])),
            ("column_breakpoints", list(&[0.0, 1.0])),
            ("table", rows(&[&[0.0, 1.0], &[2.0, 3.0]])),
        ],
        _ => vec![],
    }
}

#[test]
fn every_type_builds_with_defaults_and_has_consistent_ports() {
    for t in standard_registry().types() {
        let b = build(t.name, &minimal(t.name)).unwrap_or_else(|e| panic!("{}: {e:?}", t.name));
        let p = b.ports();
        assert_eq!(p.feedthrough.len(), p.inputs.len(), "{}", t.name);
        // Required parameters (no default) are really required.
        for param in t.params.iter().filter(|p| p.default.is_none()) {
            if matches!(t.name, "transfer_fcn" | "discrete_transfer_fcn") {
                continue; // tf or num/den: alternatives, tested separately.
            }
            let fields: Vec<_> = minimal(t.name)
                .into_iter()
                .filter(|(k, _)| *k != param.name)
                .collect();
            let e = build(t.name, &fields)
                .err()
                .unwrap_or_else(|| panic!("{}: builds without required `{}`", t.name, param.name));
            assert_eq!(e.param.as_deref(), Some(param.name), "{}", t.name);
        }
    }
}

#[test]
fn defaults_as_documented() {
    let mut y = [0.0];
    // step: time 1, initial 0, final 1.
    let mut b = build("step", &[]).unwrap();
    assert_eq!(b.next_breakpoint(0.0), Some(1.0));
    assert_eq!(b.next_breakpoint(1.0), None);
    b.take_breakpoint(0.0);
    b.output(0.5, &[], &[], &mut y);
    assert_eq!(y, [0.0]);
    b.take_breakpoint(1.0);
    b.output(1.0, &[], &[], &mut y);
    assert_eq!(y, [1.0]);
    // sum: "++".
    let b = build("sum", &[]).unwrap();
    b.output(0.0, &[], &[2.0, 3.0], &mut y);
    assert_eq!(y, [5.0]);
    // product: "**".
    let b = build("product", &[]).unwrap();
    b.output(0.0, &[], &[2.0, 3.0], &mut y);
    assert_eq!(y, [6.0]);
    // sine: sin(t).
    let b = build("sine", &[]).unwrap();
    b.output(0.5, &[], &[], &mut y);
    assert_eq!(y, [0.5f64.sin()]);
    // ramp: slope 1 from 0.
    let mut b = build("ramp", &[]).unwrap();
    b.take_breakpoint(0.0);
    b.output(2.5, &[], &[], &mut y);
    assert_eq!(y, [2.5]);
    // clock.
    let b = build("clock", &[]).unwrap();
    b.output(4.25, &[], &[], &mut y);
    assert_eq!(y, [4.25]);
    // min_max: two inputs.
    assert_eq!(
        build("min_max", &minimal("min_max"))
            .unwrap()
            .ports()
            .inputs,
        vec!["in1", "in2"]
    );
    // noise: in [-1, 1).
    let b = build("uniform_noise", &minimal("uniform_noise")).unwrap();
    b.output(0.0, &[], &[], &mut y);
    assert!((-1.0..1.0).contains(&y[0]));
}

#[test]
fn expressions_in_parameters() {
    let b = build_with("gain", &[("gain", s("2*Km + 1"))], &[("Km", 0.8)]).unwrap();
    let mut y = [0.0];
    b.output(0.0, &[], &[10.0], &mut y);
    assert!((y[0] - 26.0).abs() < 1e-12);
    let e = build("gain", &[("gain", s("2*Kx"))]).err().unwrap();
    assert_eq!(e.param.as_deref(), Some("gain"));
}

#[test]
fn builder_errors_name_the_parameter_and_the_valid_range() {
    type Case = (
        &'static str,
        Vec<(&'static str, Value)>,
        &'static str,
        &'static str,
    );
    let cases: Vec<Case> = vec![
        (
            "constant",
            vec![("value", n(f64::INFINITY))],
            "value",
            "finite",
        ),
        ("step", vec![("time", n(f64::NAN))], "time", "finite"),
        (
            "sum",
            vec![("signs", s("+x"))],
            "signs",
            "`signs` must contain only '+' and '-', got \"+x\"",
        ),
        ("sum", vec![("signs", n(2.0))], "signs", "string"),
        ("product", vec![("ops", s("*+"))], "ops", "only '*' and '/'"),
        (
            "saturation",
            vec![("lower", n(2.0)), ("upper", n(-1.0))],
            "upper",
            "`upper` (-1) must be >= `lower` (2)",
        ),
        (
            "transport_delay",
            vec![("delay", n(-0.2))],
            "delay",
            "`delay` must be >= 0 and finite, got -0.2",
        ),
        (
            "transport_delay",
            vec![("delay", n(f64::NAN))],
            "delay",
            "must be >= 0 and finite, got NaN",
        ),
        (
            "transport_delay",
            vec![("delay", n(f64::INFINITY))],
            "delay",
            "must be >= 0 and finite, got inf",
        ),
        (
            "pulse",
            vec![("period", n(1.0)), ("width", n(1.5))],
            "width",
            "strictly between 0 and 1",
        ),
        (
            "pulse",
            vec![("period", n(-1.0))],
            "period",
            "`period` must be > 0",
        ),
        (
            "pulse",
            vec![("period", n(1.0)), ("delay", n(-1.0))],
            "delay",
            ">= 0",
        ),
        (
            "uniform_noise",
            vec![("sample_time", n(0.0))],
            "sample_time",
            "> 0",
        ),
        (
            "uniform_noise",
            vec![("sample_time", n(1.0)), ("seed", n(1.5))],
            "seed",
            "integer",
        ),
        (
            "uniform_noise",
            vec![("sample_time", n(1.0)), ("min", n(1.0)), ("max", n(0.0))],
            "max",
            "`max` (0) must be >= `min` (1)",
        ),
        (
            "zero_order_hold",
            vec![("sample_time", n(-1.0))],
            "sample_time",
            "> 0",
        ),
        (
            "min_max",
            vec![("function", s("mean"))],
            "function",
            "\"min\" or \"max\"",
        ),
        (
            "min_max",
            vec![("function", s("min")), ("inputs", n(0.0))],
            "inputs",
            "integer from 1",
        ),
        (
            "min_max",
            vec![("function", s("min")), ("inputs", n(2.5))],
            "inputs",
            "integer",
        ),
        ("inport", vec![("port", n(0.0))], "port", "integer from 1"),
        ("outport", vec![("port", n(1.5))], "port", "integer"),
    ];
    for (ty, fields, param, message) in cases {
        let e = build_err(ty, &fields);
        assert_eq!(e.param.as_deref(), Some(param), "{ty}: {e:?}");
        assert!(
            e.message.contains(message),
            "{ty}: {:?} lacks {message:?}",
            e.message
        );
    }
}

#[test]
fn transport_delay_describes_itself() {
    let b = build("transport_delay", &[("delay", n(0.4)), ("initial", n(2.0))]).unwrap();
    assert_eq!(
        b.transport_delay(),
        Some(TransportDelay {
            delay: 0.4,
            initial: 2.0
        })
    );
    assert_eq!(b.ports().feedthrough, vec![false]);
    let mut y = [0.0];
    b.output(0.0, &[], &[5.0], &mut y);
    assert_eq!(y, [2.0]);
    assert!(b.linear_model(0.0, &[], &[0.0]).is_none());
    let b = build("transport_delay", &[("delay", n(0.0))]).unwrap();
    assert_eq!(b.ports().feedthrough, vec![true]);
    assert_eq!(b.linear_model(0.0, &[], &[0.0]).unwrap().d, vec![1.0]);
}

#[test]
fn structural_markers() {
    let i = build("inport", &[("port", n(2.0))]).unwrap();
    let p = i.ports();
    assert_eq!(
        (p.inputs.len(), p.outputs.clone()),
        (0, vec!["y".to_string()])
    );
    let o = build("outport", &[]).unwrap();
    let p = o.ports();
    assert_eq!(
        (p.inputs.clone(), p.outputs.len()),
        (vec!["u".to_string()], 0)
    );
}

#[test]
fn linear_models_of_static_blocks() {
    let check = |b: &dyn Block, u: &[f64], d: &[f64]| {
        let lm = b.linear_model(0.0, &[], u).unwrap();
        assert!(lm.a.is_empty() && lm.b.is_empty() && lm.c.is_empty());
        assert_eq!(lm.d, d);
    };
    check(
        &*build("gain", &[("gain", n(-4.0))]).unwrap(),
        &[1.0],
        &[-4.0],
    );
    check(
        &*build("sum", &[("signs", s("-+"))]).unwrap(),
        &[1.0, 1.0],
        &[-1.0, 1.0],
    );
    check(&*build("constant", &[("value", n(1.0))]).unwrap(), &[], &[]);
}
