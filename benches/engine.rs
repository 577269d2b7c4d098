//! Engine benchmarks (criterion). Results and the machine they ran on go in BENCHMARKS.md.
//!
//! * `fig03_flat_30s_rtol1e-6`: the Fig. 3-shaped loop (13 states, 3 transport delays), 30 s of
//!   simulated time at rtol 1e-6, compile excluded, rows discarded. Target: under 5 ms.
//! * `compile_fig03_flat`: loading and compiling the same file.
//! * `fig03_flat_horizon/*`: the same run over longer horizons (cost linear in simulated time).

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};

use blocksim_engine::compile::compile_file;
use blocksim_engine::compile::options::OptionOverrides;
use blocksim_engine::run::record::NullRecorder;
use blocksim_engine::run::sim::simulate_with;

fn fixture() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("benches/fixtures/fig03_flat.yaml")
}

fn fig03(c: &mut Criterion) {
    let registry = blocksim::registry();
    let path = fixture();
    c.bench_function("compile_fig03_flat", |b| {
        b.iter(|| compile_file(&path, &[], &registry).unwrap())
    });
    c.bench_function("fig03_flat_30s_rtol1e-6", |b| {
        b.iter_batched(
            || compile_file(&path, &[], &registry).unwrap(),
            |mut model| simulate_with(&mut model, &mut NullRecorder, None).unwrap(),
            criterion::BatchSize::SmallInput,
        )
    });
    let mut group = c.benchmark_group("fig03_flat_horizon");
    group.sample_size(10);
    for stop in [30.0, 300.0, 3000.0] {
        group.bench_with_input(BenchmarkId::from_parameter(stop), &stop, |b, &stop| {
            b.iter_batched(
                || compile_file(&path, &[], &registry).unwrap(),
                |mut model| {
                    let horizon = OptionOverrides {
                        stop: Some(stop),
                        ..Default::default()
                    };
                    model.apply_overrides(&horizon).unwrap();
                    simulate_with(&mut model, &mut NullRecorder, None).unwrap()
                },
                criterion::BatchSize::SmallInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, fig03);
criterion_main!(benches);
