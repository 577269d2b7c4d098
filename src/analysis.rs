//! `blocksim freq` and `blocksim linearize`: the command-line side of linear analysis.
//!
//! The numerics live in the engine ([`blocksim_engine::linear`], [`blocksim_engine::linear::freq`]):
//! a diagram is linearized at an operating point (its initial state, or the state a run reaches
//! at `--at T`), every transport delay stays an exact `e^(-sD)`, and responses are evaluated
//! exactly at `s = jω`. This module parses the options, picks the input points and outputs,
//! and writes CSV, text, JSON and Bode plots.
//!
//! * `blocksim freq FILE --from NAME --to NAME[,NAME...] (--omega LIST | --omega-range
//!   LO:HI:N)`: the response from an input point (a source block, replaced by the test input,
//!   or any named signal, where the test input is added) to the signals. CSV columns: `omega`,
//!   then per output `<name>_re,<name>_im,<name>_mag_db,<name>_phase_deg` (phase unwrapped).
//! * `blocksim freq FILE --loop NAME ...`: the loop opened at a signal, `L = -(signal / r)`
//!   (negative feedback), its gain and phase margins and `M_s`, `M_t` (text, or `--json`);
//!   `--out` writes the CSV of `L`, `S = 1/(1+L)` and `T = L/(1+L)` in the same format.
//! * `blocksim linearize FILE [--inputs ...] [--outputs ...] [--pade N] --out model.json`: the
//!   internal-delay state-space model (format in `docs/linearize-format.md`).

use std::io::Write as _;
use std::path::{Path, PathBuf};

use clap::Args;

use plotters::prelude::*;

use blocksim_engine::linear::freq::{self, Complex, Crossing, FreqResponse, LoopMeasures, Peak};
use blocksim_engine::linear::{self, BlockMode, InputPoint, Linearization};
use serde::Serialize;

use crate::{figure, output};

/// `blocksim freq`.
#[derive(Args, Debug)]
pub struct FreqArgs {
    pub file: PathBuf,
    /// Input point: a source block (replaced by the test input) or a signal (the test input is
    /// added to it).
    #[arg(
        long,
        value_name = "NAME",
        required_unless_present = "loop_at",
        conflicts_with = "loop_at"
    )]
    pub from: Option<String>,
    /// Output signals.
    #[arg(
        long,
        value_name = "NAME[,NAME...]",
        value_delimiter = ',',
        required_unless_present = "loop_at",
        conflicts_with = "loop_at"
    )]
    pub to: Vec<String>,
    /// Open the loop at this signal and report L(jω) = -(signal / test input), the gain and
    /// phase margins and M_s, M_t (negative-feedback convention).
    #[arg(long = "loop", value_name = "NAME")]
    pub loop_at: Option<String>,
    /// Angular frequencies (rad/s), increasing.
    #[arg(
        long,
        value_name = "W[,W...]",
        value_delimiter = ',',
        required_unless_present = "omega_range",
        conflicts_with = "omega_range"
    )]
    pub omega: Vec<f64>,
    /// N log-spaced angular frequencies from LO to HI (rad/s).
    #[arg(long = "omega-range", value_name = "LO:HI:N")]
    pub omega_range: Option<String>,
    /// Override a parameter: NAME=EXPR (repeatable).
    #[arg(long = "set", value_name = "NAME=EXPR")]
    pub set: Vec<String>,
    /// Linearize at the state a run reaches at this time (default: the initial state).
    #[arg(long, value_name = "T")]
    pub at: Option<f64>,
    /// Write the CSV here (atomically) instead of stdout.
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// Draw a Bode plot (magnitude, unwrapped phase; with --loop the margins marked); SVG, PNG
    /// or PDF by the extension. The CSV then goes only to --out.
    #[arg(long, value_name = "FILE.svg|png|pdf")]
    pub plot: Option<PathBuf>,
    /// Draw a Nyquist plot (Im against Re; with --loop L with -1 and the unit circle); SVG, PNG
    /// or PDF by the extension. The CSV then goes only to --out.
    #[arg(long, value_name = "FILE.svg|png|pdf")]
    pub nyquist: Option<PathBuf>,
    /// The step response of the linear model from --from to --to (a unit step at t = 0, every
    /// delay exact, over the diagram's run length), as a figure (SVG, PNG, PDF) or as CSV, by
    /// the extension.
    #[arg(long, value_name = "FILE.svg|png|pdf|csv", conflicts_with = "loop_at")]
    pub step: Option<PathBuf>,
    /// With --loop: print the measures as JSON.
    #[arg(long, requires = "loop_at")]
    pub json: bool,
    /// Print no loop report (set by `gallery`, which only wants the figures).
    #[arg(skip)]
    pub quiet: bool,
}

/// `blocksim linearize`.
#[derive(Args, Debug)]
pub struct LinearizeArgs {
    pub file: PathBuf,
    /// Input points (default: every source block).
    #[arg(long, value_name = "NAME[,NAME...]", value_delimiter = ',')]
    pub inputs: Vec<String>,
    /// Outputs (default: the recorded signals).
    #[arg(long, value_name = "NAME[,NAME...]", value_delimiter = ',')]
    pub outputs: Vec<String>,
    /// Override a parameter: NAME=EXPR (repeatable).
    #[arg(long = "set", value_name = "NAME=EXPR")]
    pub set: Vec<String>,
    /// Linearize at the state a run reaches at this time (default: the initial state).
    #[arg(long, value_name = "T")]
    pub at: Option<f64>,
    /// Replace every delay by its [N/N] Padé approximant (a delay-free, approximate model).
    #[arg(long, value_name = "N")]
    pub pade: Option<usize>,
    /// Write the JSON here (atomically) instead of stdout.
    #[arg(long, value_name = "FILE.json")]
    pub out: Option<PathBuf>,
}

/// Load, compile and linearize at the initial state or at `--at`; also the diagram's stop time.
fn linearization(
    file: &Path,
    set: &[String],
    at: Option<f64>,
) -> Result<(Linearization, f64), String> {
    let mut model = crate::load(file, set)?;
    let stop = model.options().stop;
    let op = match at {
        None => linear::initial_operating_point(&mut model),
        Some(t) => linear::operating_point_at(&mut model, t),
    }
    .map_err(|e| e.to_string())?;
    Ok((
        Linearization::new(&model, &op).map_err(|e| e.to_string())?,
        stop,
    ))
}

/// The frequency grid of `--omega` or `--omega-range` (also `blocksim view`'s).
pub(crate) fn omegas(list: &[f64], range: Option<&str>) -> Result<Vec<f64>, String> {
    let grid = match range {
        Some(text) => {
            let bad = || {
                format!("--omega-range {text}: expected LO:HI:N, e.g. --omega-range 1e-3:1e3:400")
            };
            let parts: Vec<&str> = text.split(':').collect();
            let [lo, hi, n] = parts.as_slice() else {
                return Err(bad());
            };
            let lo: f64 = lo.trim().parse().map_err(|_| bad())?;
            let hi: f64 = hi.trim().parse().map_err(|_| bad())?;
            let n: usize = n.trim().parse().map_err(|_| bad())?;
            freq::log_space(lo, hi, n).map_err(|e| format!("--omega-range {text}: {e}"))?
        }
        None => list.to_vec(),
    };
    freq::check_omegas(&grid).map_err(|e| e.to_string())?;
    Ok(grid)
}

/// Tell which nonlinear blocks were linearized in which mode.
fn report_modes(t: f64, modes: &[BlockMode]) {
    for m in modes {
        eprintln!(
            "note: at t = {t}, block `{}` ({}) is linearized in mode `{}` (the slope of that mode)",
            m.block, m.kind, m.mode
        );
    }
}

/// Write `text` to `path` atomically, or to stdout.
fn emit(path: Option<&Path>, text: &str) -> Result<(), String> {
    match path {
        Some(p) => output::write_atomically(p, |mut file| {
            file.write_all(text.as_bytes())
                .and_then(|()| file.flush())
                .map_err(|e| format!("{}: cannot write: {e}", p.display()))
        }),
        None => crate::stdout::write_all(text.as_bytes()),
    }
}

/// `blocksim freq`.
pub fn freq_command(args: &FreqArgs) -> Result<(), String> {
    // An unknown figure format fails before anything is computed or written.
    for (flag, path) in [("--plot", &args.plot), ("--nyquist", &args.nyquist)] {
        if let Some(p) = path {
            figure::Format::of(p).map_err(|e| format!("{flag} {e}"))?;
        }
    }
    if let Some(p) = &args.step {
        if !is_csv(p) {
            figure::Format::of(p).map_err(|e| format!("--step {e} (or .csv for the numbers)"))?;
        }
    }
    let grid = omegas(&args.omega, args.omega_range.as_deref())?;
    let (lin, stop) = linearization(&args.file, &args.set, args.at)?;
    let (resp, title, measures) = match &args.loop_at {
        Some(name) => {
            let ls = freq::loop_transfer(&lin, name).map_err(|e| e.to_string())?;
            report_modes(lin.t, &ls.sys.modes);
            let one = Complex::new(1.0, 0.0);
            // L, S = 1/(1+L), T = L/(1+L) on a grid.
            let lst = |grid: &[f64]| -> Result<Vec<Vec<Complex<f64>>>, String> {
                let l: Vec<Complex<f64>> = grid
                    .iter()
                    .map(|&w| ls.eval(w))
                    .collect::<Result<_, _>>()
                    .map_err(|e| e.to_string())?;
                Ok(vec![
                    l.iter().map(|&v| one / (one + v)).collect(),
                    l.iter().map(|&v| v / (one + v)).collect(),
                    l,
                ])
            };
            let mut values = lst(&grid)?;
            values.rotate_right(1);
            let measures = freq::loop_measures(|w| ls.eval(w), &grid).map_err(|e| e.to_string())?;
            let text = if args.json {
                loop_json(name, lin.t, &grid, &measures, &ls.sys.modes)
            } else {
                loop_text(name, lin.t, &grid, &measures)
            };
            let resp = FreqResponse {
                omega: grid.clone(),
                input: name.clone(),
                outputs: vec!["L".into(), "S".into(), "T".into()],
                values,
            };
            let coarse = coarse_unwraps(&grid, &resp.values, &|nearby| {
                let mut v = lst(nearby)?;
                v.rotate_right(1);
                Ok(v)
            })?;
            warn_coarse_unwraps(&resp, &coarse);
            if !args.quiet {
                crate::stdout::write_all(text.as_bytes())?;
            }
            if let Some(out) = &args.out {
                emit(Some(out), &resp.to_csv())?;
            }
            let title = format!("{}: loop opened at {name}", lin.name);
            (resp, title, Some(measures))
        }
        None => {
            let from = args.from.as_deref().unwrap_or_default();
            let sys = lin
                .system(&[InputPoint::additive(from)], &args.to)
                .map_err(|e| e.to_string())?;
            report_modes(lin.t, &sys.modes);
            let resp = freq::response(&sys, &grid).map_err(|e| e.to_string())?;
            let coarse = coarse_unwraps(&grid, &resp.values, &|nearby| {
                freq::response(&sys, nearby)
                    .map(|r| r.values)
                    .map_err(|e| e.to_string())
            })?;
            warn_coarse_unwraps(&resp, &coarse);
            let plotted = args.plot.is_some() || args.nyquist.is_some() || args.step.is_some();
            if args.out.is_some() || !plotted {
                emit(args.out.as_deref(), &resp.to_csv())?;
            }
            if let Some(path) = &args.step {
                step_response(&args.file, &lin, stop, &sys, from, path)?;
            }
            (resp, format!("{}: from {from}", lin.name), None)
        }
    };
    if let Some(path) = &args.plot {
        figure::write(path, &bode_svg(&title, &resp, measures.as_ref())?)?;
    }
    if let Some(path) = &args.nyquist {
        let svg = nyquist_svg(&title, &resp, args.loop_at.is_some())?;
        figure::write(path, &svg)?;
    }
    Ok(())
}

fn fmt_crossing_pm(c: &Crossing) -> String {
    format!("{:.4}° at ω = {:.6} rad/s", c.margin, c.omega)
}

fn fmt_crossing_gm(c: &Crossing) -> String {
    format!(
        "{:.4} dB (factor {:.6}) at ω = {:.6} rad/s",
        c.margin,
        10f64.powf(c.margin / 20.0),
        c.omega
    )
}

fn fmt_peak(p: &Peak) -> String {
    format!(
        "{:.6} ({:.4} dB) at ω = {:.6} rad/s{}",
        p.value,
        20.0 * p.value.log10(),
        p.omega,
        if p.at_grid_end {
            " (at the end of the grid: the true peak may lie outside it)"
        } else {
            ""
        }
    )
}

/// The loop report as text.
fn loop_text(name: &str, t: f64, grid: &[f64], m: &LoopMeasures) -> String {
    use std::fmt::Write as _;
    let mut o = String::new();
    let _ = writeln!(o, "loop opened at `{name}`, linearized at t = {t}");
    let _ = writeln!(o, "L = -({name} / r) with r injected into the consumers of `{name}` (negative feedback: S = 1/(1+L), T = L/(1+L))");
    let _ = writeln!(
        o,
        "grid: {} frequencies from {} to {} rad/s",
        grid.len(),
        grid[0],
        grid[grid.len() - 1]
    );
    let _ = writeln!(
        o,
        "phase margin: {}",
        m.phase_margin
            .as_ref()
            .map(fmt_crossing_pm)
            .unwrap_or_else(|| "none (|L| never crosses 1 on the grid)".into())
    );
    let _ = writeln!(
        o,
        "gain margin:  {}",
        m.gain_margin
            .as_ref()
            .map(fmt_crossing_gm)
            .unwrap_or_else(|| "none (L never crosses the negative real axis on the grid)".into())
    );
    let _ = writeln!(o, "M_s = max |1/(1+L)| = {}", fmt_peak(&m.ms));
    let _ = writeln!(o, "M_t = max |L/(1+L)| = {}", fmt_peak(&m.mt));
    if m.gain_crossovers.len() > 1 {
        let _ = writeln!(o, "all gain crossovers (|L| = 1):");
        for c in &m.gain_crossovers {
            let _ = writeln!(o, "  phase margin {}", fmt_crossing_pm(c));
        }
    }
    if m.phase_crossovers.len() > 1 {
        let _ = writeln!(o, "all phase crossovers (L on the negative real axis):");
        for c in &m.phase_crossovers {
            let _ = writeln!(o, "  gain margin {}", fmt_crossing_gm(c));
        }
    }
    let _ = writeln!(
        o,
        "(margins are read off the Nyquist curve L(jω) over the grid and assume nothing about stability: they hold for unstable open loops too; crossings closer together than the grid spacing can be missed)"
    );
    o
}

/// A gain crossover in the loop report: its phase margin in degrees.
#[derive(Serialize)]
struct GainCrossingDocument {
    omega: f64,
    deg: f64,
    re: f64,
    im: f64,
}

impl From<&Crossing> for GainCrossingDocument {
    fn from(c: &Crossing) -> Self {
        GainCrossingDocument {
            omega: c.omega,
            deg: c.margin,
            re: c.l.re,
            im: c.l.im,
        }
    }
}

/// A phase crossover in the loop report: its gain margin in dB.
#[derive(Serialize)]
struct PhaseCrossingDocument {
    omega: f64,
    db: f64,
    re: f64,
    im: f64,
}

impl From<&Crossing> for PhaseCrossingDocument {
    fn from(c: &Crossing) -> Self {
        PhaseCrossingDocument {
            omega: c.omega,
            db: c.margin,
            re: c.l.re,
            im: c.l.im,
        }
    }
}

#[derive(Serialize)]
struct PeakDocument {
    value: f64,
    omega: f64,
    at_grid_end: bool,
}

impl From<&Peak> for PeakDocument {
    fn from(p: &Peak) -> Self {
        PeakDocument {
            value: p.value,
            omega: p.omega,
            at_grid_end: p.at_grid_end,
        }
    }
}

/// The `freq --loop --json` document, member by member in its order.
#[derive(Serialize)]
struct LoopDocument<'a> {
    #[serde(rename = "loop")]
    name: &'a str,
    convention: &'static str,
    t: f64,
    /// First and last ω of the grid, and its number of points.
    omega_range: (f64, f64, usize),
    phase_margin: Option<GainCrossingDocument>,
    gain_margin: Option<PhaseCrossingDocument>,
    ms: PeakDocument,
    mt: PeakDocument,
    gain_crossovers: Vec<GainCrossingDocument>,
    phase_crossovers: Vec<PhaseCrossingDocument>,
    modes: &'a [BlockMode],
}

/// The loop report as JSON: `phase_margin` `{omega, deg, re, im}`, `gain_margin`
/// `{omega, db, re, im}` (or null), every crossing, `ms`/`mt` `{value, omega, at_grid_end}`.
fn loop_json(name: &str, t: f64, grid: &[f64], m: &LoopMeasures, modes: &[BlockMode]) -> String {
    linear::json::to_document(&LoopDocument {
        name,
        convention: "L = -(signal / injected input), negative feedback",
        t,
        omega_range: (grid[0], grid[grid.len() - 1], grid.len()),
        phase_margin: m.phase_margin.as_ref().map(Into::into),
        gain_margin: m.gain_margin.as_ref().map(Into::into),
        ms: (&m.ms).into(),
        mt: (&m.mt).into(),
        gain_crossovers: m.gain_crossovers.iter().map(Into::into).collect(),
        phase_crossovers: m.phase_crossovers.iter().map(Into::into).collect(),
        modes,
    })
}

/// The step of the phase axis's ticks: the smallest multiple of 45° (45, 90, 180, 360, ...)
/// that gives at most 8 intervals over `span` degrees.
fn phase_tick_step(span: f64) -> f64 {
    let mut step = 45.0;
    while span / step > 8.0 && step < 1e9 {
        step *= 2.0;
    }
    step
}

/// Linear interpolation of `values` over `ln ω` at `omega` (inside the grid).
fn interpolate_log(omegas: &[f64], values: &[f64], omega: f64) -> f64 {
    let k = omegas
        .partition_point(|&w| w < omega)
        .clamp(1, omegas.len() - 1);
    let (w0, w1) = (omegas[k - 1].ln(), omegas[k].ln());
    let f = if w1 > w0 {
        (omega.ln() - w0) / (w1 - w0)
    } else {
        0.0
    };
    values[k - 1] + f * (values[k] - values[k - 1])
}

/// A Bode plot: magnitude (dB) and unwrapped phase (degrees, ticks at multiples of 45°) over
/// log ω, one colour per output. With `margins` (a loop, output 0 is `L`), the gain crossover
/// of the phase margin and the phase crossover of the gain margin are marked: a dashed vertical
/// line through both panels, the margin itself as a bar from the 0 dB or -180° line to the curve.
fn bode_svg(
    title: &str,
    resp: &FreqResponse,
    margins: Option<&LoopMeasures>,
) -> Result<String, String> {
    let positive: Vec<usize> = (0..resp.omega.len())
        .filter(|&k| resp.omega[k] > 0.0)
        .collect();
    if positive.len() < 2 {
        return Err("--plot: a Bode plot needs at least two frequencies > 0".into());
    }
    let omegas: Vec<f64> = positive.iter().map(|&k| resp.omega[k]).collect();
    let (w0, w1) = (omegas[0], omegas[omegas.len() - 1]);
    let pick = |v: Vec<f64>| -> Vec<f64> { positive.iter().map(|&k| v[k]).collect() };
    let mags: Vec<Vec<f64>> = (0..resp.outputs.len())
        .map(|o| pick(resp.mag_db(o)))
        .collect();
    // For a loop the phase of L alone: the margins are read on it, and the phases of S and T
    // would only crowd it.
    let phased = if margins.is_some() {
        1
    } else {
        resp.outputs.len()
    };
    let phases: Vec<Vec<f64>> = (0..phased).map(|o| pick(resp.phase_deg(o))).collect();
    let colour = |o: usize| figure::PALETTE[o % figure::PALETTE.len()];
    let mut legend: Vec<figure::Entry> = resp
        .outputs
        .iter()
        .enumerate()
        .map(|(o, name)| figure::Entry::line(name.clone(), colour(o), figure::LineStyle::Solid))
        .collect();
    let marker = RGBColor(90, 90, 90);
    let pm = margins.and_then(|m| m.phase_margin);
    let gm = margins.and_then(|m| m.gain_margin);
    if let Some(c) = &pm {
        legend.push(figure::Entry::line(
            format!("PM {:.1}° at {:.3} rad/s", c.margin, c.omega),
            marker,
            figure::LineStyle::Dashed,
        ));
    }
    if let Some(c) = &gm {
        legend.push(figure::Entry::line(
            format!("GM {:.2} dB at {:.3} rad/s", c.margin, c.omega),
            marker,
            figure::LineStyle::Dotted,
        ));
    }
    let legend_w = figure::legend_width(&legend);
    let mut svg = String::new();
    let mut overlay = figure::Overlay::default();
    {
        let root = SVGBackend::with_string(&mut svg, (760 + legend_w, 640)).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| format!("--plot: drawing: {e}");
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(err)?;
        let areas = root.split_evenly((2, 1));
        let mut frames = Vec::new();
        for (panel, area) in areas.iter().enumerate() {
            let curves = if panel == 0 { &mags } else { &phases };
            let (mut lo, mut hi) = crate::plot::padded_range(curves.iter().flatten().copied());
            let step = phase_tick_step(hi - lo);
            if panel == 1 {
                lo = (lo / step).floor() * step;
                hi = (hi / step).ceil() * step;
            }
            let mut chart = ChartBuilder::on(area)
                .margin(10)
                .margin_right(legend_w + 14)
                .x_label_area_size(42)
                .y_label_area_size(66)
                .build_cartesian_2d((w0..w1).log_scale(), lo..hi)
                .map_err(err)?;
            let span = hi - lo;
            let formatter = |v: &f64| figure::tick_text(*v, span);
            let log_formatter = |v: &f64| figure::tick_text(*v, v.abs());
            let mut mesh = chart.configure_mesh();
            crate::plot::style_mesh(&mut mesh)
                .x_desc("ω [rad/s]")
                .y_desc(if panel == 0 {
                    "magnitude [dB]"
                } else {
                    "phase [deg]"
                })
                .x_label_formatter(&log_formatter)
                .y_label_formatter(&formatter);
            if panel == 1 {
                // Multiples of 45°, which plotters' own choice of ticks would not give.
                mesh.y_labels(0);
            }
            mesh.draw().map_err(err)?;
            let frame = figure::Frame::new(
                chart.plotting_area().get_pixel_range(),
                figure::Scale {
                    lo: w0,
                    hi: w1,
                    log: true,
                },
                figure::Scale { lo, hi, log: false },
            );
            if panel == 1 {
                let n = ((hi - lo) / step).round() as i64;
                let ticks: Vec<(f64, String)> = (0..=n)
                    .map(|k| {
                        let v = lo + k as f64 * step;
                        (v, figure::tick_text(v, span))
                    })
                    .collect();
                overlay.y_ticks(&frame, &ticks);
            }
            // The reference of the margins: 0 dB, and for a loop the -180° branch its phase
            // margin is measured from (the plotted phase is unwrapped: it may be -540°).
            let refs: Vec<f64> = if panel == 0 {
                vec![0.0]
            } else if let Some(c) = pm.as_ref() {
                let drawn = interpolate_log(&omegas, &phases[0], c.omega);
                vec![((drawn - c.margin + 180.0) / 360.0).round() * 360.0 - 180.0]
            } else if margins.is_some() {
                vec![-180.0]
            } else {
                Vec::new()
            };
            for r in refs.into_iter().filter(|r| *r >= lo && *r <= hi) {
                let (_, y) = frame.pixel((w0, r));
                overlay.line(
                    (frame.left, y),
                    (frame.right, y),
                    marker,
                    figure::LineStyle::Dashed,
                );
            }
            let drawn: Vec<figure::Curve> = curves
                .iter()
                .enumerate()
                .map(|(o, c)| figure::Curve {
                    title: resp.outputs[o].clone(),
                    points: omegas.iter().copied().zip(c.iter().copied()).collect(),
                    colour: colour(o),
                    dash: figure::LineStyle::Solid,
                    width: 1.8,
                })
                .collect();
            overlay.curves(&frame, &drawn);
            frames.push(frame);
        }
        let (mag, phase) = (frames[0], frames[1]);
        let in_view = |w: f64| w >= w0 && w <= w1;
        if let Some(c) = pm.as_ref().filter(|c| in_view(c.omega)) {
            let (x, _) = mag.pixel((c.omega, 0.0));
            overlay.line(
                (x, mag.top),
                (x, mag.bottom),
                marker,
                figure::LineStyle::Dashed,
            );
            overlay.line(
                (x, phase.top),
                (x, phase.bottom),
                marker,
                figure::LineStyle::Dashed,
            );
            // The branch of arg L at the crossover that the plotted (unwrapped) curve is on.
            let drawn = interpolate_log(&omegas, &phases[0], c.omega);
            let arg = c.l.arg().to_degrees();
            let at = arg + 360.0 * ((drawn - arg) / 360.0).round();
            let reference = at - c.margin;
            overlay.line(
                phase.pixel((c.omega, reference)),
                phase.pixel((c.omega, at)),
                RGBColor(0, 0, 0),
                figure::LineStyle::Solid,
            );
            overlay.dot(phase.pixel((c.omega, at)), 3.5, RGBColor(0, 0, 0));
        }
        if let Some(c) = gm.as_ref().filter(|c| in_view(c.omega)) {
            let (x, _) = mag.pixel((c.omega, 0.0));
            overlay.line(
                (x, mag.top),
                (x, mag.bottom),
                marker,
                figure::LineStyle::Dotted,
            );
            overlay.line(
                (x, phase.top),
                (x, phase.bottom),
                marker,
                figure::LineStyle::Dotted,
            );
            let at = 20.0 * c.l.norm().log10();
            overlay.line(
                mag.pixel((c.omega, 0.0)),
                mag.pixel((c.omega, at)),
                RGBColor(0, 0, 0),
                figure::LineStyle::Solid,
            );
            overlay.dot(mag.pixel((c.omega, at)), 3.5, RGBColor(0, 0, 0));
        }
        overlay.legend(mag.right + 14.0, mag.top, &legend);
        root.present().map_err(err)?;
    }
    Ok(overlay.finish(svg))
}

/// A Nyquist plot: `Im` against `Re` of each output over the grid, equal scales. For a loop (`L` only) the critical point -1 and the unit circle are drawn and
/// the view is the region around them (|L| <= 3), where margins are read: an integrating loop
/// goes to infinity at low ω and would squeeze it to a point.
fn nyquist_svg(title: &str, resp: &FreqResponse, is_loop: bool) -> Result<String, String> {
    let outputs: Vec<usize> = if is_loop {
        vec![0]
    } else {
        (0..resp.outputs.len()).collect()
    };
    let finite = |v: &Complex<f64>| v.re.is_finite() && v.im.is_finite();
    let mut view: Vec<(f64, f64)> = outputs
        .iter()
        .flat_map(|&o| resp.values[o].iter())
        .filter(|v| finite(v) && (!is_loop || v.norm() <= 3.0))
        .map(|v| (v.re, v.im))
        .collect();
    if is_loop {
        view.extend([(-1.0, 0.0), (0.0, 0.0), (1.0, 1.0), (-1.2, -1.2)]);
    }
    if view.is_empty() {
        return Err("--nyquist: no finite value to draw".into());
    }
    let (x0, x1) = crate::plot::padded_range(view.iter().map(|p| p.0));
    let (y0, y1) = crate::plot::padded_range(view.iter().map(|p| p.1));
    let colour = |o: usize| figure::PALETTE[o % figure::PALETTE.len()];
    let mut legend: Vec<figure::Entry> = outputs
        .iter()
        .map(|&o| figure::Entry::line(resp.outputs[o].clone(), colour(o), figure::LineStyle::Solid))
        .collect();
    legend.push(figure::Entry::heading(format!(
        "ω = {} .. {} rad/s",
        resp.omega[0],
        resp.omega[resp.omega.len() - 1]
    )));
    if is_loop {
        legend.push(figure::Entry::line(
            "|L| = 1",
            RGBColor(150, 150, 150),
            figure::LineStyle::Dashed,
        ));
        legend.push(figure::Entry::heading("cross: -1"));
    }
    let legend_w = figure::legend_width(&legend);
    let (width, height) = (800 + legend_w, 680);
    // Equal scales on both axes (a circle stays round): widen the narrower range to the shape
    // of the data area (the figure less its margins, label areas, caption and legend).
    let (area_w, area_h) = (
        (width - legend_w - 14 - 2 * 14 - 66) as f64,
        (height - 2 * 14 - 30 - 42) as f64,
    );
    let per_unit = (area_w / (x1 - x0)).min(area_h / (y1 - y0));
    let (xc, yc) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (x0, x1) = (xc - 0.5 * area_w / per_unit, xc + 0.5 * area_w / per_unit);
    let (y0, y1) = (yc - 0.5 * area_h / per_unit, yc + 0.5 * area_h / per_unit);
    let mut svg = String::new();
    let mut overlay = figure::Overlay::default();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| format!("--nyquist: drawing: {e}");
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 16))
            .margin(14)
            .margin_right(legend_w + 14)
            .x_label_area_size(42)
            .y_label_area_size(66)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        let (xs, ys) = (x1 - x0, y1 - y0);
        crate::plot::style_mesh(&mut chart.configure_mesh())
            .x_desc("Re")
            .y_desc("Im")
            .x_label_formatter(&|v| figure::tick_text(*v, xs))
            .y_label_formatter(&|v| figure::tick_text(*v, ys))
            .draw()
            .map_err(err)?;
        let frame = figure::Frame::new(
            chart.plotting_area().get_pixel_range(),
            figure::Scale {
                lo: x0,
                hi: x1,
                log: false,
            },
            figure::Scale {
                lo: y0,
                hi: y1,
                log: false,
            },
        );
        let mut curves = Vec::new();
        if is_loop {
            curves.push(figure::Curve {
                title: "|L| = 1".into(),
                points: (0..=360)
                    .map(|k| {
                        let a = (k as f64).to_radians();
                        (a.cos(), a.sin())
                    })
                    .collect(),
                colour: RGBColor(150, 150, 150),
                dash: figure::LineStyle::Dashed,
                width: 1.0,
            });
        }
        for &o in &outputs {
            curves.push(figure::Curve {
                title: resp.outputs[o].clone(),
                points: resp.values[o].iter().map(|v| (v.re, v.im)).collect(),
                colour: colour(o),
                dash: figure::LineStyle::Solid,
                width: 1.8,
            });
        }
        overlay.curves(&frame, &curves);
        if is_loop {
            let (x, y) = frame.pixel((-1.0, 0.0));
            let black = RGBColor(0, 0, 0);
            overlay.line((x - 6.0, y), (x + 6.0, y), black, figure::LineStyle::Solid);
            overlay.line((x, y - 6.0), (x, y + 6.0), black, figure::LineStyle::Solid);
        }
        overlay.legend(frame.right + 14.0, frame.top, &legend);
        root.present().map_err(err)?;
    }
    Ok(overlay.finish(svg))
}

/// Evaluates every output's response on a grid of ω.
type Responses<'a> = dyn Fn(&[f64]) -> Result<Vec<Vec<Complex<f64>>>, String> + 'a;

/// Where the unwrapped phase of each output cannot be trusted. Unwrapping picks the branch
/// nearest the previous point, which is wrong where the phase turns by more than 180° between
/// two grid points (a dead time on a coarse grid) — and then nothing in the wrapped values
/// shows it. The phase's slope does: it is measured at every grid point from a second
/// evaluation a relative 1e-7 higher (no wrap ambiguity over so short a step), and the turn it
/// predicts over each interval (trapezoid) is compared with the unwrapped one. Where they
/// differ by more than 90°, the grid is too coarse there. Returns, per output that has such an
/// interval, the frequency where the first one starts.
fn coarse_unwraps(
    omegas: &[f64],
    values: &[Vec<Complex<f64>>],
    evaluate: &Responses,
) -> Result<Vec<(usize, f64)>, String> {
    if omegas.len() < 2 {
        return Ok(Vec::new());
    }
    let nearby: Vec<f64> = omegas
        .iter()
        .map(|&w| if w != 0.0 { w * (1.0 + 1e-7) } else { 1e-12 })
        .collect();
    let shifted = evaluate(&nearby)?;
    let mut out = Vec::new();
    for (o, v) in values.iter().enumerate() {
        let slope: Vec<f64> = (0..v.len())
            .map(|k| (shifted[o][k] / v[k]).arg().to_degrees() / (nearby[k] - omegas[k]))
            .collect();
        let unwrapped = freq::unwrapped_phase_deg(v);
        let first = (1..v.len()).find(|&k| {
            let predicted = 0.5 * (slope[k - 1] + slope[k]) * (omegas[k] - omegas[k - 1]);
            let turned = unwrapped[k] - unwrapped[k - 1];
            (predicted - turned).abs() > 90.0
        });
        if let Some(k) = first {
            out.push((o, omegas[k - 1]));
        }
    }
    Ok(out)
}

/// Warn (stderr) where the grid is too coarse to unwrap the phase reliably.
fn warn_coarse_unwraps(resp: &FreqResponse, found: &[(usize, f64)]) {
    for &(o, w) in found {
        eprintln!(
            "warning: the phase of `{}` is unreliable from ω = {w} rad/s on: the grid is too coarse to unwrap it there (its slope says it turns by more than unwrapping can follow between grid points); give more frequencies, e.g. --omega-range {}:{}:{}",
            resp.outputs[o],
            resp.omega[0],
            resp.omega[resp.omega.len() - 1],
            4 * resp.omega.len()
        );
    }
}

fn is_csv(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
}

/// A number as YAML text that reads back to the same f64.
fn yaml_number(v: f64) -> String {
    format!("{:?}", v + 0.0)
}

/// A matrix as a YAML list of rows.
fn yaml_matrix(rows: usize, cols: usize, at: impl Fn(usize, usize) -> f64) -> String {
    let rows: Vec<String> = (0..rows)
        .map(|r| {
            let row: Vec<String> = (0..cols).map(|c| yaml_number(at(r, c))).collect();
            format!("[{}]", row.join(", "))
        })
        .collect();
    format!("[{}]", rows.join(", "))
}

/// The step response of a linear model (`--step`): the internal-delay state space of `sys`
/// written as a diagram — a unit step into a `state_space` block whose delay outputs return
/// through `transport_delay` blocks — and simulated by the engine, so the delays stay exact
/// (no Padé fit). The values are deviations from the operating point. Runs over the original
/// diagram's span (at rtol 1e-8); the figure or CSV goes to `path` by its extension.
fn step_response(
    file: &Path,
    lin: &Linearization,
    stop: f64,
    sys: &linear::LinearSystem,
    from: &str,
    path: &Path,
) -> Result<(), String> {
    let ss = sys.state_space().map_err(|e| e.to_string())?;
    let (ny, nd) = (ss.outputs.len(), ss.delays.len());
    if ss.a.nrows() == 0 {
        return Err(format!(
            "--step: the linear model from `{from}` has no state; its step response is the constant gain (see the CSV at ω → 0)"
        ));
    }
    if let Some(d) = ss.delays.iter().find(|d| d.delay <= 0.0) {
        return Err(format!(
            "--step: the internal delay of `{}` is {}; a step response needs positive delays",
            d.block, d.delay
        ));
    }
    let span = stop - lin.t;
    if span.is_nan() || span <= 0.0 {
        return Err(format!(
            "--step: the diagram stops at {stop}, not after the operating point at t = {}",
            lin.t
        ));
    }
    let mut yaml = String::new();
    use std::fmt::Write as _;
    let _ = writeln!(
        yaml,
        "name: \"{}: step response of the linear model from {from}\"",
        lin.name.replace('"', "'")
    );
    let _ = writeln!(
        yaml,
        "simulation: {{stop: {}, rtol: 1e-8, atol: 1e-12, output_step: {}}}",
        yaml_number(span),
        yaml_number(span / 1000.0)
    );
    let _ = writeln!(yaml, "blocks:");
    let _ = writeln!(
        yaml,
        "  step: {{type: step, time: 0, initial: 0, final: 1}}"
    );
    let inputs: Vec<String> = std::iter::once("step".to_string())
        .chain((0..nd).map(|j| format!("z{j}")))
        .collect();
    let _ = writeln!(
        yaml,
        "  model: {{type: state_space, a: {}, b: {}, c: {}, d: {}, in: [{}]}}",
        yaml_matrix(ss.a.nrows(), ss.a.ncols(), |r, c| ss.a[(r, c)]),
        yaml_matrix(ss.b.nrows(), ss.b.ncols(), |r, c| ss.b[(r, c)]),
        yaml_matrix(ss.c.nrows(), ss.c.ncols(), |r, c| ss.c[(r, c)]),
        yaml_matrix(ss.d.nrows(), ss.d.ncols(), |r, c| ss.d[(r, c)]),
        inputs.join(", ")
    );
    for (j, d) in ss.delays.iter().enumerate() {
        let _ = writeln!(
            yaml,
            "  z{j}: {{type: transport_delay, delay: {}, in: [model.out{}]}}",
            yaml_number(d.delay),
            ny + j + 1
        );
    }
    let outs: Vec<String> = (1..=ny).map(|k| format!("model.out{k}")).collect();
    let _ = writeln!(yaml, "record: [{}]", outs.join(", "));
    let labels: Vec<String> = outs
        .iter()
        .zip(&ss.outputs)
        .map(|(o, name)| format!("{o}: \"{}\"", name.replace('"', "'")))
        .collect();
    let _ = writeln!(
        yaml,
        "plot:\n  title: \"Step response of the linear model from {from}\"\n  panels:\n    - {{title: \"unit step at t = 0; deviations from the operating point at t = {}\", signals: [{}], labels: {{{}}}, xlabel: \"t\"}}",
        lin.t,
        outs.join(", "),
        labels.join(", ")
    );
    // Compiled from memory: the generated diagram is never a file (it includes none, so it
    // reads nothing and there is nothing of it to protect from the output).
    let mut model = blocksim_engine::compile::compile_str(&yaml, &[], &crate::registry())
        .map_err(|e| format!("--step: the generated model: {e}"))?;
    if is_csv(path) {
        let csv = crate::plot::run_to_memory(&mut model, None, None)?.0;
        let mut text = String::from("t");
        for name in &ss.outputs {
            text.push(',');
            text.push_str(name);
        }
        text.push('\n');
        for (k, t) in csv.t.iter().enumerate() {
            let _ = write!(text, "{t:?}");
            for c in &csv.columns {
                let _ = write!(text, ",{:?}", c[k] + 0.0);
            }
            text.push('\n');
        }
        return emit(Some(path), &text);
    }
    let (data, _) = crate::plot::run_to_memory(&mut model, None, None)?;
    let title = model.name().to_string();
    let svg = crate::plot::render_svg(
        file,
        &title,
        model.plot(),
        &[crate::plot::PlotRun { label: None, data }],
    )?;
    figure::write(path, &svg)
}

/// `blocksim linearize`.
pub fn linearize_command(args: &LinearizeArgs) -> Result<(), String> {
    let (lin, _) = linearization(&args.file, &args.set, args.at)?;
    let inputs: Vec<String> = if args.inputs.is_empty() {
        lin.source_names().to_vec()
    } else {
        args.inputs.clone()
    };
    let outputs: Vec<String> = if args.outputs.is_empty() {
        lin.recorded_names().to_vec()
    } else {
        args.outputs.clone()
    };
    if inputs.is_empty() {
        return Err(format!(
            "{}: the diagram has no source block; name the input points with --inputs",
            args.file.display()
        ));
    }
    if outputs.is_empty() {
        return Err(format!(
            "{}: nothing is recorded; name the outputs with --outputs",
            args.file.display()
        ));
    }
    let points: Vec<InputPoint> = inputs.iter().map(|n| InputPoint::additive(n)).collect();
    let sys = lin.system(&points, &outputs).map_err(|e| e.to_string())?;
    report_modes(lin.t, &sys.modes);
    let mut ss = sys.state_space().map_err(|e| e.to_string())?;
    if let Some(n) = args.pade {
        ss = ss.pade(n).map_err(|e| e.to_string())?;
    }
    emit(args.out.as_deref(), &ss.to_json())?;
    eprintln!(
        "{}: {} states, {} inputs, {} outputs, {} internal delays{}",
        args.file.display(),
        ss.states.len(),
        ss.inputs.len(),
        ss.outputs.len(),
        ss.delays.len(),
        ss.pade
            .map(|n| format!(" (delays replaced by [{n}/{n}] Padé approximants)"))
            .unwrap_or_default()
    );
    Ok(())
}
