//! Reply lines that answer no command (issue 13, item 4): a rig that sends an extra line is
//! not allowed to shift every later reading by one sample. Before each command the block takes
//! every line already received as stray, counts it, and past `max_out_of_sync` ends the run
//! before the next command (the safe state still goes out).
//!
//! The rig here is a scripted TCP peer: it answers the k-th set command with temperature k
//! (`R k.00 2.0 0`), so a reading taken from the wrong reply shows at once, and sends its extra
//! line (`R 99.00 2.0 0`) in the same write as the reply to the commands it is told to, so the
//! line is certainly there before the next command. It records every line it receives.

mod common;

use std::io::{BufRead, BufReader, Write};
use std::net::TcpListener;
use std::thread::JoinHandle;
use std::time::Duration;

use blocksim_engine::block::Block;
use blocksim_hw::transport::Backend;
use blocksim_hw::{Tom1aBlock, Tom1aConfig};
use common::*;

/// A rig that adds `R 99.00 2.0 0` after its reply to every command `k` with `extra(k)`;
/// returns its address and the lines it received.
fn doubling_rig(extra: fn(u64) -> bool) -> (String, JoinHandle<Vec<String>>) {
    rig_adding("R 99.00 2.0 0", extra)
}

/// A rig that adds the line `added` after its reply to every command `k` with `extra(k)`.
fn rig_adding(added: &'static str, extra: fn(u64) -> bool) -> (String, JoinHandle<Vec<String>>) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let rig = std::thread::spawn(move || {
        let (stream, _) = listener.accept().unwrap();
        stream
            .set_read_timeout(Some(Duration::from_secs(10)))
            .unwrap();
        let mut out = stream.try_clone().unwrap();
        let mut k = 0u64;
        let mut lines = Vec::new();
        for line in BufReader::new(stream).lines() {
            let Ok(line) = line else { break };
            if line == "I" {
                out.write_all(b"I scripted rig\n").unwrap();
            } else if line.starts_with("S ") {
                k += 1;
                let mut reply = format!("R {k}.00 2.0 0\n");
                if extra(k) {
                    reply.push_str(added);
                    reply.push('\n');
                }
                out.write_all(reply.as_bytes()).unwrap();
            }
            lines.push(line);
        }
        lines
    });
    (format!("tcp:{addr}"), rig)
}

fn block(backend: &str, max_out_of_sync: u64) -> Tom1aBlock {
    Tom1aBlock::new(Tom1aConfig {
        backend: Backend::parse(backend).unwrap(),
        max_out_of_sync,
        ..sim_config()
    })
    .unwrap()
}

#[test]
fn an_extra_line_does_not_make_the_readings_stale() {
    // Extra lines after the replies to commands 3 and 7.
    let (backend, rig) = doubling_rig(|k| k == 3 || k == 7);
    let mut b = block(&backend, 10);
    for k in 1..=12u64 {
        let y = step(&mut b, (k - 1) as f64 * 0.02, [10.0, 5.0, 0.0]).unwrap();
        // The old code read 99 at sample 4 and k - 1 from then on.
        assert_eq!(y[0], k as f64, "sample {k}: a reading from the wrong reply");
    }
    assert_eq!(b.out_of_sync_count(), 2);
    b.finish().unwrap();
    drop(b);
    let lines = rig.join().unwrap();
    assert_eq!(lines.last().map(String::as_str), Some("S 0.00 100.00 0.00"));
}

#[test]
fn too_many_stray_lines_end_the_run_before_the_next_command() {
    // An extra line after every reply: the 4th command finds the 3rd stray line, one more
    // than max_out_of_sync = 2 allows.
    let (backend, rig) = doubling_rig(|_| true);
    let mut b = block(&backend, 2);
    for k in 1..=3u64 {
        let y = step(&mut b, (k - 1) as f64 * 0.02, [10.0, 5.0, 0.0]).unwrap();
        assert_eq!(y[0], k as f64);
    }
    let e = step(&mut b, 0.06, [10.0, 5.0, 0.0]).unwrap_err();
    assert_eq!(
        e,
        "tom1a (tcp:".to_string()
            + &backend["tcp:".len()..]
            + ") at t = 0.06 s: 3 reply lines from the rig answered no command (more than `max_out_of_sync` = 2): the replies are out of step with the commands (last one \"R 99.00 2.0 0\"); is another program or a debug print writing to the rig's line?"
    );
    b.finish().unwrap();
    assert!(b.safe_state_sent());
    drop(b);
    let lines = rig.join().unwrap();
    // Hello, three samples, no fourth bulb command, the safe state last.
    assert_eq!(
        lines,
        [
            "I",
            "S 10.00 5.00 0.00",
            "S 10.00 5.00 0.00",
            "S 10.00 5.00 0.00",
            "S 0.00 100.00 0.00"
        ]
    );
}

#[test]
fn an_unsolicited_error_line_ends_the_run_before_the_next_command() {
    // The firmware reports a fault by itself, after its reply to command 2.
    let (backend, rig) = rig_adding("E over-temperature", |k| k == 2);
    let mut b = block(&backend, 10);
    for k in 1..=2u64 {
        step(&mut b, (k - 1) as f64 * 0.02, [10.0, 5.0, 0.0]).unwrap();
    }
    let e = step(&mut b, 0.04, [10.0, 5.0, 0.0]).unwrap_err();
    assert!(
        e.ends_with("at t = 0.04 s: the rig reported an error: over-temperature"),
        "{e}"
    );
    b.finish().unwrap();
    drop(b);
    let lines = rig.join().unwrap();
    assert_eq!(
        lines,
        [
            "I",
            "S 10.00 5.00 0.00",
            "S 10.00 5.00 0.00",
            "S 0.00 100.00 0.00"
        ]
    );
}
