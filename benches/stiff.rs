//! Stiff-diagram benchmarks (criterion): `dopri5`, `rodas4` and `auto` on the cases of issue 20
//! (`bench/peers/stiff_*.yaml`, run at rtol 1e-8) and on the Fig. 3 loop, which is not stiff
//! (`benches/fixtures/fig03_flat.yaml`, rtol 1e-6). Compile excluded, rows discarded. Results
//! and the machine they ran on go in BENCHMARKS.md.
//!
//! `lag_chain/{dense,sparse}/N`: `rodas4` on a chain of `N` lags (the diagram of
//! `chain_of_400_lags_matches_the_cascade_closed_form`), its Jacobian forced dense and forced
//! sparse: the crossover that sets the size rule (`solver::DENSE_BELOW_STATES`) and the
//! 400-lag rows. `BENCH_LAGS=N1,N2,...` picks the sizes (default 16,32,64,128,400; 2000 runs
//! sparse only, the dense LU takes tens of seconds a run).

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};

use blocksim_engine::compile::options::SolverKind;
use blocksim_engine::compile::{compile_file, compile_str};
use blocksim_engine::run::jacobian::{with_forced_storage, Storage};
use blocksim_engine::run::record::NullRecorder;
use blocksim_engine::run::sim::simulate_with;

// The chain of the stiff tests, from the one builder they use.
#[path = "../tests/support/lag_chain.rs"]
mod lag_chain;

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
                            let mut options = model.options().clone();
                            options.solver = solver;
                            model.set_options(options).unwrap();
                            simulate_with(&mut model, &mut NullRecorder, None).unwrap()
                        },
                        criterion::BatchSize::SmallInput,
                    )
                },
            );
        }
        group.finish();
    }
}

fn lag_chain(c: &mut Criterion) {
    let registry = blocksim::registry();
    let sizes: Vec<usize> = std::env::var("BENCH_LAGS")
        .unwrap_or_else(|_| "16,32,64,128,400".into())
        .split(',')
        .map(|v| {
            v.trim()
                .parse()
                .expect("BENCH_LAGS: sizes separated by commas")
        })
        .collect();
    let mut group = c.benchmark_group("lag_chain");
    group.sample_size(10);
    for &n in &sizes {
        // [0, 2] s, rodas4, rtol 1e-8, atol 1e-10, the last stage recorded.
        let (_, yaml) = lag_chain::lag_chain(
            n,
            "stop: 2, solver: rodas4, rtol: 1e-8, atol: 1e-10",
            &format!("y{}", n - 1),
        );
        for (name, storage) in [("dense", Storage::Dense), ("sparse", Storage::Sparse)] {
            if n > 1000 && storage == Storage::Dense {
                continue;
            }
            group.bench_with_input(BenchmarkId::new(name, n), &storage, |b, &storage| {
                b.iter_batched(
                    || compile_str(&yaml, &[], &registry).unwrap(),
                    |mut model| {
                        with_forced_storage(storage, || {
                            simulate_with(&mut model, &mut NullRecorder, None).unwrap()
                        })
                    },
                    criterion::BatchSize::SmallInput,
                )
            });
        }
    }
    group.finish();
}

criterion_group!(benches, stiff, lag_chain);
criterion_main!(benches);
