//! `blocksim graph`: the SVG picture and the DOT export of a diagram name every block, and the
//! DOT has one edge per wire, balanced braces and one cluster per subsystem.

use std::fs;
use std::path::PathBuf;
use std::process::Command;

mod scratch;
use scratch::Scratch;

fn shipped(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("diagrams")
        .join(name)
}

/// A fresh directory for one test, removed when it ends.
fn scratch(test: &str) -> Scratch {
    Scratch::new(&format!("cli-graph-{test}"))
}

/// A small diagram with a subsystem and a feedback loop.
fn small(dir: &std::path::Path) -> PathBuf {
    fs::write(
        dir.join("inner.yaml"),
        "params: {T: 1}\nblocks:\n  u: {type: inport}\n  lag: {type: transfer_fcn, tf: \"1/(1 + T*s)\", in: [u]}\n  y: {type: outport, in: [lag]}\n",
    )
    .unwrap();
    let top = dir.join("top.yaml");
    fs::write(
        &top,
        "name: small\nblocks:\n  w: {type: step, time: 1}\n  e: {type: sum, signs: \"+-\", in: [w, plant]}\n  k: {type: gain, gain: 2, in: [e]}\n  plant: {type: subsystem, file: inner.yaml, params: {T: 0.5}, in: {u: k}}\nrecord: [plant]\n",
    )
    .unwrap();
    top
}

fn graph(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .arg("graph")
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Block paths and the number of wires, from `blocksim check`.
fn blocks_and_wires(file: &str) -> (Vec<String>, usize) {
    let out = Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .args(["check", file])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let mut blocks = Vec::new();
    let mut wires = 0;
    for line in text.lines() {
        let line = line.trim();
        // "  12. ctrl/Ci (transfer_fcn) <- a, b"
        if let Some((num, rest)) = line.split_once(". ") {
            if num.chars().all(|c| c.is_ascii_digit()) && !num.is_empty() {
                blocks.push(rest.split(' ').next().unwrap().to_string());
                if let Some((_, inputs)) = rest.split_once(" <- ") {
                    wires += inputs.split(", ").count();
                }
            }
        }
    }
    (blocks, wires)
}

fn check_dot(dot: &str, blocks: &[String], wires: usize) {
    assert!(dot.starts_with("digraph "));
    let open = dot.matches('{').count();
    let close = dot.matches('}').count();
    assert_eq!(open, close, "unbalanced braces");
    assert_eq!(
        dot.lines().filter(|l| l.contains(" -> ")).count(),
        wires,
        "one edge per wire"
    );
    for b in blocks {
        assert!(
            dot.contains(&format!("\"{b}\" [label=")),
            "DOT misses node {b}"
        );
    }
}

#[test]
fn small_diagram_svg_and_dot() {
    let dir = scratch("small");
    let top = small(&dir);
    let file = top.to_str().unwrap();
    let (blocks, wires) = blocks_and_wires(file);
    assert_eq!(blocks.len(), 4, "{blocks:?}");
    let svg = graph(&[file]);
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    for b in &blocks {
        assert!(svg.contains(&format!("id=\"{b}\"")), "SVG misses block {b}");
    }
    assert!(svg.contains("1/(1 + T*s)"), "key parameter shown");
    assert_eq!(svg.matches("class=\"wire\"").count(), wires);
    assert!(svg.contains("class=\"subsystem\" id=\"plant\""));
    let dot = graph(&[file, "--format", "dot"]);
    check_dot(&dot, &blocks, wires);
    assert!(dot.contains("subgraph \"cluster_plant\""));
    // --out writes the same text, the format from the extension.
    let out = dir.join("g.dot");
    graph(&[file, "--out", out.to_str().unwrap()]);
    assert_eq!(fs::read_to_string(out).unwrap(), dot);
    // A picture file: SVG, PNG or PDF by the extension; anything else is refused.
    let png = dir.join("g.png");
    graph(&[file, "--out", png.to_str().unwrap()]);
    assert_eq!(&fs::read(&png).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
    let pdf = dir.join("g.pdf");
    graph(&[file, "--out", pdf.to_str().unwrap()]);
    assert!(fs::read(&pdf).unwrap().starts_with(b"%PDF-"));
    let bad = dir.join("g.jpg");
    let out = Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .args(["graph", file, "--out", bad.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains(".svg, .png or .pdf"),
        "{err}"
    );
    assert!(!bad.exists());
}

#[test]
fn fig03_svg_and_dot_name_every_block() {
    let file = shipped("fig03_rm_dtc_dipdt.yaml");
    if !file.exists() {
        eprintln!("skipped: {} not there", file.display());
        return;
    }
    let file = file.to_str().unwrap();
    let (blocks, wires) = blocks_and_wires(file);
    assert!(blocks.len() > 20, "{blocks:?}");
    let svg = graph(&[file, "--format", "svg"]);
    for b in &blocks {
        let name = b.rsplit('/').next().unwrap();
        assert!(
            svg.contains(&format!(">{name}<")),
            "SVG misses block label {name}"
        );
        assert!(svg.contains(&format!("id=\"{b}\"")), "SVG misses block {b}");
    }
    let dot = graph(&[file, "--format", "dot"]);
    check_dot(&dot, &blocks, wires);
    for cluster in ["ctrl", "ctrl/primary", "ctrl/observer", "ctrl/dff", "plant"] {
        assert!(
            dot.contains(&format!("subgraph \"cluster_{cluster}\"")),
            "{cluster}"
        );
    }
}

#[test]
fn unknown_format_is_an_error() {
    let dir = scratch("format");
    let top = small(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .args(["graph", top.to_str().unwrap(), "--format", "png"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("svg, dot"));
}
