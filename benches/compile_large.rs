//! Compiling a 10^4-block diagram (criterion). The YAML is generated here: 2500 chains of a
//! source, a gain, a first-order transfer function and a sum that adds the previous chain's
//! output, so the graph is connected, deep (2500 sums in series) and has 2500 states.
//! Target: bounded, roughly linear in the block count (compare the 10^3 and 10^4 sizes).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};

use blocksim_engine::compile::compile_file;

fn diagram(chains: usize) -> String {
    let mut y =
        String::from("name: large\nparams: {K: 0.5, T: 2}\nsimulation: {stop: 1}\nblocks:\n");
    for i in 0..chains {
        y.push_str(&format!(
            "  w{i}: {{type: step, time: {}}}\n",
            0.1 + (i % 7) as f64 * 0.1
        ));
        y.push_str(&format!("  g{i}: {{type: gain, gain: K, in: [w{i}]}}\n"));
        y.push_str(&format!(
            "  p{i}: {{type: transfer_fcn, tf: \"1/(1 + T*s)\", in: [g{i}]}}\n"
        ));
        let prev = if i == 0 {
            format!("p{i}")
        } else {
            format!("s{}", i - 1)
        };
        y.push_str(&format!(
            "  s{i}: {{type: sum, signs: \"++\", in: [p{i}, {prev}]}}\n"
        ));
    }
    y.push_str(&format!("record: [s{}]\n", chains - 1));
    y
}

fn compile_large(c: &mut Criterion) {
    let registry = blocksim::registry();
    let dir = std::env::temp_dir().join(format!("blocksim-bench-large-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut group = c.benchmark_group("compile_large");
    group.sample_size(10);
    for blocks in [1_000usize, 10_000] {
        let path = dir.join(format!("large_{blocks}.yaml"));
        std::fs::write(&path, diagram(blocks / 4)).unwrap();
        let model = compile_file(&path, &[], &registry).unwrap();
        assert_eq!(model.num_blocks(), blocks);
        group.bench_with_input(BenchmarkId::from_parameter(blocks), &path, |b, path| {
            b.iter(|| compile_file(path, &[], &registry).unwrap())
        });
    }
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, compile_large);
criterion_main!(benches);
