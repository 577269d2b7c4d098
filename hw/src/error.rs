//! The one error type of the crate.

use std::time::Duration;

use blocksim_engine::block::BlockError;
use blocksim_engine::registry::BuildError;

/// Everything that can go wrong talking to the rig, serving it, or pacing a run.
#[derive(Debug, thiserror::Error)]
pub enum HwError {
    /// An operating-system I/O failure, with what we were doing.
    #[error("{context}: {source}")]
    Io {
        /// What was being done ("writing to tcp:127.0.0.1:5555").
        context: String,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// No complete reply line within the timeout.
    #[error("no reply from the rig ({what}) within {:.3} s", after.as_secs_f64())]
    Timeout {
        /// Which exchange timed out.
        what: String,
        /// The timeout that elapsed.
        after: Duration,
    },
    /// The other end closed the connection.
    #[error("connection to the rig closed ({0})")]
    Closed(String),
    /// A received line exceeded the maximum line length.
    #[error(
        "line from the rig longer than {max} bytes (garbage on the line, or a wrong baud rate?)"
    )]
    LineTooLong {
        /// The limit in bytes.
        max: usize,
    },
    /// A received line does not match the expected format.
    #[error("bad line from the rig: {message} in {line:?}")]
    Protocol {
        /// What is wrong.
        message: String,
        /// The offending line, lossily decoded and shortened.
        line: String,
    },
    /// A reading kept jumping implausibly (the plausibility hold of the `udaq28lt` dialect).
    #[error("implausible readings: {0}")]
    Implausible(String),
    /// The rig answered with an error line (`E ...`).
    #[error("the rig reported an error: {0}")]
    Rig(String),
    /// A command or reply template is malformed.
    #[error("bad template {template:?}: {message}")]
    Template {
        /// The template text.
        template: String,
        /// What is wrong.
        message: String,
    },
    /// A configuration value is invalid (backend string, option).
    #[error("{0}")]
    Config(String),
    /// The run log could not be written (disk full, I/O error): the run ends, as the record of
    /// the experiment would be incomplete.
    #[error("{0}; the run is stopped: its record would be incomplete (the log keeps every complete line)")]
    Log(String),
    /// The serial port could not be opened or configured.
    #[error("serial port {device}: {message}")]
    Serial {
        /// The device path.
        device: String,
        /// The driver's message.
        message: String,
    },
    /// Too many real-time deadline overruns in a row.
    #[error("real-time pacing aborted: {consecutive} deadline overruns in a row (last one {:.3} ms late at t = {t} s); the machine cannot keep up at this speed", late.as_secs_f64() * 1e3)]
    Overrun {
        /// Overruns in a row when the run was aborted.
        consecutive: u32,
        /// The simulation time of the last overrun.
        t: f64,
        /// How late the last sample was.
        late: Duration,
    },
    /// A stop signal (SIGINT, SIGTERM, SIGHUP, SIGQUIT) arrived.
    #[error("stopped by {by}")]
    Stopped {
        /// What stopped the run ([`crate::signals::stop_cause`]: "SIGINT", ...).
        by: &'static str,
    },
    /// The rig sent more reply lines that answered no command than the block tolerates.
    #[error("{count} reply lines from the rig answered no command (more than `max_out_of_sync` = {limit}): the replies are out of step with the commands (last one {line:?}); is another program or a debug print writing to the rig's line?")]
    OutOfSync {
        /// Stray lines so far.
        count: u64,
        /// The block's `max_out_of_sync`.
        limit: u64,
        /// The last stray line, lossily decoded and shortened.
        line: String,
    },
}

impl HwError {
    /// An I/O error with context.
    pub fn io(context: impl Into<String>, source: std::io::Error) -> HwError {
        HwError::Io {
            context: context.into(),
            source,
        }
    }

    /// A protocol error about `line` (shortened to 80 characters for the message).
    pub fn protocol(message: impl Into<String>, line: &[u8]) -> HwError {
        HwError::Protocol {
            message: message.into(),
            line: excerpt(line),
        }
    }
}

/// A received line for a message: lossily decoded, at most 80 characters and `...`.
pub fn excerpt(line: &[u8]) -> String {
    let text = String::from_utf8_lossy(line);
    let mut shown: String = text.chars().take(80).collect();
    if text.chars().count() > 80 {
        shown.push_str("...");
    }
    shown
}

impl From<HwError> for BlockError {
    fn from(e: HwError) -> BlockError {
        BlockError(e.to_string())
    }
}

impl From<HwError> for BuildError {
    fn from(e: HwError) -> BuildError {
        BuildError::new(e.to_string())
    }
}

/// The crate's result type.
pub type Result<T, E = HwError> = std::result::Result<T, E>;
