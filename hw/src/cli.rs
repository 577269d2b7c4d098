//! Entry points for the command line (`src/main.rs` is someone else's; it calls these).

use std::time::Duration;

use blocksim_engine::spec::{DiagramSpec, Value};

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
    use blocksim_engine::spec::BlockSpec;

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
