//! A pseudo-terminal pair (libc `openpty`), so the virtual rig can sit behind a real serial
//! device node and the `serial` backend is exercised for real.

use std::ffi::CStr;
use std::io;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
use std::path::{Path, PathBuf};
use std::time::Duration;

use crate::error::{HwError, Result};
use crate::transport::ByteStream;

/// The master side of a pty, with the slave kept open so that a client closing the device
/// does not end the stream.
pub struct Pty {
    master: OwnedFd,
    _slave: OwnedFd,
    path: PathBuf,
}

impl Pty {
    /// Open a new pty in raw mode (no echo, no line editing, no CR/LF translation).
    pub fn open() -> Result<Pty> {
        let mut master: libc::c_int = -1;
        let mut slave: libc::c_int = -1;
        // SAFETY: openpty writes two fds; the name, termios and winsize pointers may be null.
        // (`null_mut`: glibc's prototype takes const pointers, macOS's mutable ones.)
        let rc = unsafe {
            libc::openpty(
                &mut master,
                &mut slave,
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut(),
            )
        };
        if rc != 0 {
            return Err(HwError::io("openpty", io::Error::last_os_error()));
        }
        // SAFETY: both fds were just returned by openpty and are owned by nobody else.
        let (master, slave) =
            unsafe { (OwnedFd::from_raw_fd(master), OwnedFd::from_raw_fd(slave)) };
        // SAFETY: termios is plain data; tcgetattr fills it for a valid tty fd.
        unsafe {
            let mut tio: libc::termios = std::mem::zeroed();
            if libc::tcgetattr(slave.as_raw_fd(), &mut tio) == 0 {
                libc::cfmakeraw(&mut tio);
                libc::tcsetattr(slave.as_raw_fd(), libc::TCSANOW, &tio);
            }
        }
        let mut buf = [0 as libc::c_char; 256];
        // SAFETY: the buffer is writable for its whole length; ttyname_r NUL-terminates.
        let rc = unsafe { libc::ttyname_r(slave.as_raw_fd(), buf.as_mut_ptr(), buf.len()) };
        if rc != 0 {
            return Err(HwError::io(
                "ttyname_r on the pty",
                io::Error::from_raw_os_error(rc),
            ));
        }
        // SAFETY: ttyname_r succeeded, so buf holds a NUL-terminated string.
        let name = unsafe { CStr::from_ptr(buf.as_ptr()) };
        let path = PathBuf::from(name.to_string_lossy().into_owned());
        Ok(Pty {
            master,
            _slave: slave,
            path,
        })
    }

    /// The slave device path (e.g. `/dev/pts/3`).
    pub fn slave_path(&self) -> &Path {
        &self.path
    }

    fn poll(&self, events: libc::c_short, timeout: Duration) -> io::Result<bool> {
        let mut fds = libc::pollfd {
            fd: self.master.as_raw_fd(),
            events,
            revents: 0,
        };
        let ms = timeout.as_millis().clamp(1, i32::MAX as u128) as libc::c_int;
        // SAFETY: one valid pollfd.
        let rc = unsafe { libc::poll(&mut fds, 1, ms) };
        if rc < 0 {
            return Err(io::Error::last_os_error());
        }
        Ok(rc > 0)
    }
}

impl ByteStream for Pty {
    fn read_timeout(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        if !self.poll(libc::POLLIN, timeout)? {
            return Err(io::Error::new(io::ErrorKind::TimedOut, "timed out"));
        }
        // SAFETY: buf is valid for buf.len() bytes.
        let n = unsafe { libc::read(self.master.as_raw_fd(), buf.as_mut_ptr().cast(), buf.len()) };
        if n < 0 {
            let e = io::Error::last_os_error();
            // EIO: no slave open right now; behave like a timeout after a short pause.
            if e.raw_os_error() == Some(libc::EIO) {
                std::thread::sleep(Duration::from_millis(10));
                return Err(io::Error::new(io::ErrorKind::TimedOut, "no client"));
            }
            return Err(e);
        }
        Ok(n as usize)
    }

    fn write_all_flush(&mut self, mut bytes: &[u8]) -> io::Result<()> {
        while !bytes.is_empty() {
            if !self.poll(libc::POLLOUT, Duration::from_millis(500))? {
                return Err(io::Error::new(
                    io::ErrorKind::TimedOut,
                    "pty full: nobody reads",
                ));
            }
            // SAFETY: bytes is valid for bytes.len() bytes.
            let n =
                unsafe { libc::write(self.master.as_raw_fd(), bytes.as_ptr().cast(), bytes.len()) };
            if n < 0 {
                let e = io::Error::last_os_error();
                if e.kind() == io::ErrorKind::Interrupted {
                    continue;
                }
                return Err(e);
            }
            bytes = &bytes[n as usize..];
        }
        Ok(())
    }
}
