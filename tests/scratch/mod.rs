//! A test's own temporary directory, removed when the guard is dropped: at the end of the test,
//! and also when it fails (a panic unwinds through the drop, an early `return Err` of a
//! proptest case too). `blocksim-NAME-XXXXXX` under the temporary directory (`TMPDIR`), a
//! fresh name each time, so tests running in parallel never share one.
//!
//! The rig tests keep theirs when they fail, on purpose (`tests/rig_support`: `TempDir`).

#![allow(dead_code)]

use std::ffi::OsStr;
use std::path::Path;

/// The guard; it derefs to the directory's path.
pub struct Scratch(tempfile::TempDir);

impl Scratch {
    /// A fresh empty directory named after `name` (the test, or what it holds).
    pub fn new(name: &str) -> Scratch {
        let dir = tempfile::Builder::new()
            .prefix(&format!("blocksim-{name}-"))
            .tempdir()
            .unwrap_or_else(|e| panic!("a temporary directory for {name}: {e}"));
        Scratch(dir)
    }
}

impl std::ops::Deref for Scratch {
    type Target = Path;

    fn deref(&self) -> &Path {
        self.0.path()
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        self.0.path()
    }
}

/// As a command's argument or a variable's value.
impl AsRef<OsStr> for Scratch {
    fn as_ref(&self) -> &OsStr {
        self.0.path().as_os_str()
    }
}
