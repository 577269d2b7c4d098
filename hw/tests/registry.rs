//! Registration and construction from diagram fields, as the loader does it.

use blocksim_engine::load::expr::Scope;
use blocksim_engine::load::spec::Value;
use blocksim_engine::registry::{BlockArgs, Registry};
use indexmap::IndexMap;

fn build(
    reg: &Registry,
    ty: &str,
    fields: &[(&str, Value)],
) -> Result<Box<dyn blocksim_engine::block::Block>, blocksim_engine::registry::BuildError> {
    let bt = reg.get(ty).unwrap();
    let map: IndexMap<String, Value> = fields
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    let scope = Scope::default();
    let mut args = BlockArgs::new(bt, &map, &scope);
    (bt.build)(&mut args)
}

fn text(s: &str) -> Value {
    Value::Text(s.into())
}

#[test]
fn both_types_registered_with_docs() {
    let mut reg = Registry::new();
    blocksim_hw::register(&mut reg);
    let names: Vec<_> = reg.names().collect();
    assert_eq!(names, ["tom1a_model", "tom1a"]);
    for t in reg.types() {
        assert!(!t.summary.is_empty() && !t.inputs.is_empty() && !t.outputs.is_empty());
        for p in t.params {
            assert!(!p.doc.is_empty(), "{}.{}", t.name, p.name);
        }
    }
    let tom1a = reg.get("tom1a").unwrap();
    for p in [
        "backend",
        "sample_time",
        "timeout",
        "safe_fan",
        "limits",
        "command",
        "reply",
        "log",
    ] {
        assert!(tom1a.params.iter().any(|d| d.name == p), "{p}");
    }
}

#[test]
fn builds_from_fields_and_runs() {
    let mut reg = Registry::new();
    blocksim_hw::register(&mut reg);
    let mut m = build(
        &reg,
        "tom1a_model",
        &[
            ("sample_time", Value::Number(0.05)),
            ("seed", Value::Number(3.0)),
            ("noise", Value::Bool(false)),
            ("ambient", Value::Number(20.0)),
            ("initial_temperature", Value::Number(30.0)),
        ],
    )
    .unwrap();
    assert_eq!(m.sample_time().unwrap().period, 0.05);
    m.update_discrete(0.0, &[], &[0.0; 3]).unwrap();
    let mut y = [0.0; 3];
    m.output(0.0, &[], &[0.0; 3], &mut y);
    assert_eq!(y[0], 30.0);

    let mut b = build(
        &reg,
        "tom1a",
        &[
            ("backend", text("sim")),
            ("command", text("SET {bulb:.1} {fan:.1} {led:.1}")),
            (
                "limits",
                Value::List(vec![Value::Number(0.0), Value::Number(80.0)]),
            ),
            ("safe_fan", Value::Number(50.0)),
            ("noise", Value::Bool(false)),
        ],
    )
    .unwrap();
    // The virtual rig speaks the block's custom command template.
    b.update_discrete(0.0, &[], &[90.0, 0.0, 0.0]).unwrap();
    b.update_discrete(0.02, &[], &[90.0, 0.0, 0.0]).unwrap();
    b.finish().unwrap();
}

/// (block type, fields, parameter at fault, part of the message)
type Case = (
    &'static str,
    Vec<(&'static str, Value)>,
    &'static str,
    &'static str,
);

#[test]
fn bad_fields_name_the_parameter() {
    let mut reg = Registry::new();
    blocksim_hw::register(&mut reg);
    let cases: Vec<Case> = vec![
        (
            "tom1a",
            vec![("backend", text("usb"))],
            "backend",
            "unknown backend `usb`",
        ),
        (
            "tom1a",
            vec![("backend", text("tcp:nowhere"))],
            "backend",
            "tcp:HOST:PORT",
        ),
        (
            "tom1a",
            vec![("limits", Value::List(vec![Value::Number(1.0)]))],
            "limits",
            "two numbers",
        ),
        (
            "tom1a",
            vec![("reply", text("R {light}"))],
            "reply",
            "`{temperature}` is required",
        ),
        (
            "tom1a",
            vec![("command", text("S {bulb:x}"))],
            "command",
            "bad format",
        ),
        (
            "tom1a",
            vec![("timeout", Value::Number(0.0))],
            "timeout",
            "must be > 0",
        ),
        (
            "tom1a",
            vec![("noise", text("maybe"))],
            "noise",
            "expected true or false",
        ),
        (
            "tom1a",
            vec![("max_line", Value::Number(3.0))],
            "max_line",
            "16..=65536",
        ),
        (
            "tom1a_model",
            vec![("seed", Value::Number(-1.0))],
            "seed",
            "whole number",
        ),
        (
            "tom1a_model",
            vec![("sample_time", Value::Number(-1.0))],
            "sample_time",
            "must be > 0",
        ),
    ];
    for (ty, fields, param, msg) in cases {
        let e = match build(&reg, ty, &fields) {
            Ok(_) => panic!("{ty} {fields:?} built"),
            Err(e) => e,
        };
        assert_eq!(e.param.as_deref(), Some(param), "{e:?}");
        assert!(e.message.contains(msg), "{e:?}");
    }
    let e = match build(&reg, "tom1a", &[("sample_time", Value::Number(2.0))]) {
        Ok(_) => panic!("built"),
        Err(e) => e,
    };
    assert!(e.message.contains("watchdog"), "{e:?}");
}
