//! `blocksim gallery` and `blocksim study` regenerate the committed figures and tables of
//! docs/figures byte for byte: no timestamps, no thread-order effects, nothing left stale. The
//! commands write into a scratch directory; every file they write must equal the committed
//! one, and every committed figure must be written by one of them.

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

mod scratch;
use scratch::Scratch;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn blocksim(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .current_dir(root())
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "blocksim {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn files(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

#[test]
fn gallery_and_study_regenerate_the_committed_figures_byte_for_byte() {
    let scratch = Scratch::new("gallery-rerun");
    let out = scratch.to_str().unwrap();
    blocksim(&["gallery", "--out", out]);
    blocksim(&["study", "robustness", "--out-dir", out, "--threads", "2"]);
    blocksim(&["study", "fig14", "--out-dir", out, "--threads", "1"]);
    let committed = root().join("docs/figures");
    let written = files(&scratch);
    for name in &written {
        let mut new = std::fs::read(scratch.join(name)).unwrap();
        if name == "README.md" {
            // The index shows each equivalent command with the output directory given.
            new = String::from_utf8(new)
                .unwrap()
                .replace(out, "docs/figures")
                .into_bytes();
        }
        let old = std::fs::read(committed.join(name))
            .unwrap_or_else(|e| panic!("docs/figures/{name} is written but not committed: {e}"));
        assert!(
            new == old,
            "docs/figures/{name} differs from what `blocksim gallery`/`study` writes now: regenerate it"
        );
    }
    // Every committed figure is made by these commands (loop_measures.md is prose).
    let by_hand: BTreeSet<String> = ["loop_measures.md".to_string()].into();
    let stale: Vec<String> = files(&committed)
        .into_iter()
        .filter(|n| !written.contains(n) && !by_hand.contains(n))
        .collect();
    assert!(stale.is_empty(), "committed but made by nothing: {stale:?}");
}
