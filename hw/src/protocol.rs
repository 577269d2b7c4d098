//! The line protocol between the `tom1a` block and the rig (see `hw/PROTOCOL.md`).
//!
//! Lines are ASCII, ended by `\n` (a `\r` before it is dropped), at most [`DEFAULT_MAX_LINE`]
//! bytes unless configured otherwise. The default exchange is
//!
//! ```text
//! host -> rig   I                               identify (hello)
//! rig  -> host  I TOM1A ...                     any text after "I "
//! host -> rig   S 35.00 5.00 0.00              set bulb, fan, led in %
//! rig  -> host  R 31.42 23.1 302               temperature °C, light %, fan rpm
//! host -> rig   X                               safe state (bulb 0, led 0, fan safe)
//! rig  -> host  E <message>                     an error, in answer to anything
//! ```
//!
//! The set command and its reply are [`Template`]s, so a lab can match its own firmware
//! without recompiling: `{bulb:.2}` is replaced by the bulb command with two decimals; in a
//! reply template `{temperature}` matches a number, `{_}` skips one token, a run of spaces
//! matches one or more spaces or tabs, and any other text must appear as written. Parsing
//! never panics: every byte sequence gives values or an error that says what was expected
//! where.

use crate::error::{HwError, Result};
use crate::udaq::Udaq;

/// Default maximum line length in bytes (without the newline).
pub const DEFAULT_MAX_LINE: usize = 256;
/// Default set-command template.
pub const DEFAULT_COMMAND: &str = "S {bulb:.2} {fan:.2} {led:.2}";
/// Default reply template.
pub const DEFAULT_REPLY: &str = "R {temperature:.2} {light:.1} {fan_speed:.0}";
/// Default hello (identify) line.
pub const DEFAULT_HELLO: &str = "I";
/// Default prefix of the answer to the hello line.
pub const DEFAULT_HELLO_REPLY: &str = "I ";
/// Default prefix of an error line from the rig.
pub const DEFAULT_ERROR_PREFIX: &str = "E";
/// The safe-state command of the default protocol (our virtual rig understands it).
pub const SAFE_COMMAND: &str = "X";

/// Field names of the set command, in value order.
pub const COMMAND_FIELDS: [&str; 3] = ["bulb", "fan", "led"];
/// Field names of the reply, in value order.
pub const REPLY_FIELDS: [&str; 3] = ["temperature", "light", "fan_speed"];

#[derive(Clone, Debug, PartialEq)]
enum Segment {
    /// Literal text (no whitespace inside).
    Lit(Vec<u8>),
    /// A run of whitespace: one or more spaces/tabs on the line.
    Space,
    /// A numeric field: index into the field list, format precision.
    Field(usize, Option<usize>),
    /// `{_}`: skip one token (up to the next whitespace or the next literal).
    Skip,
}

/// A line template over a fixed list of three named numeric fields.
#[derive(Clone, Debug, PartialEq)]
pub struct Template {
    text: String,
    names: [&'static str; 3],
    segments: Vec<Segment>,
    present: [bool; 3],
}

impl Template {
    /// Parse `text` with fields from `names`. Errors: unknown field, bad precision, unclosed
    /// brace, two fields with nothing between them (the boundary would be ambiguous),
    /// `required` field missing, a newline in the template.
    pub fn new(text: &str, names: [&'static str; 3], required: &[&str]) -> Result<Template> {
        let err = |message: String| HwError::Template {
            template: text.to_string(),
            message,
        };
        if text.contains('\n') || text.contains('\r') {
            return Err(err("a template is one line: no newline inside".into()));
        }
        let trimmed = text.trim();
        if trimmed.is_empty() {
            return Err(err("the template is empty".into()));
        }
        let mut segments: Vec<Segment> = Vec::new();
        let mut present = [false; 3];
        let bytes = trimmed.as_bytes();
        let mut i = 0;
        let mut lit: Vec<u8> = Vec::new();
        let flush = |lit: &mut Vec<u8>, segments: &mut Vec<Segment>| {
            if !lit.is_empty() {
                segments.push(Segment::Lit(std::mem::take(lit)));
            }
        };
        while i < bytes.len() {
            let c = bytes[i];
            if c == b'{' && bytes.get(i + 1) == Some(&b'{') {
                lit.push(b'{');
                i += 2;
            } else if c == b'}' && bytes.get(i + 1) == Some(&b'}') {
                lit.push(b'}');
                i += 2;
            } else if c == b'}' {
                return Err(err(format!(
                    "unmatched `}}` at column {} (write `}}}}` for a literal brace)",
                    i + 1
                )));
            } else if c == b'{' {
                let close = trimmed[i..]
                    .find('}')
                    .ok_or_else(|| err(format!("unclosed `{{` at column {}", i + 1)))?
                    + i;
                let inner = &trimmed[i + 1..close];
                flush(&mut lit, &mut segments);
                if matches!(
                    segments.last(),
                    Some(Segment::Field(..)) | Some(Segment::Skip)
                ) {
                    return Err(err(format!(
                        "field at column {} follows another field directly: put a separator between them",
                        i + 1
                    )));
                }
                let (name, spec) = match inner.split_once(':') {
                    Some((n, s)) => (n.trim(), Some(s.trim())),
                    None => (inner.trim(), None),
                };
                if name == "_" {
                    segments.push(Segment::Skip);
                } else {
                    let idx = names.iter().position(|n| *n == name).ok_or_else(|| {
                        err(format!(
                            "unknown field `{name}`; valid fields: {}, and `_` to skip a token",
                            names.join(", ")
                        ))
                    })?;
                    let precision = match spec {
                        None | Some("") => None,
                        Some(s) => {
                            let digits = s.strip_prefix('.').ok_or_else(|| {
                                err(format!(
                                    "bad format `{s}` for `{name}`: expected `.N`, N decimals"
                                ))
                            })?;
                            match digits.parse::<usize>() {
                                Ok(n) if n <= 12 => Some(n),
                                _ => {
                                    return Err(err(format!(
                                    "bad format `{s}` for `{name}`: expected `.N` with N in 0..=12"
                                )))
                                }
                            }
                        }
                    };
                    present[idx] = true;
                    segments.push(Segment::Field(idx, precision));
                }
                i = close + 1;
            } else if c == b' ' || c == b'\t' {
                flush(&mut lit, &mut segments);
                if segments.last() != Some(&Segment::Space) {
                    segments.push(Segment::Space);
                }
                i += 1;
            } else {
                lit.push(c);
                i += 1;
            }
        }
        flush(&mut lit, &mut segments);
        // A number is read greedily: a literal right after a field must not be able to
        // continue it, or what the rig writes cannot be read back (`{temperature}.` writes
        // `30.` for 30 and reads `30.` as the number; the fuzz target found it).
        for pair in segments.windows(2) {
            if let [Segment::Field(i, _), Segment::Lit(b)] = pair {
                if let Some(c) = b
                    .first()
                    .filter(|c| c.is_ascii_digit() || b".eE".contains(c))
                {
                    return Err(err(format!(
                        "`{{{}}}` is followed directly by `{}`, which could continue its number: put a space or another character between them",
                        names[*i],
                        *c as char
                    )));
                }
            }
        }
        for r in required {
            if let Some(idx) = names.iter().position(|n| n == r) {
                if !present[idx] {
                    return Err(err(format!("the field `{{{r}}}` is required")));
                }
            }
        }
        Ok(Template {
            text: text.to_string(),
            names,
            segments,
            present,
        })
    }

    /// The set-command template (fields `bulb`, `fan`, `led`; `bulb` required).
    pub fn command(text: &str) -> Result<Template> {
        Template::new(text, COMMAND_FIELDS, &["bulb"])
    }

    /// The reply template (fields `temperature`, `light`, `fan_speed`; `temperature`
    /// required).
    pub fn reply(text: &str) -> Result<Template> {
        Template::new(text, REPLY_FIELDS, &["temperature"])
    }

    /// The template as written.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// Does the template contain field `i`?
    pub fn has_field(&self, i: usize) -> bool {
        self.present.get(i).copied().unwrap_or(false)
    }

    /// Fill in the values (in field order). A field without precision is written in the
    /// shortest form that reads back exactly; `{_}` is written as `0` (`1` when the text after
    /// it starts with `0`, where the skipped token ends).
    pub fn format(&self, values: [f64; 3]) -> String {
        let mut out = String::new();
        for (k, s) in self.segments.iter().enumerate() {
            match s {
                Segment::Lit(b) => out.push_str(&String::from_utf8_lossy(b)),
                Segment::Space => out.push(' '),
                Segment::Field(i, Some(p)) => out.push_str(&format!("{:.*}", p, values[*i])),
                Segment::Field(i, None) => out.push_str(&format!("{}", values[*i])),
                Segment::Skip => match self.segments.get(k + 1) {
                    Some(Segment::Lit(b)) if b.first() == Some(&b'0') => out.push('1'),
                    _ => out.push('0'),
                },
            }
        }
        out
    }

    /// Match a line (without its newline; surrounding whitespace ignored) and return the
    /// values in field order; a field the template lacks is 0.
    pub fn parse(&self, line: &[u8]) -> Result<[f64; 3]> {
        let line = trim_ascii(line);
        let mut values = [0.0; 3];
        let mut pos = 0usize;
        for (k, s) in self.segments.iter().enumerate() {
            match s {
                Segment::Lit(b) => {
                    if line[pos..].starts_with(b) {
                        pos += b.len();
                    } else {
                        return Err(HwError::protocol(
                            format!(
                                "expected `{}` at column {}",
                                String::from_utf8_lossy(b),
                                pos + 1
                            ),
                            line,
                        ));
                    }
                }
                Segment::Space => {
                    let n = line[pos..]
                        .iter()
                        .take_while(|c| **c == b' ' || **c == b'\t')
                        .count();
                    if n == 0 {
                        return Err(HwError::protocol(
                            format!("expected a space at column {}", pos + 1),
                            line,
                        ));
                    }
                    pos += n;
                }
                Segment::Field(i, _) => {
                    let n = number_len(&line[pos..]);
                    let field = self.names[*i];
                    if n == 0 {
                        let what = if pos >= line.len() {
                            "the line ends".to_string()
                        } else {
                            format!("found `{}`", String::from_utf8_lossy(token(&line[pos..])))
                        };
                        return Err(HwError::protocol(
                            format!(
                                "expected a number for `{field}` at column {}, {what}",
                                pos + 1
                            ),
                            line,
                        ));
                    }
                    // number_len only accepts ASCII digits, signs, '.', 'e': valid UTF-8.
                    let text = std::str::from_utf8(&line[pos..pos + n]).unwrap_or("");
                    let v: f64 = text.parse().map_err(|_| {
                        HwError::protocol(
                            format!("`{text}` is not a number (`{field}`, column {})", pos + 1),
                            line,
                        )
                    })?;
                    if !v.is_finite() {
                        return Err(HwError::protocol(format!("`{field}` is not finite"), line));
                    }
                    values[*i] = v;
                    pos += n;
                }
                Segment::Skip => {
                    let stop = match self.segments.get(k + 1) {
                        Some(Segment::Lit(b)) => b.first().copied(),
                        _ => None,
                    };
                    let n = line[pos..]
                        .iter()
                        .take_while(|c| **c != b' ' && **c != b'\t' && Some(**c) != stop)
                        .count();
                    if n == 0 {
                        return Err(HwError::protocol(
                            format!("expected a token at column {}", pos + 1),
                            line,
                        ));
                    }
                    pos += n;
                }
            }
        }
        if pos < line.len() {
            return Err(HwError::protocol(
                format!(
                    "unexpected text `{}` at column {} after the end of the template `{}`",
                    String::from_utf8_lossy(token(trim_ascii(&line[pos..]))),
                    pos + 1,
                    self.text
                ),
                line,
            ));
        }
        Ok(values)
    }
}

fn trim_ascii(mut b: &[u8]) -> &[u8] {
    while let [first, rest @ ..] = b {
        if first.is_ascii_whitespace() {
            b = rest;
        } else {
            break;
        }
    }
    while let [rest @ .., last] = b {
        if last.is_ascii_whitespace() {
            b = rest;
        } else {
            break;
        }
    }
    b
}

/// The first whitespace-delimited token, at most 20 bytes, for messages.
fn token(b: &[u8]) -> &[u8] {
    let n = b
        .iter()
        .take_while(|c| !c.is_ascii_whitespace())
        .count()
        .min(20);
    &b[..n]
}

/// Length of the longest prefix that looks like a decimal number:
/// `[+-]? digits [. digits] [(e|E) [+-]? digits]`, with at least one digit in the mantissa.
fn number_len(b: &[u8]) -> usize {
    let mut i = 0;
    if matches!(b.first(), Some(b'+') | Some(b'-')) {
        i = 1;
    }
    let int_start = i;
    while b.get(i).is_some_and(u8::is_ascii_digit) {
        i += 1;
    }
    let mut digits = i - int_start;
    if b.get(i) == Some(&b'.') {
        let frac_start = i + 1;
        let mut j = frac_start;
        while b.get(j).is_some_and(u8::is_ascii_digit) {
            j += 1;
        }
        digits += j - frac_start;
        if digits > 0 {
            i = j;
        }
    }
    if digits == 0 {
        return 0;
    }
    if matches!(b.get(i), Some(b'e') | Some(b'E')) {
        let mut j = i + 1;
        if matches!(b.get(j), Some(b'+') | Some(b'-')) {
            j += 1;
        }
        let exp_start = j;
        while b.get(j).is_some_and(u8::is_ascii_digit) {
            j += 1;
        }
        if j > exp_start {
            i = j;
        }
    }
    i
}

/// Splits a byte stream into lines, enforcing the maximum line length. An over-long line is
/// reported once as [`HwError::LineTooLong`] and its bytes are dropped up to the next newline,
/// so the stream resynchronises.
#[derive(Clone, Debug)]
pub struct LineBuffer {
    buf: Vec<u8>,
    max: usize,
    discarding: bool,
}

impl LineBuffer {
    /// A buffer for lines of at most `max` bytes (at least 1).
    pub fn new(max: usize) -> LineBuffer {
        LineBuffer {
            buf: Vec::new(),
            max: max.max(1),
            discarding: false,
        }
    }

    /// Append received bytes.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    /// The maximum line length.
    pub fn max_len(&self) -> usize {
        self.max
    }

    /// Bytes of an unfinished line.
    pub fn pending(&self) -> usize {
        self.buf.len()
    }

    /// Take every line received so far that nobody asked for: the complete lines (an
    /// over-long one cut to the maximum length), and the unfinished one, whose rest is then
    /// dropped when it arrives (it began before the command about to be sent, so it cannot
    /// be its answer). The remainder of an over-long line already reported is not counted.
    pub fn take_stale(&mut self) -> Vec<Vec<u8>> {
        let mut stale = Vec::new();
        while let Some(nl) = self.buf.iter().position(|c| *c == b'\n') {
            let mut line: Vec<u8> = self.buf.drain(..=nl).collect();
            line.pop();
            if line.last() == Some(&b'\r') {
                line.pop();
            }
            if std::mem::take(&mut self.discarding) {
                continue;
            }
            line.truncate(self.max);
            stale.push(line);
        }
        if !self.buf.is_empty() {
            let mut partial = std::mem::take(&mut self.buf);
            if !self.discarding {
                partial.truncate(self.max);
                stale.push(partial);
            }
            self.discarding = true;
        }
        stale
    }

    /// The next complete line (without `\n` and a trailing `\r`), an over-long-line error, or
    /// `None` when no complete line is buffered yet.
    pub fn next_line(&mut self) -> Option<Result<Vec<u8>>> {
        loop {
            match self.buf.iter().position(|c| *c == b'\n') {
                Some(nl) => {
                    let mut line: Vec<u8> = self.buf.drain(..=nl).collect();
                    line.pop();
                    if line.last() == Some(&b'\r') {
                        line.pop();
                    }
                    if self.discarding {
                        self.discarding = false;
                        continue;
                    }
                    if line.len() > self.max {
                        return Some(Err(HwError::LineTooLong { max: self.max }));
                    }
                    return Some(Ok(line));
                }
                None => {
                    // `max` bytes plus a possible `\r` may still be a valid line.
                    if self.buf.len() > self.max + 1 {
                        self.buf.clear();
                        if !self.discarding {
                            self.discarding = true;
                            return Some(Err(HwError::LineTooLong { max: self.max }));
                        }
                    }
                    return None;
                }
            }
        }
    }
}

/// The whole protocol as the host side uses it.
#[derive(Clone, Debug, PartialEq)]
pub struct Protocol {
    /// The set command (fields `bulb`, `fan`, `led`).
    pub command: Template,
    /// The reply to a set command (fields `temperature`, `light`, `fan_speed`).
    pub reply: Template,
    /// Line sent once after connecting to identify the rig; `None`: no handshake.
    pub hello: Option<String>,
    /// Prefix of the expected answer to `hello`.
    pub hello_reply: String,
    /// Prefix of an error line from the rig; `None`: the rig sends none.
    pub error_prefix: Option<String>,
    /// Maximum line length in bytes.
    pub max_line: usize,
    /// The `udaq28lt` dialect: integer commands and six raw, calibrated readings instead of
    /// the templates (`command` and `reply` are then unused).
    pub udaq: Option<Udaq>,
}

impl Default for Protocol {
    fn default() -> Protocol {
        Protocol {
            // The defaults are valid templates; a failure here is impossible.
            command: Template::command(DEFAULT_COMMAND).unwrap_or_else(|_| unreachable!()),
            reply: Template::reply(DEFAULT_REPLY).unwrap_or_else(|_| unreachable!()),
            hello: Some(DEFAULT_HELLO.to_string()),
            hello_reply: DEFAULT_HELLO_REPLY.to_string(),
            error_prefix: Some(DEFAULT_ERROR_PREFIX.to_string()),
            max_line: DEFAULT_MAX_LINE,
            udaq: None,
        }
    }
}

impl Protocol {
    /// The set command for these actuator values, in %.
    pub fn format_command(&self, bulb: f64, fan: f64, led: f64) -> String {
        match &self.udaq {
            Some(u) => u.format_command([bulb, fan, led]),
            None => self.command.format([bulb, fan, led]),
        }
    }

    /// Parse a reply line: an error line from the rig gives [`HwError::Rig`]; anything else
    /// must match the reply template (or the dialect's six fields). Returns the readings in
    /// the order of [`crate::udaq::READINGS`]: temperature, light, fan_speed, then the
    /// `udaq28lt` dialect's filtered temperature, filtered light and fan current (0 with the
    /// templates).
    pub fn parse_reply(&self, line: &[u8]) -> Result<[f64; 6]> {
        if line.len() > self.max_line {
            return Err(HwError::LineTooLong { max: self.max_line });
        }
        if let Some(msg) = self.error_message(line) {
            return Err(HwError::Rig(msg));
        }
        match &self.udaq {
            Some(u) => u.parse_reply(line),
            None => {
                let [t, l, f] = self.reply.parse(line)?;
                Ok([t, l, f, 0.0, 0.0, 0.0])
            }
        }
    }

    /// If `line` is an error line (`E` alone, or `E` and a space and a message), its message.
    pub fn error_message(&self, line: &[u8]) -> Option<String> {
        let prefix = self.error_prefix.as_deref()?.as_bytes();
        let line = trim_ascii(line);
        let rest = line.strip_prefix(prefix)?;
        if rest.is_empty() {
            return Some("(no message)".into());
        }
        if rest[0] == b' ' || rest[0] == b'\t' {
            let msg = String::from_utf8_lossy(trim_ascii(rest)).into_owned();
            return Some(msg.chars().take(200).collect());
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_round_trip() {
        let p = Protocol::default();
        assert_eq!(p.format_command(35.0, 5.0, 0.0), "S 35.00 5.00 0.00");
        let line = p.reply.format([31.4234, 23.12, 302.4]);
        assert_eq!(line, "R 31.42 23.1 302");
        assert_eq!(
            p.parse_reply(line.as_bytes()).unwrap(),
            [31.42, 23.1, 302.0, 0.0, 0.0, 0.0]
        );
        assert_eq!(
            p.parse_reply(b"  R\t31.42   23.1 302 \r").unwrap()[0],
            31.42
        );
    }

    #[test]
    fn errors_say_what_and_where() {
        let p = Protocol::default();
        let e = p.parse_reply(b"R 31.4 x 3").unwrap_err().to_string();
        assert!(
            e.contains("expected a number for `light` at column 8"),
            "{e}"
        );
        let e = p.parse_reply(b"R 31.4").unwrap_err().to_string();
        assert!(e.contains("expected a space at column 7"), "{e}");
        let e = p.parse_reply(b"Q 1 2 3").unwrap_err().to_string();
        assert!(e.contains("expected `R` at column 1"), "{e}");
        let e = p.parse_reply(b"R 1 2 3 4").unwrap_err().to_string();
        assert!(e.contains("unexpected text `4`"), "{e}");
        let e = p.parse_reply(b"E overheated").unwrap_err().to_string();
        assert!(e.contains("rig reported an error: overheated"), "{e}");
        assert!(p.parse_reply(b"R nan 1 2").is_err());
        assert!(p.parse_reply(b"R 1e999 1 2").is_err());
    }

    #[test]
    fn custom_templates() {
        let t = Template::reply("T={temperature};L={light};{_};F={fan_speed}rpm").unwrap();
        assert_eq!(
            t.parse(b"T=30.5;L=-1e-1;junk;F=1200rpm").unwrap(),
            [30.5, -0.1, 1200.0]
        );
        let t = Template::reply("{temperature}").unwrap();
        assert_eq!(t.parse(b"36.6").unwrap(), [36.6, 0.0, 0.0]);
        assert!(Template::reply("R {temperature}{light}").is_err());
        assert!(Template::reply("R {light}").is_err());
        assert!(Template::reply("R {temp}").is_err());
        assert!(Template::command("S {bulb:2}").is_err());
        assert!(Template::command("S {bulb").is_err());
        assert!(Template::command("S }").is_err());
        let c = Template::command("{{set}} {bulb:.1},{fan:.0}").unwrap();
        assert_eq!(c.format([12.34, 50.0, 0.0]), "{set} 12.3,50");
        assert_eq!(c.parse(b"{set} 12.3,50").unwrap(), [12.3, 50.0, 0.0]);
    }

    /// Fuzz finding (fuzz/seeds/rig_reply/finding_field_then_dot): `{temperature}.` was
    /// accepted, wrote 30000000 as `30000000.` and could not read that back (the number took
    /// the dot). A literal that could continue a number may not follow a field.
    #[test]
    fn a_literal_that_could_continue_a_number_may_not_follow_a_field() {
        let e = Template::reply("{temperature}.").unwrap_err().to_string();
        assert_eq!(
            e,
            "bad template \"{temperature}.\": `{temperature}` is followed directly by `.`, which could continue its number: put a space or another character between them"
        );
        for bad in [
            "R {temperature}.{light}",
            "{temperature}5",
            "{temperature}e5",
            "{temperature}E",
        ] {
            assert!(Template::reply(bad).is_err(), "{bad}");
        }
        // Found reading the fuzz target's invariant: `{_}` was written as `0` even where the
        // text after it starts with `0`, the byte at which the skip stops.
        let t = Template::reply("{_}0 {temperature}").unwrap();
        assert_eq!(t.format([1.0, 0.0, 0.0]), "10 1");
        assert_eq!(t.parse(b"10 1").unwrap(), [1.0, 0.0, 0.0]);
        let t = Template::reply("T{temperature}C,{light}%").unwrap();
        assert_eq!(t.format([30000000.0, 2.5, 0.0]), "T30000000C,2.5%");
        assert_eq!(t.parse(b"T30000000C,2.5%").unwrap(), [30000000.0, 2.5, 0.0]);
    }

    #[test]
    fn stale_lines_are_taken_with_the_unfinished_one() {
        let mut b = LineBuffer::new(8);
        b.push(b"R 1 2 3\nabcdefghijkl\nR 4");
        let stale = b.take_stale();
        assert_eq!(stale, [&b"R 1 2 3"[..], b"abcdefgh", b"R 4"]);
        // The rest of the unfinished line is dropped when it comes; the next line is read.
        b.push(b" 5 6\nR 7 8 9\n");
        assert_eq!(b.next_line().unwrap().unwrap(), b"R 7 8 9");
        assert!(b.take_stale().is_empty());
    }

    #[test]
    fn line_buffer_limits_and_resyncs() {
        let mut b = LineBuffer::new(8);
        b.push(b"R 1 2 3\r\nabc");
        assert_eq!(b.next_line().unwrap().unwrap(), b"R 1 2 3");
        assert!(b.next_line().is_none());
        b.push(b"defghijklmnop");
        assert!(matches!(
            b.next_line(),
            Some(Err(HwError::LineTooLong { max: 8 }))
        ));
        b.push(b"qrstuvwxyz0123456789");
        assert!(b.next_line().is_none());
        b.push(b"tail\nok\n");
        assert_eq!(b.next_line().unwrap().unwrap(), b"ok");
        b.push(b"123456789\n");
        assert!(matches!(
            b.next_line(),
            Some(Err(HwError::LineTooLong { .. }))
        ));
    }
}
