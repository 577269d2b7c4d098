//! The `blocksim` command line: argument parsing, wiring the registries, printing.
//! Everything else lives in the library crates.

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

use blocksim::registry;
use blocksim_engine::compile::{compile_file, Model};
use blocksim_engine::options::SolverKind;
use blocksim_engine::record::CsvRecorder;
use blocksim_engine::sim;

mod analysis;
mod gallery;
mod graph;
mod live;
mod output;
mod plot;
mod study;
mod sweep;

#[derive(Parser)]
#[command(
    name = "blocksim",
    version,
    about = "Simulate continuous-time block diagrams written as YAML"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate a diagram and write the recorded signals as CSV.
    Run(RunArgs),
    /// Load and compile a diagram, then print what the engine will run (or every error).
    Check {
        file: PathBuf,
        /// Override a parameter: NAME=EXPR (repeatable).
        #[arg(long = "set", value_name = "NAME=EXPR")]
        set: Vec<String>,
    },
    /// List every block type with its ports and parameters.
    Blocks {
        /// Only this type.
        name: Option<String>,
    },
    /// The virtual TOM1A rig: `blocksim rig serve [--tcp ADDR | --pty]`.
    Rig(live::RigArgs),
    /// Draw a diagram as a block-diagram picture (SVG) or export it as Graphviz DOT.
    Graph(graph::GraphArgs),
    /// Regenerate every figure (responses and diagram pictures) into docs/figures/.
    Gallery(gallery::GalleryArgs),
    /// Frequency response from an input point to signals, or loop measures (--loop), exact for
    /// transport delays.
    Freq(analysis::FreqArgs),
    /// Linearize at an operating point: state space with internal delays, as JSON.
    Linearize(analysis::LinearizeArgs),
    /// Run a diagram over a parameter grid (in parallel) and tabulate performance measures.
    Sweep(sweep::SweepArgs),
    /// Join the shard tables of `sweep --shard I/N` into the table of the whole sweep.
    Merge(sweep::MergeArgs),
    /// The paper's controller comparisons: `study robustness` (Fig. 7, 8), `study fig14`.
    Study(study::StudyArgs),
}

#[derive(Args)]
struct RunArgs {
    file: PathBuf,
    /// Override a parameter: NAME=EXPR (repeatable).
    #[arg(long = "set", value_name = "NAME=EXPR")]
    set: Vec<String>,
    /// Write the CSV here (atomically: a temporary file renamed at the end) instead of stdout.
    #[arg(long, value_name = "FILE.csv")]
    out: Option<PathBuf>,
    /// Stop time (overrides the file).
    #[arg(long)]
    stop: Option<f64>,
    /// Solver: euler, rk4 or dopri5.
    #[arg(long)]
    solver: Option<String>,
    #[arg(long)]
    rtol: Option<f64>,
    #[arg(long)]
    atol: Option<f64>,
    /// Fixed step of euler and rk4.
    #[arg(long)]
    step: Option<f64>,
    /// Record on a uniform grid (from the dense output).
    #[arg(long = "output-step")]
    output_step: Option<f64>,
    /// Fail when the solver has taken this many steps (a budget that bounds any run).
    #[arg(long = "max-steps")]
    max_steps: Option<u64>,
    /// Fail when the run would record more rows than this (default 10^6).
    #[arg(long = "max-rows")]
    max_rows: Option<u64>,
    /// Print run statistics (steps, evaluations, wall time of compile and simulate) to stderr.
    #[arg(long)]
    stats: bool,
    #[command(flatten)]
    live: live::LiveArgs,
    /// Draw the recorded signals as SVG, in the panels of the diagram's `plot:` section (one
    /// panel with every recorded signal without one). The CSV then goes only to --out, if given.
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
    /// Run once per value (each as --set NAME=v), overlay the runs in --plot, write one CSV per
    /// run (--out base.csv -> base_NAME=v.csv).
    #[arg(long, value_name = "NAME=v1,v2,...")]
    family: Option<String>,
}

/// `NAME=EXPR` pairs.
fn parse_sets(sets: &[String]) -> Result<Vec<(String, String)>, String> {
    sets.iter()
        .map(|s| match s.split_once('=') {
            Some((name, value)) if !name.trim().is_empty() && !value.trim().is_empty() => {
                Ok((name.trim().to_string(), value.trim().to_string()))
            }
            _ => Err(format!("--set {s}: expected NAME=EXPR, e.g. --set Km=0.8")),
        })
        .collect()
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => run(args),
        Command::Check { file, set } => check(&file, &set),
        Command::Blocks { name } => blocks(name.as_deref()),
        Command::Rig(args) => live::rig_command(&args),
        Command::Graph(args) => graph::command(&args),
        Command::Gallery(args) => gallery::command(&args),
        Command::Freq(args) => analysis::freq_command(&args),
        Command::Linearize(args) => analysis::linearize_command(&args),
        Command::Sweep(args) => sweep::command(&args),
        Command::Merge(args) => sweep::merge_command(&args),
        Command::Study(args) => study::command(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            // Messages quote user text: never raw control characters or whole files.
            eprintln!("error: {}", blocksim_engine::error::printable(&message));
            ExitCode::FAILURE
        }
    }
}

fn load(file: &Path, set: &[String]) -> Result<Model, String> {
    let overrides = parse_sets(set)?;
    compile_file(file, &overrides, &registry()).map_err(|e| e.to_string())
}

fn run(args: RunArgs) -> Result<(), String> {
    // Ctrl-C and SIGTERM end the run through the engine (safe state, no torn output file).
    blocksim_hw::install_stop_signal_handler().map_err(|e| e.to_string())?;
    let rig = args.live.rig_edit()?;
    let load = |sets: &[String]| {
        let overrides = parse_sets(sets)?;
        blocksim_engine::compile::compile_file_with(&args.file, &overrides, &registry(), &|spec| {
            rig.apply(spec);
            // The budgets as if the file said so: the checks at compile time see them.
            use blocksim_engine::spec::Value;
            if let Some(n) = args.max_steps {
                spec.simulation.max_steps = Some(Value::Number(n.max(1) as f64));
            }
            if let Some(n) = args.max_rows {
                spec.simulation.max_rows = Some(Value::Number(n.max(1) as f64));
            }
        })
        .map_err(|e| e.to_string())
    };
    if args.plot.is_some() || args.family.is_some() {
        let configure = |model: &Model| run_options(model, &args);
        let (out, plot) = (args.out.as_deref(), args.plot.as_deref());
        let paced = args.live.pacer()?;
        if paced.is_some() && args.family.is_some() {
            return Err("--family runs one simulation after another: it cannot be paced (--realtime, --speed)".into());
        }
        let mut hook = live::LiveHook {
            pacer: paced,
            pace_each_step: false,
            started: false,
        };
        // Pace at sample hits when the diagram has any; every step otherwise.
        hook.pace_each_step = load(&args.set)
            .map(|m| m.discrete.is_empty())
            .unwrap_or(true);
        let targets = plot::Targets {
            out,
            plot,
            title: None,
        };
        let result = plot::run_family(
            &args.file,
            &args.set,
            args.family.as_deref(),
            targets,
            &load,
            &configure,
            Some(&mut hook),
        );
        if let Some(report) = hook.report() {
            eprintln!("{report}");
        }
        rig.warn_if_unused();
        return result;
    }
    let compile_started = std::time::Instant::now();
    let mut model = load(&args.set)?;
    let compile_time = compile_started.elapsed();
    rig.warn_if_unused();
    let options = run_options(&model, &args)?;
    if model.record.is_empty() {
        eprintln!(
            "warning: {}: nothing to record (add a `record:` list)",
            args.file.display()
        );
    }
    let mut hook = live::LiveHook {
        pacer: args.live.pacer()?,
        pace_each_step: model.discrete.is_empty(),
        started: false,
    };
    let run_started = std::time::Instant::now();
    let stats = match &args.out {
        None => {
            let stdout = io::stdout().lock();
            let mut recorder = CsvRecorder::new(io::BufWriter::new(stdout));
            sim::simulate_with(&mut model, &options, &mut recorder, Some(&mut hook))
                .map_err(|e| e.to_string())
        }
        Some(path) => output::write_atomically(path, |file| {
            let mut recorder = CsvRecorder::new(io::BufWriter::new(file));
            sim::simulate_with(&mut model, &options, &mut recorder, Some(&mut hook))
                .map_err(|e| e.to_string())
        }),
    };
    let run_time = run_started.elapsed();
    if let Some(report) = hook.report() {
        eprintln!("{report}");
    }
    let stats = stats?;
    if args.stats {
        // Wall clock of this process's two phases (the run includes writing the rows).
        eprintln!(
            "compile {:.3} ms, simulate {:.3} ms",
            compile_time.as_secs_f64() * 1e3,
            run_time.as_secs_f64() * 1e3
        );
        eprintln!(
            "{} accepted steps, {} rejected, {} events, {} breakpoints, {} rhs evaluations, {} output evaluations, {} rows",
            stats.accepted_steps,
            stats.rejected_steps,
            stats.events,
            stats.breakpoints,
            stats.rhs_evaluations,
            stats.output_evaluations,
            stats.rows
        );
    }
    Ok(())
}

/// The run options: the file's, overridden by the command line.
fn run_options(
    model: &Model,
    args: &RunArgs,
) -> Result<blocksim_engine::options::SimOptions, String> {
    let mut options = model.options.clone();
    if let Some(stop) = args.stop {
        options.stop = stop;
    }
    if let Some(name) = &args.solver {
        options.solver = SolverKind::parse(name).ok_or_else(|| {
            format!(
                "--solver {name}: unknown solver; valid: {}",
                SolverKind::NAMES.join(", ")
            )
        })?;
    }
    if let Some(v) = args.rtol {
        options.rtol = v;
    }
    if let Some(v) = args.atol {
        options.atol = v;
    }
    if let Some(v) = args.step {
        options.step = Some(v);
    }
    if let Some(v) = args.output_step {
        options.output_step = Some(v);
    }
    if let Some(v) = args.max_rows {
        options.max_rows = v.max(1);
    }
    if let Some(v) = args.max_steps {
        options.max_steps = v.max(1);
    }
    options
        .validate()
        .map_err(|(option, message)| format!("--{}: {message}", option.replace('_', "-")))?;
    Ok(options)
}

fn check(file: &Path, set: &[String]) -> Result<(), String> {
    let model = load(file, set)?;
    let mut out = String::new();
    use std::fmt::Write as _;
    let o = &model.options;
    let _ = writeln!(out, "{}: {}", file.display(), model.name);
    let _ = writeln!(
        out,
        "solver {} from {} to {}, rtol {}, atol {}{}{}",
        o.solver.name(),
        o.start,
        o.stop,
        o.rtol,
        o.atol,
        o.step.map(|s| format!(", step {s}")).unwrap_or_default(),
        o.output_step
            .map(|s| format!(", output every {s}"))
            .unwrap_or_default()
    );
    let dmin = model
        .delays
        .iter()
        .map(|d| d.delay)
        .filter(|&d| d > 0.0)
        .fold(f64::INFINITY, f64::min);
    let max_step = if o.solver.is_fixed_step() {
        o.max_step.unwrap_or(f64::INFINITY)
    } else {
        o.effective_max_step()
    };
    if dmin < max_step {
        let _ = writeln!(
            out,
            "max step {dmin} (the smallest transport delay: its output is never extrapolated)"
        );
    } else if max_step.is_finite() {
        let _ = writeln!(out, "max step {max_step}");
    }
    let _ = writeln!(out, "\nparameters:");
    for (name, value) in &model.scope.values {
        let _ = writeln!(out, "  {name} = {value}");
    }
    let _ = writeln!(
        out,
        "\n{} blocks, {} states, {} signals, {} zero-crossing functions; execution order:",
        model.blocks.len(),
        model.num_states(),
        model.num_signals(),
        model.num_zero_crossings()
    );
    for (k, &b) in model.order.iter().enumerate() {
        let info = &model.info[b];
        let inputs: Vec<String> = (model.input_offset[b]..model.input_offset[b + 1])
            .map(|i| model.signal_name(model.input_signal[i]))
            .collect();
        let _ = writeln!(
            out,
            "  {:>3}. {} ({}){}{}",
            k + 1,
            info.path,
            info.kind,
            if info.ports.states > 0 {
                format!(", {} states", info.ports.states)
            } else {
                String::new()
            },
            if inputs.is_empty() {
                String::new()
            } else {
                format!(" <- {}", inputs.join(", "))
            }
        );
    }
    if !model.delays.is_empty() {
        let _ = writeln!(out, "\ntransport delays:");
        for d in &model.delays {
            let _ = writeln!(
                out,
                "  {}: delay {}, initial output {}",
                model.info[d.block].path, d.delay, d.initial
            );
        }
    }
    if !model.discrete.is_empty() {
        let _ = writeln!(out, "\nsample times:");
        for (b, ts) in &model.discrete {
            let _ = writeln!(
                out,
                "  {}: every {} from offset {}",
                model.info[*b].path, ts.period, ts.offset
            );
        }
    }
    let _ = writeln!(
        out,
        "\nbreakpoints known in advance (images through delays up to depth {}):",
        o.delay_breakpoint_depth
    );
    if model.source_breakpoints.is_empty() {
        let _ = writeln!(out, "  none");
    }
    for (t, b) in &model.source_breakpoints {
        let images: Vec<String> = model.downstream_delays[*b]
            .iter()
            .map(|&d| {
                format!(
                    "{} (via {})",
                    t + model.delays[d].delay,
                    model.info[model.delays[d].block].path
                )
            })
            .collect();
        let _ = writeln!(
            out,
            "  t = {t} from {}{}",
            model.info[*b].path,
            if images.is_empty() {
                String::new()
            } else {
                format!("; first images {}", images.join(", "))
            }
        );
    }
    let names: Vec<&str> = model.record.iter().map(|(n, _)| n.as_str()).collect();
    let _ = writeln!(
        out,
        "\nrecorded: {}",
        if names.is_empty() {
            "nothing".to_string()
        } else {
            names.join(", ")
        }
    );
    io::stdout()
        .write_all(out.as_bytes())
        .map_err(|e| e.to_string())
}

fn blocks(name: Option<&str>) -> Result<(), String> {
    let registry = registry();
    let mut out = String::new();
    use std::fmt::Write as _;
    let types: Vec<_> = match name {
        None => registry.types().collect(),
        Some(n) => vec![registry.get(n).ok_or_else(|| {
            format!(
                "unknown block type `{n}`{}",
                blocksim_engine::suggest::did_you_mean(n, registry.names())
            )
        })?],
    };
    for t in types {
        let _ = writeln!(out, "{}: {}", t.name, t.summary);
        let _ = writeln!(out, "  inputs:  {}", t.inputs);
        let _ = writeln!(out, "  outputs: {}", t.outputs);
        if !t.params.is_empty() {
            let _ = writeln!(out, "  parameters:");
            for p in t.params {
                let _ = writeln!(
                    out,
                    "    {} ({}{}): {}",
                    p.name,
                    p.kind.describe(),
                    p.default
                        .map(|d| format!(", default {d}"))
                        .unwrap_or_default(),
                    p.doc
                );
            }
        }
        out.push('\n');
    }
    let _ = fs::metadata(".");
    io::stdout()
        .write_all(out.as_bytes())
        .map_err(|e| e.to_string())
}
