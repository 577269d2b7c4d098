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

/// A string field of a `cargo metadata` package, unquoted.
fn name_of<'a>(package: &'a serde_json::Value, field: &str) -> &'a str {
    package[field].as_str().unwrap_or("?")
}

/// `(major, minor)` of a `rust-version` such as `1.89` or `1.89.0`.
fn rust_version(v: &str) -> (u32, u32) {
    let mut parts = v.split('.').map(|p| p.parse::<u32>().unwrap_or(0));
    (parts.next().unwrap_or(0), parts.next().unwrap_or(0))
}

/// The workspace's declared `rust-version` must be at least every locked dependency's: a
/// crate that needs a newer compiler turns "builds on 1.N" into an error message (notify-types
/// 2.3.1 needed 1.91 while the workspace said 1.89, and no build checked it). Read from
/// `cargo metadata` on the lock file, offline; the toolchain check itself is the README's
/// `cargo +VERSION check` command.
#[test]
fn the_declared_rust_version_covers_every_dependency() {
    let root = env!("CARGO_MANIFEST_DIR");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = std::process::Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--locked", "--offline"])
        .current_dir(root)
        .output()
        .expect("running cargo metadata");
    assert!(
        out.status.success(),
        "cargo metadata: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let manifest = read("Cargo.toml");
    let declared = manifest
        .lines()
        .find_map(|l| l.strip_prefix("rust-version = "))
        .map(|v| v.trim().trim_matches('"'))
        .expect("the workspace declares rust-version");
    for member in [
        "Cargo.toml",
        "engine/Cargo.toml",
        "blocks/Cargo.toml",
        "hw/Cargo.toml",
        "view/Cargo.toml",
        "python/Cargo.toml",
    ] {
        assert!(
            read(member).contains("rust-version.workspace = true"),
            "{member} inherits the workspace's rust-version"
        );
    }
    let declared_v = rust_version(declared);
    let mut newer: Vec<String> = meta["packages"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|p| {
            let v = p["rust_version"].as_str()?;
            (rust_version(v) > declared_v)
                .then(|| format!("{} {} needs {v}", name_of(p, "name"), name_of(p, "version")))
        })
        .collect();
    newer.sort();
    assert!(
        newer.is_empty(),
        "rust-version = \"{declared}\" in Cargo.toml, but: {}",
        newer.join("; ")
    );
}
