//! The real transport, a serial port, and a virtual device on a pseudo-terminal.
//!
//! [`SerialTransport`] goes through the `serialport` crate with its default features off:
//! no libudev (port enumeration is not needed — the user names the port), so it builds on
//! a bare Debian and in CI.
//!
//! Opening the port of an Arduino Nano resets it (the USB adapter's DTR line pulses its
//! reset pin) and the bootloader then listens for about a second before the sketch starts:
//! [`SerialTransport::open`] therefore waits `boot_wait` and drops whatever arrived before
//! the handshake. The board boots vented, so this costs time, not safety.
//!
//! [`VirtualDevice`] runs the [`Device`] model in real time on the master side of a
//! pseudo-terminal pair and hands out the slave's path: the client (or the `ancf` binary)
//! opens that path exactly as it would open `/dev/ttyUSB0`, so the whole serial path —
//! termios setup, timeouts, partial reads — is exercised without hardware.

use std::io::{ErrorKind, Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use serialport::SerialPort;

use crate::device::{Device, DeviceConfig, ResetCause};
use crate::sim::Recorder;
use crate::transport::{LinkError, Transport};

/// A serial port as a [`Transport`].
pub struct SerialTransport {
    port: Box<dyn SerialPort>,
    name: String,
}

impl std::fmt::Debug for SerialTransport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "SerialTransport({})", self.name)
    }
}

fn is_gone(e: &std::io::Error) -> bool {
    // EIO, ENXIO, ENODEV: what Linux returns once a USB adapter or a pty's other side is gone.
    matches!(e.kind(), ErrorKind::BrokenPipe | ErrorKind::UnexpectedEof)
        || matches!(e.raw_os_error(), Some(5) | Some(6) | Some(19))
}

fn link_error(e: std::io::Error, port: &str) -> LinkError {
    if is_gone(&e) {
        LinkError::Disconnected(format!("{port}: {e}"))
    } else {
        LinkError::Io(e)
    }
}

impl SerialTransport {
    /// Opens `path` at `baud` (8N1, no flow control), waits `boot_wait` for a board that
    /// resets on open (2 s suits an Arduino Nano; zero for a board that does not reset or a
    /// pseudo-terminal), then discards any input received so far.
    pub fn open(path: &str, baud: u32, boot_wait: Duration) -> Result<SerialTransport, LinkError> {
        let port = serialport::new(path, baud)
            .timeout(Duration::from_millis(10))
            .open()
            .map_err(|e| LinkError::Open {
                port: path.to_string(),
                reason: e.to_string(),
            })?;
        let mut t = SerialTransport {
            port,
            name: path.to_string(),
        };
        if !boot_wait.is_zero() {
            std::thread::sleep(boot_wait);
        }
        t.discard_input()?;
        Ok(t)
    }

    /// Wraps a port opened by the caller.
    pub fn from_port(port: Box<dyn SerialPort>, name: &str) -> SerialTransport {
        SerialTransport {
            port,
            name: name.to_string(),
        }
    }
}

impl Transport for SerialTransport {
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), LinkError> {
        self.port
            .set_timeout(Duration::from_millis(500))
            .map_err(|e| LinkError::Io(e.into()))?;
        self.port
            .write_all(bytes)
            .and_then(|()| self.port.flush())
            .map_err(|e| link_error(e, &self.name))
    }

    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, LinkError> {
        self.port
            .set_timeout(timeout.max(Duration::from_millis(1)))
            .map_err(|e| LinkError::Io(e.into()))?;
        match self.port.read(buf) {
            Ok(0) => Err(LinkError::Disconnected(format!(
                "{}: end of file",
                self.name
            ))),
            Ok(n) => Ok(n),
            // A signal (Ctrl-C) interrupts the wait; the caller's loop looks at its flag.
            Err(e) if matches!(e.kind(), ErrorKind::TimedOut | ErrorKind::Interrupted) => Ok(0),
            Err(e) => Err(link_error(e, &self.name)),
        }
    }

    fn discard_input(&mut self) -> Result<(), LinkError> {
        self.port
            .clear(serialport::ClearBuffer::Input)
            .map_err(|e| LinkError::Io(e.into()))
    }

    fn describe(&self) -> String {
        self.name.clone()
    }
}

/// What a [`VirtualDevice`]'s thread shares with its owner.
pub struct VirtualState {
    /// The device model.
    pub device: Device,
    /// Its outputs, replies and safety checks, ms since the device started.
    pub recorder: Recorder,
}

/// The device model in real time behind a pseudo-terminal (Unix).
pub struct VirtualDevice {
    path: String,
    stop: Arc<AtomicBool>,
    state: Arc<Mutex<VirtualState>>,
    thread: Option<JoinHandle<()>>,
}

impl std::fmt::Debug for VirtualDevice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "VirtualDevice({})", self.path)
    }
}

impl VirtualDevice {
    /// Opens a pseudo-terminal pair and starts the device on its master side.
    pub fn spawn(cfg: DeviceConfig) -> Result<VirtualDevice, LinkError> {
        let open_err = |e: serialport::Error| LinkError::Open {
            port: "a pseudo-terminal pair".into(),
            reason: e.to_string(),
        };
        let (mut master, slave) = serialport::TTYPort::pair().map_err(open_err)?;
        let path = slave.name().ok_or_else(|| {
            open_err(serialport::Error::new(
                serialport::ErrorKind::Unknown,
                "the pseudo-terminal has no name",
            ))
        })?;
        // The slave is reopened by path by whoever connects, like a real port.
        drop(slave);
        master
            .set_timeout(Duration::from_millis(1))
            .map_err(open_err)?;
        let start = Instant::now();
        let mut device = Device::new(cfg, 0, ResetCause::PowerOn);
        device.tick(0);
        let mut recorder = Recorder::new(*device.config(), None);
        recorder.observe(0, &device);
        let state = Arc::new(Mutex::new(VirtualState { device, recorder }));
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let state = state.clone();
            let stop = stop.clone();
            std::thread::Builder::new()
                .name("ancf-virtual-device".into())
                .spawn(move || run(&mut master, &state, &stop, start))
                .map_err(LinkError::Io)?
        };
        Ok(VirtualDevice {
            path,
            stop,
            state,
            thread: Some(thread),
        })
    }

    /// The path to open (the pseudo-terminal's slave side).
    pub fn path(&self) -> &str {
        &self.path
    }

    /// The device and its recorder, locked.
    pub fn state(&self) -> MutexGuard<'_, VirtualState> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }
}

impl Drop for VirtualDevice {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn run(
    master: &mut serialport::TTYPort,
    state: &Mutex<VirtualState>,
    stop: &AtomicBool,
    start: Instant,
) {
    let mut buf = [0u8; 256];
    let mut stepped: u64 = 0;
    while !stop.load(Ordering::Relaxed) {
        let got = match master.read(&mut buf) {
            Ok(n) => n,
            Err(e) if e.kind() == ErrorKind::TimedOut => 0,
            // EIO while no one has the slave open: wait for a client.
            Err(_) => {
                std::thread::sleep(Duration::from_millis(1));
                0
            }
        };
        let now_ms = start.elapsed().as_millis() as u64;
        let mut s = state.lock().unwrap_or_else(|p| p.into_inner());
        let VirtualState { device, recorder } = &mut *s;
        // Millisecond steps first, so that the timers see every millisecond as on hardware.
        while stepped < now_ms {
            stepped += 1;
            device.tick(stepped as u32);
            recorder.observe(stepped, device);
        }
        for &b in &buf[..got] {
            if let Some(reply) = device.on_byte(b, now_ms as u32) {
                recorder.on_reply(now_ms, reply.as_bytes());
                let _ = master.write_all(reply.as_bytes());
            }
        }
        device.tick(now_ms as u32);
        recorder.observe(now_ms, device);
    }
}
