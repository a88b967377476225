//! ROS 2's serialized form of a message: CDR (XCDR1, the plain CDR of
//! DDS 1.x: every primitive aligned to its own size, counted from the end
//! of the header), little endian, after the 4-byte encapsulation header
//! `00 01 00 00` (CDR_LE, no options). That is what rmw layers put on the
//! wire and what rosbag2 and MCAP's `cdr` encoding store.
//!
//! The body is serde's derived layout of the [`crate::msg`] types through
//! `cdr-encoding`, the serializer ros2-client itself uses, so the DDS node
//! and the MCAP files share one encoding.

use byteorder::LittleEndian;
use serde::Serialize;
use serde::de::DeserializeOwned;

/// The encapsulation header of little-endian plain CDR.
pub const CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// A message that could not be encoded or decoded.
#[derive(Debug, thiserror::Error)]
pub enum CdrError {
    /// Not little-endian plain CDR.
    #[error("unsupported encapsulation {0:02x?} (only CDR_LE, 00 01, is read)")]
    Encapsulation([u8; 2]),
    /// Shorter than the header.
    #[error("{0} bytes: shorter than the 4-byte encapsulation header")]
    Short(usize),
    /// The serializer's error.
    #[error("CDR: {0}")]
    Body(#[from] cdr_encoding::Error),
}

/// `message` as ROS 2 serializes it: header, then the CDR body.
pub fn encode<M: Serialize>(message: &M) -> Result<Vec<u8>, CdrError> {
    let body = cdr_encoding::to_vec::<M, LittleEndian>(message)?;
    let mut out = Vec::with_capacity(4 + body.len());
    out.extend_from_slice(&CDR_LE);
    out.extend_from_slice(&body);
    Ok(out)
}

/// The message in `bytes` (header and CDR body).
pub fn decode<M: DeserializeOwned>(bytes: &[u8]) -> Result<M, CdrError> {
    if bytes.len() < 4 {
        return Err(CdrError::Short(bytes.len()));
    }
    if bytes[..2] != CDR_LE[..2] {
        return Err(CdrError::Encapsulation([bytes[0], bytes[1]]));
    }
    let (m, _) = cdr_encoding::from_bytes::<M, LittleEndian>(&bytes[4..])?;
    Ok(m)
}
