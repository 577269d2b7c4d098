//! The layout of the analyses' JSON documents (`blocksim linearize`, `blocksim freq --json`):
//! serde_json with a [`Formatter`] that writes the top-level object one member a line, a list
//! of lists (a matrix) one row a line, and everything else on one line with `", "` and `": "`
//! between items; numbers in Rust's shortest round-trip form (`{:?}`: `1.0`, `1e-5`), `-0.0`
//! as `0.0`, a non-finite number as `null` (serde_json's own rule for those).
//!
//! The layout is the documents' since version 1 (docs/linearize-format.md): tools that diff
//! two linearizations line by line see one matrix row per line.

use std::io::{self, Write};

use serde::Serialize;
use serde_json::ser::{CharEscape, Formatter};

/// `value` as a document in the layout of the module docs, with a final newline.
pub fn to_document<T: Serialize + ?Sized>(value: &T) -> String {
    let mut out = Vec::new();
    let mut serializer =
        serde_json::Serializer::with_formatter(&mut out, DocumentFormatter::default());
    // Writing into a Vec cannot fail, and the documents' types serialize infallibly (plain
    // structs, strings, numbers, sequences).
    value
        .serialize(&mut serializer)
        .expect("a JSON document serializes into memory");
    out.push(b'\n');
    String::from_utf8(out).expect("serde_json writes UTF-8")
}

/// Where the formatter is: the open containers, and whether the separator before the next
/// item of an array is still to be written (it depends on whether that item is an array).
#[derive(Default)]
struct DocumentFormatter {
    /// One entry per open object or array, outermost first: for an array, whether it has had
    /// an array item (a matrix: its rows on lines of their own).
    open: Vec<Container>,
    /// The next array item's position (`Some(first)`), before its separator is written.
    pending_item: Option<bool>,
}

#[derive(Clone, Copy, PartialEq)]
enum Container {
    Object,
    Array { rows: bool },
}

impl DocumentFormatter {
    /// Writes the separator an array item waits for, before a value that is not an array.
    fn value_start<W: ?Sized + Write>(&mut self, writer: &mut W) -> io::Result<()> {
        match self.pending_item.take() {
            Some(false) => writer.write_all(b", "),
            _ => Ok(()),
        }
    }
}

/// The integer writers, each after the separator an array item waits for.
macro_rules! integers {
    ($($name:ident: $ty:ty),* $(,)?) => {$(
        fn $name<W: ?Sized + Write>(&mut self, writer: &mut W, value: $ty) -> io::Result<()> {
            self.value_start(writer)?;
            write!(writer, "{value}")
        }
    )*};
}

impl Formatter for DocumentFormatter {
    fn write_null<W: ?Sized + Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.value_start(writer)?;
        writer.write_all(b"null")
    }

    fn write_bool<W: ?Sized + Write>(&mut self, writer: &mut W, value: bool) -> io::Result<()> {
        self.value_start(writer)?;
        writer.write_all(if value { b"true" } else { b"false" })
    }

    integers! {
        write_u8: u8, write_u16: u16, write_u32: u32, write_u64: u64,
        write_i8: i8, write_i16: i16, write_i32: i32, write_i64: i64,
    }

    /// serde_json calls this for finite values only (it writes `null` for the others).
    fn write_f64<W: ?Sized + Write>(&mut self, writer: &mut W, value: f64) -> io::Result<()> {
        self.value_start(writer)?;
        // `+ 0.0` turns -0.0 into 0.0.
        write!(writer, "{:?}", value + 0.0)
    }

    fn begin_string<W: ?Sized + Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.value_start(writer)?;
        writer.write_all(b"\"")
    }

    /// Every control character but `\n`, `\r`, `\t` as `\u00XX` (serde_json would write `\b`
    /// and `\f`): the documents' escapes since version 1.
    fn write_char_escape<W: ?Sized + Write>(
        &mut self,
        writer: &mut W,
        escape: CharEscape,
    ) -> io::Result<()> {
        match escape {
            CharEscape::Quote => writer.write_all(b"\\\""),
            CharEscape::ReverseSolidus => writer.write_all(b"\\\\"),
            CharEscape::Solidus => writer.write_all(b"\\/"),
            CharEscape::LineFeed => writer.write_all(b"\\n"),
            CharEscape::CarriageReturn => writer.write_all(b"\\r"),
            CharEscape::Tab => writer.write_all(b"\\t"),
            CharEscape::Backspace => writer.write_all(b"\\u0008"),
            CharEscape::FormFeed => writer.write_all(b"\\u000c"),
            CharEscape::AsciiControl(byte) => write!(writer, "\\u{byte:04x}"),
        }
    }

    fn begin_array<W: ?Sized + Write>(&mut self, writer: &mut W) -> io::Result<()> {
        // An array as an array's item is a row: on a line of its own.
        if let Some(first) = self.pending_item.take() {
            if let Some(Container::Array { rows }) = self.open.last_mut() {
                *rows = true;
            }
            writer.write_all(if first { b"\n    " } else { b",\n    " })?;
        }
        self.open.push(Container::Array { rows: false });
        writer.write_all(b"[")
    }

    fn end_array<W: ?Sized + Write>(&mut self, writer: &mut W) -> io::Result<()> {
        match self.open.pop() {
            Some(Container::Array { rows: true }) => writer.write_all(b"\n  ]"),
            _ => writer.write_all(b"]"),
        }
    }

    fn begin_array_value<W: ?Sized + Write>(
        &mut self,
        _writer: &mut W,
        first: bool,
    ) -> io::Result<()> {
        self.pending_item = Some(first);
        Ok(())
    }

    fn end_array_value<W: ?Sized + Write>(&mut self, _writer: &mut W) -> io::Result<()> {
        Ok(())
    }

    fn begin_object<W: ?Sized + Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.value_start(writer)?;
        self.open.push(Container::Object);
        writer.write_all(b"{")
    }

    fn end_object<W: ?Sized + Write>(&mut self, writer: &mut W) -> io::Result<()> {
        let top = self.open.len() == 1;
        self.open.pop();
        writer.write_all(if top { b"\n}" } else { b"}" })
    }

    fn begin_object_key<W: ?Sized + Write>(
        &mut self,
        writer: &mut W,
        first: bool,
    ) -> io::Result<()> {
        let top = self.open.len() == 1;
        writer.write_all(match (top, first) {
            (true, true) => b"\n  ",
            (true, false) => b",\n  ",
            (false, true) => b"",
            (false, false) => b", ",
        })
    }

    fn begin_object_value<W: ?Sized + Write>(&mut self, writer: &mut W) -> io::Result<()> {
        writer.write_all(b": ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct Doc {
        name: &'static str,
        point: Point,
        m: Vec<Vec<f64>>,
        empty: Vec<Vec<f64>>,
        list: Vec<f64>,
        none: Option<u32>,
    }

    #[derive(Serialize)]
    struct Point {
        t: f64,
        flag: bool,
    }

    #[test]
    fn layout_numbers_and_escapes() {
        let doc = Doc {
            name: "a\"b\\c\n\u{8}\u{1}",
            point: Point {
                t: -0.0,
                flag: true,
            },
            m: vec![vec![1.0, 1e-5], vec![f64::NAN, 2.5e16]],
            empty: vec![],
            list: vec![0.1, 100.0],
            none: None,
        };
        // Rust's `{:?}` of f64: 1e-5 in exponent form below 1e-4, 2.5e16 from 1e16 on.
        let expected = "{\n  \"name\": \"a\\\"b\\\\c\\n\\u0008\\u0001\",\n  \"point\": {\"t\": 0.0, \"flag\": true},\n  \"m\": [\n    [1.0, 1e-5],\n    [null, 2.5e16]\n  ],\n  \"empty\": [],\n  \"list\": [0.1, 100.0],\n  \"none\": null\n}\n";
        assert_eq!(to_document(&doc), expected);
    }
}
