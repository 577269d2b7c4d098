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
    for member in ["engine", "blocks", "hw", "paper"] {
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
        "paper/Cargo.toml",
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

/// The engine's top-level modules (`load`, `compile`, `run`, `linear`, the root files) and the
/// ones each imports through `crate::` paths in its code (comments and test modules left out).
fn engine_module_imports() -> std::collections::BTreeMap<String, std::collections::BTreeSet<String>>
{
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("engine/src");
    let mut imports =
        std::collections::BTreeMap::<String, std::collections::BTreeSet<String>>::new();
    let mut pending = vec![root.clone()];
    while let Some(dir) = pending.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                pending.push(path);
                continue;
            }
            if path.extension().is_none_or(|e| e != "rs") {
                continue;
            }
            let relative = path.strip_prefix(&root).unwrap();
            let first = relative
                .components()
                .next()
                .unwrap()
                .as_os_str()
                .to_string_lossy();
            let module = first.trim_end_matches(".rs").to_string();
            if module == "lib" {
                continue;
            }
            let text = std::fs::read_to_string(&path).unwrap();
            let code_end = text.find("#[cfg(test)]\nmod tests").unwrap_or(text.len());
            let code: String = text[..code_end]
                .lines()
                .map(|l| l.split("//").next().unwrap())
                .collect::<Vec<_>>()
                .join("\n");
            let targets = imports.entry(module.clone()).or_default();
            for (at, _) in code.match_indices("crate::") {
                let rest = &code[at + "crate::".len()..];
                let names: Vec<&str> = if let Some(group) = rest.strip_prefix('{') {
                    // `crate::{a, b::c}`: the first segment of each item.
                    group[..group.find('}').unwrap_or(group.len())]
                        .split(',')
                        .map(|item| item.trim().split("::").next().unwrap())
                        .collect()
                } else {
                    vec![rest
                        .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                        .next()
                        .unwrap()]
                };
                for name in names {
                    if !name.is_empty()
                        && name != module
                        && name.chars().all(|c| c.is_ascii_lowercase() || c == '_')
                    {
                        targets.insert(name.to_string());
                    }
                }
            }
        }
    }
    imports
}

/// A cycle in `graph` as a path `a -> b -> ... -> a`, if there is one (iterative DFS).
fn find_cycle(
    graph: &std::collections::BTreeMap<String, std::collections::BTreeSet<String>>,
) -> Option<Vec<String>> {
    // 0 unvisited, 1 on the stack, 2 done.
    let mut state = std::collections::BTreeMap::<&str, u8>::new();
    for start in graph.keys() {
        if state.get(start.as_str()).copied().unwrap_or(0) != 0 {
            continue;
        }
        let mut stack: Vec<(&str, Vec<&str>)> =
            vec![(start, graph[start].iter().map(String::as_str).collect())];
        state.insert(start, 1);
        while let Some((node, next)) = stack.last_mut() {
            let node = *node;
            match next.pop() {
                Some(n) => match state.get(n).copied().unwrap_or(0) {
                    0 => {
                        state.insert(n, 1);
                        let succ = graph
                            .get(n)
                            .map(|s| s.iter().map(String::as_str).collect())
                            .unwrap_or_default();
                        stack.push((n, succ));
                    }
                    1 => {
                        let from = stack.iter().position(|(m, _)| *m == n).unwrap();
                        let mut cycle: Vec<String> =
                            stack[from..].iter().map(|(m, _)| m.to_string()).collect();
                        cycle.push(n.to_string());
                        return Some(cycle);
                    }
                    _ => {}
                },
                None => {
                    state.insert(node, 2);
                    stack.pop();
                }
            }
        }
    }
    None
}

#[test]
fn the_engine_modules_import_each_other_without_a_cycle() {
    let imports = engine_module_imports();
    // The stages are there and point one way: run reads compile, compile reads load.
    for (module, reads) in [("compile", "load"), ("run", "compile"), ("linear", "run")] {
        assert!(
            imports[module].contains(reads),
            "{module} -> {reads}: {imports:?}"
        );
    }
    if let Some(cycle) = find_cycle(&imports) {
        panic!(
            "the engine's modules import in a cycle: {}\n{imports:?}",
            cycle.join(" -> ")
        );
    }
    // The detector itself finds a cycle when there is one.
    let mut with_cycle = imports.clone();
    with_cycle
        .get_mut("load")
        .unwrap()
        .insert("run".to_string());
    let cycle = find_cycle(&with_cycle).expect("load -> run -> compile -> load");
    assert_eq!(cycle.first(), cycle.last());
}

/// Issue #14: the compile stage evaluates the `simulation:` options and words their errors with
/// the lines the loader looked up (`load::OptionLocations`), never through the YAML layer.
#[test]
fn the_compile_stage_does_not_read_the_yaml_layer() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("engine/src/compile");
    let mut files = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "rs") {
            continue;
        }
        files += 1;
        let text = std::fs::read_to_string(&path).unwrap();
        let code: String = text
            .lines()
            .map(|l| l.split("//").next().unwrap())
            .collect::<Vec<_>>()
            .join("\n");
        for needle in ["yaml::", "SourceMap"] {
            assert!(
                !code.contains(needle),
                "{} uses `{needle}`: the compile stage takes option locations from the loaded Diagram",
                path.display()
            );
        }
    }
    assert!(files >= 2, "no compile stage files under {}", dir.display());
}
