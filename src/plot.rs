//! Plots of recorded signals as SVG (`blocksim run FILE --plot out.svg`).
//!
//! Why here and not in the engine: plotting is presentation, the engine only records. The CLI
//! runs the diagram once (or once per `--family` value), keeps the rows in memory with a
//! [`MemoryRecorder`] (teed with the CSV writer when `--out` is given), and draws the panels the
//! diagram's `plot:` section asks for with `plotters` (SVG backend only, no font files: the SVG
//! names a generic `sans-serif` font and the viewer renders it). Every panel shares the time
//! axis of the run, so panels stacked vertically line up like the paper's figures.
//!
//! Without a `plot:` section there is one panel with every recorded signal. A plot signal that
//! is not recorded is an error naming it and the recorded ones: nothing is drawn from a guess.

use std::io;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use blocksim_engine::compile::Model;
use blocksim_engine::options::SimOptions;
use blocksim_engine::record::{CsvRecorder, MemoryRecorder, Recorder};
use blocksim_engine::sim;
use blocksim_engine::spec::{PanelSpec, PlotSpec};

use crate::output;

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

    /// The label of one value, as in legends and file names: `Km=0.8`.
    pub fn label(&self, value: &str) -> String {
        format!("{}={}", self.name, value)
    }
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

/// Sends every row to two recorders (the CSV file and the in-memory copy for the plot).
struct Tee<'a> {
    a: &'a mut dyn Recorder,
    b: &'a mut dyn Recorder,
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

/// Run `model` once, keeping the rows in memory and, if `csv` is given, writing them there too
/// (atomically).
pub fn run_to_memory(
    model: &mut Model,
    options: &SimOptions,
    csv: Option<&Path>,
    hook: Option<&mut dyn sim::RunHook>,
) -> Result<MemoryRecorder, String> {
    let mut memory = MemoryRecorder::new();
    match csv {
        None => {
            sim::simulate_with(model, options, &mut memory, hook).map_err(|e| e.to_string())?;
        }
        Some(path) => output::write_atomically(path, |file| {
            let mut csv = CsvRecorder::new(io::BufWriter::new(file));
            let mut tee = Tee {
                a: &mut csv,
                b: &mut memory,
            };
            sim::simulate_with(model, options, &mut tee, hook).map_err(|e| e.to_string())?;
            Ok(())
        })?,
    }
    Ok(memory)
}

/// Check that every plot signal is recorded. The error names the file, the signal and the
/// recorded signals.
pub fn check_signals(
    file: &Path,
    spec: Option<&PlotSpec>,
    recorded: &[String],
) -> Result<(), String> {
    let Some(spec) = spec else { return Ok(()) };
    if spec.panels.is_empty() {
        return Err(format!(
            "{}: plot: `panels` is empty; give at least one panel",
            file.display()
        ));
    }
    for (k, panel) in spec.panels.iter().enumerate() {
        if panel.signals.is_empty() {
            return Err(format!(
                "{}: plot: panel {} has no signals",
                file.display(),
                k + 1
            ));
        }
        for s in &panel.signals {
            if !recorded.iter().any(|r| r == s) {
                return Err(format!(
                    "{}: plot: signal `{s}` (panel {}) is not recorded; recorded: {}{}",
                    file.display(),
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
    }
    Ok(())
}

/// One drawn line: legend, colour, points.
type Series = (String, RGBColor, Vec<(f64, f64)>);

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

/// Line colours: the Tableau 10 palette (distinct, readable on white, colour-blind friendlier
/// than pure RGB).
pub(crate) const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Draw the runs as an SVG document: one panel per `plot:` panel (or one with every recorded
/// signal), stacked, sharing the time axis; in a family every run of a signal is overlaid.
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
                title: None,
                signals: first.data.names.clone(),
                xlabel: Some("t".into()),
                ylabel: None,
            }];
            (&default_panel[..], title.to_string())
        }
    };
    let width = spec.and_then(|s| s.width).unwrap_or(900).clamp(200, 8000);
    let height = spec
        .and_then(|s| s.height)
        .unwrap_or(60 + 280 * panels.len() as u32)
        .clamp(150, 8000);

    let (t0, t1) = runs
        .iter()
        .flat_map(|r| r.data.t.iter().copied())
        .filter(|t| t.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
            (a.min(t), b.max(t))
        });
    let (t0, t1) = if t0.is_finite() && t1 > t0 {
        (t0, t1)
    } else {
        (0.0, 1.0)
    };

    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| format!("{}: drawing the plot: {e}", file.display());
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(&title, ("sans-serif", 20)).map_err(err)?;
        let areas = root.split_evenly((panels.len(), 1));
        for (panel, area) in panels.iter().zip(&areas) {
            // The series of this panel: (legend, colour, points).
            let mut series: Vec<Series> = Vec::new();
            for signal in &panel.signals {
                // A signal the family does not change (a setpoint) is drawn once, unlabelled.
                let same = runs.iter().all(|r| {
                    r.data.t == first.data.t && r.data.column(signal) == first.data.column(signal)
                });
                for run in runs.iter().take(if same { 1 } else { runs.len() }) {
                    let column = run.data.column(signal).ok_or_else(|| {
                        format!(
                            "{}: plot: signal `{signal}` is not recorded",
                            file.display()
                        )
                    })?;
                    let points = thin(&run.data.t, column, (t1 - t0) / width as f64);
                    let legend = match (&run.label, same) {
                        (Some(l), false) => format!("{signal} ({l})"),
                        _ => signal.clone(),
                    };
                    series.push((legend, PALETTE[series.len() % PALETTE.len()], points));
                }
            }
            let (lo, hi) = padded_range(series.iter().flat_map(|s| s.2.iter().map(|p| p.1)));
            let mut chart = ChartBuilder::on(area)
                .caption(panel.title.as_deref().unwrap_or(""), ("sans-serif", 16))
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(60)
                .build_cartesian_2d(t0..t1, lo..hi)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc(panel.xlabel.as_deref().unwrap_or("t"))
                .y_desc(panel.ylabel.as_deref().unwrap_or(""))
                .light_line_style(RGBColor(235, 235, 235))
                .bold_line_style(RGBColor(210, 210, 210))
                .label_style(("sans-serif", 12))
                .axis_desc_style(("sans-serif", 14))
                .draw()
                .map_err(err)?;
            for (legend, colour, points) in series {
                chart
                    .draw_series(LineSeries::new(points, colour.stroke_width(2)))
                    .map_err(err)?
                    .label(legend)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 22, y)], colour.stroke_width(2))
                    });
            }
            crate::plot::draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// The legend box every blocksim plot uses (white, translucent, grey border), at `position`.
pub fn draw_legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), String>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(|e| format!("drawing the legend: {e}"))
}

/// The finite points of a series, thinned for drawing: within each time bucket of width `dt`
/// (a fraction of a pixel) only the first, lowest, highest and last points are kept, so the
/// drawn curve is the same (jumps and peaks included) while the SVG stays small.
fn thin(t: &[f64], v: &[f64], dt: f64) -> Vec<(f64, f64)> {
    let points: Vec<(f64, f64)> = t
        .iter()
        .copied()
        .zip(v.iter().copied())
        .filter(|(t, v)| t.is_finite() && v.is_finite())
        .collect();
    if dt.is_nan() || dt <= 0.0 || points.len() < 8 {
        return points;
    }
    let mut out = Vec::with_capacity(points.len().min(4096));
    let mut start = 0;
    while start < points.len() {
        let bucket = (points[start].0 / dt).floor();
        let mut end = start + 1;
        while end < points.len() && (points[end].0 / dt).floor() == bucket {
            end += 1;
        }
        let chunk = &points[start..end];
        let lo = (0..chunk.len())
            .min_by(|&a, &b| chunk[a].1.total_cmp(&chunk[b].1))
            .unwrap_or(0);
        let hi = (0..chunk.len())
            .max_by(|&a, &b| chunk[a].1.total_cmp(&chunk[b].1))
            .unwrap_or(0);
        let mut keep = vec![0, lo, hi, chunk.len() - 1];
        keep.sort_unstable();
        keep.dedup();
        out.extend(keep.into_iter().map(|i| chunk[i]));
        start = end;
    }
    out
}

/// Write `svg` to `path` atomically.
pub fn write_svg(path: &Path, svg: &str) -> Result<(), String> {
    output::write_atomically(path, |mut file| {
        use io::Write as _;
        file.write_all(svg.as_bytes())
            .and_then(|()| file.flush())
            .map_err(|e| format!("{}: cannot write: {e}", path.display()))
    })
}

/// `blocksim run FILE [--family NAME=v1,...] [--plot out.svg] [--out base.csv]`: run once per
/// family value (or once), write one CSV per run when `--out` is given, and the plot when
/// `--plot` is given. `configure` turns a compiled model into its run options (the command
/// line's `--stop`, `--solver`, ...). `title`, if given, replaces the plot's title.
/// Where a family of runs goes: CSV base name, plot file, a title replacing the file's.
#[derive(Clone, Copy, Default)]
pub struct Targets<'a> {
    pub out: Option<&'a Path>,
    pub plot: Option<&'a Path>,
    pub title: Option<&'a str>,
}

pub fn run_family(
    file: &Path,
    sets: &[String],
    family: Option<&str>,
    targets: Targets<'_>,
    load: &dyn Fn(&[String]) -> Result<Model, String>,
    configure: &dyn Fn(&Model) -> Result<SimOptions, String>,
    mut hook: Option<&mut dyn sim::RunHook>,
) -> Result<(), String> {
    let Targets {
        out,
        plot,
        title: title_override,
    } = targets;
    let family = family.map(Family::parse).transpose()?;
    if family.is_some() && out.is_none() && plot.is_none() {
        return Err("--family needs --out base.csv (one CSV per value) or --plot FILE.svg".into());
    }
    let values: Vec<Option<String>> = match &family {
        Some(f) => f.values.iter().cloned().map(Some).collect(),
        None => vec![None],
    };
    let mut runs = Vec::with_capacity(values.len());
    let mut title = String::new();
    let mut plot_spec = None;
    for value in values {
        let mut sets = sets.to_vec();
        let label = match (&family, &value) {
            (Some(f), Some(v)) => {
                sets.push(format!("{}={v}", f.name));
                Some(f.label(v))
            }
            _ => None,
        };
        let mut model = load(&sets)?;
        let options = configure(&model)?;
        if model.record.is_empty() {
            return Err(format!(
                "{}: nothing to record (add a `record:` list)",
                file.display()
            ));
        }
        if runs.is_empty() {
            // Fail before the first run if the plot asks for a signal that is not recorded.
            let recorded: Vec<String> = model.record.iter().map(|(n, _)| n.clone()).collect();
            if plot.is_some() {
                check_signals(file, model.plot.as_ref(), &recorded)?;
            }
            title = model.name.clone();
            plot_spec = model.plot.clone();
        }
        let csv = match (out, &label) {
            (Some(base), Some(l)) => Some(family_csv_path(base, l)),
            (Some(base), None) => Some(base.to_path_buf()),
            (None, _) => None,
        };
        let data = run_to_memory(
            &mut model,
            &options,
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
        runs.push(PlotRun { label, data });
    }
    if let (Some(t), Some(spec)) = (title_override, plot_spec.as_mut()) {
        spec.title = Some(t.to_string());
    }
    let title = title_override.map(str::to_string).unwrap_or(title);
    if let Some(path) = plot {
        let svg = render_svg(file, &title, plot_spec.as_ref(), &runs)?;
        write_svg(path, &svg)?;
    }
    Ok(())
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
