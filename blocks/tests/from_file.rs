//! from_file: interpolation and extrapolation of a small data set against values worked out
//! by hand, its breakpoints, and its located errors.

mod common;

use std::path::Path;

use blocksim_blocks::from_file::{DataExtrapolation, DataInterpolation, FromFile};
use blocksim_engine::block::Block;
use common::*;

/// t = 0, 1, 3; y = 0, 2, 1; u = 5, 6, 7 (blocks/tests/fixtures/from_file.csv).
const DATA: &str = "t, y, u\n0, 0, 5\n1, 2, 6\n3, 1, 7\n";

fn data(i: DataInterpolation, e: DataExtrapolation) -> FromFile {
    FromFile::parse(Path::new("d.csv"), DATA, "t", None, i, e).unwrap()
}

fn y_at(b: &mut dyn Block, t: f64) -> Vec<f64> {
    // The segment is the block's mode as of the last time it was handed (take_breakpoint).
    b.take_breakpoint(t);
    let mut y = vec![f64::NAN; b.ports().outputs.len()];
    b.output(t, &[], &[], &mut y);
    y
}

#[test]
fn linear_and_zoh_with_each_extrapolation() {
    use DataExtrapolation::{Hold, Zero};
    use DataInterpolation::Zoh;
    let linear = DataInterpolation::Linear;
    let mut b = data(linear, Hold);
    assert_eq!(b.ports().outputs, vec!["y", "u"]);
    // Inside: y = 2t on [0, 1], 2 - (t - 1)/2 on [1, 3]; u = 5 + t on [0, 1], 6 + (t - 1)/2.
    assert_eq!(y_at(&mut b, 0.5), vec![1.0, 5.5]);
    assert_eq!(y_at(&mut b, 2.0), vec![1.5, 6.5]);
    assert_eq!(y_at(&mut b, 1.0), vec![2.0, 6.0]);
    assert_eq!(y_at(&mut b, -1.0), vec![0.0, 5.0]);
    assert_eq!(y_at(&mut b, 4.0), vec![1.0, 7.0]);
    let mut b = data(linear, Zero);
    assert_eq!(y_at(&mut b, -1.0), vec![0.0, 0.0]);
    assert_eq!(y_at(&mut b, 4.0), vec![0.0, 0.0]);
    let mut b = data(linear, DataExtrapolation::Linear);
    // The end segments' lines: y = 2t before 0, 1 - (t - 3)/2 after 3.
    assert_eq!(y_at(&mut b, -1.0), vec![-2.0, 4.0]);
    assert_eq!(y_at(&mut b, 4.0), vec![0.5, 7.5]);
    let mut b = data(Zoh, Hold);
    assert_eq!(y_at(&mut b, 0.5), vec![0.0, 5.0]);
    assert_eq!(y_at(&mut b, 1.0), vec![2.0, 6.0]);
    assert_eq!(y_at(&mut b, 2.9), vec![2.0, 6.0]);
    assert_eq!(y_at(&mut b, 3.0), vec![1.0, 7.0]);
    // The data times in the run are breakpoints.
    // The data times in the run are breakpoints, asked for one at a time.
    assert_eq!(b.next_breakpoint(0.5), Some(1.0));
    assert_eq!(b.next_breakpoint(1.0), Some(3.0));
    assert_eq!(b.next_breakpoint(3.0), None);
    // The segment is a mode: at the end of the step that ends at t = 1 the value is still
    // the left one until the breakpoint at 1 is taken.
    b.take_breakpoint(0.9);
    let mut y = [0.0; 2];
    b.output(1.0, &[], &[], &mut y);
    assert_eq!(y, [0.0, 5.0]);
}

#[test]
fn through_the_registry_and_selected_columns() {
    let mut b = build(
        "from_file",
        &[
            ("file", s("tests/fixtures/from_file.csv")),
            ("columns", s("u")),
            ("interpolation", s("zoh")),
        ],
    )
    .unwrap();
    assert_eq!(b.ports().outputs, vec!["u"]);
    assert_eq!(y_at(&mut *b, 2.0), vec![6.0]);
}

#[test]
fn located_errors() {
    let parse = |text: &str, columns: Option<&str>| {
        FromFile::parse(
            Path::new("d.csv"),
            text,
            "t",
            columns,
            DataInterpolation::Linear,
            DataExtrapolation::Hold,
        )
        .unwrap_err()
    };
    let e = parse("t, y\n0, 1\n2, 3\n\n2, 4\n", None);
    assert_eq!(e.param.as_deref(), Some("file"));
    assert_eq!(
        e.message,
        "d.csv:5: time 2 is not after the previous time 2 (line 3): the time column `t` must be strictly increasing"
    );
    let e = parse("t, y\n0, x\n", None);
    assert_eq!(e.message, "d.csv:2: column `y`: `x` is not a finite number");
    let e = parse("t, y\n0, 1, 2\n", None);
    assert_eq!(e.message, "d.csv:2: 3 fields, the header has 2");
    let e = parse("t, y\n0, 1\n", Some("z"));
    assert_eq!(e.message, "d.csv:1: no column `z`; the columns are t, y");
    let e = parse("time, y\n0, 1\n", None);
    assert_eq!(e.message, "d.csv:1: no column `t`; the columns are time, y");
    let e = parse("t, y\n", None);
    assert_eq!(e.message, "d.csv: no data rows after the header");
    let e = build_err("from_file", &[("file", s("tests/fixtures/missing.csv"))]);
    assert!(
        e.message
            .starts_with("cannot read tests/fixtures/missing.csv"),
        "{}",
        e.message
    );
    let e = build_err(
        "from_file",
        &[
            ("file", s("tests/fixtures/from_file.csv")),
            ("interpolation", s("cubic")),
        ],
    );
    assert_eq!(e.param.as_deref(), Some("interpolation"));
}
