//! The command line as a Unix tool: a reader that closes the pipe early (`| head`) ends
//! `run` and `freq` quietly with status 0; `blocksim --help` is one line per command with a
//! pointer to the README.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

mod scratch;
use scratch::Scratch;

/// A fresh directory for one test, removed when it ends.
fn scratch(test: &str) -> Scratch {
    Scratch::new(&format!("cli-manners-{test}"))
}

/// Start blocksim with stdout on a pipe, read one line, close the pipe, and return the exit
/// code, the line and stderr. The output is far larger than a pipe buffer (64 KiB), so the
/// process is still writing when the pipe closes.
fn first_line_then_close(args: &[&str]) -> (Option<i32>, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    {
        let mut reader = BufReader::new(child.stdout.take().unwrap());
        reader.read_line(&mut line).unwrap();
    } // the read end is dropped here: the pipe is closed
    let out = child.wait_with_output().unwrap();
    (
        out.status.code(),
        line,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn run_into_a_closed_pipe_exits_quietly_with_zero() {
    let dir = scratch("run");
    let file = dir.join("long.yaml");
    // 5e5 rows of about 40 bytes: 20 MB, if it were all written (within the default row budget).
    std::fs::write(
        &file,
        "name: long\nsimulation: {stop: 500, output_step: 0.001}\nblocks:\n  w: {type: sine, amplitude: 1, frequency: 1}\n  y: {type: integrator, in: [w]}\nrecord: [w, y]\n",
    )
    .unwrap();
    let (code, line, err) = first_line_then_close(&["run", file.to_str().unwrap()]);
    assert_eq!(line, "t,w,y\n");
    assert_eq!(code, Some(0), "stderr: {err}");
    assert_eq!(err, "", "nothing on stderr");
}

#[test]
fn freq_into_a_closed_pipe_exits_quietly_with_zero() {
    let fixture = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/linear/tf_delay.yaml"
    );
    // 20000 rows of about 90 bytes.
    let (code, line, err) = first_line_then_close(&[
        "freq",
        fixture,
        "--from",
        "w",
        "--to",
        "y",
        "--omega-range",
        "1e-2:1e1:20000",
    ]);
    assert_eq!(line, "omega,y_re,y_im,y_mag_db,y_phase_deg\n");
    assert_eq!(code, Some(0), "stderr: {err}");
    assert_eq!(err, "", "nothing on stderr");
}

/// `blocksim --help`: every command on one line (clap's two-column list, no wrapped second
/// line), and where to read on.
#[test]
fn help_is_one_line_per_command_and_points_at_the_readme() {
    let out = Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .arg("--help")
        .output()
        .unwrap();
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout);
    let commands: Vec<&str> = help
        .lines()
        .skip_while(|l| *l != "Commands:")
        .skip(1)
        .take_while(|l| !l.is_empty())
        .collect();
    let names: Vec<&str> = commands
        .iter()
        .map(|l| l.split_whitespace().next().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "run",
            "check",
            "blocks",
            "schema",
            "rig",
            "graph",
            "gallery",
            "freq",
            "linearize",
            "sweep",
            "merge",
            "study",
            "view",
            "help"
        ],
        "{help}"
    );
    for l in &commands {
        assert!(l.len() <= 100, "a long line: {l}");
        assert!(l.split_whitespace().count() > 1, "no description: {l}");
    }
    assert!(help.contains("README.md"), "{help}");
}
