//! Stiff-diagram benchmarks (criterion): `dopri5`, `rodas4` and `auto` on the cases of issue 20
//! (`bench/peers/stiff_*.yaml`, run at rtol 1e-8) and on the Fig. 3 loop, which is not stiff
//! (`benches/fixtures/fig03_flat.yaml`, rtol 1e-6). Compile excluded, rows discarded. Results
//! and the machine they ran on go in BENCHMARKS.md.

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};

use blocksim_engine::compile::compile_file;
use blocksim_engine::compile::options::SolverKind;
use blocksim_engine::run::record::NullRecorder;
use blocksim_engine::run::sim::simulate_with;

fn stiff(c: &mut Criterion) {
    let registry = blocksim::registry();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let cases = [
        ("twopole", root.join("bench/peers/stiff_twopole.yaml")),
        ("dde", root.join("bench/peers/stiff_dde.yaml")),
        ("tom1a", root.join("bench/peers/stiff_tom1a.yaml")),
        ("fig03", root.join("benches/fixtures/fig03_flat.yaml")),
    ];
    for (name, path) in &cases {
        let mut group = c.benchmark_group(format!("stiff_{name}"));
        group.sample_size(10);
        for solver in [SolverKind::Dopri5, SolverKind::Rodas4, SolverKind::Auto] {
            group.bench_with_input(
                BenchmarkId::from_parameter(solver.name()),
                &solver,
                |b, &solver| {
                    b.iter_batched(
                        || compile_file(path, &[], &registry).unwrap(),
                        |mut model| {
                            let mut options = model.options.clone();
                            options.solver = solver;
                            simulate_with(&mut model, &options, &mut NullRecorder, None).unwrap()
                        },
                        criterion::BatchSize::SmallInput,
                    )
                },
            );
        }
        group.finish();
    }
}

criterion_group!(benches, stiff);
criterion_main!(benches);
