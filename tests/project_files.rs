//! What a clone must carry besides code: the licence (MIT OR Apache-2.0 in every crate's
//! manifest, the fuzz crate's too, both texts, a README line, the vendored font's licence) and
//! the README's set-up that puts `blocksim` on PATH.

use std::path::Path;

fn read(path: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(path))
        .unwrap_or_else(|e| panic!("{path}: {e}"))
}

#[test]
fn every_manifest_states_the_licence() {
    let root = read("Cargo.toml");
    assert!(
        root.contains("[workspace.package]") && root.contains("license = \"MIT OR Apache-2.0\""),
        "the workspace states the licence"
    );
    assert!(
        root.contains("license.workspace = true"),
        "the blocksim package inherits it"
    );
    for member in ["engine", "blocks", "hw"] {
        let m = read(&format!("{member}/Cargo.toml"));
        assert!(
            m.contains("license.workspace = true"),
            "{member}/Cargo.toml"
        );
    }
    // Not a workspace member: states it itself.
    assert!(read("fuzz/Cargo.toml").contains("license = \"MIT OR Apache-2.0\""));
}

#[test]
fn the_licence_texts_and_the_vendored_font_licence_are_there() {
    assert!(read("LICENSE-MIT").starts_with("MIT License"));
    let apache = read("LICENSE-APACHE");
    assert!(apache.contains("Apache License") && apache.contains("Version 2.0, January 2004"));
    let font = read("assets/fonts/LICENSE-DejaVu.txt");
    assert!(font.contains("Bitstream") && font.contains("Permission is hereby granted"));
    assert!(Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets/fonts/DejaVuSans.ttf")
        .exists());
    let readme = read("README.md");
    assert!(readme.contains("## Licence"));
    for link in [
        "(LICENSE-APACHE)",
        "(LICENSE-MIT)",
        "(assets/fonts/LICENSE-DejaVu.txt)",
    ] {
        assert!(readme.contains(link), "README links {link}");
    }
}

#[test]
fn the_readme_installs_blocksim_on_path() {
    let readme = read("README.md");
    let setup = &readme[readme.find("## Set-up").unwrap()..];
    let setup = &setup[..setup[3..].find("\n## ").unwrap()];
    assert!(setup.contains("cargo install --path ."), "{setup}");
    assert!(setup.contains("bash .ci/run"), "{setup}");
    // .ci/run runs exactly the README's test command.
    assert!(setup.contains("cargo test --workspace --release"));
    assert!(read(".ci/run")
        .trim_end()
        .ends_with("cargo test --workspace --release"));
}
