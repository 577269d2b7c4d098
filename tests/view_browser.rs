//! `blocksim view` and `run --view` in a real browser: headless Chromium from the distribution,
//! driven over the DevTools protocol (tests/view_support). Without chromium the tests skip
//! with a loud message, except in CI (`CI=true`), where .ci/run installs it and its absence is
//! a failure.
//!
//! `BLOCKSIM_VIEW_SCREENSHOTS=1` writes docs/view-fig03.png and docs/view-live.png from these
//! browsers (so ordinary runs do not rewrite tracked files); `BLOCKSIM_VIEW_BENCH=1` also
//! measures the slider-to-plot latency of the 400 s Fig. 10 rig file (BENCHMARKS.md).

mod rig_support;
mod view_support;

use std::path::{Path, PathBuf};
use std::time::Duration;

use serde_json::Value;
use view_support::{
    chromium_or_skip, Blocksim, Browser, Scratch, CURVE_PIXELS, NEXT_FRAME, RED_PIXELS,
};

const LONG: Duration = Duration::from_secs(30);

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A copy of a diagram and the library it includes, to edit.
fn copy_diagram(dir: &Path, name: &str) -> PathBuf {
    let lib = dir.join("lib");
    std::fs::create_dir_all(&lib).unwrap();
    for entry in std::fs::read_dir(repo().join("diagrams/lib")).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), lib.join(entry.file_name())).unwrap();
    }
    let file = dir.join(name);
    std::fs::copy(repo().join("diagrams").join(name), &file).unwrap();
    file
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap_or(f64::NAN))
        .collect()
}

/// A column of `blocksim run` CSV text by its header name.
fn csv_column(csv: &str, name: &str) -> Vec<f64> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    lines
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .collect()
}

fn screenshot(browser: &mut Browser, name: &str) {
    if std::env::var_os("BLOCKSIM_VIEW_SCREENSHOTS").is_some() {
        let png = browser.screenshot();
        let path = repo().join("docs").join(name);
        std::fs::write(&path, png).unwrap();
        eprintln!("wrote {}", path.display());
    }
}

/// The center of an element, for the mouse.
fn center(browser: &mut Browser, selector: &str) -> (f64, f64, f64) {
    let r = browser.eval(&format!(
        "(() => {{ const r = document.querySelector('{selector}').getBoundingClientRect(); return [r.left, r.right, r.top + r.height / 2]; }})()"
    ));
    let r = numbers(&r);
    (r[0], r[1], r[2])
}

/// `n` slider moves of `param`, one at a time (each waits for its redraw); the page's own
/// measurements, in ms, from the input event to the end of the redraw of every plot.
fn slider_latencies(browser: &mut Browser, param: &str, n: usize) -> Vec<f64> {
    let before = browser
        .eval("blocksimView.latencies.length")
        .as_u64()
        .unwrap() as usize;
    for k in 0..n {
        // Alternate between two points of the slider's span, so every move changes the value.
        let fraction = if k % 2 == 0 { 0.45 } else { 0.55 };
        browser.eval(&format!(
            "(() => {{ const s = document.querySelector('[data-param=\"{param}\"] input[type=range]'); \
               s.value = +s.min + (s.max - s.min) * {fraction}; s.dispatchEvent(new Event('input')); }})()"
        ));
        browser.wait_for(
            &format!("blocksimView.latencies.length >= {}", before + k + 1),
            LONG,
            "the redraw after a slider move",
        );
    }
    let all = numbers(&browser.eval("blocksimView.latencies"));
    all[before..].to_vec()
}

fn summary(mut ms: Vec<f64>) -> String {
    ms.sort_by(f64::total_cmp);
    let at = |q: f64| ms[((ms.len() - 1) as f64 * q).round() as usize];
    format!(
        "{} moves: median {:.1} ms, p90 {:.1} ms, max {:.1} ms",
        ms.len(),
        at(0.5),
        at(0.9),
        at(1.0)
    )
}

#[test]
fn view_page_draws_follows_sliders_saves_and_recovers_from_a_broken_file() {
    let Some(chromium) =
        chromium_or_skip("view_page_draws_follows_sliders_saves_and_recovers_from_a_broken_file")
    else {
        return;
    };
    let dir = Scratch::new("view-fig03");
    let file = copy_diagram(&dir, "fig03_rm_dtc_dipdt.yaml");
    let file_arg = file.to_str().unwrap();
    let mut view = Blocksim::spawn(&["view", file_arg, "--loop", "plant.y"], &dir);
    let url = view.url();
    assert!(
        url.starts_with("http://127.0.0.1:") && url.contains("/?token="),
        "{url}"
    );
    let mut browser = Browser::start(&chromium, 1400, 1900);

    // Without the token the page is refused (another page in the browser cannot drive it).
    let no_token = url.split('?').next().unwrap().to_string();
    browser.navigate(&no_token);
    browser.wait_for(
        "document.body && document.body.innerText.includes('open the URL the command printed')",
        LONG,
        "the refusal of a request without the token",
    );

    // 1. The page loads and draws: the plant output (red in the first panel) is on the canvas.
    browser.navigate(&url);
    browser.wait_for(
        "window.blocksimView && blocksimView.results >= 1",
        LONG,
        "the first run",
    );
    let red = browser.eval(RED_PIXELS).as_u64().unwrap();
    assert!(
        red > 300,
        "the first panel shows {red} red pixels: the plant output is not drawn"
    );
    let kp_file = browser.eval("blocksimView.params.Kp").as_f64().unwrap();
    assert!(
        (kp_file - 0.0791 / 0.16).abs() < 1e-12,
        "the Kp slider starts at the file's value 0.0791/(Km Tm^2) = 0.494375, not {kp_file}"
    );
    let loop_text = browser.eval("document.getElementById('loop').textContent");
    assert!(
        loop_text.as_str().unwrap().contains("phase margin 23.27"),
        "the loop measures of `freq --loop plant.y` (phase margin 23.27 degrees): {loop_text}"
    );
    let y_file = numbers(&browser.eval("blocksimView.series['plant.y']"));

    // 2. Dragging the Kp slider changes the curve, to the run `blocksim run --set Kp=...` gives.
    browser.eval("document.getElementById('keep').click()");
    let (left, right, y) = center(&mut browser, "[data-param=\"Kp\"] input[type=range]");
    let results = browser.eval("blocksimView.results").as_u64().unwrap();
    browser.drag((left + right) / 2.0, left + 0.8 * (right - left), y, 8);
    browser.wait_for(
        &format!("blocksimView.results > {results} && blocksimView.params.Kp > 0.6"),
        LONG,
        "a run with the dragged Kp",
    );
    // The last request's result (the drag is over when the page has drawn its final value).
    browser.wait_for(
        "(() => { const s = document.querySelector('[data-param=\"Kp\"] input[type=range]'); return Math.abs(+s.value - blocksimView.params.Kp) < 1e-12; })()",
        LONG,
        "the run of the slider's final value",
    );
    let kp = browser.eval("blocksimView.params.Kp").as_f64().unwrap();
    let y_dragged = numbers(&browser.eval("blocksimView.series['plant.y']"));
    let change = y_file
        .iter()
        .zip(&y_dragged)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(change > 1e-2, "Kp {kp}: plant.y moved by at most {change}");
    let csv = std::process::Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .args(["run", file_arg, "--set", &format!("Kp={kp:?}")])
        .output()
        .unwrap();
    assert!(
        csv.status.success(),
        "{}",
        String::from_utf8_lossy(&csv.stderr)
    );
    let y_cli = csv_column(&String::from_utf8(csv.stdout).unwrap(), "plant.y");
    assert_eq!(
        y_cli.len(),
        y_dragged.len(),
        "rows of the page and of `run`"
    );
    let off = y_cli
        .iter()
        .zip(&y_dragged)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        off < 1e-12,
        "the page's plant.y differs from `run --set Kp={kp:?}` by {off}"
    );
    let ghost = browser.eval("document.querySelectorAll('.u-legend .u-series').length");
    assert!(
        ghost.as_u64().unwrap() >= 2 * 3 + 3,
        "the kept run adds a ghost of each signal to the legends: {ghost} legend entries"
    );
    screenshot(&mut browser, "view-fig03.png");

    // Slider to plot, end to end, measured by the page (BENCHMARKS.md; no assertion on time).
    let latencies = slider_latencies(&mut browser, "Kp", 30);
    eprintln!("fig03 slider to plot: {}", summary(latencies));

    // 3. Saving the file with a new parameter value updates the page.
    let original = std::fs::read_to_string(&file).unwrap();
    let w_line = original.lines().position(|l| l == "  W: 1").unwrap() + 1;
    std::fs::write(&file, original.replace("\n  W: 1\n", "\n  W: 2\n")).unwrap();
    browser.wait_for(
        "blocksimView.params.W === 2",
        LONG,
        "the page after saving W: 2",
    );
    let y_w2 = numbers(&browser.eval("blocksimView.series['plant.y']"));
    let end = *y_w2.last().unwrap();
    assert!(
        (end - 2.0).abs() < 0.02,
        "with W: 2 the output settles at 2, ends at {end}"
    );
    assert_eq!(
        browser.eval("blocksimView.params.Kp").as_f64(),
        Some(kp_file),
        "a save starts again from the file's values"
    );

    // 4. A broken file shows its error with file and line, keeps the plots; fixing it recovers.
    let results = browser.eval("blocksimView.results").as_u64().unwrap();
    std::fs::write(&file, original.replace("\n  W: 1\n", "\n  W: 2*\n")).unwrap();
    browser.wait_for(
        "blocksimView.error !== null",
        LONG,
        "the error of the broken file",
    );
    let error = browser.eval("document.getElementById('error-text').textContent");
    let error = error.as_str().unwrap();
    assert!(
        error.contains(&format!("fig03_rm_dtc_dipdt.yaml:{w_line}: parameter `W`")),
        "the error names the file, line {w_line} and the parameter: {error}"
    );
    assert_eq!(
        browser.eval("document.getElementById('error').hidden"),
        Value::Bool(false)
    );
    let red = browser.eval(RED_PIXELS).as_u64().unwrap();
    assert!(
        red > 300,
        "the last good plot stays while the file is broken ({red} red pixels)"
    );
    std::fs::write(&file, original.replace("\n  W: 1\n", "\n  W: 3\n")).unwrap();
    browser.wait_for(
        &format!("blocksimView.error === null && blocksimView.results > {results} && blocksimView.params.W === 3"),
        LONG,
        "the page after fixing the file",
    );
    assert_eq!(
        browser.eval("document.getElementById('error').hidden"),
        Value::Bool(true)
    );

    if std::env::var_os("BLOCKSIM_VIEW_BENCH").is_some() {
        // Fig. 3 without the loop measures (a run and its redraw only).
        let mut plain = Blocksim::spawn(&["view", "diagrams/fig03_rm_dtc_dipdt.yaml"], &repo());
        let url = plain.url();
        browser.navigate(&url);
        browser.wait_for(
            "window.blocksimView && blocksimView.results >= 1",
            LONG,
            "the Fig. 3 run",
        );
        let latencies = slider_latencies(&mut browser, "Kp", 30);
        eprintln!(
            "fig03 without --loop, slider to plot: {}",
            summary(latencies)
        );
        let mut fig10 = Blocksim::spawn(&["view", "diagrams/fig10_tom1a.yaml"], &repo());
        let url = fig10.url();
        browser.navigate(&url);
        browser.wait_for(
            "window.blocksimView && blocksimView.results >= 1",
            LONG,
            "the Fig. 10 run",
        );
        let latencies = slider_latencies(&mut browser, "Kp", 20);
        eprintln!("fig10_tom1a (400 s) slider to plot: {}", summary(latencies));
        let stats = browser.eval("document.getElementById('stats').textContent");
        eprintln!("fig10_tom1a solver: {stats}");
    }
    let status = view.interrupt();
    assert_eq!(
        status.code(),
        Some(0),
        "blocksim view ends cleanly on Ctrl-C"
    );
}

#[test]
fn run_view_streams_a_virtual_rig_run_to_the_page() {
    let Some(chromium) = chromium_or_skip("run_view_streams_a_virtual_rig_run_to_the_page") else {
        return;
    };
    let dir = Scratch::new("view-live");
    let rig = rig_support::RigProcess::start(&["--tcp", "127.0.0.1:0", "--speed", "20"]);
    let diagram = repo().join("diagrams/fig10_tom1a.yaml");
    let out = dir.join("out.csv");
    // 160 s of the experiment at 20 times real time: 8 s, with the setpoint step at 150 s.
    let mut run = Blocksim::spawn(
        &[
            "run",
            diagram.to_str().unwrap(),
            "--rig",
            &rig.backend,
            "--speed",
            "20",
            "--stop",
            "160",
            "--view",
            "--out",
            out.to_str().unwrap(),
        ],
        &dir,
    );
    let url = run.url();
    let mut browser = Browser::start(&chromium, 1400, 1300);
    browser.navigate(&url);
    browser.wait_for(
        "window.blocksimView && blocksimView.liveRows > 0",
        LONG,
        "the first live samples",
    );
    let first = browser.eval("blocksimView.liveRows").as_u64().unwrap();
    std::thread::sleep(Duration::from_millis(600));
    let later = browser.eval("blocksimView.liveRows").as_u64().unwrap();
    let ended = browser.eval("blocksimView.liveEnded");
    assert_eq!(ended, Value::Bool(false), "the run (8 s) is still going");
    // 0.6 s at x20 is 12 s of the experiment: 600 samples of 0.02 s; at least a third of them.
    assert!(
        later >= first + 200,
        "samples keep arriving while the run goes: {first} rows, then {later} 0.6 s later"
    );
    browser.wait_for("blocksimView.liveEnded", LONG, "the end of the live run");
    // The last rows are drawn on the next animation frame; y may hide under y_w, so any
    // curve colour counts.
    browser.eval(NEXT_FRAME);
    let coloured = browser.eval(CURVE_PIXELS).as_u64().unwrap();
    assert!(
        coloured > 300,
        "the live scope shows the curves ({coloured} pixels of curve colours)"
    );
    screenshot(&mut browser, "view-live.png");
    // Every row the CSV got, the page got, with the same numbers.
    let csv = std::fs::read_to_string(&out).unwrap();
    let y_csv = csv_column(&csv, "y");
    let y_page = numbers(&browser.eval("blocksimView.series.y"));
    assert_eq!(y_page.len(), y_csv.len(), "rows on the page and in the CSV");
    assert_eq!(y_page, y_csv, "the page shows the CSV's y");
    let status = run.interrupt();
    assert_eq!(
        status.code(),
        Some(0),
        "the page of a finished run ends cleanly on Ctrl-C"
    );
}
