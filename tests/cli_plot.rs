//! The `run --plot` and `run --family` command line: panels and legends from the `plot:`
//! section (titles, labels, limits), one CSV per family value, one colour per run in every
//! panel, legends beside the data, sub-pixel curves, SVG/PNG/PDF by extension, `--stats`,
//! clear errors for bad options and unrecorded signals.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod scratch;
use scratch::Scratch;

/// A fresh scratch directory for one test, removed when it ends.
fn scratch(test: &str) -> Scratch {
    Scratch::new(&format!("cli-plot-{test}"))
}

/// A first-order loop y' = K (w - y) with a `plot:` section (or `plot` replaced).
fn diagram(dir: &Path, plot: &str) -> PathBuf {
    let text = format!(
        r#"name: plot test
params: {{K: 1}}
simulation: {{stop: 2, output_step: 0.05}}
blocks:
  w: {{type: step, time: 0.5, final: 1}}
  e: {{type: sum, signs: "+-", in: [w, y]}}
  g: {{type: gain, gain: K, in: [e]}}
  y: {{type: integrator, in: [g]}}
record: [w, y, e]
{plot}
"#
    );
    let path = dir.join("loop.yaml");
    fs::write(&path, text).unwrap();
    path
}

const PLOT: &str = r#"plot:
  title: "The test figure"
  panels:
    - {title: "output panel", signals: [w, y], xlabel: "time", ylabel: "y"}
    - {title: "error panel", signals: [e]}"#;

fn blocksim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .args(args)
        .output()
        .unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The contents of every `<text>` element, trimmed.
fn texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let body = &t[t.find('>')? + 1..];
            Some(body[..body.find("</text>")?].trim().to_string())
        })
        .collect()
}

fn assert_has_texts(svg: &str, wanted: &[&str]) {
    let found = texts(svg);
    for w in wanted {
        assert!(found.iter().any(|t| t == w), "no text `{w}` in {found:?}");
    }
}

fn assert_valid_svg(svg: &str) {
    assert!(
        svg.trim_start().starts_with("<svg"),
        "not an SVG: {}",
        &svg[..svg.len().min(200)]
    );
    assert!(svg.trim_end().ends_with("</svg>"), "SVG not closed");
}

#[test]
fn plot_has_every_panel_title_and_legend_entry() {
    let dir = scratch("panels");
    let file = diagram(&dir, PLOT);
    let svg_path = dir.join("out.svg");
    let out = blocksim(&["run", s(&file), "--plot", s(&svg_path)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = fs::read_to_string(&svg_path).unwrap();
    assert_valid_svg(&svg);
    assert_has_texts(
        &svg,
        &[
            "The test figure",
            "output panel",
            "error panel",
            "time",
            "w",
            "y",
            "e",
        ],
    );
    // No temporary file left behind.
    let names: Vec<_> = fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(
        names.iter().all(|n| !n.to_string_lossy().contains(".tmp-")),
        "{names:?}"
    );
}

#[test]
fn without_a_plot_section_one_panel_has_every_recorded_signal() {
    let dir = scratch("default");
    let file = diagram(&dir, "");
    let svg_path = dir.join("out.svg");
    let out = blocksim(&["run", s(&file), "--plot", s(&svg_path)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = fs::read_to_string(&svg_path).unwrap();
    assert_valid_svg(&svg);
    assert_has_texts(&svg, &["plot test", "w", "y", "e"]);
}

#[test]
fn family_writes_one_csv_per_value_and_overlays_the_runs() {
    let dir = scratch("family");
    let file = diagram(&dir, PLOT);
    let base = dir.join("run.csv");
    let svg_path = dir.join("family.svg");
    let out = blocksim(&[
        "run",
        s(&file),
        "--family",
        "K=0.5,1,2",
        "--out",
        s(&base),
        "--plot",
        s(&svg_path),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut bodies = Vec::new();
    for v in ["0.5", "1", "2"] {
        let path = dir.join(format!("run_K={v}.csv"));
        let text = fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("t,w,y,e"));
        assert!(lines.count() > 10);
        bodies.push(text);
    }
    assert_ne!(bodies[0], bodies[1]);
    assert_ne!(bodies[1], bodies[2]);
    assert!(!base.exists(), "the base name itself is not written");
    let svg = fs::read_to_string(&svg_path).unwrap();
    assert_valid_svg(&svg);
    // Legend: the signals the runs change, those they do not, then the runs.
    assert_has_texts(
        &svg,
        &[
            "in each run's colour:",
            "y",
            "the same in every run:",
            "w",
            "e",
            "runs:",
            "K=0.5",
            "K=1",
            "K=2",
        ],
    );
    // The setpoint does not depend on K: drawn once.
    let curves = polylines(&svg);
    assert_eq!(curves.iter().filter(|c| c.title == "w").count(), 1);
    assert!(!svg.contains("w (K="), "w is the same in every run");
    for run in ["K=0.5", "K=1", "K=2"] {
        for signal in ["y", "e"] {
            let title = format!("{signal} ({run})");
            assert!(curves.iter().any(|c| c.title == title), "no curve {title}");
        }
    }
}

/// A drawn curve read back from the SVG: its `<title>`, stroke colour, dash and points.
struct Polyline {
    title: String,
    stroke: String,
    dash: Option<String>,
    points: Vec<(f64, f64)>,
}

/// The value of attribute `name` in the element text `el`.
fn attribute(el: &str, name: &str) -> Option<String> {
    let key = format!(" {name}=\"");
    let at = el.find(&key)? + key.len();
    Some(el[at..at + el[at..].find('"')?].to_string())
}

/// The curves (polylines with a `<title>`; plotters' axes and ticks have none).
fn polylines(svg: &str) -> Vec<Polyline> {
    svg.split("<polyline")
        .skip(1)
        .filter(|p| !p[..p.find('>').unwrap()].ends_with('/'))
        .map(|p| {
            let el = &p[..p.find('>').unwrap()];
            let title = p
                .find("<title>")
                .map(|a| p[a + 7..a + p[a..].find("</title>").unwrap()].to_string())
                .unwrap_or_default();
            let points = attribute(el, "points")
                .unwrap()
                .split(' ')
                .map(|xy| {
                    let (x, y) = xy.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect();
            Polyline {
                title,
                stroke: attribute(el, "stroke").unwrap(),
                dash: attribute(el, "stroke-dasharray"),
                points,
            }
        })
        .collect()
}

/// The data areas (clip rectangles) in document order: (x, y, width, height).
fn data_areas(svg: &str) -> Vec<(f64, f64, f64, f64)> {
    svg.split("<clipPath")
        .skip(1)
        .map(|c| {
            let rect = &c[c.find("<rect").unwrap()..];
            let rect = &rect[..rect.find("/>").unwrap()];
            let n = |k: &str| attribute(rect, k).unwrap().parse::<f64>().unwrap();
            (n("x"), n("y"), n("width"), n("height"))
        })
        .collect()
}

/// Legend entries: (line colour, dash, text), and the smallest x of any legend element.
fn legend_entries(svg: &str) -> (Vec<(String, Option<String>, String)>, f64) {
    let mut entries = Vec::new();
    let mut min_x = f64::INFINITY;
    for group in svg.split("<g class=\"legend\">").skip(1) {
        let group = &group[..group.find("</g>").unwrap()];
        for line in group.split("<line").skip(1) {
            let el = &line[..line.find("/>").unwrap()];
            let text = &line[line.find("<text").unwrap()..];
            let x: f64 = attribute(el, "x1").unwrap().parse().unwrap();
            min_x = min_x.min(x);
            let body = &text[text.find('>').unwrap() + 1..text.find("</text>").unwrap()];
            entries.push((
                attribute(el, "stroke").unwrap(),
                attribute(el, "stroke-dasharray"),
                body.to_string(),
            ));
        }
    }
    (entries, min_x)
}

/// In a family, run k has one colour in every panel (Tableau 10 colour k: #1f77b4, #ff7f0e,
/// #2ca02c), the legend gives that same colour for it, signals the runs change keep one line
/// style per panel position, and the legends lie right of every data area.
#[test]
fn family_colours_are_one_per_run_across_panels_and_legends_cover_nothing() {
    let dir = scratch("colours");
    let file = diagram(&dir, PLOT);
    let svg_path = dir.join("family.svg");
    let out = blocksim(&[
        "run",
        s(&file),
        "--family",
        "K=0.5,1,2",
        "--plot",
        s(&svg_path),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = fs::read_to_string(&svg_path).unwrap();
    let curves = polylines(&svg);
    let (legend, legend_x) = legend_entries(&svg);
    let expected = [("K=0.5", "#1f77b4"), ("K=1", "#ff7f0e"), ("K=2", "#2ca02c")];
    for (run, colour) in expected {
        let colours: Vec<&str> = curves
            .iter()
            .filter(|c| c.title.ends_with(&format!("({run})")))
            .map(|c| c.stroke.as_str())
            .collect();
        // y in the first panel and e in the second.
        assert_eq!(colours, [colour, colour], "{run}");
        let in_legend: Vec<&str> = legend
            .iter()
            .filter(|e| e.2 == run)
            .map(|e| e.0.as_str())
            .collect();
        assert!(
            !in_legend.is_empty() && in_legend.iter().all(|c| *c == colour),
            "{run}: {in_legend:?}"
        );
    }
    // y and e are each their panel's first signal that the runs change: solid.
    assert!(curves
        .iter()
        .filter(|c| c.title.contains("(K="))
        .all(|c| c.dash.is_none()));
    let areas = data_areas(&svg);
    assert_eq!(areas.len(), 2, "two panels");
    let right = areas.iter().map(|a| a.0 + a.2).fold(0.0, f64::max);
    assert!(
        legend_x > right,
        "legend at x = {legend_x}, data up to {right}"
    );
}

/// Curves keep sub-pixel coordinates and no repeated points: the last point of `w` before its
/// step, t = 0.45 on the axis [0, 2], lies 0.225 of the data area's width from its left edge,
/// to the hundredth of a pixel the SVG carries (plotters alone would round it to a pixel).
#[test]
fn curves_are_sub_pixel_and_thinned_without_repeats() {
    let dir = scratch("subpixel");
    let file = diagram(&dir, PLOT);
    let svg_path = dir.join("out.svg");
    let out = blocksim(&["run", s(&file), "--plot", s(&svg_path)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = fs::read_to_string(&svg_path).unwrap();
    let curves = polylines(&svg);
    // The clip rectangle spans the data area from its first to its last pixel: t = 0 at x0,
    // t = 2 at x0 + w.
    let (x0, _, w, _) = data_areas(&svg)[0];
    // On the output grid (every 0.05) the last row with w = 0 is t = 0.45; the next, t = 0.5,
    // has w = 1.
    let step_x = x0 + 0.45 / 2.0 * w;
    let wline = curves.iter().find(|c| c.title == "w").unwrap();
    let low_y = wline.points[0].1;
    let low: Vec<_> = wline.points.iter().filter(|p| p.1 == low_y).collect();
    // The horizontal run w = 0 before the step keeps only its two ends (t = 0 and t = 0.45).
    assert_eq!(low.len(), 2, "{:?}", wline.points);
    assert!((low[0].0 - x0).abs() < 0.006, "{low:?}");
    assert!(
        (low[1].0 - step_x).abs() < 0.006,
        "step at {step_x}: {low:?}"
    );
    let fractional = curves
        .iter()
        .flat_map(|c| c.points.iter())
        .filter(|p| p.0.fract() != 0.0 || p.1.fract() != 0.0)
        .count();
    assert!(fractional > 0, "every coordinate is a whole pixel");
    for c in &curves {
        for pair in c.points.windows(2) {
            assert_ne!(pair[0], pair[1], "a repeated point in {}", c.title);
        }
    }
}

/// `plot:` limits and labels: with `xlim: [0.5, 1.5]` and `ylim: [-1, 2]` the point (1, 1) of
/// `w` lies at the middle of the data area's width and a third of its height from the top
/// (by the definition of the axes: (1 - 0.5)/(1.5 - 0.5) and (2 - 1)/(2 - (-1))); the legend
/// says the label, not the signal name.
#[test]
fn plot_limits_and_labels_come_from_the_plot_section() {
    let dir = scratch("limits");
    let file = diagram(
        &dir,
        r#"plot:
  xlim: [0.5, 1.5]
  panels:
    - {signals: [w, y], xlabel: "t [s]", ylabel: "y [V]", ylim: [-1, 2], labels: {w: "setpoint w"}}"#,
    );
    let svg_path = dir.join("out.svg");
    let out = blocksim(&["run", s(&file), "--plot", s(&svg_path)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = fs::read_to_string(&svg_path).unwrap();
    assert_has_texts(&svg, &["t [s]", "y [V]", "setpoint w"]);
    let (x0, y0, w, h) = data_areas(&svg)[0];
    let wline = polylines(&svg)
        .into_iter()
        .find(|c| c.title == "setpoint w")
        .unwrap();
    // The polyline's points are thinned: its last point is (2, 1), far right of the area; the
    // segment from the step's top to it is horizontal at y = 1.
    let (right, top) = (x0 + w, y0);
    let y_of_1 = top + h / 3.0;
    let at_1 = wline
        .points
        .iter()
        .filter(|p| (p.1 - y_of_1).abs() < 0.011)
        .count();
    assert!(
        at_1 >= 2,
        "w = 1 is not drawn at y = {y_of_1}: {:?}",
        wline.points
    );
    let step = wline
        .points
        .iter()
        .find(|p| (p.1 - y_of_1).abs() < 0.011)
        .unwrap();
    assert!(
        (step.0 - x0).abs() < 0.011,
        "the step at t = 0.5 is the left edge: {step:?}"
    );
    assert!(
        wline.points.last().unwrap().0 > right,
        "t = 2 lies beyond xlim, clipped"
    );

    for (bad, expect) in [
        (
            "plot:\n  panels:\n    - {signals: [w], ylim: [2, 1]}",
            "panel 1 ylim [2, 1]",
        ),
        (
            "plot:\n  xlim: [0, 0]\n  panels:\n    - {signals: [w]}",
            "xlim [0, 0]",
        ),
        (
            "plot:\n  panels:\n    - {signals: [w], labels: {yy: q}}",
            "panel 1 labels `yy`, which is not one of its signals (w)",
        ),
    ] {
        let file = diagram(&dir, bad);
        let out = blocksim(&["run", s(&file), "--plot", s(&svg_path)]);
        assert!(!out.status.success(), "{bad}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("loop.yaml") && err.contains(expect),
            "{bad}: {err}"
        );
    }
}

/// The format follows the extension: PNG (its 8-byte signature, and an IHDR of twice the SVG's
/// 900 x 620 default size for two panels: 2·(760 + legend) wide), PDF (`%PDF-`); anything else
/// is refused before the run and nothing is written.
#[test]
fn plot_format_by_extension() {
    let dir = scratch("formats");
    let file = diagram(&dir, PLOT);
    let png = dir.join("out.png");
    let out = blocksim(&["run", s(&file), "--plot", s(&png)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(&bytes[12..16], b"IHDR");
    let height = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert_eq!(
        height,
        2 * (60 + 280 * 2),
        "two panels of 280 px and the title, at 2x"
    );

    let pdf = dir.join("out.PDF");
    let out = blocksim(&["run", s(&file), "--plot", s(&pdf)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(fs::read(&pdf).unwrap().starts_with(b"%PDF-"));

    let csv = dir.join("never.csv");
    for bad in ["out.jpg", "out"] {
        let path = dir.join(bad);
        let out = blocksim(&["run", s(&file), "--plot", s(&path), "--out", s(&csv)]);
        assert!(!out.status.success(), "{bad} accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(".svg, .png or .pdf") && err.contains(bad),
            "{err}"
        );
        assert!(
            !path.exists() && !csv.exists(),
            "{bad}: something was written"
        );
    }
}

/// `--stats` is printed with `--plot` and `--family` too: one report per run, named.
#[test]
fn stats_with_plot_and_family() {
    let dir = scratch("stats");
    let file = diagram(&dir, PLOT);
    let svg_path = dir.join("out.svg");
    let out = blocksim(&["run", s(&file), "--plot", s(&svg_path), "--stats"]);
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.matches("accepted steps").count(), 1, "{err}");
    // stop 2 with output_step 0.05: 41 rows.
    assert!(err.contains(" 41 rows"), "{err}");
    let out = blocksim(&[
        "run",
        s(&file),
        "--family",
        "K=0.5,2",
        "--plot",
        s(&svg_path),
        "--stats",
    ]);
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    for run in ["K=0.5", "K=2"] {
        assert!(err.contains(&format!("{run}: compile ")), "{err}");
        assert!(
            err.lines().any(|l| l.starts_with(&format!("{run}: "))
                && l.contains("accepted steps")
                && l.contains(" 41 rows")),
            "{err}"
        );
    }
}

#[test]
fn bad_family_syntax_is_a_clear_error() {
    let dir = scratch("badfamily");
    let file = diagram(&dir, PLOT);
    let svg_path = dir.join("x.svg");
    for bad in ["K", "K=", "K=1,,2", "=1,2"] {
        let out = blocksim(&["run", s(&file), "--family", bad, "--plot", s(&svg_path)]);
        assert!(!out.status.success(), "{bad} accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("--family") && err.contains("NAME=v1,v2"),
            "{bad}: {err}"
        );
    }
    assert!(!svg_path.exists());
}

#[test]
fn unrecorded_plot_signal_is_named_with_the_recorded_ones() {
    let dir = scratch("unrecorded");
    let file = diagram(&dir, "plot:\n  panels:\n    - {title: p, signals: [y, g]}");
    let svg_path = dir.join("x.svg");
    let out = blocksim(&["run", s(&file), "--plot", s(&svg_path)]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("loop.yaml"), "{err}");
    assert!(err.contains("`g`") && err.contains("not recorded"), "{err}");
    assert!(err.contains("w, y, e"), "{err}");
    assert!(!svg_path.exists());
}
