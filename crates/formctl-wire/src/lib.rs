//! # formctl-wire
//!
//! The wire protocol between formctl's host (`formctl hil`) and a robot's
//! firmware: `postcard` messages in COBS frames with a CRC-16 and a protocol
//! version (docs/wire.md). `#![no_std]`, no allocation: the firmware and the
//! host compile this same crate.
//!
//! * [`frame`]: one message to and from bytes: `[version][postcard][crc16]`,
//!   COBS-encoded, ended by `0x00`; every corruption is a [`WireError`].
//! * [`message`]: what the host sends ([`HostMessage`]) and what the
//!   firmware answers ([`FirmwareMessage`]).
//! * [`bounded`]: the fixed-capacity sequences the messages carry
//!   (at most [`MAX_NEIGHBOURS`] neighbours).
//! * [`server`]: the firmware's side: one robot's controller state, a
//!   frame in, a frame out, every bad frame counted and answered, no panic.
#![no_std]
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod bounded;
pub mod frame;
pub mod message;
pub mod server;

pub use bounded::Bounded;
pub use frame::{WireError, decode, encode};
pub use message::{
    AngleErrorMode, Command, Config, ErrorFrame, ErrorKind, FirmwareMessage, Heading, HostMessage,
    Measurement, RobotConfig, Stats, UnicycleReply, WheelsConfig,
};
pub use server::Server;

/// The protocol version, the first byte of every frame. A frame of another
/// version is refused ([`WireError::Version`]). Version 2 added
/// `Configured`'s `float_bits`.
pub const VERSION: u8 = 2;

/// The most neighbours one robot's firmware holds (its fixed storage).
pub const MAX_NEIGHBOURS: usize = 16;

/// The longest message before COBS: version, postcard body, CRC (bytes).
pub const MAX_PAYLOAD: usize = 512;

/// The longest frame on the wire, COBS overhead and the `0x00` included.
pub const MAX_FRAME: usize = MAX_PAYLOAD + MAX_PAYLOAD / 254 + 2;
