//! Plots of recorded signals (`blocksim run FILE --plot out.svg|png|pdf`).
//!
//! Why here and not in the engine: plotting is presentation, the engine only records. The CLI
//! runs the diagram once (or once per `--family` value), keeps the rows in memory with a
//! [`MemoryRecorder`] (teed with the CSV writer when `--out` is given), and draws the panels the
//! diagram's `plot:` section asks for (docs/plots.md): plotters draws the frames and ticks,
//! src/figure.rs the curves (sub-pixel), the legends (beside each panel, never over the data)
//! and the PNG/PDF rendering. Every panel shares the time axis of the run, so panels stacked
//! vertically line up like the paper's figures. In a family, run `k` has colour `k` in every
//! panel and a panel's `j`-th signal line style `j`.
//!
//! Without a `plot:` section there is one panel with every recorded signal. A plot signal that
//! is not recorded is an error naming it and the recorded ones: nothing is drawn from a guess.

use std::io;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use blocksim_engine::compile::Model;
use blocksim_engine::load::spec::{PanelSpec, PlotSpec};
use blocksim_engine::run::record::{CsvRecorder, MemoryRecorder, Recorder};
use blocksim_engine::run::sim;

use crate::{figure, output};

/// One simulated run to draw: its rows and, in a family, the label of its value (`Km=0.8`).
pub struct PlotRun {
    pub label: Option<String>,
    pub data: MemoryRecorder,
}

/// A `--family NAME=v1,v2,...` option: one run per value, each as `--set NAME=v`.
#[derive(Clone, Debug, PartialEq)]
pub struct Family {
    pub name: String,
    pub values: Vec<String>,
}

impl Family {
    /// Parse `NAME=v1,v2,...` (at least one value, no empty value).
    pub fn parse(text: &str) -> Result<Family, String> {
        let bad = |why: &str| {
            format!("--family {text}: {why}; expected NAME=v1,v2,..., e.g. --family Km=0.8,1,1.2")
        };
        let (name, values) = text.split_once('=').ok_or_else(|| bad("no `=`"))?;
        let name = name.trim();
        if name.is_empty() || !name.chars().all(|c| c.is_alphanumeric() || c == '_') {
            return Err(bad("the name must be a parameter name"));
        }
        let values: Vec<String> = values.split(',').map(|v| v.trim().to_string()).collect();
        if values.iter().any(String::is_empty) {
            return Err(bad("empty value"));
        }
        Ok(Family {
            name: name.to_string(),
            values,
        })
    }

    /// The label of one value, as in legends and file names: `Km=0.8`; also the `--set`
    /// that run takes.
    pub fn label(&self, value: &str) -> String {
        format!("{}={}", self.name, value)
    }
}

/// The `--set` list of the first run of `run_family`: `sets`, then with a family its first
/// value's `NAME=v`. A family that does not parse adds nothing (`run_family` reports it before
/// it runs anything), so a caller can compile the first run's model ahead of `run_family`, as
/// `blocksim run` does, and pass it as `first`.
pub fn first_run_sets(sets: &[String], family: Option<&str>) -> Vec<String> {
    let mut first = sets.to_vec();
    if let Some(Ok(f)) = family.map(Family::parse) {
        if let Some(v) = f.values.first() {
            first.push(f.label(v));
        }
    }
    first
}

/// `base.csv` -> `base_Km=0.8.csv` (the extension kept, `.csv` if there was none).
pub fn family_csv_path(base: &Path, label: &str) -> PathBuf {
    let stem = base
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = base
        .extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_else(|| "csv".into());
    base.with_file_name(format!("{stem}_{label}.{ext}"))
}

/// Sends every row to two recorders (the CSV file and the in-memory copy for the plot; the CSV
/// and the page of `run --view`).
pub struct Tee<'a> {
    pub a: &'a mut dyn Recorder,
    pub b: &'a mut dyn Recorder,
}

impl Recorder for Tee<'_> {
    fn start(&mut self, names: &[String]) -> io::Result<()> {
        self.a.start(names)?;
        self.b.start(names)
    }
    fn row(&mut self, t: f64, values: &[f64]) -> io::Result<()> {
        self.a.row(t, values)?;
        self.b.row(t, values)
    }
    fn finish(&mut self) -> io::Result<()> {
        self.a.finish()?;
        self.b.finish()
    }
}

/// Run `model` once with its options, keeping the rows in memory and, if `csv` is given,
/// writing them there too (atomically).
pub fn run_to_memory(
    model: &mut Model,
    csv: Option<&Path>,
    hook: Option<&mut dyn sim::RunHook>,
) -> Result<(MemoryRecorder, sim::RunStats), String> {
    let mut memory = MemoryRecorder::new();
    let stats = match csv {
        None => sim::simulate_with(model, &mut memory, hook).map_err(|e| e.to_string())?,
        Some(path) => output::write_atomically(path, |file| {
            let mut csv = CsvRecorder::new(io::BufWriter::new(file));
            let mut tee = Tee {
                a: &mut csv,
                b: &mut memory,
            };
            sim::simulate_with(model, &mut tee, hook).map_err(|e| e.to_string())
        })?,
    };
    Ok((memory, stats))
}

/// Check the `plot:` section against the recorded signals: every plot signal recorded, limits
/// `[lo, hi]` with `lo < hi`, labels only for the panel's signals. The error names the file,
/// the panel and the field, and says what would be valid.
pub fn check_signals(
    file: &Path,
    spec: Option<&PlotSpec>,
    recorded: &[String],
) -> Result<(), String> {
    let Some(spec) = spec else { return Ok(()) };
    let f = file.display();
    if spec.panels.is_empty() {
        return Err(format!(
            "{f}: plot: `panels` is empty; give at least one panel"
        ));
    }
    let check_limits = |what: &str, lim: Option<[f64; 2]>| match lim {
        Some([lo, hi]) if !(lo.is_finite() && hi.is_finite() && lo < hi) => Err(format!(
            "{f}: plot: {what} [{lo}, {hi}]: expected [lo, hi] with finite lo < hi, e.g. [0, 30]"
        )),
        _ => Ok(()),
    };
    check_limits("xlim", spec.xlim)?;
    for (k, panel) in spec.panels.iter().enumerate() {
        if panel.signals.is_empty() {
            return Err(format!("{f}: plot: panel {} has no signals", k + 1));
        }
        check_limits(&format!("panel {} ylim", k + 1), panel.ylim)?;
        for s in &panel.signals {
            if !recorded.iter().any(|r| r == s) {
                return Err(format!(
                    "{f}: plot: signal `{s}` (panel {}) is not recorded; recorded: {}{}",
                    k + 1,
                    if recorded.is_empty() {
                        "nothing".to_string()
                    } else {
                        recorded.join(", ")
                    },
                    blocksim_engine::suggest::did_you_mean(s, recorded.iter().map(String::as_str))
                ));
            }
        }
        if let Some(s) = panel.labels.keys().find(|l| !panel.signals.contains(l)) {
            return Err(format!(
                "{f}: plot: panel {} labels `{s}`, which is not one of its signals ({}){}",
                k + 1,
                panel.signals.join(", "),
                blocksim_engine::suggest::did_you_mean(s, panel.signals.iter().map(String::as_str))
            ));
        }
    }
    Ok(())
}

/// The y range of a panel: the finite values' span with 6 % margins; a flat or empty panel
/// gets ±1 around its value (or [-1, 1]) so the axis still has ticks.
pub(crate) fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        (-1.0, 1.0)
    } else if hi - lo <= 1e-12 * (1.0 + lo.abs()) {
        (lo - 1.0, hi + 1.0)
    } else {
        let m = 0.06 * (hi - lo);
        (lo - m, hi + m)
    }
}

/// The mesh style every blocksim chart uses: light grid, readable labels (plotters scales a
/// font size by 0.806 in SVG: 15 is 12.1 px), tick labels without floating-point noise.
pub(crate) fn style_mesh<'m, 'a, 'b, DB, X, Y>(
    mesh: &'m mut plotters::chart::MeshStyle<'a, 'b, X, Y, DB>,
) -> &'m mut plotters::chart::MeshStyle<'a, 'b, X, Y, DB>
where
    DB: DrawingBackend,
    X: plotters::coord::ranged1d::Ranged<ValueType = f64>
        + plotters::coord::ranged1d::ValueFormatter<f64>,
    Y: plotters::coord::ranged1d::Ranged<ValueType = f64>
        + plotters::coord::ranged1d::ValueFormatter<f64>,
{
    mesh.light_line_style(RGBColor(246, 246, 246))
        .bold_line_style(RGBColor(215, 215, 215))
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
}

/// Two recordings of a signal on the same time grid that no plot could tell apart: equal to
/// 1e-9 of their magnitude. A reference model whose gain cancels against a varied parameter
/// differs between runs by rounding only; it is the same curve and is drawn once.
fn indistinguishable(a: &[f64], b: &[f64]) -> bool {
    let scale = a
        .iter()
        .chain(b)
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x == y || (x - y).abs() <= 1e-9 * (1.0 + scale))
}

/// One panel's curves and legend, before drawing.
struct PanelDrawing {
    curves: Vec<figure::Curve>,
    legend: Vec<figure::Entry>,
}

/// What to draw in one panel. Without a family signal `j` has colour `j` and style `j`. In a
/// family colour `k` is run `k` in every panel and line style `j` the panel's `j`-th signal
/// that the runs change; a signal the family does not change (a setpoint) is drawn once, in
/// black or grey, with a style of its own among those.
fn panel_drawing(panel: &PanelSpec, runs: &[PlotRun], file: &Path) -> Result<PanelDrawing, String> {
    let first = &runs[0];
    let family = runs.len() > 1 || first.label.is_some();
    let (mut curves, mut legend) = (Vec::new(), Vec::new());
    // In a family: the signals the runs change (grey samples: the style only), those they do
    // not (their own colour), then the runs' colours, each group under a heading.
    let (mut per_run, mut shared) = (Vec::new(), Vec::new());
    let (mut varying, mut neutral) = (0, 0);
    for (j, signal) in panel.signals.iter().enumerate() {
        let name = panel.labels.get(signal).unwrap_or(signal).clone();
        let points = |run: &PlotRun| -> Result<Vec<(f64, f64)>, String> {
            let column = run.data.column(signal).ok_or_else(|| {
                format!(
                    "{}: plot: signal `{signal}` is not recorded",
                    file.display()
                )
            })?;
            Ok(run
                .data
                .t
                .iter()
                .copied()
                .zip(column.iter().copied())
                .collect())
        };
        if !family {
            // Colour and style both by position: a curve lying on another (a plant output
            // that tracks its reference model) still shows through in its own dashes.
            let colour = figure::PALETTE[j % figure::PALETTE.len()];
            let dash = figure::LineStyle::ALL[j % figure::LineStyle::ALL.len()];
            curves.push(figure::Curve {
                title: name.clone(),
                points: points(first)?,
                colour,
                width: 1.8,
                dash,
            });
            legend.push(figure::Entry::line(name, colour, dash));
            continue;
        }
        let same = runs.iter().all(|r| {
            r.data.t == first.data.t
                && matches!(
                    (r.data.column(signal), first.data.column(signal)),
                    (Some(a), Some(b)) if indistinguishable(a, b)
                )
        });
        if same {
            let colour = figure::NEUTRAL[neutral % figure::NEUTRAL.len()];
            let dash = figure::LineStyle::ALL[neutral % figure::LineStyle::ALL.len()];
            neutral += 1;
            curves.push(figure::Curve {
                title: name.clone(),
                points: points(first)?,
                colour,
                width: 1.4,
                dash,
            });
            shared.push(figure::Entry::line(name, colour, dash));
        } else {
            let dash = figure::LineStyle::ALL[varying % figure::LineStyle::ALL.len()];
            varying += 1;
            for (k, run) in runs.iter().enumerate() {
                curves.push(figure::Curve {
                    title: format!("{name} ({})", run.label.as_deref().unwrap_or("")),
                    points: points(run)?,
                    colour: figure::PALETTE[k % figure::PALETTE.len()],
                    width: 1.8,
                    dash,
                });
            }
            per_run.push(figure::Entry::line(name, RGBColor(150, 150, 150), dash));
        }
    }
    if family {
        if !per_run.is_empty() {
            legend.push(figure::Entry::heading("in each run's colour:"));
            legend.append(&mut per_run);
        }
        if !shared.is_empty() {
            legend.push(figure::Entry::heading("the same in every run:"));
            legend.append(&mut shared);
        }
        legend.push(figure::Entry::heading("runs:"));
        for (k, run) in runs.iter().enumerate() {
            legend.push(figure::Entry::line(
                run.label.as_deref().unwrap_or("run"),
                figure::PALETTE[k % figure::PALETTE.len()],
                figure::LineStyle::Solid,
            ));
        }
    }
    Ok(PanelDrawing { curves, legend })
}

/// Draw the runs as an SVG document: one panel per `plot:` panel (or one with every recorded
/// signal), stacked, sharing the time axis, each with its legend in a column to its right.
pub fn render_svg(
    file: &Path,
    title: &str,
    spec: Option<&PlotSpec>,
    runs: &[PlotRun],
) -> Result<String, String> {
    let first = runs
        .first()
        .ok_or_else(|| format!("{}: nothing to plot", file.display()))?;
    check_signals(file, spec, &first.data.names)?;
    let default_panel;
    let (panels, title): (&[PanelSpec], String) = match spec {
        Some(s) => (
            &s.panels,
            s.title.clone().unwrap_or_else(|| title.to_string()),
        ),
        None => {
            if first.data.names.is_empty() {
                return Err(format!(
                    "{}: nothing is recorded, so there is nothing to plot (add a `record:` list)",
                    file.display()
                ));
            }
            default_panel = [PanelSpec {
                signals: first.data.names.clone(),
                ..Default::default()
            }];
            (&default_panel[..], title.to_string())
        }
    };
    let drawings: Vec<PanelDrawing> = panels
        .iter()
        .map(|p| panel_drawing(p, runs, file))
        .collect::<Result<_, _>>()?;
    let legend_w = drawings
        .iter()
        .map(|d| figure::legend_width(&d.legend))
        .max()
        .unwrap_or(0);
    let width = spec
        .and_then(|s| s.width)
        .unwrap_or(760 + legend_w)
        .clamp(200, 8000);
    let height = spec
        .and_then(|s| s.height)
        .unwrap_or(60 + 280 * panels.len() as u32)
        .clamp(150, 8000);

    let (t0, t1) = match spec.and_then(|s| s.xlim) {
        Some([lo, hi]) => (lo, hi),
        None => {
            let (a, b) = runs
                .iter()
                .flat_map(|r| r.data.t.iter().copied())
                .filter(|t| t.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
                    (a.min(t), b.max(t))
                });
            if a.is_finite() && b > a {
                (a, b)
            } else {
                (0.0, 1.0)
            }
        }
    };

    let mut svg = String::new();
    let mut overlay = figure::Overlay::default();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| format!("{}: drawing the plot: {e}", file.display());
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(&title, ("sans-serif", 20)).map_err(err)?;
        let areas = root.split_evenly((panels.len(), 1));
        for ((panel, drawing), area) in panels.iter().zip(&drawings).zip(&areas) {
            let (lo, hi) = match panel.ylim {
                Some([lo, hi]) => (lo, hi),
                None => padded_range(drawing.curves.iter().flat_map(|c| {
                    c.points
                        .iter()
                        .filter(|p| p.0 >= t0 && p.0 <= t1)
                        .map(|p| p.1)
                })),
            };
            let mut chart = ChartBuilder::on(area)
                .caption(panel.title.as_deref().unwrap_or(""), ("sans-serif", 16))
                .margin(10)
                .margin_right(legend_w + 14)
                .x_label_area_size(42)
                .y_label_area_size(66)
                .build_cartesian_2d(t0..t1, lo..hi)
                .map_err(err)?;
            let (xspan, yspan) = (t1 - t0, hi - lo);
            style_mesh(&mut chart.configure_mesh())
                .x_desc(panel.xlabel.as_deref().unwrap_or("t"))
                .y_desc(panel.ylabel.as_deref().unwrap_or(""))
                .x_labels(10)
                .y_labels(7)
                .x_label_formatter(&|v| figure::tick_text(*v, xspan))
                .y_label_formatter(&|v| figure::tick_text(*v, yspan))
                .draw()
                .map_err(err)?;
            let frame = figure::Frame::new(
                chart.plotting_area().get_pixel_range(),
                figure::Scale {
                    lo: t0,
                    hi: t1,
                    log: false,
                },
                figure::Scale { lo, hi, log: false },
            );
            overlay.curves(&frame, &drawing.curves);
            overlay.legend(frame.right + 14.0, frame.top, &drawing.legend);
        }
        root.present().map_err(err)?;
    }
    Ok(overlay.finish(svg))
}

/// Where a family of runs goes: CSV base name, plot file, a title replacing the file's.
#[derive(Clone, Copy, Default)]
pub struct Targets<'a> {
    pub out: Option<&'a Path>,
    pub plot: Option<&'a Path>,
    pub title: Option<&'a str>,
}

/// What one run of a family cost, for `--stats`.
pub struct RunReport {
    pub label: Option<String>,
    pub compile: std::time::Duration,
    pub simulate: std::time::Duration,
    pub stats: sim::RunStats,
}

/// `blocksim run FILE [--family NAME=v1,...] [--plot out.svg|png|pdf] [--out base.csv]`: run
/// once per family value (or once), write one CSV per run when `--out` is given, and the plot
/// when `--plot` is given. `configure` sets a compiled model's run options (the command
/// line's `--stop`, `--solver`, ...). `first` is the first run's model with its
/// compile time (or the error compiling it) when the caller compiled it already (a single
/// run: `run --plot` compiles once), else every run's model comes from `load`. Returns what
/// each run cost.
#[allow(clippy::too_many_arguments)]
pub fn run_family(
    file: &Path,
    sets: &[String],
    family: Option<&str>,
    targets: Targets<'_>,
    load: &dyn Fn(&[String]) -> Result<Model, String>,
    configure: &dyn Fn(&mut Model) -> Result<(), String>,
    mut first: Option<Result<(Model, std::time::Duration), String>>,
    mut hook: Option<&mut dyn sim::RunHook>,
) -> Result<Vec<RunReport>, String> {
    let Targets {
        out,
        plot,
        title: title_override,
    } = targets;
    let family = family.map(Family::parse).transpose()?;
    if family.is_some() && out.is_none() && plot.is_none() {
        return Err(
            "--family needs --out base.csv (one CSV per value) or --plot FILE.svg|png|pdf".into(),
        );
    }
    // An unknown figure format fails before anything runs.
    if let Some(path) = plot {
        figure::Format::of(path).map_err(|e| format!("--plot {e}"))?;
    }
    let values: Vec<Option<String>> = match &family {
        Some(f) => f.values.iter().cloned().map(Some).collect(),
        None => vec![None],
    };
    let mut runs = Vec::with_capacity(values.len());
    let mut reports = Vec::with_capacity(values.len());
    let mut title = String::new();
    let mut plot_spec = None;
    for value in values {
        let mut sets = sets.to_vec();
        let label = match (&family, &value) {
            (Some(f), Some(v)) => {
                sets.push(f.label(v));
                Some(f.label(v))
            }
            _ => None,
        };
        let (mut model, compile) = match first.take() {
            Some(compiled) => compiled?,
            None => {
                let compile_started = std::time::Instant::now();
                let model = load(&sets)?;
                (model, compile_started.elapsed())
            }
        };
        configure(&mut model)?;
        if model.recorded().len() == 0 {
            return Err(format!(
                "{}: nothing to record (add a `record:` list)",
                file.display()
            ));
        }
        if runs.is_empty() {
            // Fail before the first run if the plot asks for a signal that is not recorded.
            let recorded: Vec<String> = model.recorded().map(str::to_string).collect();
            if plot.is_some() {
                check_signals(file, model.plot(), &recorded)?;
            }
            title = model.name().to_string();
            plot_spec = model.plot().cloned();
        }
        let csv = match (out, &label) {
            (Some(base), Some(l)) => Some(family_csv_path(base, l)),
            (Some(base), None) => Some(base.to_path_buf()),
            (None, _) => None,
        };
        let run_started = std::time::Instant::now();
        let (data, stats) = run_to_memory(
            &mut model,
            csv.as_deref(),
            match hook.as_mut() {
                Some(h) => Some(&mut **h),
                None => None,
            },
        )
        .map_err(|e| match &label {
            Some(l) => format!("{e} (run with {l})"),
            None => e,
        })?;
        reports.push(RunReport {
            label: label.clone(),
            compile,
            simulate: run_started.elapsed(),
            stats,
        });
        runs.push(PlotRun { label, data });
    }
    if let (Some(t), Some(spec)) = (title_override, plot_spec.as_mut()) {
        spec.title = Some(t.to_string());
    }
    let title = title_override.map(str::to_string).unwrap_or(title);
    if let Some(path) = plot {
        let svg = render_svg(file, &title, plot_spec.as_ref(), &runs)?;
        figure::write(path, &svg)?;
    }
    Ok(reports)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn family_syntax() {
        let f = Family::parse("Km=0.8, 1 ,1.2").unwrap();
        assert_eq!(f.name, "Km");
        assert_eq!(f.values, ["0.8", "1", "1.2"]);
        assert_eq!(f.label("0.8"), "Km=0.8");
        for bad in ["Km", "=1,2", "Km=", "Km=1,,2", "K m=1"] {
            assert!(Family::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn csv_names() {
        assert_eq!(
            family_csv_path(Path::new("out/r.csv"), "Km=0.8"),
            Path::new("out/r_Km=0.8.csv")
        );
        assert_eq!(
            family_csv_path(Path::new("r"), "Km=1"),
            Path::new("r_Km=1.csv")
        );
    }
}
