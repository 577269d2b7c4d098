//! SIGTERM during a run: the block stops with "stopped by SIGTERM" and the safe state goes out.
//! (Its own test binary: the stop request is process-wide.)

mod common;

use blocksim_hw::signals::{clear_stop_request, install_stop_signal_handler, stop_requested};
use blocksim_hw::Tom1aBlock;
use common::*;

#[test]
fn sigterm_stops_the_run_cleanly() {
    install_stop_signal_handler().unwrap();
    assert!(!stop_requested());
    let mut b = Tom1aBlock::new(sim_config()).unwrap();
    step(&mut b, 0.0, [90.0, 0.0, 0.0]).unwrap();
    let rig = b.sim_handle().unwrap();
    // SAFETY: raising a signal whose handler we installed.
    assert_eq!(unsafe { libc::raise(libc::SIGTERM) }, 0);
    assert!(stop_requested());
    assert_eq!(blocksim_hw::stop_exit_code(), Some(143));
    let e = step(&mut b, 0.02, [90.0, 0.0, 0.0]).unwrap_err();
    assert_eq!(e, "tom1a (sim) at t = 0.02 s: stopped by SIGTERM");
    blocksim_engine::block::Block::finish(&mut b).unwrap();
    assert_eq!(rig.status().inputs, (0.0, 100.0, 0.0));
    clear_stop_request();
    assert!(!stop_requested());
}
