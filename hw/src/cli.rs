//! Entry points for the command line (`src/main.rs` is someone else's; it calls these).

use std::time::Duration;

use blocksim_engine::load::spec::{DiagramSpec, Value};

use crate::error::{HwError, Result};
use crate::protocol::Protocol;
use crate::rig::RigServer;
use crate::signals::stop_requested;
use crate::transport::Backend;
use crate::udaq::Udaq;

/// `--rig X`: set the `backend` field of every top-level `tom1a` block of the diagram to `X`
/// (`sim`, `serial:/dev/ttyACM0[@BAUD]`, `tcp:HOST:PORT`), after checking `X`. Returns how
/// many blocks were changed; 0 means the diagram has no `tom1a` block (worth a warning).
pub fn set_rig_backend(spec: &mut DiagramSpec, backend: &str) -> Result<usize> {
    Backend::parse(backend)?;
    let mut n = 0;
    for b in spec.blocks.values_mut().filter(|b| b.kind == "tom1a") {
        b.fields
            .insert("backend".to_string(), Value::Text(backend.to_string()));
        n += 1;
    }
    Ok(n)
}

/// `--dialect D`: set the `dialect` field of every top-level `tom1a` block (checked first with
/// [`dialect_protocol`]); returns how many blocks were changed.
pub fn set_rig_dialect(spec: &mut DiagramSpec, dialect: &str) -> usize {
    let mut n = 0;
    for b in spec.blocks.values_mut().filter(|b| b.kind == "tom1a") {
        b.fields
            .insert("dialect".to_string(), Value::Text(dialect.to_string()));
        n += 1;
    }
    n
}

/// The protocol of a named dialect with its defaults: `tom1a` (the default templates) or
/// `udaq28lt` (no hello, no error line, the drivers' scale, order and calibration).
pub fn dialect_protocol(dialect: &str) -> Result<Protocol> {
    match dialect {
        "tom1a" => Ok(Protocol::default()),
        "udaq28lt" => Ok(Protocol {
            hello: None,
            error_prefix: None,
            udaq: Some(Udaq::default()),
            ..Protocol::default()
        }),
        other => Err(HwError::Config(format!(
            "unknown dialect `{other}`; valid: `tom1a` or `udaq28lt`"
        ))),
    }
}

/// `rig serve --dialect udaq28lt` with a configured dialect: the same fields as the block's
/// (`command_order`, `reply_order`, `scale`, `cal_*`), so the virtual rig can speak a
/// non-default variant. `settings` are `(field, text)` pairs as given; an error names the
/// field and says what is valid. The tom1a dialect takes none.
pub fn configure_dialect(protocol: &mut Protocol, settings: &[(&str, &str)]) -> Result<()> {
    let Some(udaq) = &mut protocol.udaq else {
        return match settings.first() {
            Some((field, _)) => Err(HwError::Config(format!(
                "--{}: belongs to --dialect udaq28lt; the tom1a dialect is described by templates",
                field.replace('_', "-")
            ))),
            None => Ok(()),
        };
    };
    for (field, text) in settings {
        match *field {
            "command_order" => {
                udaq.command_order = crate::udaq::parse_order(field, text, &["bulb", "fan", "led"])?
            }
            "reply_order" => {
                udaq.reply_order = crate::udaq::parse_order(field, text, &crate::udaq::READINGS)?
            }
            "scale" => match text.trim().parse::<f64>() {
                Ok(v) if v > 0.0 && v <= 1e6 => udaq.scale = v,
                _ => {
                    return Err(HwError::Config(format!(
                        "--scale {text}: command integers per percent, > 0 (the drivers use 2.55)"
                    )))
                }
            },
            other => {
                let quantity = other.strip_prefix("cal_").unwrap_or(other);
                let q = crate::udaq::QUANTITIES
                    .iter()
                    .position(|n| *n == quantity)
                    .ok_or_else(|| HwError::Config(format!("unknown dialect field `{other}`")))?;
                udaq.calibration[q] = crate::udaq::Calibration::new(quantity, text)?;
            }
        }
    }
    Ok(())
}

/// `--log PATH`: the run log of every top-level `tom1a` block of this file is `PATH`, with any
/// backend (the `sim` backend too: `sim_log: true`). Returns how many blocks were changed; the
/// caller refuses more than one in the whole diagram (one log cannot take two rigs).
pub fn set_run_log(spec: &mut DiagramSpec, path: &str) -> usize {
    let mut n = 0;
    for b in spec.blocks.values_mut().filter(|b| b.kind == "tom1a") {
        b.fields
            .insert("log".to_string(), Value::Text(path.to_string()));
        b.fields.insert("sim_log".to_string(), Value::Bool(true));
        n += 1;
    }
    n
}

/// The run log next to the results: every relative `log:` of a top-level `tom1a` block of
/// this file becomes `dir/log` (the directory of `--out`), so that a log never lands silently
/// in whatever directory the run was started from. Returns how many were moved.
pub fn place_run_logs(spec: &mut DiagramSpec, dir: &std::path::Path) -> usize {
    let mut n = 0;
    for b in spec.blocks.values_mut().filter(|b| b.kind == "tom1a") {
        if let Some(Value::Text(log)) = b.fields.get_mut("log") {
            let path = std::path::Path::new(log.as_str());
            if path.is_relative() {
                *log = dir.join(path).to_string_lossy().into_owned();
                n += 1;
            }
        }
    }
    n
}

/// The run logs the `tom1a` blocks of this file will write (as their `log:` says, relative to
/// the working directory): the block's rule of `sim_log`, read from the spec, so that the CLI
/// can refuse an output over a log before anything runs.
pub fn run_logs(spec: &DiagramSpec) -> Vec<std::path::PathBuf> {
    spec.blocks
        .values()
        .filter(|b| b.kind == "tom1a")
        .filter_map(|b| {
            let Some(Value::Text(log)) = b.fields.get("log") else {
                return None;
            };
            let sim = match b.fields.get("backend") {
                None => true,
                Some(Value::Text(t)) => t.trim() == "sim",
                Some(_) => false,
            };
            let sim_log = matches!(
                b.fields.get("sim_log"),
                Some(Value::Bool(true)) | Some(Value::Number(1.0))
            );
            (!sim || sim_log).then(|| std::path::PathBuf::from(log))
        })
        .collect()
}

/// `blocksim rig serve`: block until a stop signal (install the handler first with
/// [`crate::install_stop_signal_handler`]) or until the server ends by itself, then stop the
/// server. Prints nothing; the caller prints `server.backend()` before calling this.
pub fn serve_until_stopped(server: &mut RigServer) -> Result<()> {
    while !stop_requested() && !server.is_finished() {
        std::thread::sleep(Duration::from_millis(50));
    }
    server.stop()
}

/// `--rig X` and `rig probe X`: `auto` is the one uDAQ28/LT attached
/// ([`crate::discovery::auto_backend`]), a bare device path (`/dev/ttyUSB0`) its `serial:`
/// backend; anything else is returned as given (checked by [`Backend::parse`]).
pub fn resolve_backend(text: &str) -> Result<String> {
    let text = text.trim();
    if text == "auto" {
        crate::discovery::auto_backend()
    } else if text.starts_with('/') {
        Ok(format!("serial:{text}"))
    } else {
        Ok(text.to_string())
    }
}

/// Samples `rig probe` reads, and the time between them.
pub const PROBE_SAMPLES: usize = 5;
const PROBE_INTERVAL: Duration = Duration::from_millis(200);

/// `blocksim rig probe BACKEND`: connect, identify the dialect (`dialect`, or else `tom1a`'s
/// hello and then the `udaq28lt` start command, each at its dialect's baud rate when the
/// backend names none), read [`PROBE_SAMPLES`] samples and return them as a table of
/// calibrated readings. Only the safe command is ever sent (bulb 0, LED 0, the dialect's safe
/// fan): a probe heats nothing. `backend` is what [`resolve_backend`] returned.
pub fn probe(backend: &str, dialect: Option<&str>) -> Result<String> {
    let parsed = Backend::parse(backend)?;
    // No serial support in this build: say that, not "no dialect answered".
    #[cfg(not(all(unix, feature = "serial")))]
    if let Backend::Serial { device, baud } = &parsed {
        return crate::transport::serial_open(device, *baud, 64).map(|_| String::new());
    }
    let dialects: Vec<&str> = match dialect {
        Some(d) => vec![d],
        None => vec!["tom1a", "udaq28lt"],
    };
    let mut failures = Vec::new();
    for d in &dialects {
        let protocol = dialect_protocol(d)?;
        let is_udaq = protocol.udaq.is_some();
        let mut link = parsed.clone();
        if let Backend::Serial { baud, .. } = &mut link {
            if is_udaq && !backend.contains('@') {
                *baud = crate::transport::UDAQ_BAUD;
            }
        }
        let cfg = crate::Tom1aConfig {
            backend: link,
            safe_fan: if is_udaq { 0.0 } else { 100.0 },
            protocol,
            // One dialect of two may be wrong: do not wait the default 5 s for it.
            connect_timeout: Duration::from_secs(if dialects.len() > 1 { 2 } else { 5 }),
            ..crate::Tom1aConfig::default()
        };
        match probe_with(&cfg, d) {
            Ok(table) => return Ok(table),
            Err(e @ HwError::Stopped { .. }) => return Err(e),
            Err(e) => failures.push(format!("as {d}: {e}")),
        }
    }
    Err(HwError::Config(format!(
        "rig probe {backend}: no dialect answered ({}); check the cable, the power and the baud rate (tom1a: 115200, udaq28lt: 256000; `serial:DEVICE@BAUD` sets one)",
        failures.join("; ")
    )))
}

/// `blocksim rig identify BACKEND`: the open-loop step of `plan` in `dialect` on the rig, the
/// FOPDT fitted ([`crate::identify`]), returned as the `params:` block to paste.
pub fn identify(backend: &str, dialect: &str, plan: &crate::identify::StepPlan) -> Result<String> {
    let protocol = dialect_protocol(dialect)?;
    let is_udaq = protocol.udaq.is_some();
    let mut link = Backend::parse(backend)?;
    if let Backend::Serial { baud, .. } = &mut link {
        if is_udaq && !backend.contains('@') {
            *baud = crate::transport::UDAQ_BAUD;
        }
    }
    let step_ok = plan.bulb > 0.0 && plan.bulb <= 100.0;
    if !step_ok || !(0.0..=100.0).contains(&plan.fan) {
        return Err(HwError::Config(format!(
            "--bulb {} / --fan {}: the step must lie in (0, 100] % and the fan in [0, 100] %",
            plan.bulb, plan.fan
        )));
    }
    if !(plan.hold >= 10.0 && plan.hold <= 3600.0) {
        return Err(HwError::Config(format!(
            "--hold {}: expected 10 to 3600 s (a few time constants of the rig)",
            plan.hold
        )));
    }
    // The run's speed is the rig's: the speed guard compares them.
    crate::realtime::declare_run_speed(Some(plan.speed));
    let cfg = crate::Tom1aConfig {
        backend: link,
        safe_fan: if is_udaq { 0.0 } else { 100.0 },
        protocol,
        ..crate::Tom1aConfig::default()
    };
    let (t, y, t_step) = crate::identify::step_response(&cfg, plan)?;
    let fit = crate::identify::fit_fopdt(&t, &y, plan.bulb, t_step)?;
    Ok(crate::identify::params_block(&fit, plan))
}

fn probe_with(cfg: &crate::Tom1aConfig, dialect: &str) -> Result<String> {
    use crate::block::session::{Exchange, Session};
    let mut session = Session::open(cfg, &cfg.backend, 0.0)?;
    let safe = cfg.protocol.format_command(0.0, cfg.safe_fan, 0.0);
    let names: &[&str] = if cfg.protocol.udaq.is_some() {
        &crate::udaq::READINGS
    } else {
        &crate::udaq::READINGS[..3]
    };
    let mut table = format!(
        "{}: dialect {dialect} ({})\nsent {} times, {} ms apart, the safe command {safe:?} (nothing heats); the readings, calibrated:\nsample,{},latency_ms\n",
        cfg.backend,
        session.identity.as_deref().unwrap_or("no identity"),
        PROBE_SAMPLES,
        PROBE_INTERVAL.as_millis(),
        names.join(",")
    );
    for i in 0..PROBE_SAMPLES {
        if i > 0 {
            std::thread::sleep(PROBE_INTERVAL);
        }
        let sent = std::time::Instant::now();
        let r = session.exchange(cfg, &safe, Exchange::Sample)?;
        let latency = sent.elapsed().as_secs_f64() * 1e3;
        let values: Vec<String> = r[..names.len()].iter().map(|v| v.to_string()).collect();
        table.push_str(&format!("{},{},{latency:.1}\n", i + 1, values.join(",")));
    }
    if session.out_of_sync > 0 {
        table.push_str(&format!(
            "warning: {} reply lines answered no command (a firmware printing on its own, or two programs on the port)\n",
            session.out_of_sync
        ));
    }
    Ok(table)
}

/// Parse the rig speed factor of `--speed` (positive, finite).
pub fn parse_speed(s: &str) -> Result<f64> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(HwError::Config(format!(
            "bad speed `{s}`: expected a positive factor (1 = real time, 10 = ten times faster)"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use blocksim_engine::load::spec::BlockSpec;

    #[test]
    fn rig_override_touches_only_tom1a_blocks() {
        let mut spec = DiagramSpec::default();
        for (name, kind) in [("plant", "tom1a"), ("w", "step")] {
            spec.blocks.insert(
                name.into(),
                BlockSpec {
                    kind: kind.into(),
                    inputs: Default::default(),
                    fields: Default::default(),
                },
            );
        }
        assert_eq!(set_rig_backend(&mut spec, "tcp:127.0.0.1:5555").unwrap(), 1);
        assert_eq!(
            spec.blocks["plant"].fields["backend"],
            Value::Text("tcp:127.0.0.1:5555".into())
        );
        assert!(spec.blocks["w"].fields.is_empty());
        assert!(set_rig_backend(&mut spec, "usb").is_err());
        assert_eq!(parse_speed("10").unwrap(), 10.0);
        assert!(parse_speed("0").is_err() && parse_speed("x").is_err());
    }
}
