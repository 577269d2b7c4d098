//! The registration of `tom1a_model` and `tom1a`: their parameters read and checked, their
//! documentation (what `blocksim blocks` prints).

use std::path::PathBuf;
use std::time::Duration;

use blocksim_engine::block::Block;
use blocksim_engine::load::spec::Value;
use blocksim_engine::registry::{BlockArgs, BlockType, BuildError, ParamDoc, ParamKind, Registry};

use crate::error::HwError;
use crate::model::ModelParams;
use crate::protocol::{self, Protocol, Template};
use crate::rig::RigOptions;
use crate::transport::Backend;
use crate::udaq;

use super::{Tom1aBlock, Tom1aConfig, Tom1aModelBlock, DEFAULT_MAX_OUT_OF_SYNC, INPUTS};

fn flag(args: &BlockArgs, name: &str, default: bool) -> Result<bool, BuildError> {
    match args.value(name) {
        None => Ok(default),
        Some(Value::Bool(b)) => Ok(*b),
        Some(Value::Number(x)) if *x == 0.0 || *x == 1.0 => Ok(*x == 1.0),
        Some(other) => Err(BuildError::param(
            name,
            format!("expected true or false, found {}", other.kind()),
        )),
    }
}

fn positive(args: &BlockArgs, name: &str, default: f64) -> Result<f64, BuildError> {
    let v = args.finite_or(name, default)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(BuildError::param(
            name,
            format!("`{name}` must be > 0, got {v}"),
        ))
    }
}

fn whole(args: &BlockArgs, name: &str, default: u64) -> Result<u64, BuildError> {
    let v = args.finite_or(name, default as f64)?;
    if v >= 0.0 && v.fract() == 0.0 && v < 9.007e15 {
        Ok(v as u64)
    } else {
        Err(BuildError::param(
            name,
            format!("`{name}` must be a whole number >= 0, got {v}"),
        ))
    }
}

fn model_params(args: &BlockArgs) -> Result<ModelParams, BuildError> {
    let seed = args.finite_or("seed", 1.0)?;
    if !(seed >= 0.0 && seed.fract() == 0.0 && seed < 9.007e15) {
        return Err(BuildError::param(
            "seed",
            format!("`seed` must be a whole number >= 0, got {seed}"),
        ));
    }
    let initial_temperature = match args.opt_number("initial_temperature")? {
        None => None,
        Some(v) if v.is_finite() => Some(v),
        Some(v) => {
            return Err(BuildError::param(
                "initial_temperature",
                format!("`initial_temperature` must be finite, got {v}"),
            ))
        }
    };
    let p = ModelParams {
        seed: seed as u64,
        noise: flag(args, "noise", true)?,
        ambient: args.finite_or("ambient", 25.0)?,
        initial_temperature,
        ..ModelParams::default()
    };
    p.validate().map_err(BuildError::new)?;
    Ok(p)
}

fn build_tom1a_model(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    let p = model_params(args)?;
    let st = positive(args, "sample_time", 0.01)?;
    Ok(Box::new(
        Tom1aModelBlock::new(p, st).map_err(|m| BuildError::param("sample_time", m))?,
    ))
}

fn template_param(
    args: &BlockArgs,
    name: &str,
    default: &str,
    reply: bool,
) -> Result<Template, BuildError> {
    let text = args.text(name)?.unwrap_or(default);
    let t = if reply {
        Template::reply(text)
    } else {
        Template::command(text)
    };
    t.map_err(|e| BuildError::param(name, e.to_string()))
}

/// The run log the block writes: `log:` against a rig outside the process; with the in-process
/// `sim` backend only when `sim_log: true` asks for it (an offline run writes no file unasked).
fn run_log_path(args: &BlockArgs, backend: &Backend) -> Result<Option<PathBuf>, BuildError> {
    let sim_log = flag(args, "sim_log", false)?;
    let log = args.text("log")?.map(PathBuf::from);
    Ok(log.filter(|_| sim_log || *backend != Backend::Sim))
}

/// The fields of `dialect: udaq28lt` only.
const UDAQ_FIELDS: [&str; 8] = [
    "scale",
    "command_order",
    "reply_order",
    "cal_temperature",
    "cal_light",
    "cal_fan_current",
    "cal_fan_speed",
    "max_jump",
];

fn udaq_dialect(args: &BlockArgs) -> Result<udaq::Udaq, BuildError> {
    let scale = args.finite_or("scale", udaq::DEFAULT_SCALE)?;
    if !(scale > 0.0 && scale <= 1e6) {
        return Err(BuildError::param(
            "scale",
            format!("`scale` (command integers per percent) must be > 0, got {scale}; the drivers use 2.55 (100 % = 255)"),
        ));
    }
    let command_order = match args.text("command_order")? {
        None => [0, 1, 2],
        Some(t) => udaq::parse_order("command_order", t, &INPUTS)
            .map_err(|e| BuildError::param("command_order", e.to_string()))?,
    };
    let reply_order = match args.text("reply_order")? {
        None => udaq::DEFAULT_REPLY_ORDER,
        Some(t) => udaq::parse_order("reply_order", t, &udaq::READINGS)
            .map_err(|e| BuildError::param("reply_order", e.to_string()))?,
    };
    let mut calibration = udaq::Udaq::default().calibration;
    for (q, quantity) in udaq::QUANTITIES.iter().enumerate() {
        let field = format!("cal_{quantity}");
        if let Some(text) = args.text(&field)? {
            calibration[q] = udaq::Calibration::new(quantity, text)
                .map_err(|e| BuildError::param(&field, e.to_string()))?;
        }
    }
    Ok(udaq::Udaq {
        scale,
        command_order,
        reply_order,
        calibration,
    })
}

fn build_tom1a(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    let backend_text = args.text("backend")?.unwrap_or("sim");
    let mut backend =
        Backend::parse(backend_text).map_err(|e| BuildError::param("backend", e.to_string()))?;
    if args.text("dialect")? == Some("udaq28lt") && !backend_text.contains('@') {
        if let Backend::Serial { baud, .. } = &mut backend {
            *baud = crate::transport::UDAQ_BAUD;
        }
    }
    let limits = match args.numbers("limits")? {
        None => (0.0, 100.0),
        Some(v) if v.len() == 2 => (v[0], v[1]),
        Some(v) => {
            return Err(BuildError::param(
                "limits",
                format!("`limits` is [lo, hi]: two numbers, got {}", v.len()),
            ))
        }
    };
    let max_line = args.finite_or("max_line", protocol::DEFAULT_MAX_LINE as f64)?;
    if !(16.0..=65536.0).contains(&max_line) || max_line.fract() != 0.0 {
        return Err(BuildError::param(
            "max_line",
            format!("`max_line` must be a whole number in 16..=65536, got {max_line}"),
        ));
    }
    let udaq = match args.text("dialect")?.unwrap_or("tom1a") {
        "tom1a" => {
            for name in UDAQ_FIELDS {
                if args.value(name).is_some() {
                    return Err(BuildError::param(
                        name,
                        format!("`{name}` belongs to `dialect: udaq28lt`; the tom1a dialect is described by `command:` and `reply:` templates"),
                    ));
                }
            }
            None
        }
        "udaq28lt" => Some(udaq_dialect(args)?),
        other => {
            return Err(BuildError::param(
                "dialect",
                format!("unknown dialect `{other}`; valid: `tom1a` (the templates of hw/PROTOCOL.md) or `udaq28lt` (the DIGICON uDAQ28/LT: integer commands, six raw readings)"),
            ))
        }
    };
    if udaq.is_some() {
        for name in ["command", "reply"] {
            if args.value(name).is_some() {
                return Err(BuildError::param(
                    name,
                    format!("`dialect: udaq28lt` has no `{name}:` template: its lines are fixed (`command_order`, `reply_order`, `scale` and the `cal_*` fields configure them)"),
                ));
            }
        }
    }
    // The uDAQ28/LT has no identify line and no error line.
    let default_hello = udaq.is_none().then(|| protocol::DEFAULT_HELLO.to_string());
    let default_error = udaq
        .is_none()
        .then(|| protocol::DEFAULT_ERROR_PREFIX.to_string());
    let hello = match args.text("hello")? {
        None => default_hello,
        Some("") => None,
        Some(s) => Some(s.to_string()),
    };
    let proto = Protocol {
        command: template_param(args, "command", protocol::DEFAULT_COMMAND, false)?,
        reply: template_param(args, "reply", protocol::DEFAULT_REPLY, true)?,
        hello,
        hello_reply: args
            .text("hello_reply")?
            .unwrap_or(protocol::DEFAULT_HELLO_REPLY)
            .to_string(),
        error_prefix: match args.text("error_prefix")? {
            None => default_error,
            Some("") => None,
            Some(s) => Some(s.to_string()),
        },
        max_line: max_line as usize,
        udaq,
    };
    let is_udaq = proto.udaq.is_some();
    let max_jump = match args.numbers("max_jump")? {
        None if is_udaq => Some(udaq::DEFAULT_MAX_JUMP),
        None => None,
        Some(v) if v.len() == 2 && v.iter().all(|x| x.is_finite() && *x > 0.0) => {
            Some([v[0], v[1]])
        }
        Some(v) => {
            return Err(BuildError::param(
                "max_jump",
                format!("`max_jump` is [°C, %]: two positive numbers (the largest plausible change of a temperature and of a light reading between two samples), got {v:?}"),
            ))
        }
    };
    let log = run_log_path(args, &backend)?;
    let cfg = Tom1aConfig {
        backend,
        sample_time: positive(args, "sample_time", 0.02)?,
        timeout: Duration::from_secs_f64(positive(args, "timeout", 0.5)?.min(3600.0)),
        connect_timeout: Duration::from_secs_f64(
            positive(args, "connect_timeout", 5.0)?.min(3600.0),
        ),
        // The uDAQ28/LT's safe state is `S0,0,0`: everything off.
        safe_fan: args.finite_or("safe_fan", if is_udaq { 0.0 } else { 100.0 })?,
        limits,
        protocol: proto,
        max_out_of_sync: whole(args, "max_out_of_sync", DEFAULT_MAX_OUT_OF_SYNC)?,
        max_retries: whole(
            args,
            "max_retries",
            if is_udaq {
                udaq::DEFAULT_MAX_RETRIES
            } else {
                0
            },
        )?,
        max_jump,
        log,
        sim: RigOptions::default(),
    };
    // The virtual rig speaks the protocol the block is configured for, and its watchdog
    // uses the same safe fan level.
    let cfg = Tom1aConfig {
        sim: RigOptions {
            model: model_params(args)?,
            protocol: cfg.protocol.clone(),
            safe_fan: cfg.safe_fan,
            ..RigOptions::default()
        },
        ..cfg
    };
    Ok(Box::new(Tom1aBlock::new(cfg).map_err(|e| match e {
        HwError::Config(m) => BuildError::new(m),
        other => BuildError::new(other.to_string()),
    })?))
}

const MODEL_PARAMS: [ParamDoc; 4] = [
    ParamDoc {
        name: "seed",
        kind: ParamKind::Number,
        default: Some("1"),
        doc: "seed of the measurement noise (whole number); same seed, same run",
    },
    ParamDoc {
        name: "noise",
        kind: ParamKind::Boolean,
        default: Some("true"),
        doc: "measurement noise on (true or 1) or off (false or 0); readings stay quantized",
    },
    ParamDoc {
        name: "ambient",
        kind: ParamKind::Number,
        default: Some("25"),
        doc: "ambient temperature, °C",
    },
    ParamDoc {
        name: "initial_temperature",
        kind: ParamKind::Number,
        default: None,
        doc: "initial temperature, °C (both thermal modes at the matching equilibrium); default: ambient",
    },
];

const TOM1A_MODEL_PARAMS: [ParamDoc; 5] = [
    ParamDoc {
        name: "sample_time",
        kind: ParamKind::Number,
        default: Some("0.01"),
        doc: "sample period, s (keep it well below the 0.3 s dead time)",
    },
    MODEL_PARAMS[0],
    MODEL_PARAMS[1],
    MODEL_PARAMS[2],
    MODEL_PARAMS[3],
];

const TOM1A_PARAMS: [ParamDoc; 29] = [
    ParamDoc {
        name: "dialect",
        kind: ParamKind::Text,
        default: Some("tom1a"),
        doc: "`tom1a`: the `command:`/`reply:` templates; `udaq28lt`: the DIGICON uDAQ28/LT (`S<bulb>,<fan>,<led>` integers 0..255, six raw readings calibrated by the `cal_*` fields, extra outputs temperature_filtered, light_filtered, fan_current; no hello, safe state `S0,0,0`)",
    },
    ParamDoc {
        name: "scale",
        kind: ParamKind::Number,
        default: Some("2.55"),
        doc: "udaq28lt: command integers per percent (round(percent*scale), clamped to 0..255)",
    },
    ParamDoc {
        name: "command_order",
        kind: ParamKind::Text,
        default: Some("bulb,fan,led"),
        doc: "udaq28lt: the order of the three command fields on the wire (one C driver writes `bulb,led,fan`)",
    },
    ParamDoc {
        name: "reply_order",
        kind: ParamKind::Text,
        default: Some("temperature,temperature_filtered,light,light_filtered,fan_current,fan_speed"),
        doc: "udaq28lt: the order of the six reply fields on the wire",
    },
    ParamDoc {
        name: "cal_temperature",
        kind: ParamKind::Text,
        default: Some("raw/40.96"),
        doc: "udaq28lt: °C from the raw integer of both temperature channels, an expression of `raw` (another driver: raw/28.6705)",
    },
    ParamDoc {
        name: "cal_light",
        kind: ParamKind::Text,
        default: Some("raw/40.96"),
        doc: "udaq28lt: light % from the raw integer of both light channels (another driver: raw/40.95)",
    },
    ParamDoc {
        name: "cal_fan_current",
        kind: ParamKind::Text,
        default: Some("raw/81.91"),
        doc: "udaq28lt: fan current from its raw integer (another driver: raw/81.92)",
    },
    ParamDoc {
        name: "cal_fan_speed",
        kind: ParamKind::Text,
        default: Some("raw/1.67"),
        doc: "udaq28lt: fan rpm from its raw integer (another driver: raw)",
    },
    ParamDoc {
        name: "max_retries",
        kind: ParamKind::Number,
        default: Some("0 (udaq28lt: 20)"),
        doc: "malformed reply lines retried per sample (the command sent again), each counted and reported; one more ends the run",
    },
    ParamDoc {
        name: "max_jump",
        kind: ParamKind::NumberList,
        default: Some("[5, 50]"),
        doc: "udaq28lt: [°C, %]: a temperature or light reading that changes more than this between two samples is held at its last value, counted and reported; 10 held samples in a row end the run",
    },
    ParamDoc {
        name: "backend",
        kind: ParamKind::Text,
        default: Some("sim"),
        doc: "`sim` (virtual rig over the real protocol), `serial:/dev/ttyACM0[@115200]`, or `tcp:HOST:PORT`",
    },
    ParamDoc {
        name: "sample_time",
        kind: ParamKind::Number,
        default: Some("0.02"),
        doc: "sample period, s: commands are held between hits, readings sampled and held; below the rig's 1 s watchdog",
    },
    ParamDoc {
        name: "timeout",
        kind: ParamKind::Number,
        default: Some("0.5"),
        doc: "reply timeout per sample, s; no reply in time ends the run with an error (safe state sent)",
    },
    ParamDoc {
        name: "connect_timeout",
        kind: ParamKind::Number,
        default: Some("5"),
        doc: "time for the hello handshake after opening, s (an Arduino reboots when its port is opened)",
    },
    ParamDoc {
        name: "safe_fan",
        kind: ParamKind::Number,
        default: Some("100 (udaq28lt: 0)"),
        doc: "fan level of the safe state sent at the end of every run (bulb 0, LED 0), %",
    },
    ParamDoc {
        name: "limits",
        kind: ParamKind::NumberList,
        default: Some("[0, 100]"),
        doc: "[lo, hi]: every command is clamped to this range, each clamped sample counted and reported",
    },
    ParamDoc {
        name: "command",
        kind: ParamKind::Text,
        default: Some(protocol::DEFAULT_COMMAND),
        doc: "set-command template: {bulb}, {fan}, {led} with optional {x:.N} decimals, {{ }} literal braces",
    },
    ParamDoc {
        name: "reply",
        kind: ParamKind::Text,
        default: Some(protocol::DEFAULT_REPLY),
        doc: "reply template: {temperature} (required), {light}, {fan_speed}, {_} skips a token; spaces match any run of spaces",
    },
    ParamDoc {
        name: "hello",
        kind: ParamKind::Text,
        default: Some(protocol::DEFAULT_HELLO),
        doc: "identify line sent after connecting; empty string: no handshake",
    },
    ParamDoc {
        name: "hello_reply",
        kind: ParamKind::Text,
        default: Some(protocol::DEFAULT_HELLO_REPLY),
        doc: "prefix of the answer to `hello`; other lines are skipped during the handshake",
    },
    ParamDoc {
        name: "error_prefix",
        kind: ParamKind::Text,
        default: Some(protocol::DEFAULT_ERROR_PREFIX),
        doc: "a reply `E <message>` is an error from the firmware; empty string: none",
    },
    ParamDoc {
        name: "max_line",
        kind: ParamKind::Number,
        default: Some("256"),
        doc: "maximum line length in bytes; a longer line is an error",
    },
    ParamDoc {
        name: "max_out_of_sync",
        kind: ParamKind::Number,
        default: Some("10"),
        doc: "reply lines that answered no command (already there before a command: duplicates, late answers, debug prints) tolerated in a run; each is counted and reported, one more ends the run with an error (safe state sent)",
    },
    ParamDoc {
        name: "log",
        kind: ParamKind::Text,
        default: None,
        doc: "run log path (CSV: t, wall, commands, readings, latency_ms, jitter_ms), one complete line per sample, written unbuffered; for the tcp and serial backends (sim: see sim_log); a file that is not a previous run log is never overwritten, and a log in use by another run is refused",
    },
    ParamDoc {
        name: "sim_log",
        kind: ParamKind::Boolean,
        default: Some("false"),
        doc: "also write the `log:` with the sim backend (true or 1); by default an offline run writes no log",
    },
    MODEL_PARAMS[0],
    MODEL_PARAMS[1],
    MODEL_PARAMS[2],
    MODEL_PARAMS[3],
];

/// The `tom1a_model` block type.
pub const TOM1A_MODEL: BlockType = BlockType {
    name: "tom1a_model",
    summary: "TOM1A thermo-opto-mechanical plant, simulated: about 0.01 e^(-0.3 s)/(s + 0.05) from bulb % to °C, plus a slow convection mode, fan cooling and sensor noise",
    inputs: "bulb, fan, led (%, clamped to [0, 100]; held between samples)",
    outputs: "temperature (°C), light (%), fan_speed (rpm); sampled and held",
    params: &TOM1A_MODEL_PARAMS,
    build: build_tom1a_model,
};

/// The `tom1a` block type.
pub const TOM1A: BlockType = BlockType {
    name: "tom1a",
    summary: "the TOM1A rig through a backend (virtual, serial or TCP) over the line protocol of hw/PROTOCOL.md; safe state at the end of every run",
    inputs: "bulb, fan, led (%; clamped to `limits`, held between samples)",
    outputs: "temperature (°C), light (%), fan_speed (rpm) as the rig reports them; udaq28lt also temperature_filtered, light_filtered, fan_current; sampled and held",
    params: &TOM1A_PARAMS,
    build: build_tom1a,
};

/// Register `tom1a_model` and `tom1a`.
pub fn register(registry: &mut Registry) {
    registry.register(TOM1A_MODEL);
    registry.register(TOM1A);
}
