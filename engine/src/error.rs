//! The engine's one error type.
//!
//! Every user-facing failure says what is wrong, where (file, line and column where the fault
//! has one; block and port otherwise) and, where it can, what would be valid.

use std::fmt;
use std::path::PathBuf;

/// Where in the input a fault is.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Location {
    /// The diagram file, as the loader resolved it (a subsystem's `file:` through the source's
    /// search path); empty for a diagram given as a string without a name.
    pub file: PathBuf,
    /// 1-based line in `file`, where the fault has one (the YAML parser's, or the line
    /// [`SourceMap`](crate::load::yaml::SourceMap) finds for a block, field or parameter).
    pub line: Option<usize>,
    /// 1-based column on `line` (in characters), set only with a line and only where the
    /// fault has a column (a parse error, a token of an expression).
    pub column: Option<usize>,
}

impl Location {
    /// A location at `line` of `file` without a column.
    pub fn new(file: impl Into<PathBuf>, line: Option<usize>) -> Location {
        Location {
            file: file.into(),
            line,
            column: None,
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
            if let Some(col) = self.column {
                write!(f, ":{col}")?;
            }
        }
        Ok(())
    }
}

/// Everything that can go wrong loading, compiling or running a diagram.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A diagram file (the top one or a subsystem's `file:`) cannot be read through the
    /// [`DiagramSource`](crate::DiagramSource): missing, unreadable, not UTF-8, or not found on
    /// the search path.
    #[error("{path}: cannot read: {source}")]
    Read {
        /// The path as resolved (or as written, when resolving it failed).
        path: PathBuf,
        /// What the source's `read` or `resolve` reported.
        #[source]
        source: std::io::Error,
    },
    /// The text is not a diagram at the level of its shape: YAML syntax, an unknown or missing
    /// section or key, a value of the wrong kind (serde's message, its quotes cut).
    #[error("{at}: {message}")]
    Yaml {
        /// The parser's line and column where it has them.
        at: Location,
        /// What is wrong and, for an unknown key, what would be valid.
        message: String,
    },
    /// An entry of a `params:` section (or a `--set` override) does not evaluate: a parse
    /// error, an unknown name or function, a dependency cycle, a non-finite value.
    #[error("{at}: parameter `{param}`: {message}")]
    Param {
        /// The line of the parameter (of the diagram's `params:` or a subsystem's).
        at: Location,
        /// The parameter's name, `sub/inner` for one inside a subsystem.
        param: String,
        /// What is wrong, with a near match for an unknown name.
        message: String,
    },
    /// A block cannot be built: an unknown type (with a near match), an unknown, missing or
    /// invalid field (its type's constructor rejected it), a subsystem nested too deep or
    /// including itself, too many blocks; at compile time, a delay that is negative or not
    /// finite, a delay or sample time below what the step options allow, switching times
    /// closer than the run's time resolution.
    #[error("{at}: block `{block}`{}: {message}", param.as_ref().map(|p| format!(", parameter `{p}`")).unwrap_or_default())]
    Block {
        /// The line of the block, or of the offending field when the loader finds it.
        at: Location,
        /// The block's path (`sub/inner` inside a subsystem).
        block: String,
        /// The field at fault, when one is.
        param: Option<String>,
        /// What is wrong and what would be valid.
        message: String,
    },
    /// A block's `in:` is wrong: an unknown source block or output port (with a near match), an
    /// input driven twice or not at all, too many or too few entries, a subsystem port that
    /// resolves to nothing.
    #[error("{at}: block `{block}`{}: {message}", port.as_ref().map(|p| format!(", input `{p}`")).unwrap_or_default())]
    Wiring {
        /// The line of the block whose input it is.
        at: Location,
        /// The path of the block whose input is at fault.
        block: String,
        /// The input port's name, when one is at fault.
        port: Option<String>,
        /// What is wrong and which signals or ports would be valid.
        message: String,
    },
    /// The direct-feedthrough graph has a cycle (raised when compiling): no execution order
    /// exists, so the message names the blocks of the loop and the blocks that would break it.
    #[error("{at}: algebraic loop through direct-feedthrough inputs: {}; break it with a block without direct feedthrough (integrator, transfer_fcn with more poles than zeros, transport_delay with delay > 0, zero_order_hold, unit_delay)", blocks.join(" -> "))]
    AlgebraicLoop {
        /// The diagram's file (the loop has no one line).
        at: Location,
        /// The paths of the blocks on the cycle, in the order the signals flow.
        blocks: Vec<String>,
    },
    /// An entry of the `record:` section names no signal (raised when loading; the message has
    /// a near match among the diagram's signals).
    #[error("{at}: record: {message}")]
    Record {
        /// The line of the `record:` entry.
        at: Location,
        /// What is wrong and a near match.
        message: String,
    },
    /// A solver option of the `simulation:` section, or an override of one (command-line flag,
    /// Python keyword), is invalid: an unknown solver, a non-positive or non-finite tolerance
    /// or step, `stop` before `start`, a fixed-step solver without its step.
    #[error("{at}: simulation option `{option}`: {message}")]
    Option {
        /// The line of the option in the file, or the file alone for an override.
        at: Location,
        /// The option's name as the file spells it (`rel_tol`, `max_step`, ...).
        option: String,
        /// What is wrong and what would be valid.
        message: String,
    },
    /// The numbers failed during a run or a linearisation: a signal or state became NaN or
    /// infinite, the step size fell below `min_step` (or what f64 resolves at `t`), the error
    /// estimate is not finite, the modes do not settle, or time stopped advancing (Zeno
    /// behaviour).
    #[error("at t = {}: block `{block}`: {message}", show_time(*t))]
    Numerical {
        /// Simulation time of the fault, in the diagram's time unit (seconds by convention).
        t: f64,
        /// The block that produced the first non-finite value, or whose error is largest.
        block: String,
        /// What went wrong and, where there is one, a remedy (`solver: rodas4`).
        message: String,
    },
    /// A block refused during a run: its `update_discrete` or `finish` returned an error (a
    /// hardware block's link), or it declared a switching time that is NaN, not after the
    /// current time, or two within the run's time resolution.
    #[error("at t = {}: block `{block}`: {message}", show_time(*t))]
    Runtime {
        /// Simulation time of the fault, in the diagram's time unit.
        t: f64,
        /// The block's path.
        block: String,
        /// The block's own message, or what is wrong with its switching times.
        message: String,
    },
    /// The run was stopped before `stop`: from outside (a [`RunHook`](crate::run::sim::RunHook)
    /// refused: a signal, the real-time overrun policy) or by a budget (`max_steps` trials or
    /// `max_rows` rows spent).
    #[error("at t = {}: {message}", show_time(*t))]
    Stopped {
        /// Simulation time reached when the run stopped.
        t: f64,
        /// Why: the hook's message, or which budget is spent and how to raise it.
        message: String,
    },
    /// The [`Recorder`](crate::Recorder) failed to take the header, a row or the end of the
    /// results (a full disk, a closed pipe).
    #[error("writing the results: {0}")]
    Output(#[source] std::io::Error),
}

/// `std::result::Result` with the engine's [`Error`] as its default error.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// The most characters of a user's text one message quotes: a message must never print a
/// whole file (serde_yaml quoted `/etc/passwd` whole when given it as a diagram).
pub const QUOTE_LIMIT: usize = 60;

/// `text` as a message may quote it: control characters (ANSI escapes, newlines, NUL) written
/// as Rust escapes (`\u{1b}`, `\n`), and cut to [`QUOTE_LIMIT`] characters with a note of how
/// many were left out.
pub(crate) fn quote(text: &str) -> String {
    let total = text.chars().count();
    let mut out = escape_controls(&text.chars().take(QUOTE_LIMIT).collect::<String>());
    if total > QUOTE_LIMIT {
        out.push_str(&format!("…({} more characters)", total - QUOTE_LIMIT));
    }
    out
}

/// The part of `text` around the 1-based `column`, as `quote` would show it: what a message
/// about a fault at that column of a long expression quotes.
pub fn quote_around(text: &str, column: usize) -> String {
    let total = text.chars().count();
    if total <= QUOTE_LIMIT {
        return escape_controls(text);
    }
    let start = column
        .saturating_sub(1 + QUOTE_LIMIT / 2)
        .min(total - QUOTE_LIMIT);
    let window: String = text.chars().skip(start).take(QUOTE_LIMIT).collect();
    let rest = total - start - QUOTE_LIMIT;
    format!(
        "{}{}{}",
        if start > 0 {
            format!("({start} characters)…")
        } else {
            String::new()
        },
        escape_controls(&window),
        if rest > 0 {
            format!("…({rest} more characters)")
        } else {
            String::new()
        }
    )
}

/// Control characters written as Rust escapes, everything else as is.
pub(crate) fn escape_controls(text: &str) -> String {
    if !text.chars().any(char::is_control) {
        return text.to_string();
    }
    text.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().collect()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// A whole message as a terminal may show it: control characters escaped (but line breaks
/// kept), each line longer than 16 quotes cut in the middle. The last line of defence for
/// messages built from user text that no `quote` reached.
pub fn printable(message: &str) -> String {
    message
        .split('\n')
        .map(|line| cut_middle(line, 16 * QUOTE_LIMIT))
        .collect::<Vec<_>>()
        .join("\n")
}

/// `text` with control characters escaped and, past `limit` characters, its middle cut out
/// (two thirds kept in front, one third at the end, where messages say what was expected).
pub(crate) fn cut_middle(text: &str, limit: usize) -> String {
    let text = escape_controls(text);
    let n = text.chars().count();
    if n <= limit {
        return text;
    }
    let (front, back) = (limit * 2 / 3, limit / 3);
    let head: String = text.chars().take(front).collect();
    let tail: String = text.chars().skip(n - back).collect();
    format!("{head}…({} characters)…{tail}", n - front - back)
}

/// A time for messages: twelve significant digits, so `17 * 0.02` reads `0.34`, not
/// `0.33999999999999997` (the exact value is in the CSV).
pub(crate) fn show_time(t: f64) -> String {
    if !t.is_finite() || t == 0.0 {
        return format!("{t}");
    }
    if t.abs() < 1e-3 {
        return format!("{t:e}");
    }
    let digits = (11 - t.abs().log10().floor() as i32).clamp(0, 17) as usize;
    let s = format!("{t:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quotes_are_cut_and_escaped() {
        assert_eq!(quote("abc"), "abc");
        assert_eq!(quote("a\u{1b}[31mb\n"), "a\\u{1b}[31mb\\n");
        let long = "x".repeat(1000);
        assert_eq!(
            quote(&long),
            format!("{}…(940 more characters)", "x".repeat(60))
        );
        let text = format!("{}+{}", "a".repeat(500), "b".repeat(500));
        assert_eq!(
            quote_around(&text, 501),
            format!(
                "(470 characters)…{}+{}…(471 more characters)",
                "a".repeat(30),
                "b".repeat(29)
            )
        );
        assert_eq!(quote_around("1+\u{1b}+x", 4), "1+\\u{1b}+x");
        let message = format!("error: {}\n\u{7}second", "y".repeat(5000));
        let shown = printable(&message);
        assert!(
            shown.len() < 1100 && shown.ends_with("\n\\u{7}second"),
            "{shown}"
        );
    }

    #[test]
    fn times_read_as_written() {
        assert_eq!(show_time(17.0 * 0.02), "0.34");
        assert_eq!(show_time(1.0000000986016868), "1.0000000986");
        assert_eq!(show_time(0.0), "0");
        assert_eq!(show_time(250.0), "250");
        assert_eq!(show_time(1e-300), "1e-300");
    }
}
