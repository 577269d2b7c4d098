//! bytes -> the host's side of the rig protocol: a reply template, then a byte stream split into
//! lines and parsed as replies, as the `tom1a` block reads them (`hw/src/protocol.rs`). No input
//! may panic or hang, and:
//!
//! * every line the line buffer gives is at most `max_line` bytes and has no newline;
//! * every reply that parses has finite values;
//! * what the rig writes with a template, the host reads back: formatting the values of a
//!   parsed reply and parsing that again gives the same text when formatted once more, and the
//!   same values when the template has no `:.N` precision (the virtual rig answers with
//!   `Template::format`, the block reads with `Template::parse`).
//!
//! Input: the first line is the reply template (when it is not a valid one, the default is
//! used); the first byte also sets the chunk size in which the rest arrives (1..=16 bytes) and
//! the maximum line length (16..=271); every fifth chunk the stale lines are taken, as before a
//! command.
//!
//! Run: `cd fuzz && cargo +nightly fuzz run rig_reply corpus/rig_reply seeds/rig_reply -- -max_total_time=300`

#![no_main]

use blocksim_hw::protocol::{LineBuffer, Protocol, Template, DEFAULT_REPLY};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&knob, rest)) = data.split_first() else {
        return;
    };
    let (template_text, stream) = match rest.iter().position(|c| *c == b'\n') {
        Some(nl) => (&rest[..nl], &rest[nl + 1..]),
        None => (&b""[..], rest),
    };
    let reply = std::str::from_utf8(template_text)
        .ok()
        .and_then(|t| Template::reply(t).ok())
        .unwrap_or_else(|| Template::reply(DEFAULT_REPLY).unwrap());
    let max_line = 16 + (knob as usize) % 256;
    let protocol = Protocol {
        reply: reply.clone(),
        max_line,
        ..Protocol::default()
    };
    let mut lines = LineBuffer::new(max_line);
    let chunk = 1 + (knob as usize) % 16;
    let check = |line: &[u8]| {
        assert!(line.len() <= max_line, "a line of {} bytes", line.len());
        assert!(!line.contains(&b'\n'));
        let _ = protocol.error_message(line);
        if let Ok(v6) = protocol.parse_reply(line) {
            assert!(v6.iter().all(|x| x.is_finite()), "{v6:?}");
            // The template dialect fills the first three readings.
            let v = [v6[0], v6[1], v6[2]];
            let written = reply.format(v);
            let again = reply
                .parse(written.as_bytes())
                .unwrap_or_else(|e| panic!("{:?} formats {v:?} as {written:?}, which it cannot read back: {e}", reply.text()));
            assert_eq!(reply.format(again), written, "{:?}", reply.text());
            // Without `:.N` a value is written in the shortest form that reads back exactly:
            // then the values themselves must come back, not just the text.
            if !reply.text().contains(':') {
                assert_eq!(again, v, "{:?} writes {v:?} as {written:?} and reads it back as {again:?}", reply.text());
            }
        }
    };
    for (k, piece) in stream.chunks(chunk).enumerate() {
        lines.push(piece);
        if k % 5 == 4 {
            for stale in lines.take_stale() {
                assert!(stale.len() <= max_line);
            }
        }
        while let Some(line) = lines.next_line() {
            if let Ok(line) = line {
                check(&line);
            }
        }
    }
});
