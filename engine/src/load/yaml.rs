//! The one place that reads YAML.
//!
//! serde_yaml is deprecated upstream; everything that touches it lives here, so that swapping
//! the YAML library is a change to this file alone. The rest of the engine sees
//! [`DiagramSpec`] and [`SourceMap`].
//!
//! serde_yaml reports line and column for syntax and type errors but keeps no spans for values,
//! so [`SourceMap`] finds the line of a block, a parameter or a field by reading the text's
//! indentation. It understands block-style YAML (what the shipped diagrams use) and flow maps
//! written on one line (`w: {type: step, time: 1}`); for anything else it answers `None` and the
//! error is reported without a line.

use std::collections::HashMap;

use crate::load::spec::DiagramSpec;

/// A YAML failure with the position serde_yaml gives (1-based).
#[derive(Debug, Clone, PartialEq)]
pub struct YamlError {
    /// serde_yaml's message, control characters escaped and its middle cut past 240
    /// characters (serde_yaml quotes an offending scalar whole).
    pub message: String,
    /// 1-based line of the fault, when serde_yaml reports one.
    pub line: Option<usize>,
    /// 1-based column on that line, when serde_yaml reports one.
    pub column: Option<usize>,
}

/// How deeply flow collections (`[...]`, `{...}`) may nest. The YAML scanner's time grows
/// with the square of the nesting (200 KB of `[[[...]]]` took 38 s, 500 KB two minutes,
/// before serde_yaml's own recursion limit of 128 said no); a diagram needs four or five
/// levels (a matrix in a block in `blocks:`).
pub(crate) const MAX_FLOW_DEPTH: usize = 64;

/// Parse a diagram file's text.
pub fn parse_diagram(text: &str) -> Result<DiagramSpec, YamlError> {
    check_flow_depth(text)?;
    let spec = serde_yaml::from_str::<DiagramSpec>(text).map_err(yaml_error)?;
    // Maps into IndexMap keep the last of two equal keys without a word; serde_yaml's own
    // Value rejects them, so a second pass catches a block, parameter or field written twice.
    serde_yaml::from_str::<serde_yaml::Value>(text).map_err(yaml_error)?;
    Ok(spec)
}

/// A YAML text as the JSON value a JSON Schema validator checks (yaml-language-server reads a
/// diagram the same way: YAML 1.2 scalars, `yes` a string). JSON has no infinities and no NaN:
/// `.inf` becomes the largest finite number and `.nan` 0, so that a schema sees the numbers they
/// are (serde_json would make them `null`); a tag is dropped, a key that is not a string is
/// written as YAML writes it.
pub fn to_json(text: &str) -> Result<serde_json::Value, YamlError> {
    check_flow_depth(text)?;
    let value = serde_yaml::from_str::<serde_yaml::Value>(text).map_err(yaml_error)?;
    Ok(yaml_to_json(value))
}

fn yaml_to_json(value: serde_yaml::Value) -> serde_json::Value {
    use serde_json::Value as Json;
    use serde_yaml::Value as Yaml;
    match value {
        Yaml::Null => Json::Null,
        Yaml::Bool(b) => Json::Bool(b),
        Yaml::Number(n) => match (n.as_u64(), n.as_i64(), n.as_f64()) {
            (Some(u), _, _) => Json::from(u),
            (None, Some(i), _) => Json::from(i),
            (None, None, Some(x)) => {
                let finite = if x.is_nan() {
                    0.0
                } else {
                    x.clamp(-f64::MAX, f64::MAX)
                };
                Json::from(finite)
            }
            (None, None, None) => Json::Null,
        },
        Yaml::String(s) => Json::String(s),
        Yaml::Sequence(items) => Json::Array(items.into_iter().map(yaml_to_json).collect()),
        Yaml::Mapping(map) => Json::Object(
            map.into_iter()
                .map(|(k, v)| {
                    let key = match k {
                        Yaml::String(s) => s,
                        other => serde_yaml::to_string(&other)
                            .unwrap_or_default()
                            .trim_end()
                            .to_string(),
                    };
                    (key, yaml_to_json(v))
                })
                .collect(),
        ),
        Yaml::Tagged(tagged) => yaml_to_json(tagged.value),
    }
}

/// Refuse flow collections nested deeper than [`MAX_FLOW_DEPTH`], in one linear pass and
/// before the YAML scanner sees them. A bracket counts where YAML reads it as one: inside a
/// flow collection, or where a value starts; quoted scalars, comments and block scalars
/// (`|`, `>`) are skipped. Anything else is left to serde_yaml to judge.
fn check_flow_depth(text: &str) -> Result<(), YamlError> {
    let mut depth = 0usize;
    let (mut line, mut col) = (1usize, 0usize);
    // The last character that was not a space: a value starts after `:`, `-`, `?`, `,`, an
    // opening bracket or at the start of a line.
    let mut prev: Option<char> = None;
    // Inside a block scalar: the indentation of the line that opened it.
    let mut block_scalar: Option<usize> = None;
    let mut at_line_start = true;
    let mut indent = 0usize;
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        col += 1;
        if c == '\n' {
            (line, col, prev, at_line_start, indent) = (line + 1, 0, None, true, 0);
            continue;
        }
        if at_line_start {
            if c == ' ' {
                indent += 1;
                continue;
            }
            at_line_start = false;
            if let Some(opened) = block_scalar {
                if indent > opened {
                    skip_line(&mut chars);
                    (line, col, prev, at_line_start, indent) = (line + 1, 0, None, true, 0);
                    continue;
                }
                block_scalar = None;
            }
        }
        let value_start = matches!(prev, None | Some(':' | '-' | '?' | ',' | '[' | '{'));
        match c {
            ' ' | '\t' | '\r' => continue,
            '#' => {
                skip_line(&mut chars);
                (line, col, prev, at_line_start, indent) = (line + 1, 0, None, true, 0);
                continue;
            }
            '"' | '\'' if value_start => {
                // A quoted scalar, possibly over several lines; `\"` and `''` do not end it.
                while let Some(q) = chars.next() {
                    col += 1;
                    if q == '\n' {
                        (line, col) = (line + 1, 0);
                    } else if c == '"' && q == '\\' {
                        if chars.next() == Some('\n') {
                            (line, col) = (line + 1, 0);
                        } else {
                            col += 1;
                        }
                    } else if q == c {
                        if c == '\'' && chars.peek() == Some(&'\'') {
                            chars.next();
                            col += 1;
                        } else {
                            break;
                        }
                    }
                }
            }
            '|' | '>' if value_start && depth == 0 => block_scalar = Some(indent),
            '[' | '{' if value_start || depth > 0 => {
                depth += 1;
                if depth > MAX_FLOW_DEPTH {
                    return Err(YamlError {
                        message: format!(
                            "lists and maps nested more than {MAX_FLOW_DEPTH} levels deep (`[` and `{{` inside each other); a diagram needs a handful"
                        ),
                        line: Some(line),
                        column: Some(col),
                    });
                }
            }
            ']' | '}' if depth > 0 => depth -= 1,
            // Inside a plain scalar (`name: a[b`): not a bracket, and not a value start after.
            '[' | '{' => continue,
            _ => {}
        }
        prev = Some(c);
    }
    Ok(())
}

fn skip_line(chars: &mut std::iter::Peekable<std::str::Chars<'_>>) {
    for c in chars.by_ref() {
        if c == '\n' {
            break;
        }
    }
}

fn yaml_error(e: serde_yaml::Error) -> YamlError {
    let location = e.location();
    YamlError {
        // serde_yaml quotes the offending value whole: a whole file when the file is one
        // scalar (`/etc/passwd` given as a diagram).
        message: crate::error::cut_middle(
            &clean_message(&e.to_string()),
            4 * crate::error::QUOTE_LIMIT,
        ),
        line: location.as_ref().map(|l| l.line()),
        column: location.as_ref().map(|l| l.column()),
    }
}

/// serde_yaml appends " at line L column C" to its messages; we print the position ourselves.
/// Its message for an `in:` that is none of the accepted shapes names a Rust type; say what
/// is accepted instead.
fn clean_message(message: &str) -> String {
    let message = match message.rfind(" at line ") {
        Some(i) => &message[..i],
        None => message,
    };
    match message.strip_suffix("data did not match any variant of untagged enum Inputs") {
        Some(path) => format!(
            "{path}`in:` must be a signal name, a list of signal names (port order) or a map port: signal name"
        ),
        None => message.to_string(),
    }
}

/// Line lookup in a diagram's text.
#[derive(Debug, Clone, Default)]
pub struct SourceMap {
    lines: Vec<String>,
    /// Top-level key -> its first line (1-based).
    top: HashMap<String, usize>,
    /// Top-level key -> (key of a direct child written in block style -> its first line).
    children: HashMap<String, HashMap<String, usize>>,
}

impl SourceMap {
    /// Index the text once, so that looking up a block is O(1) however large the file is
    /// (a linear scan per block made loading 10^4 blocks quadratic).
    pub(crate) fn new(text: &str) -> SourceMap {
        let lines: Vec<String> = text.lines().map(str::to_string).collect();
        let mut top = HashMap::new();
        let mut children: HashMap<String, HashMap<String, usize>> = HashMap::new();
        // The section being read (only its first occurrence) and its children's indent.
        let mut section: Option<String> = None;
        let mut child_indent = None;
        for (i, line) in lines.iter().enumerate() {
            if is_blank(line) {
                continue;
            }
            let ind = indent(line);
            if ind == 0 {
                section = None;
                child_indent = None;
                if let Some(key) = key_of(line) {
                    if !top.contains_key(key) {
                        top.insert(key.to_string(), i + 1);
                        section = Some(key.to_string());
                        // A section written as a flow map on its own line
                        // (`blocks: {a: {...}, b: {...}}`): its keys are indexed too. Searching
                        // the line once per block was quadratic (4·10^4 blocks: 20 s).
                        let rest = &line[line.find(':').map_or(line.len(), |c| c + 1)..];
                        let entries = children.entry(key.to_string()).or_default();
                        for name in flow_map_keys(rest) {
                            entries.entry(name.to_string()).or_insert(i + 1);
                        }
                    }
                }
                continue;
            }
            let Some(sec) = &section else { continue };
            let ci = *child_indent.get_or_insert(ind);
            if ind == ci {
                if let Some(key) = key_of(line) {
                    children
                        .entry(sec.clone())
                        .or_default()
                        .entry(key.to_string())
                        .or_insert(i + 1);
                }
            }
        }
        SourceMap {
            lines,
            top,
            children,
        }
    }

    /// Line (1-based) of a top-level key such as `params` or `blocks`.
    pub(crate) fn top_key(&self, key: &str) -> Option<usize> {
        self.top.get(key).copied()
    }

    /// Line of the entry `name` directly under the top-level `section`.
    pub(crate) fn entry(&self, section: &str, name: &str) -> Option<usize> {
        self.children.get(section)?.get(name).copied()
    }

    /// The entries directly under the top-level `section` (block style, or a flow map on the
    /// section's own line) with their lines, in no particular order.
    pub fn entries<'a>(&'a self, section: &str) -> impl Iterator<Item = (&'a str, usize)> + 'a {
        self.children
            .get(section)
            .into_iter()
            .flat_map(|entries| entries.iter().map(|(name, &line)| (name.as_str(), line)))
    }

    /// Line of field `field` of the entry `name` under `section` (same line for a flow map).
    pub(crate) fn field(&self, section: &str, name: &str, field: &str) -> Option<usize> {
        let entry = self.entry(section, name)?;
        if Some(entry) == self.top_key(section) {
            // The whole section is one flow map on this line: nothing finer to find.
            return Some(entry);
        }
        let entry_line = &self.lines[entry - 1];
        if inline_key(entry_line, field, 0).is_some() && key_of(entry_line) != Some(field) {
            return Some(entry);
        }
        let base = indent(entry_line);
        for (i, line) in self.lines.iter().enumerate().skip(entry) {
            if is_blank(line) {
                continue;
            }
            if indent(line) <= base {
                break;
            }
            if key_of(line) == Some(field) || inline_key(line, field, 0).is_some() {
                return Some(i + 1);
            }
        }
        Some(entry)
    }
}

fn is_blank(line: &str) -> bool {
    let t = line.trim_start();
    t.is_empty() || t.starts_with('#')
}

fn indent(line: &str) -> usize {
    line.len() - line.trim_start_matches([' ', '-']).len()
}

/// The key of a `key: value` line, if it is one.
fn key_of(line: &str) -> Option<&str> {
    let t = line.trim_start_matches([' ', '-']);
    let colon = t.find(':')?;
    let key = t[..colon].trim().trim_matches(['"', '\'']);
    (!key.is_empty() && !key.contains(['{', '[', ' '])).then_some(key)
}

/// The keys of the flow map that `text` starts with (after spaces), at its own level only;
/// stops at the end of the text (a flow map continued on the next lines yields its first
/// line's keys). Quoted keys lose their quotes.
fn flow_map_keys(text: &str) -> Vec<&str> {
    let mut keys = Vec::new();
    let trimmed = text.trim_start();
    if !trimmed.starts_with('{') {
        return keys;
    }
    let bytes = trimmed.as_bytes();
    let mut depth = 0usize;
    // Where the current top-level key starts, and whether its value is being read.
    let (mut key_start, mut in_value) = (None, false);
    // The last byte that was not a space: a quote opens a scalar only at a token's start.
    let mut prev = b'{';
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        match c {
            b'"' | b'\'' if matches!(prev, b'{' | b'[' | b',' | b':') => {
                let open = i;
                i += 1;
                while i < bytes.len() {
                    if c == b'"' && bytes[i] == b'\\' {
                        i += 2;
                        continue;
                    }
                    if bytes[i] == c {
                        if c == b'\'' && bytes.get(i + 1) == Some(&b'\'') {
                            i += 2;
                            continue;
                        }
                        break;
                    }
                    i += 1;
                }
                if depth == 1 && !in_value && key_start.is_none() {
                    key_start = Some(open);
                }
            }
            b'{' | b'[' => {
                depth += 1;
                if depth == 1 {
                    (key_start, in_value) = (None, false);
                }
            }
            b'}' | b']' => {
                depth = depth.saturating_sub(1);
                if depth == 0 {
                    break;
                }
            }
            b',' if depth == 1 => (key_start, in_value) = (None, false),
            b':' if depth == 1 && !in_value => {
                if let Some(start) = key_start.take() {
                    let key = trimmed[start..i].trim().trim_matches(['"', '\'']);
                    if !key.is_empty() {
                        keys.push(key);
                    }
                }
                in_value = true;
            }
            b' ' | b'\t' => {
                i += 1;
                continue;
            }
            _ if depth == 1 && !in_value && key_start.is_none() => key_start = Some(i),
            _ => {}
        }
        prev = c;
        i += 1;
    }
    keys
}

/// Column of `key:` inside a flow map on this line (after byte offset `from`).
fn inline_key(line: &str, key: &str, from: usize) -> Option<usize> {
    // An empty key matches everywhere and would never advance the search (a 46-byte file with
    // `"": 1` in a flow map hung every command); it has no line of its own to find.
    if key.is_empty() {
        return None;
    }
    let hay = line.get(from..)?;
    let brace = hay.find('{')?;
    let inner = &hay[brace..];
    let mut search = 0;
    while let Some(pos) = inner[search..].find(key) {
        let at = search + pos;
        let before = inner[..at].chars().last();
        let after = inner[at + key.len()..].trim_start();
        if matches!(before, Some('{') | Some(',') | Some(' ')) && after.starts_with(':') {
            return Some(from + brace + at + 1);
        }
        search = at + key.len();
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "name: x\nparams:\n  Ks: 1\n  Km: Ks\nblocks:\n  w: {type: step, time: 1}\n  # comment\n  sat:\n    type: saturation\n    lower: -1\n    in: [w]\nrecord: [w]\n";

    #[test]
    fn finds_entries_and_fields() {
        let map = SourceMap::new(TEXT);
        assert_eq!(map.top_key("blocks"), Some(5));
        assert_eq!(map.entry("params", "Km"), Some(4));
        assert_eq!(map.entry("blocks", "w"), Some(6));
        assert_eq!(map.entry("blocks", "sat"), Some(8));
        assert_eq!(map.field("blocks", "sat", "lower"), Some(10));
        assert_eq!(map.field("blocks", "w", "time"), Some(6));
        assert_eq!(map.entry("blocks", "nope"), None);
    }

    #[test]
    fn empty_keys_are_found_without_hanging() {
        // `"": 1` in a flow map never advanced the search in `inline_key`: every command hung.
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let map = SourceMap::new("blocks:\n  w: {type: step, \"\": 1}\nparams: {\"\": 1}\n");
            let _ = tx.send((map.field("blocks", "w", ""), map.entry("params", "")));
        });
        let found = rx.recv_timeout(std::time::Duration::from_secs(60));
        // No line of its own: the block's line, and none for the parameter.
        assert_eq!(found, Ok((Some(2), None)));
    }

    #[test]
    fn deep_flow_nesting_is_refused_where_it_goes_too_deep() {
        // 64 `[` inside a `{` on line 2: the last `[` is level 65, at column 9 + 64 (after
        // `  w: {x: `).
        let text = format!(
            "blocks:\n  w: {{x: {}{}}}\n",
            "[".repeat(64),
            "]".repeat(64)
        );
        let e = parse_diagram(&text).unwrap_err();
        assert!(
            e.message.starts_with("lists and maps nested more than 64"),
            "{}",
            e.message
        );
        assert_eq!((e.line, e.column), (Some(2), Some(9 + 64)));
        // 64 levels are fine as far as nesting goes (serde_yaml then says what it thinks).
        let ok = format!("blocks:\n  w: {}{}\n", "[".repeat(64), "]".repeat(64));
        assert!(!parse_diagram(&ok)
            .unwrap_err()
            .message
            .contains("nested more"));
        // Brackets in quotes, comments, block scalars and plain scalars do not count.
        let deep = "[".repeat(100);
        for text in [
            format!("name: \"{deep}\"\nblocks: {{}}\n"),
            format!("name: '{deep}'\nblocks: {{}}\n"),
            format!("# {deep}\nblocks: {{}}  # {deep}\n"),
            format!("description: |\n  {deep}\n  {deep}\nblocks: {{}}\n"),
            format!("name: a{deep}\nblocks: {{}}\n"),
        ] {
            assert!(
                parse_diagram(&text).is_ok(),
                "{text}: {:?}",
                parse_diagram(&text).err()
            );
        }
    }

    #[test]
    fn a_section_written_as_one_flow_map_is_indexed() {
        let map = SourceMap::new(
            "name: x\nblocks: {w: {type: step, time: 1}, 'q r': {in: [w, \"a, b: c\"]}, g: {type: gain}}\nrecord: [w]\n",
        );
        for name in ["w", "q r", "g"] {
            assert_eq!(map.entry("blocks", name), Some(2), "{name}");
        }
        // Keys of the blocks' own maps, and text inside quotes, are not entries.
        for name in ["type", "time", "in", "a", "b"] {
            assert_eq!(map.entry("blocks", name), None, "{name}");
        }
        assert_eq!(map.field("blocks", "g", "type"), Some(2));
        assert_eq!(
            flow_map_keys(" {a: 1, \"b\": [1, {c: 2}], d: don't, e: 3"),
            ["a", "b", "d", "e"]
        );
    }

    #[test]
    fn syntax_error_has_position() {
        let e = parse_diagram("blocks:\n  a: {type: [\n").unwrap_err();
        assert!(e.line.is_some());
    }

    #[test]
    fn keys_written_twice_are_errors() {
        // These used to load, silently keeping the last definition.
        for text in [
            "blocks:\n  c: {type: constant, value: 1}\n  c: {type: constant, value: 2}\n",
            "blocks:\n  c: {type: constant, value: 1, value: 2}\n",
            "params:\n  a: 1\n  a: 2\nblocks: {}\n",
        ] {
            let e = parse_diagram(text).unwrap_err();
            assert!(
                e.message.contains("duplicate entry"),
                "{text}: {}",
                e.message
            );
            assert!(e.line.is_some(), "{text}");
        }
    }

    #[test]
    fn bad_inputs_shape_says_what_is_accepted() {
        let e = parse_diagram("blocks:\n  g: {type: gain, in: [1]}\n").unwrap_err();
        assert!(
            e.message
                .starts_with("blocks.g: `in:` must be a signal name"),
            "{}",
            e.message
        );
        assert_eq!(e.line, Some(2));
    }

    #[test]
    fn unknown_top_level_field_is_an_error() {
        let e = parse_diagram("blokcs: {}\n").unwrap_err();
        assert!(
            e.message.contains("unknown field `blokcs`"),
            "{}",
            e.message
        );
    }
}
