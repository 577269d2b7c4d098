//! bytes -> YAML text -> load + compile + a short simulation. No input may panic or hang;
//! every failure must be a typed `blocksim_engine::error::Error`.
//!
//! The engine's default budgets (10^7 steps, 10^6 rows) allow seconds per input; to keep each
//! input to milliseconds the run is bounded further through its options: stop <= start + 1,
//! min_step >= 1e-6 (adaptive), step and max_step >= 1e-5 (fixed-step), output_step >= 1e-4,
//! max_steps <= 10^5.
//! The registry is the standard library plus `subsystem` and the paper's functions (the tuning
//! rules and the polynomial `Niy`, which the dictionary names); the hardware blocks are left
//! out so that no input can open a serial port, a TCP connection or a log file.
//!
//! Run: `cd fuzz && cargo +nightly fuzz run load_compile_run -- -max_total_time=600`

#![no_main]

use std::path::Path;
use std::sync::OnceLock;

use blocksim_engine::compile::compile_from;
use blocksim_engine::run::record::NullRecorder;
use blocksim_engine::registry::Registry;
use blocksim_engine::run::sim::simulate_with;
use blocksim_engine::MemorySource;
use libfuzzer_sys::fuzz_target;

fn registry() -> &'static Registry {
    static REGISTRY: OnceLock<Registry> = OnceLock::new();
    REGISTRY.get_or_init(|| {
        let mut registry = Registry::new();
        blocksim_blocks::register_standard(&mut registry);
        blocksim_engine::load::register_structural(&mut registry);
        blocksim_paper::register(&mut registry);
        registry
    })
}

/// A subsystem a fuzzed diagram may include by name (`file: lib.yaml`).
const LIB: &str = "params: {K: 1}\nblocks:\n  u: {type: inport}\n  g: {type: gain, gain: K, in: [u]}\n  y: {type: outport, in: [g]}\n";

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // Everything from memory: no file is written or read.
    let source = MemorySource::new()
        .with("diagram.yaml", text)
        .with("lib.yaml", LIB);
    let compiled = compile_from(&source, Path::new("diagram.yaml"), &[], registry(), &|_| {});
    let mut model = match compiled {
        Ok(m) => m,
        Err(e) => {
            // Rendering the message must not panic either.
            let _ = e.to_string();
            return;
        }
    };
    let mut options = model.options().clone();
    options.stop = options.stop.min(options.start + 1.0);
    options.min_step = Some(options.min_step.unwrap_or(0.0).max(1e-6));
    if let Some(step) = options.step.as_mut() {
        *step = step.max(1e-5);
    }
    if let Some(max) = options.max_step.as_mut() {
        *max = max.max(1e-5);
    }
    if let Some(out) = options.output_step.as_mut() {
        *out = out.max(1e-4);
    }
    options.max_steps = options.max_steps.min(100_000);
    if let Some(min) = options.min_step {
        if let Some(max) = options.max_step {
            options.max_step = Some(max.max(min));
        }
    }
    if let Err(e) = model.set_options(options) {
        let _ = e.at(Path::new("diagram.yaml")).to_string();
        return;
    }
    if let Err(e) = simulate_with(&mut model, &mut NullRecorder, None) {
        let _ = e.to_string();
    }
});
