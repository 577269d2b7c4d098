//! The `udaq28lt` dialect against a scripted uDAQ28/LT (issue 15, item 1): integer commands
//! on the wire, six raw integers calibrated by the table, a malformed line retried
//! (counted), an implausible jump held (counted), and `S0,0,0` at the start and at the end.
//!
//! The rig is a TCP peer that answers every line starting with `S` with `reply(k)`, k the
//! number of that line (the start command is k = 0), and records every line it receives.

mod common;

use std::io::{BufRead, BufReader, Write};
use std::net::TcpListener;
use std::thread::JoinHandle;
use std::time::Duration;

use blocksim_engine::block::Block;
use blocksim_hw::transport::Backend;
use blocksim_hw::{cli, Tom1aBlock, Tom1aConfig};
use common::*;

/// The readings of the table's defaults for `1280 1290 2048 2040 1638 501`.
const GOOD: &str = "1280 1290 2048 2040 1638 501";

fn scripted_rig(reply: fn(u64) -> String) -> (String, JoinHandle<Vec<String>>) {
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
            if line.starts_with('S') {
                out.write_all(format!("{}\n", reply(k)).as_bytes()).unwrap();
                k += 1;
            }
            lines.push(line);
        }
        lines
    });
    (format!("tcp:{addr}"), rig)
}

fn udaq_block(backend: &str) -> Tom1aBlock {
    Tom1aBlock::new(Tom1aConfig {
        backend: Backend::parse(backend).unwrap(),
        protocol: cli::dialect_protocol("udaq28lt").unwrap(),
        safe_fan: 0.0,
        max_retries: 20,
        max_jump: Some([5.0, 50.0]),
        ..sim_config()
    })
    .unwrap()
}

fn step6(b: &mut Tom1aBlock, t: f64, u: [f64; 3]) -> Result<[f64; 6], String> {
    b.update_discrete(t, &[], &u).map_err(|e| e.0)?;
    let mut y = [0.0; 6];
    b.output(t, &[], &u, &mut y);
    Ok(y)
}

#[test]
fn integers_on_the_wire_and_readings_calibrated_by_the_table() {
    let (backend, rig) = scripted_rig(|_| GOOD.to_string());
    let mut b = udaq_block(&backend);
    assert_eq!(b.ports().outputs.len(), 6);
    let y = step6(&mut b, 0.0, [50.0, 5.0, 0.0]).unwrap();
    // temperature 1280/40.96, light 2048/40.96, rpm 501/1.67, filtered temperature
    // 1290/40.96, filtered light 2040/40.96, fan current 1638/81.91.
    assert_eq!(
        y,
        [
            31.25,
            50.0,
            300.0,
            1290.0 / 40.96,
            2040.0 / 40.96,
            1638.0 / 81.91
        ]
    );
    step6(&mut b, 0.1, [100.0, 33.3, 120.0]).unwrap();
    // What was sent, in percent of the integer: 100 % -> 255, 33.3 % -> round(84.915) = 85.
    assert_eq!(b.last_sent(), Some([100.0, 85.0 / 2.55, 100.0]));
    b.finish().unwrap();
    assert!(b.safe_state_sent());
    drop(b);
    let lines = rig.join().unwrap();
    // 50 × 2.55 is 127.49999999999999 in binary floating point (in MATLAB too): 127;
    // round(5 × 2.55 = 12.75) = 13; the LED's 120 % is clamped to 100 % = 255.
    assert_eq!(lines, ["S0,0,0", "S127,13,0", "S255,85,255", "S0,0,0"]);
}

#[test]
fn a_malformed_line_is_retried_and_counted() {
    // The reply to the first sample's command (k = 1) is cut short; its resend is answered.
    let (backend, rig) = scripted_rig(|k| {
        if k == 1 {
            "1280 12".to_string()
        } else {
            GOOD.to_string()
        }
    });
    let mut b = udaq_block(&backend);
    let y = step6(&mut b, 0.0, [10.0, 0.0, 0.0]).unwrap();
    assert_eq!(y[0], 31.25);
    assert_eq!(b.retried_count(), 1);
    b.finish().unwrap();
    drop(b);
    assert_eq!(
        rig.join().unwrap(),
        ["S0,0,0", "S26,0,0", "S26,0,0", "S0,0,0"]
    );
}

#[test]
fn a_rig_that_only_sends_garbage_ends_the_run_after_20_retries() {
    let (backend, rig) = scripted_rig(|k| {
        if k == 0 {
            GOOD.to_string()
        } else {
            "12 x 7".to_string()
        }
    });
    let mut b = udaq_block(&backend);
    let e = step6(&mut b, 0.0, [10.0, 0.0, 0.0]).unwrap_err();
    assert!(e.contains("expected 6 integers"), "{e}");
    assert_eq!(b.retried_count(), 20);
    // The safe state goes out; its answer is garbage too, so it is not acknowledged.
    let e = b.finish().unwrap_err().0;
    assert!(e.contains("could not put the rig in its safe state"), "{e}");
    drop(b);
    let lines = rig.join().unwrap();
    // The start, the command and its 20 resends, the safe state.
    assert_eq!(lines.len(), 1 + 21 + 1);
    assert_eq!(lines.last().map(String::as_str), Some("S0,0,0"));
}

#[test]
fn an_implausible_jump_is_held_and_counted() {
    // Command 3 is answered with both temperature channels 400 raw higher (+9.77 °C, more
    // than the default 5 °C per sample): the last plausible value is held for that sample.
    let (backend, rig) = scripted_rig(|k| {
        if k == 3 {
            "1680 1690 2048 2040 1638 501".to_string()
        } else {
            GOOD.to_string()
        }
    });
    let mut b = udaq_block(&backend);
    for k in 0..5 {
        let y = step6(&mut b, k as f64 * 0.1, [10.0, 0.0, 0.0]).unwrap();
        assert_eq!(y[0], 31.25, "sample {k}");
        assert_eq!(y[3], 1290.0 / 40.96, "sample {k}");
    }
    assert_eq!(b.held_count(), 1);
    b.finish().unwrap();
    drop(b);
    rig.join().unwrap();
}

#[test]
fn a_jump_that_stays_ends_the_run() {
    // From command 2 on the temperature stays 9.77 °C higher: 10 held samples in a row are a
    // fault, not a glitch.
    let (backend, rig) = scripted_rig(|k| {
        if k >= 2 {
            "1680 1690 2048 2040 1638 501".to_string()
        } else {
            GOOD.to_string()
        }
    });
    let mut b = udaq_block(&backend);
    step6(&mut b, 0.0, [10.0, 0.0, 0.0]).unwrap();
    for k in 1..10 {
        step6(&mut b, k as f64 * 0.1, [10.0, 0.0, 0.0]).unwrap();
    }
    let e = step6(&mut b, 1.0, [10.0, 0.0, 0.0]).unwrap_err();
    assert!(e.contains("10 samples in a row jumped"), "{e}");
    assert_eq!(b.held_count(), 10);
    b.finish().unwrap();
    drop(b);
    rig.join().unwrap();
}
