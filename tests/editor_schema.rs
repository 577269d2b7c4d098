//! The editor schema (`blocksim schema`, committed as schema/blocksim.schema.json) and the block
//! reference (`blocksim blocks --markdown`, committed as docs/blocks.md): both are current, the
//! schema is a draft-07 schema that every shipped diagram satisfies (each points at it with a
//! yaml-language-server modeline), and it agrees with the loader: files it rejects the loader
//! rejects, and files the loader takes it takes. Checked with a real validator (the
//! `jsonschema` crate), the YAML read as the loader reads it (`yaml::to_json`).

use std::path::{Path, PathBuf};
use std::process::Command;

use blocksim_engine::{MemorySource, Simulation};
use serde_json::{json, Value};

const REGENERATE: &str = "bash tools/regenerate.sh";

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn blocksim(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "blocksim {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn schema() -> Value {
    let text = std::fs::read_to_string(root().join("schema/blocksim.schema.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn validator() -> jsonschema::Validator {
    jsonschema::draft7::new(&schema()).expect("the schema compiles")
}

/// The schema's complaints about a YAML text, as `instance path: message`; `None` when the text
/// is not YAML at all.
fn complaints(validator: &jsonschema::Validator, yaml: &str) -> Option<Vec<String>> {
    let instance = blocksim_engine::load::yaml::to_json(yaml).ok()?;
    Some(
        validator
            .iter_errors(&instance)
            .map(|e| format!("{}: {e}", e.instance_path))
            .collect(),
    )
}

fn loads(yaml: &str) -> Result<(), String> {
    Simulation::from_str(yaml, &blocksim::registry())
        .map(|_| ())
        .map_err(|e| e.to_string())
}

fn yaml_files(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    let mut pending = vec![dir.to_path_buf()];
    while let Some(dir) = pending.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                pending.push(path);
            } else if path.extension().is_some_and(|e| e == "yaml") {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

#[test]
fn the_committed_schema_and_block_reference_are_what_the_commands_print() {
    for (file, args) in [
        ("schema/blocksim.schema.json", &["schema"][..]),
        ("docs/blocks.md", &["blocks", "--markdown"][..]),
    ] {
        let committed = std::fs::read_to_string(root().join(file)).unwrap();
        assert!(
            committed == blocksim(args),
            "{file} is not what `blocksim {}` prints now (a block type, a field or its doc changed): run `{REGENERATE}` and commit the result",
            args.join(" ")
        );
    }
}

#[test]
fn the_schema_is_draft_07_by_its_meta_schema() {
    let schema = schema();
    // yaml-language-server reads draft-07 best.
    assert_eq!(schema["$schema"], "http://json-schema.org/draft-07/schema#");
    jsonschema::draft7::meta::validate(&schema).expect("a valid draft-07 schema");
}

#[test]
fn every_shipped_diagram_points_at_the_schema_and_satisfies_it() {
    let validator = validator();
    let diagrams = root().join("diagrams");
    let files = yaml_files(&diagrams);
    // The figures, the controller library and the studies.
    assert!(files.len() >= 20, "found only {} diagrams", files.len());
    for file in files {
        let text = std::fs::read_to_string(&file).unwrap();
        let depth = file.strip_prefix(&diagrams).unwrap().components().count();
        let relative = format!("{}schema/blocksim.schema.json", "../".repeat(depth));
        let modeline = format!("# yaml-language-server: $schema={relative}");
        assert_eq!(
            text.lines().next(),
            Some(modeline.as_str()),
            "{}: the first line is the modeline (a path relative to the file, which works in a clone)",
            file.display()
        );
        assert!(file.parent().unwrap().join(&relative).is_file());
        let found = complaints(&validator, &text).expect("YAML");
        assert!(found.is_empty(), "{}: {found:#?}", file.display());
    }
}

/// Wrong files: each rejected by the schema at the place given, and by the loader.
#[test]
fn wrong_files_are_rejected_where_they_are_wrong() {
    let validator = validator();
    let cases = [
        (
            "unknown block type",
            "blocks:\n  w: {type: stpe}\nrecord: [w]\n",
            "/blocks/w/type",
        ),
        (
            "unknown field of a block",
            "blocks:\n  w: {type: step, tme: 1}\nrecord: [w]\n",
            "/blocks/w",
        ),
        (
            "another type's field",
            "blocks:\n  w: {type: step, gain: 2}\nrecord: [w]\n",
            "/blocks/w",
        ),
        (
            "a string where a list is required",
            "blocks:\n  w: {type: step}\nrecord: w\n",
            "/record",
        ),
        (
            "a number where a list of numbers is required",
            "blocks:\n  g: {type: transfer_fcn, num: 1, den: [1, 1]}\nrecord: [g]\n",
            "/blocks/g/num",
        ),
        (
            "a misspelt simulation option",
            "simulation: {stpo: 5}\nblocks:\n  w: {type: step}\nrecord: [w]\n",
            "/simulation",
        ),
        (
            "an unknown solver",
            "simulation: {solver: rk5, step: 0.1}\nblocks:\n  w: {type: step}\nrecord: [w]\n",
            "/simulation/solver",
        ),
        (
            "inputs that are numbers",
            "blocks:\n  w: {type: step}\n  g: {type: gain, gain: 2, in: [1]}\nrecord: [g]\n",
            "/blocks/g/in",
        ),
        (
            "a block without a type",
            "blocks:\n  w: {time: 1}\nrecord: [w]\n",
            "/blocks/w",
        ),
        (
            "a parameter that is a list",
            "params: {K: [1, 2]}\nblocks:\n  w: {type: step}\nrecord: [w]\n",
            "/params/K",
        ),
        (
            "an unknown key of a plot panel",
            "blocks:\n  w: {type: step}\nrecord: [w]\nplot: {panels: [{signals: [w], colour: red}]}\n",
            "/plot",
        ),
        (
            "a table that is not a list of rows",
            "blocks:\n  w: {type: step}\n  t: {type: lookup_2d, row_breakpoints: [0, 1], column_breakpoints: [0, 1], table: [1, 2], in: [w, w]}\nrecord: [t]\n",
            "/blocks/t/table",
        ),
    ];
    for (what, yaml, at) in cases {
        let found = complaints(&validator, yaml).expect("YAML");
        assert!(
            found.iter().any(|c| c.starts_with(&format!("{at}: "))),
            "{what}: the schema should reject it at {at}, says {found:#?}"
        );
        assert!(loads(yaml).is_err(), "{what}: the loader should reject it");
    }
}

/// Files the loader takes, in the forms a schema easily gets too strict about.
#[test]
fn what_the_loader_accepts_the_schema_accepts() {
    let validator = validator();
    let cases = [
        (
            "numbers as expressions, every form of `in:`",
            "params: {K: 2, T: 'K + 1'}\nsimulation: {stop: 'T * 2', solver: ode45}\nblocks:\n  w: {type: step, time: K}\n  a: {type: gain, gain: K, in: w}\n  b: {type: gain, gain: '-K', in: [a]}\n  c: {type: sum, signs: '+-', in: {in1: a, in2: b}}\nrecord: [c]\n",
        ),
        (
            "empty sections and fields (their defaults)",
            "name:\nparams:\nsimulation:\nblocks:\n  w: {type: step, time: }\nrecord:\nplot:\n",
        ),
        (
            "scalars where texts go (serde_yaml reads them as strings)",
            "name: 5\ndescription: true\nblocks:\n  w: {type: step}\nrecord: [w]\nplot: {title: 2024, panels: [{signals: [w], ylabel: 1, labels: {w: 7}}]}\n",
        ),
        (
            "a 1 x 1 state-space model given as numbers, a table as rows",
            "blocks:\n  w: {type: step}\n  p: {type: state_space, a: -1, b: 1, c: [[1]], in: [w]}\n  t: {type: lookup_2d, row_breakpoints: [0, 1], column_breakpoints: [0, 1], table: [[0, 1], [1, 2]], in: [w, p]}\nrecord: [t]\n",
        ),
        (
            "a transfer function as an expression and as a number",
            "blocks:\n  w: {type: step}\n  g: {type: transfer_fcn, tf: '1/(s + 1)', in: [w]}\n  h: {type: transfer_fcn, tf: 2, in: [g]}\nrecord: [h]\n",
        ),
        (
            "a flag as true/false and as 0/1",
            "blocks:\n  u: {type: constant, value: 10}\n  p: {type: tom1a_model, noise: 0, in: [u, u, u]}\n  q: {type: tom1a_model, noise: false, in: [u, u, u]}\nrecord: [p.temperature, q.temperature]\n",
        ),
    ];
    for (what, yaml) in cases {
        loads(yaml).unwrap_or_else(|e| panic!("{what}: the loader should take it: {e}"));
        let found = complaints(&validator, yaml).expect("YAML");
        assert!(found.is_empty(), "{what}: {found:#?}");
    }
}

#[test]
fn a_subsystem_with_its_ports_satisfies_the_schema() {
    let validator = validator();
    let top = "params: {K: 2}\nblocks:\n  w: {type: step}\n  s: {type: subsystem, file: sub.yaml, params: {G: K}, in: {u: w}}\nrecord: [s]\n";
    let sub = "params: {G: 1}\nblocks:\n  u: {type: inport, port: }\n  g: {type: gain, gain: G, in: [u]}\n  y: {type: outport, port: 1, in: [g]}\n";
    let source = MemorySource::new()
        .with("top.yaml", top)
        .with("sub.yaml", sub);
    Simulation::from_source(source, "top.yaml", &blocksim::registry()).unwrap();
    for text in [top, sub] {
        let found = complaints(&validator, text).expect("YAML");
        assert!(found.is_empty(), "{text}: {found:#?}");
    }
}

/// Every documented default the schema states (`default`) satisfies its own field's schema:
/// an editor inserting it writes a valid file.
#[test]
fn every_stated_default_satisfies_its_field() {
    let schema = schema();
    let validator = validator();
    let mut stated = 0;
    for (id, definition) in schema["definitions"].as_object().unwrap() {
        let Some(block_type) = id.strip_prefix("block_") else {
            continue;
        };
        for (field, field_schema) in definition["properties"].as_object().unwrap() {
            let Some(default) = field_schema.get("default") else {
                continue;
            };
            stated += 1;
            let instance = json!({"blocks": {"b": {"type": block_type, field: default}}});
            assert!(
                validator.is_valid(&instance),
                "{block_type}.{field}: default {default}"
            );
        }
    }
    assert!(stated > 50, "only {stated} defaults stated");
}

/// tests/bad_diagrams holds one failure per file. The schema rejects exactly those whose fault is
/// one of shape (not YAML, a key written twice, an unknown key or type, a value of the wrong
/// kind); every file the loader rejects for a semantic reason (wiring, an algebraic loop, a
/// range, a missing field, NaN) it accepts, so it is not stricter than the loader. A new bad
/// diagram of the first kind goes in this list.
#[test]
fn the_bad_diagrams_the_schema_rejects_are_the_shape_errors() {
    let shape_errors = [
        "block_param_is_a_map.yaml",
        "option_solver_is_number.yaml",
        "option_unknown_solver.yaml",
        "param_is_a_boolean.yaml",
        "param_is_a_list.yaml",
        "subsystem_params_not_a_map.yaml",
        "subsystem_unknown_field.yaml",
        "tf_not_a_string.yaml",
        "tom1a_unknown_field.yaml",
        "unknown_block_field.yaml",
        "unknown_block_type.yaml",
        "unknown_block_type_with_escapes.yaml",
        "unknown_simulation_option.yaml",
        "unknown_top_level_field.yaml",
        "yaml_bad_indent.yaml",
        "yaml_blocks_is_a_list.yaml",
        // A key written twice: not a YAML map (yaml-language-server says so too).
        "yaml_duplicate_block.yaml",
        "yaml_duplicate_field.yaml",
        "yaml_duplicate_param.yaml",
        "yaml_duplicate_section.yaml",
        "yaml_empty_block.yaml",
        "yaml_empty_field_name.yaml",
        "yaml_in_is_numbers.yaml",
        "yaml_invalid_utf8.yaml",
        "yaml_missing_type.yaml",
        "yaml_nested_too_deep.yaml",
        "yaml_not_a_map.yaml",
        "yaml_null_document.yaml",
        "yaml_plot_unknown_field.yaml",
        "yaml_record_is_a_map.yaml",
        "yaml_simulation_is_a_list.yaml",
        "yaml_tab_indent.yaml",
        "yaml_type_is_a_list.yaml",
        "yaml_unclosed_flow_map.yaml",
        "yaml_unclosed_quote.yaml",
    ];
    let validator = validator();
    let dir = root().join("tests/bad_diagrams");
    let mut rejected = Vec::new();
    let mut total = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "yaml") {
            continue;
        }
        total += 1;
        let bytes = std::fs::read(&path).unwrap();
        let verdict = std::str::from_utf8(&bytes)
            .ok()
            .and_then(|text| complaints(&validator, text));
        match verdict {
            Some(found) if found.is_empty() => {}
            _ => rejected.push(path.file_name().unwrap().to_string_lossy().into_owned()),
        }
    }
    rejected.sort();
    assert!(total > 150, "found only {total} bad diagrams");
    assert_eq!(rejected, shape_errors);
}
