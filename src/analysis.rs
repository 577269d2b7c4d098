//! `blocksim freq` and `blocksim linearize`: the command-line side of linear analysis.
//!
//! The numerics live in the engine ([`blocksim_engine::linear`], [`blocksim_engine::freq`]):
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

use std::io::{self, Write as _};
use std::path::{Path, PathBuf};

use clap::Args;

use plotters::prelude::*;

use blocksim_engine::freq::{self, Complex, Crossing, FreqResponse, LoopMeasures, Peak};
use blocksim_engine::linear::{self, json_string, BlockMode, InputPoint, Linearization};

use crate::output;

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
    /// Draw a Bode plot (magnitude and phase) as SVG. The CSV then goes only to --out.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// With --loop: print the measures as JSON.
    #[arg(long, requires = "loop_at")]
    pub json: bool,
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

/// Load, compile and linearize at the initial state or at `--at`.
fn linearization(file: &Path, set: &[String], at: Option<f64>) -> Result<Linearization, String> {
    let mut model = crate::load(file, set)?;
    let op = match at {
        None => linear::initial_operating_point(&mut model),
        Some(t) => linear::operating_point_at(&mut model, t),
    }
    .map_err(|e| e.to_string())?;
    Linearization::new(&model, &op).map_err(|e| e.to_string())
}

/// The frequency grid of `--omega` or `--omega-range`.
fn omegas(list: &[f64], range: Option<&str>) -> Result<Vec<f64>, String> {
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
        None => io::stdout()
            .lock()
            .write_all(text.as_bytes())
            .map_err(|e| e.to_string()),
    }
}

/// `blocksim freq`.
pub fn freq_command(args: &FreqArgs) -> Result<(), String> {
    let grid = omegas(&args.omega, args.omega_range.as_deref())?;
    let lin = linearization(&args.file, &args.set, args.at)?;
    let (resp, title) = match &args.loop_at {
        Some(name) => {
            let ls = freq::loop_transfer(&lin, name).map_err(|e| e.to_string())?;
            report_modes(lin.t, &ls.sys.modes);
            let l: Vec<Complex<f64>> = grid
                .iter()
                .map(|&w| ls.eval(w))
                .collect::<Result<_, _>>()
                .map_err(|e| e.to_string())?;
            let measures = freq::loop_measures(|w| ls.eval(w), &grid).map_err(|e| e.to_string())?;
            let text = if args.json {
                loop_json(name, lin.t, &grid, &measures, &ls.sys.modes)
            } else {
                loop_text(name, lin.t, &grid, &measures)
            };
            io::stdout()
                .lock()
                .write_all(text.as_bytes())
                .map_err(|e| e.to_string())?;
            let one = Complex::new(1.0, 0.0);
            let resp = FreqResponse {
                omega: grid.clone(),
                input: name.clone(),
                outputs: vec!["L".into(), "S".into(), "T".into()],
                values: vec![
                    l.clone(),
                    l.iter().map(|&v| one / (one + v)).collect(),
                    l.iter().map(|&v| v / (one + v)).collect(),
                ],
            };
            if let Some(out) = &args.out {
                emit(Some(out), &resp.to_csv())?;
            }
            (resp, format!("{}: loop opened at {name}", lin.name))
        }
        None => {
            let from = args.from.as_deref().unwrap_or_default();
            let sys = lin
                .system(&[InputPoint::additive(from)], &args.to)
                .map_err(|e| e.to_string())?;
            report_modes(lin.t, &sys.modes);
            let resp = freq::response(&sys, &grid).map_err(|e| e.to_string())?;
            if args.out.is_some() || args.plot.is_none() {
                emit(args.out.as_deref(), &resp.to_csv())?;
            }
            (resp, format!("{}: from {from}", lin.name))
        }
    };
    if let Some(path) = &args.plot {
        let svg = bode_svg(&title, &resp)?;
        emit(Some(path), &svg)?;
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

fn json_f(v: f64) -> String {
    if v.is_finite() {
        format!("{:?}", v + 0.0)
    } else {
        "null".into()
    }
}

fn crossing_json(c: &Crossing, key: &str) -> String {
    format!(
        "{{\"omega\": {}, \"{key}\": {}, \"re\": {}, \"im\": {}}}",
        json_f(c.omega),
        json_f(c.margin),
        json_f(c.l.re),
        json_f(c.l.im)
    )
}

fn peak_json(p: &Peak) -> String {
    format!(
        "{{\"value\": {}, \"omega\": {}, \"at_grid_end\": {}}}",
        json_f(p.value),
        json_f(p.omega),
        p.at_grid_end
    )
}

/// The loop report as JSON: `phase_margin` `{omega, deg, re, im}`, `gain_margin`
/// `{omega, db, re, im}` (or null), every crossing, `ms`/`mt` `{value, omega, at_grid_end}`.
fn loop_json(name: &str, t: f64, grid: &[f64], m: &LoopMeasures, modes: &[BlockMode]) -> String {
    let gc: Vec<String> = m
        .gain_crossovers
        .iter()
        .map(|c| crossing_json(c, "deg"))
        .collect();
    let pc: Vec<String> = m
        .phase_crossovers
        .iter()
        .map(|c| crossing_json(c, "db"))
        .collect();
    let modes: Vec<String> = modes
        .iter()
        .map(|b| {
            format!(
                "{{\"block\": {}, \"type\": {}, \"mode\": {}}}",
                json_string(&b.block),
                json_string(&b.kind),
                json_string(&b.mode)
            )
        })
        .collect();
    format!(
        "{{\n  \"loop\": {},\n  \"convention\": \"L = -(signal / injected input), negative feedback\",\n  \"t\": {},\n  \"omega_range\": [{}, {}, {}],\n  \"phase_margin\": {},\n  \"gain_margin\": {},\n  \"ms\": {},\n  \"mt\": {},\n  \"gain_crossovers\": [{}],\n  \"phase_crossovers\": [{}],\n  \"modes\": [{}]\n}}\n",
        json_string(name),
        json_f(t),
        json_f(grid[0]),
        json_f(grid[grid.len() - 1]),
        grid.len(),
        m.phase_margin.as_ref().map(|c| crossing_json(c, "deg")).unwrap_or_else(|| "null".into()),
        m.gain_margin.as_ref().map(|c| crossing_json(c, "db")).unwrap_or_else(|| "null".into()),
        peak_json(&m.ms),
        peak_json(&m.mt),
        gc.join(", "),
        pc.join(", "),
        modes.join(", ")
    )
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// A Bode plot: magnitude (dB) and unwrapped phase (degrees) over log ω, one curve per output.
fn bode_svg(title: &str, resp: &FreqResponse) -> Result<String, String> {
    let positive: Vec<usize> = (0..resp.omega.len())
        .filter(|&k| resp.omega[k] > 0.0)
        .collect();
    if positive.len() < 2 {
        return Err("--plot: a Bode plot needs at least two frequencies > 0".into());
    }
    let (w0, w1) = (
        resp.omega[positive[0]],
        resp.omega[*positive.last().unwrap_or(&0)],
    );
    let panels: [(&str, Vec<Vec<f64>>); 2] = [
        (
            "magnitude (dB)",
            (0..resp.outputs.len()).map(|o| resp.mag_db(o)).collect(),
        ),
        (
            "phase (deg)",
            (0..resp.outputs.len()).map(|o| resp.phase_deg(o)).collect(),
        ),
    ];
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 640)).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| format!("--plot: drawing: {e}");
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(err)?;
        let areas = root.split_evenly((2, 1));
        for ((ylabel, curves), area) in panels.iter().zip(&areas) {
            let (lo, hi) = crate::plot::padded_range(
                curves
                    .iter()
                    .flat_map(|c| positive.iter().map(move |&k| c[k])),
            );
            let mut chart = ChartBuilder::on(area)
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(60)
                .build_cartesian_2d((w0..w1).log_scale(), lo..hi)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("ω (rad/s)")
                .y_desc(*ylabel)
                .light_line_style(RGBColor(235, 235, 235))
                .bold_line_style(RGBColor(210, 210, 210))
                .label_style(("sans-serif", 12))
                .axis_desc_style(("sans-serif", 14))
                .draw()
                .map_err(err)?;
            for (o, curve) in curves.iter().enumerate() {
                let colour = PALETTE[o % PALETTE.len()];
                let points: Vec<(f64, f64)> = positive
                    .iter()
                    .map(|&k| (resp.omega[k], curve[k]))
                    .filter(|p| p.1.is_finite())
                    .collect();
                chart
                    .draw_series(LineSeries::new(points, colour.stroke_width(2)))
                    .map_err(err)?
                    .label(resp.outputs[o].clone())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 22, y)], colour.stroke_width(2))
                    });
            }
            crate::plot::draw_legend(&mut chart, SeriesLabelPosition::LowerLeft)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// `blocksim linearize`.
pub fn linearize_command(args: &LinearizeArgs) -> Result<(), String> {
    let lin = linearization(&args.file, &args.set, args.at)?;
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
