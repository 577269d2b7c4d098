//! blocksim: the command line's library half. It wires the block registries together so that
//! the CLI, the integration tests and the benchmarks build diagrams the same way.
//!
//! A host embeds the engine through its front door ([`blocksim_engine::Simulation`]); the
//! registry here gives it every shipped block type. A loop that exists only as a string,
//! `y' = w - y` after a unit step at 0, run twice (examples/embed.rs does the same with the
//! paper's Fig. 3):
//!
//! ```
//! use blocksim_engine::Simulation;
//!
//! let yaml = "simulation: {stop: 10, rtol: 1e-10, atol: 1e-12, output_step: 0.5}
//! blocks:
//!   w: {type: step, time: 0}
//!   e: {type: sum, signs: '+-', in: [w, y]}
//!   y: {type: integrator, in: [e]}
//! record: [y]
//! ";
//! let mut sim = Simulation::from_str(yaml, &blocksim::registry()).unwrap();
//! let run1 = sim.run().unwrap().clone();
//! let run2 = sim.run().unwrap();
//! assert_eq!(run1, *run2); // bit for bit
//! // y(t) = 1 - e^(-t): y(10) = 1 - e^(-10), to the tolerances' 1e-8.
//! let y10 = sim.value("y").unwrap();
//! assert!((y10 - (1.0 - (-10.0f64).exp())).abs() < 1e-8);
//! ```

pub mod metrics;

use std::path::PathBuf;
use std::sync::OnceLock;

use blocksim_engine::load::source::FileSystem;
use blocksim_engine::registry::Registry;

/// The `--lib-path` directories of this process's command line (set once by the CLI).
static LIB_PATH: OnceLock<Vec<PathBuf>> = OnceLock::new();

/// Record the command line's `--lib-path` directories (the first call wins).
pub fn set_lib_path(dirs: Vec<PathBuf>) {
    let _ = LIB_PATH.set(dirs);
}

/// Where the CLI reads diagrams from: the file system, a subsystem file not found next to the
/// file including it then looked for in each `--lib-path` directory and each directory of the
/// `BLOCKSIM_PATH` variable (separated as `PATH` is), in that order.
pub fn diagram_source() -> FileSystem {
    let mut search_path = LIB_PATH.get().cloned().unwrap_or_default();
    if let Some(value) = std::env::var_os("BLOCKSIM_PATH") {
        search_path.extend(std::env::split_paths(&value).filter(|p| !p.as_os_str().is_empty()));
    }
    FileSystem::with_search_path(search_path)
}

/// Every block type: the standard library, the loader's `subsystem`, the hardware blocks; and
/// the paper's tuning rules as functions of diagram expressions (`blocksim-paper`).
pub fn registry() -> Registry {
    let mut registry = Registry::new();
    blocksim_blocks::register_standard(&mut registry);
    blocksim_engine::load::register_structural(&mut registry);
    blocksim_hw::register(&mut registry);
    blocksim_paper::register(&mut registry);
    registry
}
