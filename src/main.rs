//! The `blocksim` command line: argument parsing, wiring the registries, printing.
//! Everything else lives in the library crates.

use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

use blocksim::registry;
use blocksim_engine::compile::{compile_from, Model};
use blocksim_engine::run::record::CsvRecorder;
use blocksim_engine::run::sim;

mod analysis;
mod block_docs;
mod figure;
mod gallery;
mod graph;
mod live;
mod output;
mod plot;
mod stdout;
mod study;
mod sweep;
#[cfg(feature = "view")]
mod view;

#[derive(Parser)]
#[command(
    name = "blocksim",
    version,
    about = "Simulate continuous-time block diagrams written as YAML",
    after_help = "`blocksim COMMAND --help` for a command's options. The diagram format, every command \
                  with examples and the docs: README.md (and docs/) of the repository."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// A directory to look for subsystem files in when they are not next to the file that
    /// includes them (repeatable; then the directories of BLOCKSIM_PATH).
    #[arg(long = "lib-path", value_name = "DIR", global = true)]
    lib_path: Vec<PathBuf>,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate a diagram and write the recorded signals as CSV.
    Run(RunArgs),
    /// Compile a diagram and print what the engine will run (or every error).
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
        /// As Markdown (docs/blocks.md is this output).
        #[arg(long)]
        markdown: bool,
        /// Write here instead of stdout (atomically).
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
    },
    /// The JSON Schema of the diagram format (draft-07), for completion in editors.
    ///
    /// Every block type with its fields, from the registry; schema/blocksim.schema.json is this
    /// output.
    Schema {
        /// Write here instead of stdout (atomically).
        #[arg(long, value_name = "FILE.json")]
        out: Option<PathBuf>,
    },
    /// A rig: `rig probe RIG` first, `rig identify RIG`; `rig serve` (the virtual TOM1A).
    Rig(live::RigArgs),
    /// Draw a diagram as a block-diagram picture (SVG) or Graphviz DOT.
    Graph(graph::GraphArgs),
    /// Regenerate every figure of docs/figures/ (byte for byte).
    Gallery(gallery::GalleryArgs),
    /// Frequency response (Bode, Nyquist, step) or loop margins; delays exact.
    Freq(analysis::FreqArgs),
    /// Linearize at an operating point: state space with internal delays, as JSON.
    Linearize(analysis::LinearizeArgs),
    /// Run a diagram over a parameter grid in parallel; tabulate measures.
    Sweep(sweep::SweepArgs),
    /// Join the shard tables of `sweep --shard I/N` into one table.
    Merge(sweep::MergeArgs),
    /// The paper's comparisons: `study robustness` (Fig. 7, 8), `study fig14`.
    Study(study::StudyArgs),
    /// Serve a live page of a diagram: scopes, parameter sliders, re-run on every change.
    #[cfg(feature = "view")]
    View(view::ViewArgs),
}

#[derive(Args)]
struct RunArgs {
    file: PathBuf,
    /// Override a parameter: NAME=EXPR (repeatable).
    #[arg(long = "set", value_name = "NAME=EXPR")]
    set: Vec<String>,
    /// Write the CSV here instead of stdout (`-`): a file atomically (a temporary file renamed
    /// at the end; through a symlink, its target), a device or FIFO directly.
    #[arg(long, value_name = "FILE.csv")]
    out: Option<PathBuf>,
    /// Stop time (overrides the file).
    #[arg(long)]
    stop: Option<f64>,
    /// Solver: euler, rk4, dopri5, rodas4 (stiff diagrams) or auto (switches between the two).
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
    /// Print run statistics (steps, evaluations, wall time of compile and simulate) to stderr;
    /// with --family, one report per run.
    #[arg(long)]
    stats: bool,
    #[command(flatten)]
    live: live::LiveArgs,
    /// Draw the recorded signals in the panels of the diagram's `plot:` section (one panel with
    /// every recorded signal without one); SVG, PNG or PDF by the extension. The CSV then goes
    /// only to --out, if given.
    #[arg(long, value_name = "FILE.svg|png|pdf")]
    plot: Option<PathBuf>,
    /// Run once per value (each as --set NAME=v), overlay the runs in --plot, write one CSV per
    /// run (--out base.csv -> base_NAME=v.csv).
    #[arg(long, value_name = "NAME=v1,v2,...")]
    family: Option<String>,
    /// Serve a page (its URL printed) whose scopes show each recorded row as it arrives
    /// (docs/view.md); the page stays up after the run until Ctrl-C.
    #[cfg(feature = "view")]
    #[arg(long)]
    view: bool,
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
    blocksim::set_lib_path(cli.lib_path.clone());
    // A signal that ends a command still removes its temporary output files (`run` and `rig
    // serve` replace this with the handler that stops the run cleanly).
    if let Err(e) = blocksim_hw::exit_cleanup::remove_on_fatal_signals() {
        eprintln!("warning: {e}");
    }
    let result = match cli.command {
        Command::Run(args) => run(args),
        Command::Check { file, set } => check(&file, &set),
        Command::Blocks {
            name,
            markdown,
            out,
        } => blocks(name.as_deref(), markdown, out.as_deref()),
        Command::Schema { out } => schema(out.as_deref()),
        Command::Rig(args) => live::rig_command(&args),
        Command::Graph(args) => graph::command(&args),
        Command::Gallery(args) => gallery::command(&args),
        Command::Freq(args) => analysis::freq_command(&args),
        Command::Linearize(args) => analysis::linearize_command(&args),
        Command::Sweep(args) => sweep::command(&args),
        Command::Merge(args) => sweep::merge_command(&args),
        Command::Study(args) => study::command(&args),
        #[cfg(feature = "view")]
        Command::View(args) => view::command(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // The reader of our stdout went away (`| head`): not a failure (src/stdout.rs).
        Err(_) if stdout::closed() => ExitCode::SUCCESS,
        Err(message) => {
            // Not eprintln!: a closed stderr must not turn a clean stop into a panic.
            // Messages quote user text: never raw control characters or whole files.
            blocksim_hw::console::line(&format!(
                "error: {}",
                blocksim_engine::error::printable(&message)
            ));
            // A run stopped by a signal ends as a shell expects: 128 + the signal's number.
            match blocksim_hw::stop_exit_code() {
                Some(code) => ExitCode::from(code),
                None => ExitCode::FAILURE,
            }
        }
    }
}

fn load(file: &Path, set: &[String]) -> Result<Model, String> {
    let overrides = parse_sets(set)?;
    let model = compile_from(
        &blocksim::diagram_source(),
        file,
        &overrides,
        &registry(),
        &|_| {},
    )
    .map_err(|e| e.to_string())?;
    // No result of this command may be written over a file it read.
    output::protect("a file of the diagram", model.files());
    Ok(model)
}

fn run(args: RunArgs) -> Result<(), String> {
    // Ctrl-C, SIGTERM, SIGHUP and SIGQUIT end the run through the engine (safe state, no
    // torn output file); SIGPIPE is ignored.
    blocksim_hw::install_stop_signal_handler().map_err(|e| e.to_string())?;
    let rig = args.live.rig_edit(args.out.as_deref())?;
    let load = |sets: &[String]| {
        let overrides = parse_sets(sets)?;
        let model = compile_from(
            &blocksim::diagram_source(),
            &args.file,
            &overrides,
            &registry(),
            &|spec| {
                rig.apply(spec);
                // The budgets as if the file said so: the checks at compile time see them.
                use blocksim_engine::load::spec::Value;
                if let Some(n) = args.max_steps {
                    spec.simulation.max_steps = Some(Value::Number(n.max(1) as f64));
                }
                if let Some(n) = args.max_rows {
                    spec.simulation.max_rows = Some(Value::Number(n.max(1) as f64));
                }
            },
        )
        .map_err(|e| e.to_string())?;
        // Neither --out nor --plot may be written over a file of the diagram or a run log.
        output::protect("a file of the diagram", model.files());
        output::protect("the run log of the diagram's rig", rig.take_logs()?);
        Ok::<Model, String>(model)
    };
    if args.plot.is_some() || args.family.is_some() {
        #[cfg(feature = "view")]
        if args.view {
            return Err("--view shows one run as it goes: it cannot be combined with --plot or --family (`blocksim view FILE --family ...` overlays a family)".into());
        }
        let configure = |model: &mut Model| apply_run_options(model, &args);
        let (out, plot) = (args.out.as_deref(), args.plot.as_deref());
        let paced = args.live.pacer()?;
        if paced.is_some() && args.family.is_some() {
            return Err("--family runs one simulation after another: it cannot be paced (--realtime, --speed)".into());
        }
        let mut hook = live::LiveHook {
            pacer: paced,
            pace_each_step: false,
            started: false,
            status: None,
        };
        // The first run's model (with --family, its first value's), compiled here, before any
        // run: the sample hits decide the pacing (at sample hits when the diagram has any,
        // every step otherwise), and the load registers the diagram's files, so an output
        // over one is refused before anything runs. run_family runs this model first and
        // compiles one per further value: N compiles for N runs. A load error is reported
        // where run_family would report it.
        let compile_started = std::time::Instant::now();
        let loaded = load(&plot::first_run_sets(&args.set, args.family.as_deref()));
        let compile = compile_started.elapsed();
        if loaded.is_err() && args.family.is_some() {
            // The first value does not compile (`--family x=1,2` of a name the diagram lacks):
            // run_family reports that, but an output over a file of the diagram is refused
            // first, so the files come from the diagram without the family's value.
            let _ = load(&args.set);
        }
        hook.pace_each_step = loaded
            .as_ref()
            .map(|m| m.sample_times().is_empty())
            .unwrap_or(true);
        // That load registered the diagram's files: refuse an output over one before any run.
        if args.family.is_some() && out.is_some_and(|p| p.as_os_str() == "-") {
            return Err("--family writes one CSV per value: `--out -` (stdout) cannot take them; give a base name (--out base.csv)".into());
        }
        for path in out.into_iter().chain(plot) {
            output::check_not_an_input(path)?;
        }
        let first = Some(loaded.map(|model| (model, compile)));
        let targets = plot::Targets {
            out,
            plot,
            title: None,
        };
        let reports = plot::run_family(
            &args.file,
            &args.set,
            args.family.as_deref(),
            targets,
            &load,
            &configure,
            first,
            Some(&mut hook),
        );
        if let Some(report) = hook.report() {
            blocksim_hw::console::line(&report);
        }
        rig.warn_if_unused();
        if args.stats {
            for r in reports.as_deref().unwrap_or_default() {
                print_stats(r.label.as_deref(), r.compile, r.simulate, &r.stats);
            }
        }
        return reports.map(|_| ());
    }
    let compile_started = std::time::Instant::now();
    let mut model = load(&args.set)?;
    let compile_time = compile_started.elapsed();
    rig.warn_if_unused();
    apply_run_options(&mut model, &args)?;
    if model.recorded().len() == 0 {
        blocksim_hw::console::line(&format!(
            "warning: {}: nothing to record (add a `record:` list)",
            args.file.display()
        ));
    }
    let pacer = args.live.pacer()?;
    #[cfg(feature = "view")]
    let viewed = args.view;
    #[cfg(not(feature = "view"))]
    let viewed = false;
    // A paced run without a page shows where it is on a terminal's status line.
    let (status, last_row) = match pacer.is_some() && !viewed {
        true => live::StatusLine::if_terminal().unzip(),
        false => (None, None),
    };
    let mut hook = live::LiveHook {
        pacer,
        pace_each_step: model.sample_times().is_empty(),
        started: false,
        status,
    };
    // `--view`: the page is up before the run starts, and every row goes to it as well.
    #[cfg(feature = "view")]
    let mut live_view = match args.view {
        true => Some(view::live(model.name().to_string(), model.plot().cloned())?),
        false => None,
    };
    let run_started = std::time::Instant::now();
    let mut simulate = |recorder: &mut dyn blocksim_engine::Recorder| {
        let mut with_status;
        let recorder: &mut dyn blocksim_engine::Recorder = match &last_row {
            Some(last) => {
                with_status = live::StatusRecorder {
                    inner: recorder,
                    last: std::rc::Rc::clone(last),
                };
                &mut with_status
            }
            None => recorder,
        };
        #[cfg(feature = "view")]
        if let Some((_, feed)) = live_view.as_mut() {
            let mut tee = plot::Tee {
                a: recorder,
                b: feed,
            };
            return sim::simulate_with(&mut model, &mut tee, Some(&mut hook))
                .map_err(|e| e.to_string());
        }
        sim::simulate_with(&mut model, recorder, Some(&mut hook)).map_err(|e| e.to_string())
    };
    let stats = match &args.out {
        None => simulate(&mut CsvRecorder::new(io::BufWriter::new(stdout::Stdout))),
        Some(path) => output::write_run(path, |file| {
            simulate(&mut CsvRecorder::new(io::BufWriter::new(file)))
        }),
    };
    let run_time = run_started.elapsed();
    if let Some(report) = hook.report() {
        blocksim_hw::console::line(&report);
    }
    #[cfg(feature = "view")]
    if let Some((server, mut feed)) = live_view {
        let status = match &stats {
            Ok(_) => hook.report().unwrap_or_else(|| "run finished".into()),
            Err(e) => format!("error: {e}"),
        };
        feed.end(&status);
        // A run stopped by Ctrl-C ends here; a finished one leaves its page up to look at.
        if !blocksim_hw::stop_requested() {
            blocksim_hw::console::line(&format!(
                "run ended; its page stays at {} until Ctrl-C",
                server.url()
            ));
            view::wait_for_stop();
        }
        drop(server);
    }
    let stats = stats?;
    if args.stats {
        print_stats(None, compile_time, run_time, &stats);
    }
    Ok(())
}

/// `--stats`: to stderr, the wall clock of a run's two phases (the run includes writing the
/// rows) and the solver's counts; `label` names the run of a family.
fn print_stats(
    label: Option<&str>,
    compile: std::time::Duration,
    simulate: std::time::Duration,
    stats: &sim::RunStats,
) {
    let prefix = label.map(|l| format!("{l}: ")).unwrap_or_default();
    // Not eprintln!: a closed stderr must not turn a finished run into a panic.
    blocksim_hw::console::line(&format!(
        "{prefix}compile {:.3} ms, simulate {:.3} ms",
        compile.as_secs_f64() * 1e3,
        simulate.as_secs_f64() * 1e3
    ));
    blocksim_hw::console::line(&format!(
        "{prefix}{} accepted steps, {} rejected, {} events, {} breakpoints, {} rhs evaluations, {} output evaluations, {} rows, at most {} landings queued, at most {} history segments",
        stats.accepted_steps,
        stats.rejected_steps,
        stats.events,
        stats.breakpoints,
        stats.rhs_evaluations,
        stats.output_evaluations,
        stats.rows,
        stats.max_pending_breakpoints,
        stats.max_history_segments
    ));
    if let Some(jacobian) = stats.jacobian {
        blocksim_hw::console::line(&format!("{prefix}jacobian: {jacobian}"));
    }
}

/// The run options: the file's, overridden by the command line and checked as a whole
/// (`Model::apply_overrides`, the one check of overrides), worded as flags.
fn apply_run_options(model: &mut Model, args: &RunArgs) -> Result<(), String> {
    let overrides = blocksim_engine::compile::options::OptionOverrides {
        stop: args.stop,
        solver: args.solver.clone(),
        rtol: args.rtol,
        atol: args.atol,
        step: args.step,
        output_step: args.output_step,
        max_rows: args.max_rows,
        max_steps: args.max_steps,
    };
    model
        .apply_overrides(&overrides)
        .map_err(|e| e.flag_message())
}

fn check(file: &Path, set: &[String]) -> Result<(), String> {
    let model = load(file, set)?;
    // What `run` would refuse before it starts, `check` refuses too.
    model.check_budgets().map_err(|e| e.to_string())?;
    let mut out = String::new();
    use std::fmt::Write as _;
    let o = model.options();
    let _ = writeln!(out, "{}: {}", file.display(), model.name());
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
        .transport_delays()
        .map(|(_, d)| d.delay)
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
    for (name, value) in model.parameters() {
        let _ = writeln!(out, "  {name} = {value}");
    }
    let _ = writeln!(
        out,
        "\n{} blocks, {} states, {} signals, {} zero-crossing functions; execution order:",
        model.num_blocks(),
        model.num_states(),
        model.num_signals(),
        model.num_zero_crossings()
    );
    for (k, &b) in model.execution_order().iter().enumerate() {
        let info = model.block(b);
        let inputs: Vec<String> = model
            .inputs(b)
            .iter()
            .map(|&s| model.signal_name(s))
            .collect();
        let _ = writeln!(
            out,
            "  {:>3}. {} ({}){}{}",
            k + 1,
            info.path(),
            info.kind(),
            if info.ports().states > 0 {
                format!(", {} states", info.ports().states)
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
    if model.transport_delays().len() > 0 {
        let _ = writeln!(out, "\ntransport delays:");
        for (b, d) in model.transport_delays() {
            let _ = writeln!(
                out,
                "  {}: delay {}, initial output {}",
                model.block(b).path(),
                d.delay,
                d.initial
            );
        }
    }
    if !model.sample_times().is_empty() {
        let _ = writeln!(out, "\nsample times:");
        for (b, ts) in model.sample_times() {
            let _ = writeln!(
                out,
                "  {}: every {} from offset {}",
                model.block(*b).path(),
                ts.period,
                ts.offset
            );
        }
    }
    // The run asks each block for its next switching time one at a time; list the first few.
    const LISTED: usize = 8;
    let _ = writeln!(
        out,
        "\nbreakpoints known in advance (the first {LISTED} per block; every jump is followed through the delays while it is sharper than a 5th-derivative discontinuity):"
    );
    let known = model.known_breakpoints(LISTED);
    for k in &known {
        let images: Vec<String> = k
            .images
            .iter()
            .map(|&(t, via)| format!("{t} (via {})", model.block(via).path()))
            .collect();
        let _ = writeln!(
            out,
            "  t = {} from {}{}",
            k.t,
            model.block(k.block).path(),
            if images.is_empty() {
                String::new()
            } else {
                format!("; first images {}", images.join(", "))
            }
        );
    }
    if known.is_empty() {
        let _ = writeln!(out, "  none");
    }
    let names: Vec<&str> = model.recorded().collect();
    let _ = writeln!(
        out,
        "\nrecorded: {}",
        if names.is_empty() {
            "nothing".to_string()
        } else {
            names.join(", ")
        }
    );
    stdout::write_all(out.as_bytes())
}

/// Write `text` to `out` atomically, or to stdout.
fn emit(out: Option<&Path>, text: &str) -> Result<(), String> {
    match out {
        Some(path) => graph::write_text(path, text),
        None => stdout::write_all(text.as_bytes()),
    }
}

fn schema(out: Option<&Path>) -> Result<(), String> {
    let schema = blocksim_engine::schema::diagram_schema(&registry());
    let mut text = serde_json::to_string_pretty(&schema).map_err(|e| e.to_string())?;
    text.push('\n');
    emit(out, &text)
}

fn blocks(name: Option<&str>, markdown: bool, out: Option<&Path>) -> Result<(), String> {
    let registry = registry();
    let mut text = String::new();
    use std::fmt::Write as _;
    // `blocks NAME` shows one type, or one function of expressions.
    let (types, functions): (Vec<_>, Vec<_>) = match name {
        None => (
            registry.types().collect(),
            registry.functions().entries().collect(),
        ),
        Some(n) => match (registry.get(n), registry.functions().entry(n)) {
            (Some(t), _) => (vec![t], Vec::new()),
            (None, Some(f)) => (Vec::new(), vec![f]),
            (None, None) => {
                return Err(format!(
                    "unknown block type `{n}`{}",
                    blocksim_engine::suggest::did_you_mean(
                        n,
                        registry.names().chain(registry.functions().names())
                    )
                ))
            }
        },
    };
    if markdown {
        return emit(out, &block_docs::markdown(&types, &functions));
    }
    for t in types {
        let _ = writeln!(text, "{}: {}", t.name, t.summary);
        let _ = writeln!(text, "  inputs:  {}", t.inputs);
        let _ = writeln!(text, "  outputs: {}", t.outputs);
        if !t.params.is_empty() {
            let _ = writeln!(text, "  parameters:");
            for p in t.params {
                let _ = writeln!(
                    text,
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
        text.push('\n');
    }
    if !functions.is_empty() {
        let _ = writeln!(text, "functions of expressions:");
        for f in functions {
            let kind = if f.is_polynomial() {
                "(a polynomial in s, only in a transfer function) "
            } else {
                ""
            };
            let _ = writeln!(text, "  {}({}): {kind}{}", f.name(), f.args(), f.doc());
        }
    }
    let _ = fs::metadata(".");
    emit(out, &text)
}
