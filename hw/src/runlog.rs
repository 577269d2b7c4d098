//! The run log of a `tom1a` block: the experiment's record, so it must neither destroy what
//! was there before nor lose lines silently.
//!
//! * **Opening never destroys a file that is not ours.** An existing regular file is reused
//!   only when it starts with the log's [`HEADER`] (a previous run log of blocksim) or is
//!   empty; anything else (a diagram, a result CSV) is refused, untouched.
//! * **One live run per log.** The file is locked (`File::try_lock`: `flock` on Unix,
//!   `LockFileEx` on Windows; exclusive, non-blocking) before it
//!   is truncated, and stays locked while the block holds it: a second run pointed at the same
//!   log fails at once and cannot wipe the first one's record.
//! * **Every line is complete or absent.** A line is written with one `write_all`; when that
//!   fails (disk full, I/O error) the file is cut back to the end of the last complete line and
//!   the error is kept for the block to end the run with ([`RunLog::write_line`]).
//! * A character device or FIFO (`/dev/stderr`, a pipe to a logger) is written in place, neither
//!   locked nor truncated. A FIFO is opened non-blocking first (libc: the `unix` feature; a
//!   build without it refuses a FIFO log rather than risk hanging on one nobody reads).

use std::fs::{File, FileType, OpenOptions, TryLockError};
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};

use crate::error::HwError;

/// The first line of every run log: how a previous run log is recognised.
pub const HEADER: &str = "t,wall,bulb,fan,led,temperature,light,fan_speed,latency_ms,jitter_ms\n";

/// An open, locked run log.
#[derive(Debug)]
pub struct RunLog {
    file: File,
    path: PathBuf,
    /// A regular file (locked, truncated to `complete` after a failed write).
    regular: bool,
    /// Bytes of complete lines written.
    complete: u64,
}

impl RunLog {
    /// Open `path` as a run log and write the header (the module doc says what is refused).
    pub fn create(path: &Path) -> Result<RunLog, HwError> {
        let shown = path.display();
        let kind = match std::fs::metadata(path) {
            Ok(meta) => Some(meta.file_type()),
            Err(e) if e.kind() == io::ErrorKind::NotFound => None,
            Err(e) => return Err(HwError::io(format!("the run log {shown}"), e)),
        };
        let mut log = match kind {
            Some(k) if is_device_or_fifo(&k) => RunLog {
                file: open_device_or_fifo(path, &k)?,
                path: path.to_path_buf(),
                regular: false,
                complete: 0,
            },
            None => Self::open_regular(path)?,
            Some(k) if k.is_file() => Self::open_regular(path)?,
            Some(_) => {
                return Err(HwError::Config(format!(
                "the run log {shown} is not a regular file (a directory?); give `log:` a file name"
            )))
            }
        };
        log.write_line(HEADER)?;
        Ok(log)
    }

    /// Would [`RunLog::create`] refuse `path` because of what is there now (a file that is
    /// not a run log, a log another run holds)? Checked before a run connects to its rig, so
    /// that such a refusal comes first; creates nothing.
    pub fn check(path: &Path) -> Result<(), HwError> {
        match std::fs::metadata(path) {
            Ok(meta) if meta.is_file() => {
                let mut file = File::open(path).map_err(|e| {
                    HwError::io(format!("opening the run log {}", path.display()), e)
                })?;
                check_ours(&mut file, path)
            }
            // Nothing there yet, a device, a FIFO, a directory: `create` decides.
            _ => Ok(()),
        }
    }

    fn open_regular(path: &Path) -> Result<RunLog, HwError> {
        let shown = path.display();
        // No `truncate`: nothing is cut before the lock is held and the content is checked.
        let mut file = OpenOptions::new()
            .read(true)
            .append(true)
            .create(true)
            .open(path)
            .map_err(|e| HwError::io(format!("opening the run log {shown}"), e))?;
        check_ours(&mut file, path)?;
        // Ours (or empty), and locked: the previous run's lines go.
        file.set_len(0)
            .map_err(|e| HwError::io(format!("truncating the run log {shown}"), e))?;
        Ok(RunLog {
            file,
            path: path.to_path_buf(),
            regular: true,
            complete: 0,
        })
    }

    /// Write one line (with its `\n`) in one call, unbuffered: a crash loses at most the line
    /// in flight. On failure a regular file is cut back to its last complete line, so no torn
    /// line stays, and the error names the log.
    pub fn write_line(&mut self, line: &str) -> Result<(), HwError> {
        match self.file.write_all(line.as_bytes()) {
            Ok(()) => {
                self.complete += line.len() as u64;
                Ok(())
            }
            Err(e) => {
                if self.regular {
                    let _ = self.file.set_len(self.complete);
                }
                Err(HwError::io(
                    format!("writing the run log {}", self.path.display()),
                    e,
                ))
            }
        }
    }

    /// The log's path as given.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Lock `file` (the run log at `path`) and check that it is empty or starts with [`HEADER`].
fn check_ours(file: &mut File, path: &Path) -> Result<(), HwError> {
    let shown = path.display();
    match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => return Err(HwError::Config(format!(
                "the run log {shown} is in use by another run (it is locked); wait for that run to end, or give this one another `log:`"
            ))),
            Err(TryLockError::Error(e)) => {
                return Err(HwError::io(format!("locking the run log {shown}"), e))
            }
        }
    let mut start = Vec::with_capacity(HEADER.len());
    (&mut *file)
        .take(HEADER.len() as u64)
        .read_to_end(&mut start)
        .map_err(|e| HwError::io(format!("reading the run log {shown}"), e))?;
    if !start.is_empty() && start != HEADER.as_bytes() {
        return Err(HwError::Config(format!(
                "{shown} exists and is not a blocksim run log (its first line is not `{}`): refusing to overwrite it; move it away or give `log:` another path",
                HEADER.trim_end()
            )));
    }
    Ok(())
}

/// The `tom1a` block's side of its run log: what a sample's row holds, and the first failed
/// write kept for the block to end the run with (the record of the experiment would be
/// incomplete), while later lines (the error, the safe state) are still tried.
#[derive(Debug, Default)]
pub(crate) struct BlockLog {
    log: Option<RunLog>,
    failure: Option<HwError>,
}

/// One sample, as a row of the run log ([`HEADER`]).
pub(crate) struct SampleRow {
    /// Simulation time, s.
    pub t: f64,
    /// Wall-clock seconds since the first sample.
    pub wall: f64,
    /// The commands sent (bulb, fan, led), %.
    pub sent: [f64; 3],
    /// The readings (temperature, light, fan speed first).
    pub readings: [f64; 6],
    /// From the command to its reply, s.
    pub latency: f64,
    /// Wall-clock lateness of the sample at the run's speed, s.
    pub jitter: f64,
}

impl BlockLog {
    /// Open the run log at `path` (refused as [`RunLog::create`] says).
    pub(crate) fn open(&mut self, path: &Path) -> Result<(), HwError> {
        self.log = Some(RunLog::create(path)?);
        Ok(())
    }

    /// Write a line (one write, unbuffered: a crash loses at most the sample in flight); a
    /// failure is kept for [`Self::check`].
    pub(crate) fn line(&mut self, line: &str) {
        if let Some(log) = &mut self.log {
            if let Err(e) = log.write_line(line) {
                self.failure.get_or_insert(e);
            }
        }
    }

    /// A sample's row.
    pub(crate) fn sample(&mut self, row: &SampleRow) {
        if self.log.is_none() {
            return;
        }
        let (c, r) = (row.sent, row.readings);
        self.line(&format!(
            "{},{:.6},{},{},{},{},{},{},{:.3},{:.3}\n",
            row.t,
            row.wall,
            c[0],
            c[1],
            c[2],
            r[0],
            r[1],
            r[2],
            row.latency * 1e3,
            row.jitter * 1e3
        ));
    }

    /// The first write failure, if any: the run must end (safe state) with it.
    pub(crate) fn check(&mut self) -> Result<(), HwError> {
        match self.failure.take() {
            None => Ok(()),
            Some(e) => Err(HwError::Log(e.to_string())),
        }
    }

    /// The open log's path.
    pub(crate) fn path(&self) -> Option<&Path> {
        self.log.as_ref().map(RunLog::path)
    }
}

/// A character device or a FIFO (written in place, never locked or truncated).
#[cfg(unix)]
fn is_device_or_fifo(kind: &FileType) -> bool {
    use std::os::unix::fs::FileTypeExt;
    kind.is_char_device() || kind.is_fifo()
}

/// A character device or a FIFO: Unix's file kinds only.
#[cfg(not(unix))]
fn is_device_or_fifo(_kind: &FileType) -> bool {
    false
}

/// Open a device or FIFO for writing. Non-blocking first: a FIFO nobody reads is an error now,
/// not a hang at the first sample (with a live rig waiting); then blocking writes again, so a
/// slow reader delays a sample and does not fail it.
#[cfg(all(unix, feature = "unix"))]
fn open_device_or_fifo(path: &Path, _kind: &FileType) -> Result<File, HwError> {
    use std::os::unix::fs::OpenOptionsExt;
    use std::os::unix::io::AsRawFd;
    let shown = path.display();
    let file = OpenOptions::new()
        .write(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
        .map_err(|e| match e.raw_os_error() {
            Some(libc::ENXIO) => HwError::Config(format!(
                "the run log {shown} is a FIFO that no process reads; start its reader first"
            )),
            _ => HwError::io(format!("opening the run log {shown}"), e),
        })?;
    // SAFETY: fcntl on a valid, owned descriptor.
    unsafe {
        let fd = file.as_raw_fd();
        let flags = libc::fcntl(fd, libc::F_GETFL);
        if flags >= 0 {
            libc::fcntl(fd, libc::F_SETFL, flags & !libc::O_NONBLOCK);
        }
    }
    Ok(file)
}

/// Open a device for writing; a FIFO is refused (module doc: no non-blocking open here).
#[cfg(not(all(unix, feature = "unix")))]
fn open_device_or_fifo(path: &Path, kind: &FileType) -> Result<File, HwError> {
    #[cfg(unix)]
    if std::os::unix::fs::FileTypeExt::is_fifo(kind) {
        return Err(HwError::Config(format!(
            "the run log {} is a FIFO: this build cannot open one without risking a hang (build with the `unix` feature: cargo build --features unix); give `log:` a regular file",
            path.display()
        )));
    }
    let _ = kind;
    OpenOptions::new()
        .write(true)
        .open(path)
        .map_err(|e| HwError::io(format!("opening the run log {}", path.display()), e))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh directory for one test, removed when the guard drops (also when it fails).
    fn scratch(name: &str) -> tempfile::TempDir {
        tempfile::Builder::new()
            .prefix(&format!("blocksim-runlog-{name}-"))
            .tempdir()
            .unwrap()
    }

    #[test]
    fn a_foreign_file_is_refused_untouched_and_a_previous_log_reused() {
        let scratch = scratch("foreign");
        let dir = scratch.path();
        let diagram = dir.join("d.yaml");
        std::fs::write(&diagram, "blocks: {}\n").unwrap();
        let e = RunLog::create(&diagram).unwrap_err().to_string();
        assert!(e.contains("is not a blocksim run log"), "{e}");
        assert_eq!(std::fs::read_to_string(&diagram).unwrap(), "blocks: {}\n");

        let log = dir.join("run.log");
        std::fs::write(&log, format!("{HEADER}0,0,1,2,3,4,5,6,7,8\n")).unwrap();
        let mut l = RunLog::create(&log).unwrap();
        l.write_line("# next run\n").unwrap();
        assert_eq!(
            std::fs::read_to_string(&log).unwrap(),
            format!("{HEADER}# next run\n")
        );
    }

    #[test]
    fn a_live_log_is_locked_against_a_second_run() {
        let scratch = scratch("lock");
        let dir = scratch.path();
        let path = dir.join("run.log");
        let mut first = RunLog::create(&path).unwrap();
        first.write_line("1,2\n").unwrap();
        let e = RunLog::create(&path).unwrap_err().to_string();
        assert!(e.contains("in use by another run"), "{e}");
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            format!("{HEADER}1,2\n")
        );
        drop(first);
        assert!(RunLog::create(&path).is_ok(), "the lock ends with the log");
    }

    #[test]
    #[cfg(all(unix, feature = "unix"))]
    fn a_fifo_without_reader_is_an_error_not_a_hang() {
        let scratch = scratch("fifo");
        let dir = scratch.path();
        let fifo = dir.join("log.fifo");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: a valid C string.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let e = RunLog::create(&fifo).unwrap_err().to_string();
        assert!(e.contains("is a FIFO that no process reads"), "{e}");
    }

    #[test]
    fn a_failed_write_on_a_full_device_is_an_error_naming_the_log() {
        // /dev/full: every write fails with ENOSPC (Linux). A character device: not truncated.
        if !Path::new("/dev/full").exists() {
            eprintln!("skipped: no /dev/full on this system");
            return;
        }
        let e = RunLog::create(Path::new("/dev/full"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("writing the run log /dev/full") && e.contains("No space left"),
            "{e}"
        );
    }
}
