//! The `tom1a` block against the `sim` backend (the rig code over an in-memory transport),
//! and the `tom1a_model` block.

mod common;

use blocksim_engine::block::Block;
use blocksim_hw::model::ModelParams;
use blocksim_hw::{Tom1aBlock, Tom1aConfig, Tom1aModelBlock};
use common::*;

#[test]
fn commands_go_out_readings_come_back_clamps_counted_safe_state_on_finish() {
    let dir = scratch();
    let log = dir.path().join("sim.csv");
    let mut b = Tom1aBlock::new(Tom1aConfig {
        log: Some(log.clone()),
        ..sim_config()
    })
    .unwrap();
    let p = b.ports();
    assert_eq!(p.inputs, ["bulb", "fan", "led"]);
    assert_eq!(p.outputs, ["temperature", "light", "fan_speed"]);
    assert_eq!(p.feedthrough, [false, false, false]);
    assert_eq!(b.sample_time().unwrap().period, 0.02);

    let mut last = [0.0; 3];
    for k in 0..500 {
        let t = k as f64 * 0.02;
        // The bulb command is over the limit: clamped to 100 and counted.
        last = step(&mut b, t, [150.0, 5.0, 20.0]).unwrap();
    }
    assert_eq!(b.samples(), 500);
    assert_eq!(b.clamp_count(), 500);
    assert_eq!(b.last_sent(), Some([100.0, 5.0, 20.0]));
    assert!(b.identity().unwrap().contains("TOM1A virtual rig"));
    // ~10 s of 100 % bulb: 25 °C + (about 0.01*100*(10 - 0.3) minus losses) ~ 33 °C.
    assert!((30.0..36.0).contains(&last[0]), "temperature {}", last[0]);
    assert!(
        (last[1] - (2.0 + 60.0 + 8.0)).abs() < 0.2,
        "light {}",
        last[1]
    );
    assert!((last[2] - 300.0).abs() <= 1.0, "fan {}", last[2]);

    let rig = b.sim_handle().unwrap();
    assert_eq!(rig.status().inputs, (100.0, 5.0, 20.0));
    b.finish().unwrap();
    assert!(b.safe_state_sent());
    let s = rig.status();
    assert_eq!(s.inputs, (0.0, 100.0, 0.0));
    assert_eq!(s.commands, 501);
    b.finish().unwrap(); // idempotent

    let text = std::fs::read_to_string(&log).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,wall,bulb,fan,led,temperature,light,fan_speed,latency_ms,jitter_ms"
    );
    assert!(lines
        .next()
        .unwrap()
        .starts_with("# connected to sim (TOM1A"));
    assert_eq!(text.lines().filter(|l| !l.starts_with('#')).count(), 501);
    assert!(text.contains("# safe state sent: S 0.00 100.00 0.00"));
    let row: Vec<&str> = text.lines().nth(2).unwrap().split(',').collect();
    assert_eq!(row.len(), 10);
    assert_eq!(&row[2..5], ["100", "5", "20"]);
}

#[test]
fn sim_backend_matches_the_model_block_and_is_deterministic() {
    let run_sim = || {
        let mut cfg = sim_config();
        cfg.sim.model = ModelParams {
            seed: 42,
            ..ModelParams::default()
        };
        cfg.sample_time = 0.01;
        let mut b = Tom1aBlock::new(cfg).unwrap();
        let out: Vec<[f64; 3]> = (0..300)
            .map(|k| {
                let t = k as f64 * 0.01;
                step(&mut b, t, [40.0 + (k % 7) as f64, 10.0, 5.0]).unwrap()
            })
            .collect();
        b.finish().unwrap();
        out
    };
    let a = run_sim();
    assert_eq!(a, run_sim());
    let mut m = Tom1aModelBlock::new(
        ModelParams {
            seed: 42,
            ..ModelParams::default()
        },
        0.01,
    )
    .unwrap();
    for (k, sim) in a.iter().enumerate() {
        let t = k as f64 * 0.01;
        let y = step(&mut m, t, [40.0 + (k % 7) as f64, 10.0, 5.0]).unwrap();
        // The wire carries 2, 1 and 0 decimals: the model's quanta exactly.
        assert!((y[0] - sim[0]).abs() < 1e-9, "t = {t}: {y:?} vs {sim:?}");
        assert!((y[1] - sim[1]).abs() < 1e-9, "t = {t}: {y:?} vs {sim:?}");
        assert!((y[2] - sim[2]).abs() < 1e-9, "t = {t}: {y:?} vs {sim:?}");
    }
}

#[test]
fn model_block_holds_and_rejects_nan() {
    let mut m = Tom1aModelBlock::new(ModelParams::default(), 0.01).unwrap();
    assert!(m.ports().feedthrough.iter().all(|f| !f));
    let y0 = step(&mut m, 0.0, [100.0, 0.0, 0.0]).unwrap();
    let mut y = [0.0; 3];
    m.output(0.005, &[], &[0.0; 3], &mut y);
    assert_eq!(y, y0, "held between hits");
    let e = step(&mut m, 0.01, [f64::NAN, 0.0, 0.0]).unwrap_err();
    assert!(e.contains("`bulb` input is NaN"), "{e}");
    assert!(Tom1aModelBlock::new(ModelParams::default(), 0.0).is_err());
}

#[test]
fn nan_command_is_an_error_and_the_safe_state_still_goes_out() {
    let mut b = Tom1aBlock::new(sim_config()).unwrap();
    step(&mut b, 0.0, [50.0, 5.0, 0.0]).unwrap();
    let rig = b.sim_handle().unwrap();
    let e = step(&mut b, 0.02, [50.0, f64::INFINITY, 0.0]).unwrap_err();
    assert!(
        e.contains("tom1a (sim) at t = 0.02 s") && e.contains("`fan` input is inf"),
        "{e}"
    );
    b.finish().unwrap();
    assert_eq!(rig.status().inputs, (0.0, 100.0, 0.0));
}

#[test]
fn bad_configurations_are_rejected() {
    let bad = [
        Tom1aConfig {
            sample_time: 1.5,
            ..sim_config()
        },
        Tom1aConfig {
            limits: (10.0, 5.0),
            ..sim_config()
        },
        Tom1aConfig {
            safe_fan: 120.0,
            ..sim_config()
        },
    ];
    for cfg in bad {
        assert!(Tom1aBlock::new(cfg).is_err());
    }
}

#[test]
fn dropping_an_unfinished_block_sends_the_safe_state() {
    let mut b = Tom1aBlock::new(sim_config()).unwrap();
    step(&mut b, 0.0, [70.0, 0.0, 30.0]).unwrap();
    let rig = b.sim_handle().unwrap();
    drop(b);
    assert_eq!(rig.status().inputs, (0.0, 100.0, 0.0));
}
