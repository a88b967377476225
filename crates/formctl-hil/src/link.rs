//! One byte stream to one robot's firmware, with a deadline per frame.

use formctl_wire::frame::{Fed, FrameReader};
use formctl_wire::server::NoTimer;
use formctl_wire::{MAX_FRAME, Server};
use std::io::{self, Read, Write};
use std::os::unix::net::UnixStream;
use std::time::{Duration, Instant};

/// A byte stream to a firmware: frames out, frames back before a deadline.
pub trait Link: Send {
    /// Sends `bytes` (whole frames).
    fn send(&mut self, bytes: &[u8]) -> io::Result<()>;
    /// The next frame (without its `0x00`) received before `deadline`;
    /// `Ok(None)` when none came in time. A frame longer than
    /// [`MAX_FRAME`] is returned as an error of kind `InvalidData`.
    fn recv(&mut self, deadline: Instant) -> io::Result<Option<Vec<u8>>>;
}

/// Frames read from any stream whose read timeout can be set.
pub struct StreamLink<S> {
    stream: S,
    set_timeout: fn(&mut S, Duration) -> io::Result<()>,
    reader: FrameReader<MAX_FRAME>,
    pending: Vec<u8>,
}

impl<S: Read + Write + Send> StreamLink<S> {
    /// Wraps `stream`; `set_timeout` sets its read timeout.
    pub fn new(stream: S, set_timeout: fn(&mut S, Duration) -> io::Result<()>) -> Self {
        StreamLink {
            stream,
            set_timeout,
            reader: FrameReader::new(),
            pending: Vec::new(),
        }
    }

    /// The next complete frame already read, if any.
    fn take_frame(&mut self) -> io::Result<Option<Vec<u8>>> {
        while !self.pending.is_empty() {
            let byte = self.pending.remove(0);
            match self.reader.feed(byte) {
                Fed::Pending => {}
                Fed::Frame([]) => {}
                Fed::Frame(f) => return Ok(Some(f.to_vec())),
                Fed::Overflow(n) => {
                    return Err(io::Error::new(
                        io::ErrorKind::InvalidData,
                        format!("a frame of {n} bytes, longer than {MAX_FRAME}"),
                    ));
                }
            }
        }
        Ok(None)
    }
}

impl<S: Read + Write + Send> Link for StreamLink<S> {
    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.stream.write_all(bytes)?;
        self.stream.flush()
    }

    fn recv(&mut self, deadline: Instant) -> io::Result<Option<Vec<u8>>> {
        let mut buf = [0u8; 256];
        loop {
            if let Some(f) = self.take_frame()? {
                return Ok(Some(f));
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Ok(None);
            }
            (self.set_timeout)(&mut self.stream, left)?;
            match self.stream.read(&mut buf) {
                Ok(0) => {
                    return Err(io::Error::new(
                        io::ErrorKind::UnexpectedEof,
                        "the firmware closed the link",
                    ));
                }
                Ok(n) => self.pending.extend_from_slice(&buf[..n]),
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                    ) => {}
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
        }
    }
}

/// A Unix socket (QEMU's UART).
pub fn unix(stream: UnixStream) -> StreamLink<UnixStream> {
    StreamLink::new(stream, |s, d| s.set_read_timeout(Some(d)))
}

/// A serial port (a board).
pub fn serial(
    port: Box<dyn serialport::SerialPort>,
) -> StreamLink<Box<dyn serialport::SerialPort>> {
    StreamLink::new(port, |p, d| p.set_timeout(d).map_err(io::Error::other))
}

/// The firmware's code in this process, behind the same bytes: the
/// protocol and the controller without an emulator (tests, and a check of
/// a scenario before flashing).
pub struct InProcess {
    server: Server,
    reader: FrameReader<MAX_FRAME>,
    replies: Vec<Vec<u8>>,
}

impl InProcess {
    /// A fresh firmware.
    pub fn new() -> Self {
        InProcess {
            server: Server::new(),
            reader: FrameReader::new(),
            replies: Vec::new(),
        }
    }
}

impl Default for InProcess {
    fn default() -> Self {
        Self::new()
    }
}

impl Link for InProcess {
    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        let mut out = [0u8; MAX_FRAME];
        for &b in bytes {
            let n = match self.reader.feed(b) {
                Fed::Pending => 0,
                Fed::Overflow(len) => self.server.refuse_overlong(len, &mut out),
                Fed::Frame(f) => self.server.handle(f, &mut out, &mut NoTimer),
            };
            if n > 0 {
                self.replies.push(out[..n - 1].to_vec());
            }
        }
        Ok(())
    }

    fn recv(&mut self, _deadline: Instant) -> io::Result<Option<Vec<u8>>> {
        Ok((!self.replies.is_empty()).then(|| self.replies.remove(0)))
    }
}
