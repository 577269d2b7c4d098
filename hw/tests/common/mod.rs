// Shared helpers (included with `mod common;`).
#![allow(dead_code)]

use blocksim_engine::block::Block;
use blocksim_hw::model::ModelParams;
use blocksim_hw::rig::RigOptions;
use blocksim_hw::Tom1aConfig;

pub fn quiet_rig() -> RigOptions {
    RigOptions {
        model: ModelParams {
            noise: false,
            ..ModelParams::default()
        },
        ..RigOptions::default()
    }
}

pub fn sim_config() -> Tom1aConfig {
    Tom1aConfig {
        sim: quiet_rig(),
        timeout: std::time::Duration::from_millis(300),
        ..Tom1aConfig::default()
    }
}

/// One sample: update at t with inputs u, return the outputs.
pub fn step(b: &mut dyn Block, t: f64, u: [f64; 3]) -> Result<[f64; 3], String> {
    b.update_discrete(t, &[], &u).map_err(|e| e.0)?;
    let mut y = [0.0; 3];
    b.output(t, &[], &u, &mut y);
    Ok(y)
}

/// A fresh directory for one test's files, removed when the guard drops (also when the test
/// fails).
pub fn scratch() -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix("blocksim-hw-tests-")
        .tempdir()
        .expect("a temporary directory")
}
