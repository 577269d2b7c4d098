//! Writing result files without destroying anything that was not asked for.
//!
//! What is at the requested path decides how it is written ([`Target::resolve`]):
//! - `-` is stdout;
//! - a character device (`/dev/null`, a terminal) or a FIFO is opened and written directly:
//!   renaming over it would replace the device node or the pipe with a regular file;
//! - a symbolic link is followed (through any chain) and its final target is replaced, so the
//!   link stays a link;
//! - a regular file, or nothing yet, is written atomically: into a temporary file in the same
//!   directory, renamed over the path only when the whole result is written. A failed or
//!   interrupted run leaves the previous file (or none), never a torn one, and the temporary
//!   file is removed on every ending that unwinds (errors, panics, and SIGINT/SIGTERM, which
//!   end the run through the stop flag of `blocksim_hw::signals` and return an error here),
//!   and by the signal handler itself when a second signal exits a stuck run at once
//!   (`blocksim_hw::exit_cleanup`).
//!
//! Every path a command reads (the diagram, its subsystem files, a rig's run log, merge's
//! shards) is registered with [`protect`]; writing a result over one of them is refused before
//! anything is created.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Where a result goes, once what is at the requested path is known.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Target {
    /// `-`.
    Stdout,
    /// A character device or a FIFO, written in place.
    Direct(PathBuf),
    /// A regular file (or no file yet), replaced atomically; the path is the symlinks' final
    /// target.
    Replace(PathBuf),
}

/// Symlinks followed before giving up (the kernel's own limit is 40).
const MAX_SYMLINKS: usize = 40;

impl Target {
    /// What writing `path` means (module doc). A directory, a block device or a socket is an
    /// error naming the path and what would be valid.
    pub fn resolve(path: &Path) -> Result<Target, String> {
        if path.as_os_str() == "-" {
            return Ok(Target::Stdout);
        }
        let mut current = path.to_path_buf();
        for _ in 0..MAX_SYMLINKS {
            let meta = match fs::symlink_metadata(&current) {
                Ok(meta) => meta,
                Err(e) if e.kind() == io::ErrorKind::NotFound => {
                    return Ok(Target::Replace(current))
                }
                Err(e) => return Err(format!("{}: {e}", path.display())),
            };
            let kind = meta.file_type();
            if kind.is_symlink() {
                let link = fs::read_link(&current)
                    .map_err(|e| format!("{}: cannot read the link: {e}", current.display()))?;
                current = match current.parent() {
                    Some(dir) if link.is_relative() => dir.join(link),
                    _ => link,
                };
                continue;
            }
            if kind.is_file() {
                return Ok(Target::Replace(current));
            }
            if is_device_or_fifo(&kind) {
                return Ok(Target::Direct(current));
            }
            let what = if kind.is_dir() {
                "a directory"
            } else {
                not_writable_kind(&kind)
            };
            return Err(format!(
                "{}: is {what}; an output must be a file name, a character device, a FIFO, or `-` for stdout",
                path.display()
            ));
        }
        Err(format!(
            "{}: more than {MAX_SYMLINKS} symbolic links to follow",
            path.display()
        ))
    }

    /// The absolute path this target writes to, its directory resolved (for comparing with
    /// inputs that do not exist yet); `None` for stdout.
    fn location(&self) -> Option<PathBuf> {
        let path = match self {
            Target::Stdout => return None,
            Target::Direct(p) | Target::Replace(p) => p,
        };
        Some(absolute_location(path))
    }
}

/// `path` made absolute with its directory canonicalized (the file itself need not exist).
fn absolute_location(path: &Path) -> PathBuf {
    let name = path.file_name().map(PathBuf::from);
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    match (dir.canonicalize(), name) {
        (Ok(dir), Some(name)) => dir.join(name),
        _ => std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf()),
    }
}

/// An input registered with [`protect`]: its (device, inode) when it exists, and where it is.
struct Protected {
    shown: PathBuf,
    /// What it is, for the message ("a file of the diagram", "the run log").
    role: &'static str,
    id: Option<(u64, u64)>,
    location: PathBuf,
}

static PROTECTED: Mutex<Vec<Protected>> = Mutex::new(Vec::new());

/// A character device or a FIFO: written in place (Unix's file kinds).
#[cfg(unix)]
fn is_device_or_fifo(kind: &fs::FileType) -> bool {
    use std::os::unix::fs::FileTypeExt;
    kind.is_char_device() || kind.is_fifo()
}

#[cfg(not(unix))]
fn is_device_or_fifo(_kind: &fs::FileType) -> bool {
    false
}

/// What a path that is no file, directory, device or FIFO is, for the message.
#[cfg(unix)]
fn not_writable_kind(kind: &fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if kind.is_block_device() {
        "a block device"
    } else {
        "a socket"
    }
}

#[cfg(not(unix))]
fn not_writable_kind(_kind: &fs::FileType) -> &'static str {
    "not a regular file"
}

/// A file's identity, (device, inode) on Unix; elsewhere none, and files are compared by
/// location only.
#[cfg(unix)]
fn file_id(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

#[cfg(not(unix))]
fn file_id(_path: &Path) -> Option<(u64, u64)> {
    None
}

/// Register files this process reads (or a run log it will write), `role` saying what they
/// are: no result may be written over them. Paths that do not exist yet are compared by
/// location.
pub fn protect<P: AsRef<Path>>(role: &'static str, paths: impl IntoIterator<Item = P>) {
    let mut list = PROTECTED.lock().unwrap_or_else(|e| e.into_inner());
    for path in paths {
        let path = path.as_ref();
        let location = match Target::resolve(path) {
            Ok(Target::Direct(_)) | Ok(Target::Stdout) => continue, // a device is not clobbered
            Ok(Target::Replace(p)) => absolute_location(&p),
            Err(_) => absolute_location(path),
        };
        let id = file_id(path);
        if list.iter().any(|p| p.location == location) {
            continue;
        }
        list.push(Protected {
            shown: path.to_path_buf(),
            role,
            id,
            location,
        });
    }
}

/// Refuse `path` (as given on the command line) when it names a protected input.
pub fn check_not_an_input(path: &Path) -> Result<(), String> {
    let target = Target::resolve(path)?;
    let Some(location) = target.location() else {
        return Ok(());
    };
    if matches!(target, Target::Direct(_)) {
        return Ok(());
    }
    let id = file_id(&location);
    let list = PROTECTED.lock().unwrap_or_else(|e| e.into_inner());
    for p in list.iter() {
        let same = match (id, p.id) {
            (Some(a), Some(b)) => a == b,
            _ => location == p.location,
        };
        if same {
            return Err(format!(
                "{}: is {} ({}); writing a result there would destroy it: choose another output path",
                path.display(),
                p.role,
                p.shown.display()
            ));
        }
    }
    Ok(())
}

/// Where [`write_atomically`]'s closure writes: a file (temporary or direct) or stdout.
pub enum Sink {
    File(File),
    /// Through [`crate::stdout::Stdout`], so a closed pipe ends the command quietly.
    Stdout(crate::stdout::Stdout),
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self {
            Sink::File(f) => f.write(buf),
            Sink::Stdout(s) => s.write(buf),
        }
    }
    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        match self {
            Sink::File(f) => f.write_all(buf),
            Sink::Stdout(s) => s.write_all(buf),
        }
    }
    fn flush(&mut self) -> io::Result<()> {
        match self {
            Sink::File(f) => f.flush(),
            Sink::Stdout(s) => s.flush(),
        }
    }
}

impl Sink {
    /// Flush and, for a regular file, force the data to disk (`fsync`).
    pub fn sync(&mut self) -> io::Result<()> {
        self.flush()?;
        match self {
            Sink::File(f) if f.metadata().is_ok_and(|m| m.is_file()) => f.sync_all(),
            _ => Ok(()),
        }
    }
}

/// A temporary file that removes itself when dropped, unless [`TempFile::commit`] renamed it:
/// an error returned, a panic unwinding or a stop by signal (which returns an error) all drop
/// it.
struct TempFile {
    path: PathBuf,
    committed: bool,
    /// Removed by the signal handler too, if a second signal exits the process at once.
    _on_exit: blocksim_hw::exit_cleanup::Registered,
}

impl TempFile {
    /// A new, exclusively created file beside `target` (`.NAME.tmp-PID[-N]`): `create_new`
    /// never follows a symlink planted at the temporary name, nor reuses a stale file.
    fn create(target: &Path) -> Result<(TempFile, File), String> {
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let pid = std::process::id();
        let mut last = None;
        for n in 0..100u32 {
            let suffix = if n == 0 {
                format!("{pid}")
            } else {
                format!("{pid}-{n}")
            };
            let path = target.with_file_name(format!(".{name}.tmp-{suffix}"));
            match OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(file) => {
                    let on_exit = blocksim_hw::exit_cleanup::register(&path);
                    return Ok((
                        TempFile {
                            path,
                            committed: false,
                            _on_exit: on_exit,
                        },
                        file,
                    ));
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => last = Some(e),
                Err(e) => {
                    return Err(format!(
                        "{}: cannot create a temporary file beside it: {e}",
                        target.display()
                    ))
                }
            }
        }
        Err(format!(
            "{}: cannot create a temporary file beside it: {}",
            target.display(),
            last.map(|e| e.to_string()).unwrap_or_default()
        ))
    }

    fn commit(mut self, target: &Path, shown: &Path) -> Result<(), String> {
        fs::rename(&self.path, target)
            .map_err(|e| format!("{}: cannot write: {e}", shown.display()))?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_file(&self.path);
        }
    }
}

/// Write a result to `path` (module doc: stdout for `-`, in place for a device or FIFO,
/// atomically otherwise), after refusing a path that is one of the command's inputs. `write`
/// fills the sink; on any error (or panic) a regular file at `path` is untouched and no
/// temporary file is left.
pub fn write_atomically<T>(
    path: &Path,
    write: impl FnOnce(Sink) -> Result<T, String>,
) -> Result<T, String> {
    check_not_an_input(path)?;
    match Target::resolve(path)? {
        Target::Stdout => write(Sink::Stdout(crate::stdout::Stdout)),
        Target::Direct(device) => {
            // No `create`, no `truncate`: the node is written, never replaced.
            let file = OpenOptions::new()
                .write(true)
                .open(&device)
                .map_err(|e| format!("{}: cannot open for writing: {e}", path.display()))?;
            write(Sink::File(file))
        }
        Target::Replace(target) => {
            let (tmp, file) = TempFile::create(&target)?;
            // A replaced file keeps its permissions (a shared results file stays shared).
            if let Ok(meta) = fs::metadata(&target) {
                let _ = fs::set_permissions(&tmp.path, meta.permissions());
            }
            let value = write(Sink::File(file))?;
            tmp.commit(&target, path)?;
            Ok(value)
        }
    }
}

/// [`write_atomically`] for the rows of a run: when a stop signal (Ctrl-C, SIGTERM, SIGHUP,
/// SIGQUIT) ended it, the rows recorded so far are not thrown away with the temporary file but
/// kept as `PATH.partial` (replacing an older one), and the error says so; the requested path
/// is still untouched. Any other failure leaves nothing, as [`write_atomically`] does.
pub fn write_run<T>(
    path: &Path,
    write: impl FnOnce(Sink) -> Result<T, String>,
) -> Result<T, String> {
    check_not_an_input(path)?;
    let Target::Replace(target) = Target::resolve(path)? else {
        return write_atomically(path, write);
    };
    let (tmp, file) = TempFile::create(&target)?;
    if let Ok(meta) = fs::metadata(&target) {
        let _ = fs::set_permissions(&tmp.path, meta.permissions());
    }
    match write(Sink::File(file)) {
        Ok(value) => {
            tmp.commit(&target, path)?;
            Ok(value)
        }
        Err(e) if blocksim_hw::stop_requested() => {
            let mut name = target.file_name().unwrap_or_default().to_os_string();
            name.push(".partial");
            let partial = target.with_file_name(name);
            let mut shown = path.as_os_str().to_os_string();
            shown.push(".partial");
            match tmp.commit(&partial, Path::new(&shown)) {
                Ok(()) => Err(format!(
                    "{e}; the rows recorded so far are kept in {}",
                    Path::new(&shown).display()
                )),
                Err(why) => Err(format!("{e}; the rows recorded so far are lost: {why}")),
            }
        }
        Err(e) => Err(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh directory for one test, removed when the guard drops (also when it fails).
    fn scratch(name: &str) -> tempfile::TempDir {
        tempfile::Builder::new()
            .prefix(&format!("blocksim-output-{name}-"))
            .tempdir()
            .unwrap()
    }

    #[test]
    #[cfg(unix)]
    fn targets_follow_links_and_keep_devices() {
        let scratch = scratch("targets");
        let dir = scratch.path();
        assert_eq!(Target::resolve(Path::new("-")).unwrap(), Target::Stdout);
        let file = dir.join("a.csv");
        assert_eq!(
            Target::resolve(&file).unwrap(),
            Target::Replace(file.clone())
        );
        // A chain of two links, the second relative: the final target is replaced.
        std::os::unix::fs::symlink("a.csv", dir.join("l1")).unwrap();
        std::os::unix::fs::symlink(dir.join("l1"), dir.join("l2")).unwrap();
        assert_eq!(
            Target::resolve(&dir.join("l2")).unwrap(),
            Target::Replace(dir.join("a.csv"))
        );
        assert!(Target::resolve(dir).unwrap_err().contains("is a directory"));
        // A loop of links is an error, not a hang.
        std::os::unix::fs::symlink("loop2", dir.join("loop1")).unwrap();
        std::os::unix::fs::symlink("loop1", dir.join("loop2")).unwrap();
        assert!(Target::resolve(&dir.join("loop1"))
            .unwrap_err()
            .contains("symbolic links"));
    }

    #[test]
    fn a_panic_in_the_writer_leaves_no_temporary_file() {
        let scratch = scratch("panic");
        let dir = scratch.path();
        let out = dir.join("out.csv");
        fs::write(&out, "previous\n").unwrap();
        let result = std::panic::catch_unwind(|| {
            write_atomically(&out, |mut sink| -> Result<(), String> {
                sink.write_all(b"partial").unwrap();
                panic!("a bug in the middle of writing");
            })
        });
        assert!(result.is_err());
        let names: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["out.csv"], "left behind: {names:?}");
        assert_eq!(fs::read_to_string(&out).unwrap(), "previous\n");
    }
}
