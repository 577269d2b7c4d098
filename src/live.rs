//! Live runs: `--realtime`, `--speed`, `--rig`, the overrun policy, Ctrl-C, and the virtual
//! rig as its own process (`blocksim rig serve`).

use std::cell::{Cell, RefCell};
use std::path::{Path, PathBuf};
use std::rc::Rc;

use clap::{Args, Subcommand};

use blocksim_engine::block::BlockError;
use blocksim_engine::load::spec::DiagramSpec;
use blocksim_engine::run::sim::RunHook;
use blocksim_hw::realtime::{OverrunPolicy, Pacer};

/// Options of `run` that make it live.
#[derive(Args, Clone, Debug, Default)]
pub struct LiveArgs {
    /// Pace the run to the wall clock (a monotonic clock: sleep, then a short spin).
    #[arg(long)]
    pub realtime: bool,
    /// Run K times faster than the wall clock (implies --realtime).
    #[arg(long, value_name = "K")]
    pub speed: Option<f64>,
    /// Point every `tom1a` block at this rig: sim, serial:/dev/ttyACM0[@BAUD], tcp:HOST:PORT,
    /// or auto (the one DIGICON uDAQ28/LT on USB; the candidates are listed when there are
    /// none or several).
    #[arg(long, value_name = "BACKEND")]
    pub rig: Option<String>,
    /// Set the `dialect` of every `tom1a` block: tom1a (the templates) or udaq28lt.
    #[arg(long, value_name = "DIALECT")]
    pub dialect: Option<String>,
    /// Write the run log of the diagram's `tom1a` block here, whatever its backend (the sim
    /// backend writes none unless asked); replaces the block's `log:`.
    #[arg(long, value_name = "FILE")]
    pub log: Option<PathBuf>,
    /// What a missed real-time deadline does: warn (count and go on) or abort:N (fail after N in a
    /// row).
    #[arg(long, value_name = "warn|abort:N", default_value = "warn")]
    pub overrun: String,
}

impl LiveArgs {
    /// Check the options; the pacer when the run is paced.
    pub fn pacer(&self) -> Result<Option<Pacer>, String> {
        if !self.realtime && self.speed.is_none() {
            blocksim_hw::realtime::declare_run_speed(None);
            return Ok(None);
        }
        let policy = parse_overrun(&self.overrun)?;
        let speed = self.speed.unwrap_or(1.0);
        // The rig blocks check it against the speed the rig reports.
        blocksim_hw::realtime::declare_run_speed(Some(speed));
        let pacer = Pacer::new(speed).map_err(|e| format!("--speed {speed}: {e}"))?;
        Ok(Some(pacer.with_policy(policy)))
    }

    /// The spec edit that `--rig` asks for, and a counter of the blocks it changed. `out` is
    /// `--out`: a diagram's relative `log:` goes into its directory.
    pub fn rig_edit(&self, out: Option<&Path>) -> Result<RigEdit, String> {
        let mut rig = self.rig.clone();
        if let Some(backend) = &mut rig {
            let given = backend.clone();
            *backend = blocksim_hw::cli::resolve_backend(&given).map_err(|e| e.to_string())?;
            if given.trim() == "auto" {
                blocksim_hw::console::line(&format!("--rig auto: the uDAQ28/LT is {backend}"));
            }
            blocksim_hw::Backend::parse(backend).map_err(|e| format!("--rig {given}: {e}"))?;
        }
        let log = match &self.log {
            None => None,
            Some(p) => Some(
                p.to_str()
                    .ok_or_else(|| format!("--log {}: not valid UTF-8", p.display()))?
                    .to_string(),
            ),
        };
        if let Some(d) = &self.dialect {
            blocksim_hw::cli::dialect_protocol(d).map_err(|e| format!("--dialect {d}: {e}"))?;
        }
        // `--out -` is stdout: no directory (the log then stays relative to the working
        // directory, and its absolute path is printed at the end of the run).
        // A bare file name is in the working directory already.
        let log_dir = out
            .filter(|p| p.as_os_str() != "-")
            .and_then(Path::parent)
            .filter(|d| !d.as_os_str().is_empty())
            .map(Path::to_path_buf);
        Ok(RigEdit {
            backend: rig,
            log_dir,
            dialect: self.dialect.clone(),
            changed: Cell::new(0),
            log,
            logged: Cell::new(0),
            logs: RefCell::new(Vec::new()),
        })
    }
}

/// Sets the `backend` (`--rig`) and the run log (`--log`) of every `tom1a` block, in every
/// file of the diagram, and notes the run logs the blocks will write.
pub struct RigEdit {
    backend: Option<String>,
    /// Where a relative `log:` of the diagram goes (the directory of `--out`).
    log_dir: Option<PathBuf>,
    dialect: Option<String>,
    changed: Cell<usize>,
    log: Option<String>,
    /// Blocks given `--log`.
    logged: Cell<usize>,
    logs: RefCell<Vec<PathBuf>>,
}

impl RigEdit {
    pub fn apply(&self, spec: &mut DiagramSpec) {
        if let Some(backend) = &self.backend {
            if let Ok(n) = blocksim_hw::cli::set_rig_backend(spec, backend) {
                self.changed.set(self.changed.get() + n);
            }
        }
        if let Some(dialect) = &self.dialect {
            blocksim_hw::cli::set_rig_dialect(spec, dialect);
        }
        if let Some(log) = &self.log {
            let n = blocksim_hw::cli::set_run_log(spec, log);
            self.logged.set(self.logged.get() + n);
        } else if let Some(dir) = &self.log_dir {
            blocksim_hw::cli::place_run_logs(spec, dir);
        }
        self.logs
            .borrow_mut()
            .extend(blocksim_hw::cli::run_logs(spec));
    }

    /// After a load: the run logs the diagram will write, to protect from the outputs;
    /// `--log` on a diagram with other than one `tom1a` block is an error.
    pub fn take_logs(&self) -> Result<Vec<PathBuf>, String> {
        if let Some(log) = &self.log {
            match self.logged.replace(0) {
                1 => {}
                0 => return Err(format!("--log {log}: the diagram has no `tom1a` block; nothing writes a run log")),
                n => return Err(format!("--log {log}: the diagram has {n} `tom1a` blocks and one log cannot take two rigs; give each block its own `log:` (with `sim_log: true` for the sim backend)")),
            }
        }
        Ok(std::mem::take(&mut *self.logs.borrow_mut()))
    }

    /// Warn when `--rig` was given to a diagram without a hardware block.
    pub fn warn_if_unused(&self) {
        if let Some(backend) = &self.backend {
            if self.changed.get() == 0 {
                blocksim_hw::console::line(&format!(
                    "warning: --rig {backend}: the diagram has no `tom1a` block; nothing talks to a rig"
                ));
            }
        }
    }
}

fn parse_idle_timeout(s: &str) -> Result<std::time::Duration, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 1e6 => Ok(std::time::Duration::from_secs_f64(v)),
        _ => Err(format!(
            "--idle-timeout {s}: expected a positive number of seconds (at most 1e6), e.g. 10"
        )),
    }
}

fn parse_overrun(s: &str) -> Result<OverrunPolicy, String> {
    if s == "warn" {
        return Ok(OverrunPolicy::Warn);
    }
    if let Some(n) = s.strip_prefix("abort:") {
        if let Ok(n) = n.parse::<u32>() {
            if n >= 1 {
                return Ok(OverrunPolicy::Abort(n));
            }
        }
    }
    Err(format!(
        "--overrun {s}: expected `warn` or `abort:N` with N >= 1 (abort after N overruns in a row)"
    ))
}

/// The run's callbacks: Ctrl-C, SIGTERM, SIGHUP and SIGQUIT end the run cleanly (every block's
/// `finish` runs, so the rig gets its safe state, and no result file is left half-written); a
/// paced run waits for the wall clock at every sample hit, or at every step when the diagram has
/// no sample time (the pacer's sleep itself gives way to a stop signal within a few ms).
pub struct LiveHook {
    pub pacer: Option<Pacer>,
    pub pace_each_step: bool,
    /// The one-line status of a paced run on a terminal (`None`: not shown).
    pub status: Option<StatusLine>,
    /// The clock starts at the second paced point: the first sample is where a hardware block
    /// connects and handshakes (an Arduino reboots when its port opens), and that time must not
    /// count as lateness.
    pub started: bool,
}

impl LiveHook {
    fn stop_check() -> Result<(), BlockError> {
        if blocksim_hw::stop_requested() {
            Err(BlockError(format!(
                "stopped by {}; the hardware blocks were sent their safe state",
                blocksim_hw::signals::stop_cause()
            )))
        } else {
            Ok(())
        }
    }

    fn pace(&mut self, t: f64) -> Result<(), BlockError> {
        if let (Some(status), Some(pacer)) = (self.status.as_mut(), self.pacer.as_ref()) {
            status.show(t, pacer.report().overruns);
        }
        if !std::mem::replace(&mut self.started, true) {
            return Ok(());
        }
        match self.pacer.as_mut() {
            Some(p) => p.wait_until(t).map_err(|e| BlockError(e.to_string())),
            None => Ok(()),
        }
    }

    /// The pacing statistics, for the end of the run (the status line is cleared first).
    pub fn report(&mut self) -> Option<String> {
        if let Some(status) = self.status.as_mut() {
            status.clear();
        }
        self.pacer.as_ref().map(|p| p.report().to_string())
    }
}

impl RunHook for LiveHook {
    fn at_sample_hit(&mut self, t: f64) -> Result<(), BlockError> {
        Self::stop_check()?;
        if !self.pace_each_step {
            self.pace(t)?;
        }
        Ok(())
    }

    fn after_step(&mut self, t: f64) -> Result<(), BlockError> {
        Self::stop_check()?;
        if self.pace_each_step {
            self.pace(t)?;
        }
        Ok(())
    }
}

/// `blocksim rig ...`
#[derive(Args)]
pub struct RigArgs {
    #[command(subcommand)]
    pub command: RigCommand,
}

// Parsed once per process: the size of the largest variant costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
pub enum RigCommand {
    /// Fit the paper's plant model to an open-loop step on the rig: bulb 0 for --baseline s,
    /// then --bulb % for --hold s at --fan %; prints the `params:` block (Ks, Td, the FOPDT
    /// pole a, T0) to paste into the Fig. 10 diagram. The rig gets its safe state at the end.
    Identify {
        /// The rig: auto, a device (/dev/ttyUSB0), serial:DEVICE[@BAUD] or tcp:HOST:PORT.
        rig: String,
        /// The dialect (tom1a or udaq28lt; auto: udaq28lt).
        #[arg(long, value_name = "DIALECT")]
        dialect: Option<String>,
        /// The rig's speed (a virtual rig's --speed; a real rig runs at 1).
        #[arg(long, default_value = "1")]
        speed: String,
        /// The step, % of bulb.
        #[arg(long, default_value_t = 50.0)]
        bulb: f64,
        /// The fan throughout, % (the paper's operating point: 5).
        #[arg(long, default_value_t = 5.0)]
        fan: f64,
        /// Bulb 0 before the step, s.
        #[arg(long, default_value_t = 5.0)]
        baseline: f64,
        /// How long the step is held, s.
        #[arg(long, default_value_t = 60.0)]
        hold: f64,
    },
    /// The first thing to run on a rig: connect, identify the dialect, read five samples and
    /// print them calibrated. Sends only the safe command (bulb 0, LED 0): nothing heats.
    Probe {
        /// The rig: auto (the one DIGICON uDAQ28/LT on USB), a device (/dev/ttyUSB0),
        /// serial:DEVICE[@BAUD] or tcp:HOST:PORT.
        rig: String,
        /// The dialect to speak (tom1a or udaq28lt); by default tom1a's hello is tried, then
        /// udaq28lt's start command (each at its own baud rate unless DEVICE@BAUD names one).
        #[arg(long, value_name = "DIALECT")]
        dialect: Option<String>,
    },
    /// Run the virtual TOM1A rig as its own process, speaking the protocol of hw/PROTOCOL.md.
    /// Prints the backend to give `--rig` (e.g. `tcp:127.0.0.1:5555` or `serial:/dev/pts/3`),
    /// then serves until SIGINT, SIGTERM, SIGHUP or SIGQUIT. One client at a time: another one
    /// is answered `E busy ...` and closed; a client silent for --idle-timeout is dropped.
    Serve {
        /// Listen on this TCP address (default 127.0.0.1:5555).
        #[arg(long, value_name = "ADDR", conflicts_with = "pty")]
        tcp: Option<String>,
        /// Serve on a pseudo-terminal instead, so the serial backend is exercised for real.
        #[arg(long)]
        pty: bool,
        /// Rig time per wall-clock second.
        #[arg(long, default_value = "1")]
        speed: String,
        /// The protocol: `tom1a` (hw/PROTOCOL.md's default templates) or `udaq28lt` (the
        /// uDAQ28/LT: `S<int>,<int>,<int>` commands 0..255, six raw integers in reply, with
        /// the default scale, order and calibration).
        #[arg(long, value_name = "DIALECT", default_value = "tom1a")]
        dialect: String,
        /// udaq28lt: the command's field order, e.g. bulb,led,fan (default bulb,fan,led).
        #[arg(long = "command-order", value_name = "ORDER")]
        command_order: Option<String>,
        /// udaq28lt: the reply's field order (default temperature,temperature_filtered,light,
        /// light_filtered,fan_current,fan_speed).
        #[arg(long = "reply-order", value_name = "ORDER")]
        reply_order: Option<String>,
        /// udaq28lt: command integers per percent (default 2.55).
        #[arg(long, value_name = "K")]
        scale: Option<String>,
        /// udaq28lt: calibration of the temperature, an expression of `raw` (default raw/40.96).
        #[arg(long = "cal-temperature", value_name = "EXPR")]
        cal_temperature: Option<String>,
        /// udaq28lt: calibration of the light (default raw/40.96).
        #[arg(long = "cal-light", value_name = "EXPR")]
        cal_light: Option<String>,
        /// udaq28lt: calibration of the fan current (default raw/81.91).
        #[arg(long = "cal-fan-current", value_name = "EXPR")]
        cal_fan_current: Option<String>,
        /// udaq28lt: calibration of the fan speed (default raw/1.67).
        #[arg(long = "cal-fan-speed", value_name = "EXPR")]
        cal_fan_speed: Option<String>,
        /// Fan level of the safe state, % (default 100; udaq28lt: 0, its `S0,0,0`).
        #[arg(long = "safe-fan")]
        safe_fan: Option<f64>,
        /// Seed of the measurement noise (same seed, same noise).
        #[arg(long, default_value = "1")]
        seed: u64,
        /// Measurement noise: true or false (readings stay quantized).
        #[arg(long, value_name = "true|false", default_value = "true", action = clap::ArgAction::Set)]
        noise: bool,
        /// Ambient temperature, °C.
        #[arg(long, value_name = "DEGC", default_value = "25")]
        ambient: f64,
        /// Initial temperature, °C (default: the ambient).
        #[arg(long = "initial-temperature", value_name = "DEGC")]
        initial_temperature: Option<f64>,
        /// Drop a TCP client that sends nothing for this many seconds (wall time), so that it
        /// cannot lock other clients out; the rig's watchdog has made it safe long before.
        #[arg(long = "idle-timeout", value_name = "SECONDS", default_value = "10")]
        idle_timeout: String,
    },
}

pub fn rig_command(args: &RigArgs) -> Result<(), String> {
    match &args.command {
        RigCommand::Identify {
            rig,
            dialect,
            speed,
            bulb,
            fan,
            baseline,
            hold,
        } => {
            blocksim_hw::install_stop_signal_handler().map_err(|e| e.to_string())?;
            let backend = blocksim_hw::cli::resolve_backend(rig).map_err(|e| e.to_string())?;
            let dialect = dialect.as_deref().unwrap_or(if rig.trim() == "auto" {
                "udaq28lt"
            } else {
                "tom1a"
            });
            let plan = blocksim_hw::identify::StepPlan {
                bulb: *bulb,
                fan: *fan,
                baseline: baseline.clamp(1.0, 600.0),
                hold: *hold,
                speed: blocksim_hw::cli::parse_speed(speed).map_err(|e| e.to_string())?,
                ..Default::default()
            };
            let params =
                blocksim_hw::cli::identify(&backend, dialect, &plan).map_err(|e| e.to_string())?;
            use std::io::Write as _;
            let mut stdout = std::io::stdout();
            let _ = stdout
                .write_all(params.as_bytes())
                .and_then(|()| stdout.flush());
            Ok(())
        }
        RigCommand::Probe { rig, dialect } => {
            blocksim_hw::install_stop_signal_handler().map_err(|e| e.to_string())?;
            let backend = blocksim_hw::cli::resolve_backend(rig).map_err(|e| e.to_string())?;
            let table = blocksim_hw::cli::probe(
                &backend,
                dialect.as_deref().or(
                    // `auto` found a uDAQ28/LT: no need to try the other dialect first.
                    (rig.trim() == "auto").then_some("udaq28lt"),
                ),
            )
            .map_err(|e| e.to_string())?;
            use std::io::Write as _;
            let mut stdout = std::io::stdout();
            let _ = stdout
                .write_all(table.as_bytes())
                .and_then(|()| stdout.flush());
            Ok(())
        }
        RigCommand::Serve {
            tcp,
            pty,
            speed,
            dialect,
            command_order,
            reply_order,
            scale,
            cal_temperature,
            cal_light,
            cal_fan_current,
            cal_fan_speed,
            safe_fan,
            seed,
            noise,
            ambient,
            initial_temperature,
            idle_timeout,
        } => {
            let speed = blocksim_hw::cli::parse_speed(speed).map_err(|e| e.to_string())?;
            let idle_timeout = parse_idle_timeout(idle_timeout)?;
            let mut protocol = blocksim_hw::cli::dialect_protocol(dialect)
                .map_err(|e| format!("--dialect {dialect}: {e}"))?;
            let settings: Vec<(&str, &str)> = [
                ("command_order", command_order),
                ("reply_order", reply_order),
                ("scale", scale),
                ("cal_temperature", cal_temperature),
                ("cal_light", cal_light),
                ("cal_fan_current", cal_fan_current),
                ("cal_fan_speed", cal_fan_speed),
            ]
            .into_iter()
            .filter_map(|(field, value)| value.as_deref().map(|v| (field, v)))
            .collect();
            blocksim_hw::cli::configure_dialect(&mut protocol, &settings)
                .map_err(|e| e.to_string())?;
            let safe_fan = safe_fan.unwrap_or(if protocol.udaq.is_some() { 0.0 } else { 100.0 });
            if !(0.0..=100.0).contains(&safe_fan) {
                return Err(format!("--safe-fan {safe_fan}: must lie in [0, 100] %"));
            }
            let model = blocksim_hw::model::ModelParams {
                seed: *seed,
                noise: *noise,
                ambient: *ambient,
                initial_temperature: *initial_temperature,
                ..Default::default()
            };
            model
                .validate()
                .map_err(|e| format!("--ambient/--initial-temperature: {e}"))?;
            blocksim_hw::install_stop_signal_handler().map_err(|e| e.to_string())?;
            let options = blocksim_hw::RigOptions {
                speed,
                safe_fan,
                idle_timeout,
                model,
                protocol,
                ..Default::default()
            };
            let mut server = if *pty {
                blocksim_hw::serve_pty(options)
            } else {
                blocksim_hw::serve_tcp(tcp.as_deref().unwrap_or("127.0.0.1:5555"), options)
            }
            .map_err(|e| e.to_string())?;
            // The first line of stdout is the backend, for scripts and tests.
            // Not println!: a closed stdout must not kill the server with a panic.
            use std::io::Write as _;
            let mut stdout = std::io::stdout();
            let _ = writeln!(stdout, "{}", server.backend()).and_then(|()| stdout.flush());
            blocksim_hw::cli::serve_until_stopped(&mut server).map_err(|e| e.to_string())
        }
    }
}

/// The last recorded row, shared by the recorder that sees it and the status line that shows it.
#[derive(Default)]
pub struct LastRow {
    /// Which columns are shown as `y` and `u`, and under what names.
    shown: Vec<(String, usize)>,
    values: Vec<f64>,
}

/// A paced run's one-line status on stderr, rewritten in place at most every [`STATUS_EVERY`]:
/// `t = 12.34 s  y = 31.02  u = 45.1  overruns 0`. Only on a terminal: a log file or a pipe
/// gets nothing (the pacer's report at the end says the same once).
pub struct StatusLine {
    last: Rc<RefCell<LastRow>>,
    printed: Option<std::time::Instant>,
}

/// How often the status line is rewritten.
pub const STATUS_EVERY: std::time::Duration = std::time::Duration::from_millis(200);

impl StatusLine {
    /// A status line if stderr is a terminal, and the row it reads (record through
    /// [`StatusRecorder`] with it).
    pub fn if_terminal() -> Option<(StatusLine, Rc<RefCell<LastRow>>)> {
        use std::io::IsTerminal as _;
        if !std::io::stderr().is_terminal() {
            return None;
        }
        let last = Rc::new(RefCell::new(LastRow::default()));
        Some((
            StatusLine {
                last: Rc::clone(&last),
                printed: None,
            },
            last,
        ))
    }

    fn show(&mut self, t: f64, overruns: u64) {
        if self.printed.is_some_and(|at| at.elapsed() < STATUS_EVERY) {
            return;
        }
        self.printed = Some(std::time::Instant::now());
        let last = self.last.borrow();
        let mut line = format!("\rt = {t:.2} s");
        for (name, k) in &last.shown {
            if let Some(v) = last.values.get(*k) {
                line.push_str(&format!("  {name} = {v:.4}"));
            }
        }
        line.push_str(&format!("  overruns {overruns}\x1b[K"));
        // A write error (stderr gone) must not end the run: the status is only a courtesy.
        let _ = std::io::Write::write_all(&mut std::io::stderr(), line.as_bytes());
    }

    fn clear(&mut self) {
        if self.printed.take().is_some() {
            let _ = std::io::Write::write_all(&mut std::io::stderr(), b"\r\x1b[K");
        }
    }
}

/// Passes every row on to `inner` and keeps the last one for the [`StatusLine`].
pub struct StatusRecorder<'a> {
    pub inner: &'a mut dyn blocksim_engine::Recorder,
    pub last: Rc<RefCell<LastRow>>,
}

impl blocksim_engine::Recorder for StatusRecorder<'_> {
    fn start(&mut self, names: &[String]) -> std::io::Result<()> {
        // `y` and `u`: the recorded signals of those names (or ending in `.y`, `.u`), else
        // the first two recorded.
        let find = |short: &str| {
            names.iter().position(|n| {
                n == short || n.ends_with(&format!(".{short}")) || n.ends_with(&format!("/{short}"))
            })
        };
        let shown: Vec<(String, usize)> = match (find("y"), find("u")) {
            (Some(y), Some(u)) => vec![(names[y].clone(), y), (names[u].clone(), u)],
            _ => names.iter().take(2).cloned().zip(0..).collect(),
        };
        self.last.borrow_mut().shown = shown;
        self.inner.start(names)
    }

    fn row(&mut self, t: f64, values: &[f64]) -> std::io::Result<()> {
        {
            let mut last = self.last.borrow_mut();
            last.values.clear();
            last.values.extend_from_slice(values);
        }
        self.inner.row(t, values)
    }

    fn finish(&mut self) -> std::io::Result<()> {
        self.inner.finish()
    }
}
