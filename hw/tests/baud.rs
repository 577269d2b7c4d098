//! 256000 baud really set (issue 15, item 2): the uDAQ28/LT's rate is not one of the `Bxxx`
//! constants, so it takes termios2 with BOTHER on Linux. The serial backend opens a
//! pseudo-terminal at that rate, and the rate is read back through a second, independent
//! descriptor of the same terminal with `TCGETS2`: the kernel's own setting, not the serial
//! crate's memory of it.

use std::os::fd::AsRawFd;

use blocksim_hw::pty::Pty;
use blocksim_hw::transport::{configured_baud, serial_open};

#[test]
fn the_serial_backend_sets_256000_baud_and_the_kernel_reports_it() {
    let pty = match Pty::open() {
        Ok(p) => p,
        Err(e) => {
            eprintln!("skipping: no pseudo-terminal here ({e})");
            return;
        }
    };
    let path = pty.slave_path().to_str().unwrap().to_string();
    let other = std::fs::File::open(&path).unwrap();
    if configured_baud(other.as_raw_fd()).is_none() {
        eprintln!("skipping: TCGETS2 is not available on this system");
        return;
    }
    for baud in [256_000u32, 250_000, 115_200] {
        let port = serial_open(&path, baud, 256).unwrap();
        assert_eq!(
            configured_baud(other.as_raw_fd()),
            Some(baud),
            "asked for {baud}"
        );
        drop(port);
    }
}
