//! `blocksim sweep` / `merge` failure behaviour: a failed run is reported in its row, bad
//! `--grid` syntax and inconsistent shard tables are clear errors.

use std::process::{Command, Output};

mod scratch;
use scratch::Scratch;

fn blocksim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn a_failed_run_is_reported_in_its_row() {
    let dir = Scratch::new("sweep-err");
    let out = dir.join("failed.csv");
    let o = blocksim(&[
        "sweep",
        "diagrams/study/pid_2dof_noise.yaml",
        "--set",
        "stop=5",
        "--grid",
        "noise_Ts=0.1,-1,0.2",
        "--metric",
        "iae(w,plant.y)",
        "--metric",
        "settling(plant.y,w)",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("3 of 3 runs reported an error"),
        "{}",
        stderr(&o)
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4, "{text}");
    // The run with a valid diagram: IAE present; settling within 5 s fails: its cell is empty and
    // the reason is in `error`.
    assert!(
        lines[1].starts_with("0.1,") && !lines[1].starts_with("0.1,,"),
        "{}",
        lines[1]
    );
    // The invalid value: no numbers, the compile error in the row.
    assert!(lines[2].starts_with("-1,,,"), "{}", lines[2]);
    assert!(lines[2].contains("sample_time"), "{}", lines[2]);
    assert!(lines[3].starts_with("0.2,"), "{}", lines[3]);
}

#[test]
fn bad_grid_syntax_is_a_clear_error() {
    let dir = Scratch::new("sweep-err");
    let out = dir.join("never.csv");
    let o = out.to_str().unwrap();
    let file = "diagrams/study/pid_2dof_noise.yaml";
    for (grid, expect) in [
        ("a", "no `=`"),
        ("a=0:0:1", "STEP must be > 0"),
        ("a=1:0.1:0", "is above HI"),
        ("a=0:x:1", "STEP `x` is not a finite number"),
        ("a=0:1", "three parts"),
        ("a=1,,2", "value 2 is empty"),
        ("nosuch=1,2", "not a parameter of"),
    ] {
        let r = blocksim(&[
            "sweep",
            file,
            "--grid",
            grid,
            "--metric",
            "iae(w,plant.y)",
            "--out",
            o,
        ]);
        assert!(!r.status.success(), "{grid}");
        let e = stderr(&r);
        assert!(
            e.contains(expect) && e.starts_with("error: "),
            "{grid}: {e}"
        );
    }
    let r = blocksim(&[
        "sweep", file, "--grid", "a=0,1", "--metric", "iea(w,y)", "--out", o,
    ]);
    assert!(
        stderr(&r).contains("unknown metric `iea`"),
        "{}",
        stderr(&r)
    );
    let r = blocksim(&[
        "sweep", file, "--grid", "a=0,1", "--metric", "iae(w,y)", "--shard", "4/3", "--out", o,
    ]);
    assert!(stderr(&r).contains("--shard 4/3"), "{}", stderr(&r));
    assert!(!out.exists());
}

#[test]
fn merge_rejects_missing_duplicate_and_mismatched_shards() {
    let dir = Scratch::new("sweep-err");
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let a = write("a.csv", "run,runs,k,max(y),error\n0,3,1,2.0,\n1,3,2,4.0,\n");
    let b = write("b.csv", "run,runs,k,max(y),error\n2,3,3,6.0,\n");
    let dup = write(
        "dup.csv",
        "run,runs,k,max(y),error\n1,3,2,4.0,\n2,3,3,6.0,\n",
    );
    let other = write("other.csv", "run,runs,k,min(y),error\n2,3,3,6.0,\n");
    let plain = write("plain.csv", "k,max(y),error\n1,2.0,\n");
    let out = dir.join("merged.csv");
    let o = out.to_str().unwrap();
    let r = blocksim(&["merge", &b, &a, "--out", o]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        "k,max(y),error\n1,2.0,\n2,4.0,\n3,6.0,\n"
    );
    for (files, expect) in [
        (vec![&a], "1 of 3 runs missing (2)"),
        (vec![&a, &dup], "run 1 appears twice"),
        (vec![&a, &other], "header differs"),
        (vec![&plain], "not a shard table"),
    ] {
        let mut args = vec!["merge"];
        args.extend(files.iter().map(|s| s.as_str()));
        args.extend(["--out", o]);
        let r = blocksim(&args);
        assert!(!r.status.success());
        assert!(stderr(&r).contains(expect), "{expect}: {}", stderr(&r));
    }
}

#[test]
fn a_metric_on_an_unrecorded_signal_is_an_error_before_any_run() {
    let dir = Scratch::new("sweep-err");
    let out = dir.join("unrecorded.csv");
    let o = blocksim(&[
        "sweep",
        "diagrams/study/pid_2dof_noise.yaml",
        "--grid",
        "a=-0.1,0.1",
        "--metric",
        "iae(w,plant.y)",
        "--metric",
        "tv2(plant.yy)",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = stderr(&o);
    // The metric, the signal, the file, what is recorded (the file's `record:` list) and the
    // near match.
    assert!(err.contains("--metric tv2(plant.yy)"), "{err}");
    assert!(err.contains("`plant.yy` is not recorded"), "{err}");
    assert!(err.contains("diagrams/study/pid_2dof_noise.yaml"), "{err}");
    assert!(err.contains("recorded: w, plant.y, y_meas, CQ"), "{err}");
    assert!(err.contains("did you mean 'plant.y'"), "{err}");
    assert!(!out.exists(), "nothing written");
}

/// Every run of this sweep fails outright: `noise_Ts` must be > 0 (a compile error in each).
#[test]
fn a_sweep_whose_every_run_fails_exits_non_zero_with_its_table() {
    let dir = Scratch::new("sweep-err");
    let out = dir.join("all_failed.csv");
    let o = blocksim(&[
        "sweep",
        "diagrams/study/pid_2dof_noise.yaml",
        "--grid",
        "noise_Ts=-1,-2",
        "--metric",
        "iae(w,plant.y)",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("every one of the 2 runs failed"), "{err}");
    assert!(err.contains("sample_time"), "the first run's reason: {err}");
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3, "{text}");
    assert!(
        lines[1].starts_with("-1,,") && lines[2].starts_with("-2,,"),
        "{text}"
    );
}

/// Every metric the parser knows (engine's `METRIC_NAMES`) is described in `sweep --help` and
/// in docs/sweeps.md, so a new metric cannot go undocumented.
#[test]
fn sweep_help_and_docs_list_the_whole_metric_language() {
    let o = blocksim(&["sweep", "--help"]);
    assert!(o.status.success());
    let help = String::from_utf8_lossy(&o.stdout);
    let docs =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/sweeps.md")).unwrap();
    for m in blocksim::metrics::METRIC_NAMES {
        let call = &m[..m.find('(').unwrap() + 1];
        assert!(
            help.contains(call),
            "`{call}` missing from sweep --help:\n{help}"
        );
        assert!(
            docs.contains(&format!("`{call}")),
            "`{call}` missing from docs/sweeps.md"
        );
    }
    assert!(help.contains("EXPR@t0:t1") && docs.contains("EXPR@t0:t1"));
}
