//! `blocksim freq` and `blocksim linearize` from the command line: the CSV and JSON formats,
//! the loop report, and the errors (non-zero exit, a near match, no half-written file).

use std::path::PathBuf;
use std::process::Command;

mod scratch;
use scratch::Scratch;

fn fixture(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/linear")
        .join(name)
        .display()
        .to_string()
}

fn blocksim(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn freq_writes_the_documented_csv() {
    let f = fixture("tf_delay.yaml");
    let (ok, out, err) = blocksim(&[
        "freq", &f, "--from", "w", "--to", "y,g", "--omega", "0.5,2", "--set", "D=0.25",
    ]);
    assert!(ok, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(
        lines[0],
        "omega,y_re,y_im,y_mag_db,y_phase_deg,g_re,g_im,g_mag_db,g_phase_deg"
    );
    assert_eq!(lines.len(), 3);
    let row: Vec<f64> = lines[2].split(',').map(|v| v.parse().unwrap()).collect();
    // K = 2, T = 0.5, D = 0.25 at w = 2: phase -atan(1) - 0.5 rad.
    assert_eq!(row[0], 2.0);
    let phase = -(45.0f64) - 0.5f64.to_degrees();
    assert!((row[4] - phase).abs() < 1e-10, "{}", row[4]);
    assert!((row[3] - 20.0 * (2.0 / 2f64.sqrt()).log10()).abs() < 1e-10);
}

#[test]
fn freq_loop_reports_margins_as_json() {
    let f = fixture("loop_delay.yaml");
    let dir = Scratch::new("linear-cli");
    let csv = dir.join("loop.csv");
    let svg = dir.join("bode.svg");
    let (ok, out, err) = blocksim(&[
        "freq",
        &f,
        "--loop",
        "u",
        "--omega-range",
        "1e-3:1e2:200",
        "--json",
        "--set",
        "Kp=0.8",
        "--out",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    for key in [
        "\"phase_margin\": {\"omega\"",
        "\"gain_margin\": {\"omega\"",
        "\"ms\": {\"value\"",
        "\"mt\": {\"value\"",
        "\"at_grid_end\": false",
    ] {
        assert!(out.contains(key), "{key} in {out}");
    }
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(
        text.starts_with("omega,L_re,L_im,L_mag_db,L_phase_deg,S_re,"),
        "{}",
        &text[..80]
    );
    assert_eq!(text.lines().count(), 201);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    let (ok, out, _) = blocksim(&["freq", &f, "--loop", "u", "--omega-range", "1e-3:1e2:200"]);
    assert!(ok);
    assert!(
        out.contains("phase margin:") && out.contains("M_s = max |1/(1+L)|"),
        "{out}"
    );
}

#[test]
fn freq_errors_name_the_problem() {
    let f = fixture("loop_delay.yaml");
    let dir = Scratch::new("linear-cli-err");
    let csv = dir.join("never.csv");
    let (ok, _, err) = blocksim(&[
        "freq",
        &f,
        "--from",
        "d_j",
        "--to",
        "y",
        "--omega",
        "1",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        err.contains("input point `d_j`: no such signal (did you mean 'd_i'?)"),
        "{err}"
    );
    assert!(!csv.exists());
    let (ok, _, err) = blocksim(&["freq", &f, "--from", "r", "--to", "yy", "--omega", "1"]);
    assert!(
        !ok && err.contains("output `yy`") && err.contains("'y'"),
        "{err}"
    );
    let (ok, _, err) = blocksim(&[
        "freq",
        &f,
        "--from",
        "r",
        "--to",
        "y",
        "--omega-range",
        "1:0.1:10",
    ]);
    assert!(!ok && err.contains("--omega-range"), "{err}");
    let (ok, _, err) = blocksim(&[
        "freq",
        &fixture("no_model.yaml"),
        "--from",
        "w",
        "--to",
        "sum",
        "--omega",
        "1",
    ]);
    assert!(
        !ok && err.contains("block `h` (variable_transport_delay) has no linear model"),
        "{err}"
    );
}

#[test]
fn linearize_writes_the_internal_delay_model() {
    let f = fixture("loop_delay.yaml");
    let (ok, out, err) = blocksim(&["linearize", &f, "--inputs", "r", "--outputs", "y"]);
    assert!(ok, "{err}");
    for key in [
        "\"format\": \"blocksim-linearization\"",
        "\"inputs\": [\"r\"]",
        "\"outputs\": [\"y\"]",
        "\"delays\": [{\"block\": \"dly\", \"delay\": 0.7",
        "\"pade\": null",
    ] {
        assert!(out.contains(key), "{key} in {out}");
    }
    let (ok, out, err) = blocksim(&["linearize", &f, "--pade", "3"]);
    assert!(ok, "{err}");
    assert!(
        out.contains("\"pade\": {\"order\": 3}") && out.contains("\"delays\": []"),
        "{out}"
    );
    // At a later operating point, by simulation.
    let (ok, out, err) = blocksim(&[
        "linearize",
        &fixture("saturation.yaml"),
        "--at",
        "0.5",
        "--set",
        "c=3",
        "--inputs",
        "c",
        "--outputs",
        "y",
    ]);
    assert!(ok, "{err}");
    assert!(
        out.contains("\"t\": 0.5") && out.contains("\"mode\": \"at upper limit\""),
        "{out}"
    );
    assert!(err.contains("linearized in mode `at upper limit`"), "{err}");
}

/// Issue "Linear analysis", done when: `linearize`, `freq` and `freq --loop` work on every
/// diagram shipped in diagrams/ and diagrams/study/ (the rig diagrams through the model of
/// their hardware block), each at its initial operating point. The input and output names come
/// from the JSON `linearize` writes; the loop is opened at the plant output (`plant.y`, `y`, or
/// the first `*.y`: Fig. 1's `plant_tf.y`).
#[test]
fn every_shipped_diagram_linearizes_and_has_a_frequency_response_and_loop_measures() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<PathBuf> = ["diagrams", "diagrams/study"]
        .iter()
        .flat_map(|d| std::fs::read_dir(root.join(d)).unwrap())
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .collect();
    files.sort();
    assert!(files.len() >= 11, "shipped diagrams: {files:?}");
    let dir = Scratch::new("linear-every");
    for file in &files {
        let f = file.display().to_string();
        let json = dir.join("model.json");
        let (ok, _, err) = blocksim(&["linearize", &f, "--out", json.to_str().unwrap()]);
        assert!(ok, "linearize {f}: {err}");
        let model: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        let names = |key: &str| -> Vec<String> {
            model[key]
                .as_array()
                .unwrap_or_else(|| panic!("{f}: no `{key}`"))
                .iter()
                .map(|v| {
                    v.as_str()
                        .or_else(|| v["name"].as_str())
                        .unwrap()
                        .to_string()
                })
                .collect()
        };
        let (inputs, outputs) = (names("inputs"), names("outputs"));
        assert!(
            !inputs.is_empty() && !outputs.is_empty(),
            "{f}: {inputs:?} -> {outputs:?}"
        );
        let plant = outputs
            .iter()
            .find(|o| *o == "plant.y" || *o == "y")
            .or_else(|| outputs.iter().find(|o| o.ends_with(".y")))
            .unwrap_or_else(|| panic!("{f}: no plant output among {outputs:?}"));
        let (ok, csv, err) = blocksim(&[
            "freq", &f, "--from", &inputs[0], "--to", plant, "--omega", "0.1,1",
        ]);
        assert!(ok, "freq {f}: {err}");
        assert_eq!(csv.lines().count(), 3, "{f}: {csv}");
        let (ok, report, err) =
            blocksim(&["freq", &f, "--loop", plant, "--omega-range", "1e-3:1e2:400"]);
        assert!(ok, "freq --loop {f}: {err}");
        assert!(
            report.contains("phase margin:") && report.contains("M_s = "),
            "{f}: {report}"
        );
    }
}

/// The tick labels the Bode overlay writes on the phase axis (`class="tick"`; plotters' own
/// labels have no class).
fn overlay_tick_labels(svg: &str) -> Vec<f64> {
    svg.split("<text")
        .skip(1)
        .filter(|t| t.starts_with(" class=\"tick\""))
        .map(|t| {
            let body = &t[t.find('>').unwrap() + 1..t.find("</text>").unwrap()];
            body.parse::<f64>().unwrap()
        })
        .collect()
}

/// `L = Kp e^(-sD)/(s (1 + T s))` (tests/fixtures/linear/loop_delay.yaml, Kp = 0.4, T = 0.5,
/// D = 0.7): the gain crossover solves `Kp = ω sqrt(1 + (ωT)^2)`, the phase margin is
/// `90° - atan(ω T) - ω D` there. The Bode plot's phase ticks are multiples of 45°, and its
/// legend states that margin; the Nyquist plot has equal scales (the unit circle is round).
#[test]
fn bode_marks_the_margins_on_45_degree_ticks_and_nyquist_is_drawn_to_scale() {
    let f = fixture("loop_delay.yaml");
    let dir = Scratch::new("linear-bode");
    let bode = dir.join("bode.svg");
    let nyquist = dir.join("nyquist.svg");
    let (ok, _, err) = blocksim(&[
        "freq",
        &f,
        "--loop",
        "u",
        "--omega-range",
        "1e-2:1e1:400",
        "--plot",
        bode.to_str().unwrap(),
        "--nyquist",
        nyquist.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let (kp, t, d) = (0.4f64, 0.5f64, 0.7f64);
    let (mut lo, mut hi) = (1e-3f64, 10.0f64);
    for _ in 0..200 {
        let w = 0.5 * (lo + hi);
        if w * (1.0 + (w * t).powi(2)).sqrt() < kp {
            lo = w
        } else {
            hi = w
        }
    }
    let wc = 0.5 * (lo + hi);
    let pm = 90.0 - (wc * t).atan().to_degrees() - (wc * d).to_degrees();
    let svg = std::fs::read_to_string(&bode).unwrap();
    let wanted = format!("PM {pm:.1}° at {wc:.3} rad/s");
    assert!(svg.contains(&wanted), "no `{wanted}` in the Bode legend");
    let ticks = overlay_tick_labels(&svg);
    assert!(ticks.len() >= 3, "{ticks:?}");
    assert!(ticks.iter().all(|v| v % 45.0 == 0.0), "{ticks:?}");

    let svg = std::fs::read_to_string(&nyquist).unwrap();
    let circle = svg
        .split("<polyline")
        .find(|p| p.contains("<title>|L| = 1</title>"))
        .expect("the unit circle");
    let points: Vec<(f64, f64)> = circle[circle.find("points=\"").unwrap() + 8..]
        .split('"')
        .next()
        .unwrap()
        .split(' ')
        .map(|xy| {
            let (x, y) = xy.split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect();
    let span = |f: fn(&(f64, f64)) -> f64| {
        let v: Vec<f64> = points.iter().map(f).collect();
        v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
    };
    let (wx, wy) = (span(|p| p.0), span(|p| p.1));
    assert!((wx - wy).abs() < 0.02 * wx, "unit circle {wx} x {wy} px");
    assert!(svg.contains("<title>L</title>"));
}

/// `K e^(-sD)/(1 + T s)` with D = 0.3 (tests/fixtures/linear/tf_delay.yaml): on the grid
/// 1, 2, 3, 4, 40 rad/s its phase turns by less than 20° per step up to 4, then by more than
/// 36·0.3 rad = 619° from 4 to 40, which unwrapping cannot follow: a warning names ω = 4. A grid
/// fine enough gets none, and its CSV phase at ω = 10 is the exact unwrapped `-atan(ωT) - ωD`.
#[test]
fn a_grid_too_coarse_to_unwrap_the_phase_is_warned_about() {
    let f = fixture("tf_delay.yaml");
    let (ok, _, err) = blocksim(&[
        "freq",
        &f,
        "--from",
        "w",
        "--to",
        "y",
        "--omega",
        "1,2,3,4,40",
    ]);
    assert!(ok, "{err}");
    assert!(
        err.contains("warning: the phase of `y` is unreliable from ω = 4 rad/s on"),
        "{err}"
    );
    let (ok, out, err) = blocksim(&[
        "freq",
        &f,
        "--from",
        "w",
        "--to",
        "y",
        "--omega-range",
        "0.1:10:200",
    ]);
    assert!(ok, "{err}");
    assert!(!err.contains("warning"), "{err}");
    let last: Vec<f64> = out
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(last[0], 10.0);
    let exact = -(10.0f64 * 0.5).atan().to_degrees() - (10.0f64 * 0.3).to_degrees();
    assert!(
        (last[4] - exact).abs() < 1e-9,
        "{} against {exact}",
        last[4]
    );
}

#[test]
fn freq_plot_refuses_an_unknown_format_before_computing() {
    let f = fixture("tf_delay.yaml");
    let dir = Scratch::new("linear-fmt");
    let bad = dir.join("bode.gif");
    let png = dir.join("bode.png");
    let (ok, _, err) = blocksim(&[
        "freq",
        &f,
        "--from",
        "w",
        "--to",
        "y",
        "--omega-range",
        "0.1:10:50",
        "--plot",
        bad.to_str().unwrap(),
    ]);
    assert!(
        !ok && err.contains("--plot") && err.contains(".svg, .png or .pdf"),
        "{err}"
    );
    assert!(!bad.exists());
    let (ok, _, err) = blocksim(&[
        "freq",
        &f,
        "--from",
        "w",
        "--to",
        "y",
        "--omega-range",
        "0.1:10:50",
        "--nyquist",
        png.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert_eq!(&std::fs::read(&png).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
}

/// `--step`: the step response of the linear model, delays exact. For `K e^(-sD)/(1 + T s)`
/// (tests/fixtures/linear/tf_delay.yaml, K = 2, T = 0.5, D = 0.3) it is 0 before D and
/// `K (1 - e^(-(t - D)/T))` after, over the diagram's 5 s; the figure formats work as for
/// --plot.
#[test]
fn step_response_of_the_linear_model_has_the_exact_delay() {
    let f = fixture("tf_delay.yaml");
    let dir = Scratch::new("linear-step");
    let csv = dir.join("step.csv");
    let (ok, _, err) = blocksim(&[
        "freq",
        &f,
        "--from",
        "w",
        "--to",
        "y",
        "--omega",
        "1",
        "--step",
        csv.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,y"));
    let rows: Vec<(f64, f64)> = lines
        .map(|l| {
            let (t, y) = l.split_once(',').unwrap();
            (t.parse().unwrap(), y.parse().unwrap())
        })
        .collect();
    assert_eq!(rows.last().unwrap().0, 5.0);
    assert!(rows.len() > 500);
    let (k, t_lag, d) = (2.0f64, 0.5f64, 0.3f64);
    for &(t, y) in &rows {
        let exact = if t < d {
            0.0
        } else {
            k * (1.0 - (-(t - d) / t_lag).exp())
        };
        assert!((y - exact).abs() < 1e-6, "t = {t}: {y} against {exact}");
    }
    let png = dir.join("step.png");
    let (ok, _, err) = blocksim(&[
        "freq",
        &f,
        "--from",
        "w",
        "--to",
        "y",
        "--omega",
        "1",
        "--step",
        png.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert_eq!(&std::fs::read(&png).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
    let bad = dir.join("step.txt");
    let (ok, _, err) = blocksim(&[
        "freq",
        &f,
        "--from",
        "w",
        "--to",
        "y",
        "--omega",
        "1",
        "--step",
        bad.to_str().unwrap(),
    ]);
    assert!(
        !ok && err.contains("--step") && err.contains(".csv"),
        "{err}"
    );
    assert!(!bad.exists());
}
