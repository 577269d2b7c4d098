//! The GNU parallel example of docs/sweeps.md, run for real: three shards of a sweep as an
//! array job under GNU parallel, merged, give the table of the unsharded sweep byte for byte.
//! `.ci/run` installs GNU parallel; without it this test fails and says so.

use std::process::Command;

mod scratch;
use scratch::Scratch;

#[test]
fn documented_gnu_parallel_array_job_gives_the_unsharded_table() {
    let has_parallel = Command::new("parallel")
        .arg("--version")
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    assert!(
        has_parallel,
        "GNU parallel is not installed (apt-get install parallel; .ci/run does it)"
    );
    let bin = env!("CARGO_BIN_EXE_blocksim");
    let root = env!("CARGO_MANIFEST_DIR");
    let dir = Scratch::new("gnu-parallel");
    let diagram = format!("{root}/diagrams/study/rm_dtc_dipdt_noise.yaml");
    // The documented command, with the binary's path and a shorter run (stop=8).
    let common = format!(
        "{diagram} --set stop=8 --grid a=-0.2:0.1:0.2 --grid Tc=0.4,0.8 --seeds 2 \
         --metric 'iae(w,plant.y)' --metric 'tv2(ctrl.u)' --threads 1"
    );
    let script = format!(
        "cd {dir} && parallel -q {bin} sweep {common} --shard {{}}/3 --out shard{{}}.csv ::: 1 2 3 \
         && {bin} merge shard1.csv shard2.csv shard3.csv --out merged.csv \
         && {bin} sweep {common} --out whole.csv",
        dir = dir.display()
    );
    let out = Command::new("bash")
        .arg("-c")
        .arg(&script)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}\n{}",
        script,
        String::from_utf8_lossy(&out.stderr)
    );
    let merged = std::fs::read_to_string(dir.join("merged.csv")).unwrap();
    let whole = std::fs::read_to_string(dir.join("whole.csv")).unwrap();
    assert_eq!(merged, whole);
    // 5 values of a x 2 tunings x 2 seeds, plus the header.
    assert_eq!(whole.lines().count(), 21);
}
