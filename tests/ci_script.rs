//! `.ci/run` as a user who cannot install GNU parallel: a message saying what is missing and
//! how to get it, never apt's lock error, and no test run started. The user is simulated: PATH
//! holds only `dirname` and an `id` that answers a non-root uid, so neither `parallel`,
//! `sudo`, `apt-get` nor `cargo` can be found.

use std::path::Path;
use std::process::Command;

mod scratch;
use scratch::Scratch;

#[test]
fn ci_run_without_parallel_as_non_root_says_what_is_missing() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let bin = Scratch::new("ci-run");
    std::os::unix::fs::symlink("/usr/bin/dirname", bin.join("dirname")).unwrap_or(());
    let id = bin.join("id");
    std::fs::write(
        &id,
        "#!/bin/sh\ncase \"$1\" in -u) echo 1000 ;; -un) echo builder ;; esac\n",
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt as _;
    std::fs::set_permissions(&id, std::fs::Permissions::from_mode(0o755)).unwrap();
    let out = Command::new("/bin/bash")
        .arg(root.join(".ci/run"))
        .env_clear()
        .env("PATH", &bin)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("GNU parallel is not installed"), "{err}");
    assert!(err.contains("sudo apt-get install parallel"), "{err}");
    assert!(
        err.contains("as builder") || err.contains("As builder"),
        "{err}"
    );
    assert!(
        !err.contains("lock") && !err.contains("Permission denied"),
        "{err}"
    );
    assert!(out.stdout.is_empty(), "no test run started");
}
