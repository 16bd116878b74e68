//! The byte link between the client and a device, and its errors.
//!
//! A transport moves bytes and owns the time base: the client asks it for the time and
//! sleeps through it, so that a simulated link ([`crate::sim::SimLink`]) can run the whole
//! exchange — timeouts, retries, the device's watchdog — in virtual time, instantly and
//! deterministically, while a serial port ([`crate::serial::SerialTransport`]) uses the
//! defaults (the monotonic clock and `thread::sleep`).

use std::fmt;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// Why the link failed.
#[derive(Debug)]
#[non_exhaustive]
pub enum LinkError {
    /// The port could not be opened.
    Open {
        /// The port's path.
        port: String,
        /// Why.
        reason: String,
    },
    /// The device is gone (unplugged port, closed pseudo-terminal, simulated disconnect).
    Disconnected(String),
    /// Another I/O error.
    Io(std::io::Error),
}

impl fmt::Display for LinkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LinkError::Open { port, reason } => write!(f, "cannot open {port}: {reason}"),
            LinkError::Disconnected(what) => write!(f, "the link is disconnected ({what})"),
            LinkError::Io(e) => write!(f, "I/O error on the link: {e}"),
        }
    }
}

impl std::error::Error for LinkError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            LinkError::Io(e) => Some(e),
            LinkError::Disconnected(_) | LinkError::Open { .. } => None,
        }
    }
}

/// A byte link to a device.
pub trait Transport {
    /// Sends all of `bytes` (one or more whole frames).
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), LinkError>;

    /// Reads what has arrived into `buf`, waiting at most `timeout` for the first byte.
    /// Returns the number of bytes read; `Ok(0)` means nothing arrived in time.
    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, LinkError>;

    /// Monotonic time of this link.
    fn now(&self) -> Duration {
        monotonic()
    }

    /// Waits for `d` of this link's time.
    fn sleep(&mut self, d: Duration) {
        std::thread::sleep(d)
    }

    /// Drops whatever input is buffered (stale bytes from before a connection).
    fn discard_input(&mut self) -> Result<(), LinkError> {
        Ok(())
    }

    /// What the link leads to, for messages (`/dev/ttyUSB0`, `simulated device`).
    fn describe(&self) -> String;
}

impl<T: Transport + ?Sized> Transport for Box<T> {
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), LinkError> {
        (**self).write_all(bytes)
    }
    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, LinkError> {
        (**self).read(buf, timeout)
    }
    fn now(&self) -> Duration {
        (**self).now()
    }
    fn sleep(&mut self, d: Duration) {
        (**self).sleep(d)
    }
    fn discard_input(&mut self) -> Result<(), LinkError> {
        (**self).discard_input()
    }
    fn describe(&self) -> String {
        (**self).describe()
    }
}

impl<T: Transport + ?Sized> Transport for &mut T {
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), LinkError> {
        (**self).write_all(bytes)
    }
    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, LinkError> {
        (**self).read(buf, timeout)
    }
    fn now(&self) -> Duration {
        (**self).now()
    }
    fn sleep(&mut self, d: Duration) {
        (**self).sleep(d)
    }
    fn discard_input(&mut self) -> Result<(), LinkError> {
        (**self).discard_input()
    }
    fn describe(&self) -> String {
        (**self).describe()
    }
}

/// Time since the first call in this process (a monotonic clock as a `Duration`).
pub fn monotonic() -> Duration {
    static START: OnceLock<Instant> = OnceLock::new();
    START.get_or_init(Instant::now).elapsed()
}
