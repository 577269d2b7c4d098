//! A stop request that arrives while the block waits for the rig's hello answer (issue 13,
//! item 3): the answer may still come, but no bulb command may follow it. (Its own test
//! binary: the stop request is process-wide.)
//!
//! The rig here raises the stop request itself and only then answers the hello, so the answer
//! is certainly "late": the old code completed the handshake and sent the sample's command
//! `S 80.00 5.00 0.00`, bulb on, after the stop.

mod common;

use std::io::{BufRead, BufReader, Write};
use std::net::TcpListener;
use std::time::Duration;

use blocksim_engine::block::Block;
use blocksim_hw::signals::{clear_stop_request, request_stop};
use blocksim_hw::transport::Backend;
use blocksim_hw::{Tom1aBlock, Tom1aConfig};
use common::*;

#[test]
fn a_late_hello_answer_after_a_stop_is_not_followed_by_a_bulb_command() {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let rig = std::thread::spawn(move || {
        let (stream, _) = listener.accept().unwrap();
        stream
            .set_read_timeout(Some(Duration::from_secs(5)))
            .unwrap();
        let mut out = stream.try_clone().unwrap();
        let mut lines = Vec::new();
        for line in BufReader::new(stream).lines() {
            let Ok(line) = line else { break };
            match line.trim() {
                "I" if lines.is_empty() => {
                    request_stop();
                    out.write_all(b"I late rig\n").unwrap();
                }
                "I" => out.write_all(b"I late rig\n").unwrap(),
                l if l.starts_with("S ") => out.write_all(b"R 30.00 2.0 0\n").unwrap(),
                _ => out.write_all(b"E what?\n").unwrap(),
            }
            lines.push(line);
        }
        lines
    });
    let mut b = Tom1aBlock::new(Tom1aConfig {
        backend: Backend::parse(&format!("tcp:{addr}")).unwrap(),
        connect_timeout: Duration::from_secs(5),
        ..sim_config()
    })
    .unwrap();
    let e = step(&mut b, 0.0, [80.0, 5.0, 0.0]).unwrap_err();
    assert!(e.ends_with("stopped by a stop request"), "{e}");
    let _ = b.finish();
    drop(b);
    let lines = rig.join().unwrap();
    // Hello lines, and at most the safe state (bulb 0, fan 100, LED 0): nothing else.
    assert_eq!(lines[0], "I", "{lines:?}");
    for l in &lines[1..] {
        assert!(
            l == "I" || l == "S 0.00 100.00 0.00",
            "a command after the stop: {l:?} in {lines:?}"
        );
    }
    clear_stop_request();
}
