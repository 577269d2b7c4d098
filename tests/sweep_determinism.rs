//! `blocksim sweep` is deterministic: the same table, byte for byte, on 1 thread, on 2 threads,
//! and as three shards run concurrently and merged.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod scratch;
use scratch::Scratch;

fn blocksim() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_blocksim"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn ok(out: Output) {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The sweep of the test: the noisy RM-DTC of the robustness study, 5 values of `a` x 2 tunings
/// x 2 noise seeds = 20 runs, shortened to 8 s.
fn sweep_args(out: &Path) -> Vec<String> {
    [
        "sweep",
        "diagrams/study/rm_dtc_dipdt_noise.yaml",
        "--set",
        "stop=8",
        "--grid",
        "a=-0.2:0.1:0.2",
        "--grid",
        "Tc=0.4,0.8",
        "--seeds",
        "2",
        "--metric",
        "iae(w,plant.y)",
        "--metric",
        "tv2(ctrl.u)@1:",
        "--metric",
        "tv0(plant.y)",
        "--metric",
        "overshoot(plant.y,w)",
        "--out",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([out.display().to_string()])
    .collect()
}

#[test]
fn same_table_on_one_thread_two_threads_and_three_merged_shards() {
    let dir = Scratch::new("sweep-test");
    let one = dir.join("one.csv");
    let two = dir.join("two.csv");
    ok(blocksim()
        .args(sweep_args(&one))
        .args(["--threads", "1"])
        .output()
        .unwrap());
    ok(blocksim()
        .args(sweep_args(&two))
        .args(["--threads", "2"])
        .output()
        .unwrap());
    let a = std::fs::read(&one).unwrap();
    let b = std::fs::read(&two).unwrap();
    assert_eq!(a, b, "1 thread vs 2 threads");

    // The documented GNU parallel command (docs/sweeps.md)
    //   parallel blocksim sweep ... --shard {}/3 --out shard{}.csv ::: 1 2 3
    // run without GNU parallel: the three shard commands started concurrently.
    let shards: Vec<PathBuf> = (1..=3).map(|i| dir.join(format!("shard{i}.csv"))).collect();
    let children: Vec<_> = shards
        .iter()
        .enumerate()
        .map(|(k, path)| {
            blocksim()
                .args(sweep_args(path))
                .args(["--threads", "1", "--shard", &format!("{}/3", k + 1)])
                .spawn()
                .unwrap()
        })
        .collect();
    for child in children {
        ok(child.wait_with_output().unwrap());
    }
    let merged = dir.join("merged.csv");
    // Given out of order on purpose: merge sorts by run index.
    ok(blocksim()
        .arg("merge")
        .args([&shards[2], &shards[0], &shards[1]])
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap());
    assert_eq!(
        std::fs::read(&merged).unwrap(),
        a,
        "3 merged shards vs one run"
    );

    // The table: header, 20 rows in grid order (a slowest, seed fastest), every run fine, noise
    // seeds giving different numbers.
    let text = String::from_utf8(a).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        "a,Tc,seed,\"iae(w,plant.y)\",tv2(ctrl.u)@1:,tv0(plant.y),\"overshoot(plant.y,w)\",error"
    );
    assert_eq!(lines.len(), 21);
    assert!(lines[1].starts_with("-0.2,0.4,0,") && lines[2].starts_with("-0.2,0.4,1,"));
    assert!(lines[20].starts_with("0.2,0.8,1,"));
    for l in &lines[1..] {
        assert!(l.ends_with(','), "a run failed: {l}");
    }
    let field = |l: &str, k: usize| l.split(',').nth(k).unwrap().to_string();
    assert_ne!(
        field(lines[1], 4),
        field(lines[2], 4),
        "seeds 0 and 1 give the same TV2"
    );
    let shard1 = std::fs::read_to_string(&shards[0]).unwrap();
    assert!(shard1.starts_with("run,runs,a,Tc,seed,"), "{shard1}");
    assert!(shard1
        .lines()
        .nth(1)
        .unwrap()
        .starts_with("0,20,-0.2,0.4,0,"));
}
