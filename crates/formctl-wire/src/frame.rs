//! One message to and from its frame on the wire.
//!
//! ```text
//! payload = [VERSION: u8] [postcard body] [CRC-16/IBM-3740 of the two: u16 LE]
//! frame   = COBS(payload) 0x00
//! ```
//!
//! COBS leaves no `0x00` inside a frame, so a reader resynchronises at the
//! next `0x00` after any corruption. The CRC covers the version and the
//! body. Decoding checks, in order: the length, the COBS stuffing, the CRC,
//! the version, then the postcard body; each failure is its own
//! [`WireError`].

use crate::{MAX_FRAME, MAX_PAYLOAD, VERSION};
use crc::{CRC_16_IBM_3740, Crc};
use serde::{Deserialize, Serialize};

/// CRC-16/IBM-3740 (poly `0x1021`, init `0xFFFF`, no reflection; check
/// value of `"123456789"`: `0x29B1`).
pub const CRC16: Crc<u16> = Crc::<u16>::new(&CRC_16_IBM_3740);

/// Why a frame could not be read or written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WireError {
    /// The frame (before its `0x00`) is empty, shorter than version and
    /// CRC, or longer than [`MAX_FRAME`]; `found` bytes.
    Length {
        /// The frame's length in bytes.
        found: usize,
    },
    /// The COBS stuffing is broken (a code byte points past the frame).
    Cobs,
    /// The CRC does not match: the frame was corrupted.
    Crc {
        /// The CRC the frame carries.
        found: u16,
        /// The CRC of its contents.
        computed: u16,
    },
    /// The frame is of another protocol version.
    Version {
        /// The version the frame carries.
        found: u8,
    },
    /// The CRC matched but the body is not a message of this version.
    Body,
    /// The message does not fit in `out` (or in [`MAX_PAYLOAD`]).
    TooLong,
}

impl core::fmt::Display for WireError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            WireError::Length { found } => write!(
                f,
                "frame of {found} bytes (a frame has 3 to {MAX_FRAME} bytes before its 0x00)"
            ),
            WireError::Cobs => f.write_str("broken COBS stuffing"),
            WireError::Crc { found, computed } => write!(
                f,
                "CRC mismatch (frame says {found:#06x}, contents give {computed:#06x})"
            ),
            WireError::Version { found } => write!(
                f,
                "protocol version {found}, this side speaks version {VERSION}"
            ),
            WireError::Body => f.write_str("CRC good but the body is not a valid message"),
            WireError::TooLong => write!(f, "message longer than {MAX_PAYLOAD} bytes"),
        }
    }
}

/// Writes `message` as one frame into `out`, `0x00` included; returns its
/// length.
pub fn encode<T: Serialize>(message: &T, out: &mut [u8]) -> Result<usize, WireError> {
    let mut payload = [0u8; MAX_PAYLOAD];
    payload[0] = VERSION;
    let body = postcard::to_slice(message, &mut payload[1..MAX_PAYLOAD - 2])
        .map_err(|_| WireError::TooLong)?
        .len();
    let crc = CRC16.checksum(&payload[..1 + body]);
    payload[1 + body..3 + body].copy_from_slice(&crc.to_le_bytes());
    let n = 3 + body;
    if out.len() < cobs::max_encoding_length(n) + 1 {
        return Err(WireError::TooLong);
    }
    let used = cobs::encode(&payload[..n], out);
    out[used] = 0;
    Ok(used + 1)
}

/// Reads one message from `frame`, the bytes before a `0x00` (the
/// terminator not included). `frame` is decoded in place (its contents are
/// changed).
pub fn decode<'a, T: Deserialize<'a>>(frame: &'a mut [u8]) -> Result<T, WireError> {
    let found = frame.len();
    if !(3..=MAX_FRAME).contains(&found) {
        return Err(WireError::Length { found });
    }
    let n = cobs::decode_in_place(frame).map_err(|_| WireError::Cobs)?;
    if n < 3 {
        return Err(WireError::Length { found: n });
    }
    let payload = &frame[..n];
    let carried = u16::from_le_bytes([payload[n - 2], payload[n - 1]]);
    let computed = CRC16.checksum(&payload[..n - 2]);
    if carried != computed {
        return Err(WireError::Crc {
            found: carried,
            computed,
        });
    }
    if payload[0] != VERSION {
        return Err(WireError::Version { found: payload[0] });
    }
    postcard::from_bytes(&frame[1..n - 2]).map_err(|_| WireError::Body)
}

/// Splits a byte stream into frames at each `0x00`: feed bytes, get each
/// complete frame (without its `0x00`). A frame longer than the buffer is
/// dropped whole and reported as [`WireError::Length`] at its `0x00`.
#[derive(Debug)]
pub struct FrameReader<const N: usize> {
    buf: [u8; N],
    len: usize,
    overflow: usize,
}

/// What one byte fed to a [`FrameReader`] completed.
#[derive(Debug, PartialEq, Eq)]
pub enum Fed<'a> {
    /// Nothing yet.
    Pending,
    /// A frame (without its `0x00`), to be [`decode`]d.
    Frame(&'a mut [u8]),
    /// A frame longer than the reader's buffer ended here; it was dropped.
    Overflow(usize),
}

impl<const N: usize> FrameReader<N> {
    /// An empty reader.
    pub const fn new() -> Self {
        FrameReader {
            buf: [0; N],
            len: 0,
            overflow: 0,
        }
    }

    /// Takes one byte of the stream.
    pub fn feed(&mut self, byte: u8) -> Fed<'_> {
        if byte != 0 {
            if self.len < N {
                self.buf[self.len] = byte;
                self.len += 1;
            } else {
                self.overflow += 1;
            }
            return Fed::Pending;
        }
        let (len, overflow) = (self.len, self.overflow);
        self.len = 0;
        self.overflow = 0;
        if overflow > 0 {
            Fed::Overflow(len + overflow)
        } else {
            Fed::Frame(&mut self.buf[..len])
        }
    }
}

impl<const N: usize> Default for FrameReader<N> {
    fn default() -> Self {
        Self::new()
    }
}
