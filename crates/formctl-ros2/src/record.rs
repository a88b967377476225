//! The one MCAP writer of formctl (Foxglove's `mcap` crate, uncompressed):
//! `formctl run --mcap` and the node's `--record` both write through it.
//! Profile `ros2`, schemas `ros2msg`, messages `cdr`, as `ros2 bag record`
//! writes them, so rosbag2, Foxglove, PlotJuggler and Rerun open the file.

use crate::cdr::{self, CdrError};
use crate::msg::{RosMessage, schema_of};
use std::collections::BTreeMap;
use std::io::{Seek, Write};

/// A recording that could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The MCAP writer's error.
    #[error("MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
    /// A message that could not be encoded.
    #[error(transparent)]
    Cdr(#[from] CdrError),
}

/// A channel of a [`Recorder`]: one topic of one message type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Channel {
    id: u16,
}

/// An MCAP file being written: topics, then messages with their log time.
pub struct Recorder<W: Write + Seek> {
    writer: mcap::Writer<W>,
    schemas: BTreeMap<&'static str, u16>,
    sequence: BTreeMap<u16, u32>,
    /// Messages written.
    pub messages: u64,
}

impl<W: Write + Seek> Recorder<W> {
    /// A recording into `w` (profile `ros2`, no compression).
    pub fn new(w: W) -> Result<Self, RecordError> {
        let writer = mcap::WriteOptions::new()
            .profile("ros2")
            .compression(None)
            .create(w)?;
        Ok(Recorder {
            writer,
            schemas: BTreeMap::new(),
            sequence: BTreeMap::new(),
            messages: 0,
        })
    }

    /// The channel of `topic` carrying `M` (its schema stored once).
    pub fn channel<M: RosMessage>(&mut self, topic: &str) -> Result<Channel, RecordError> {
        let schema = match self.schemas.get(M::NAME) {
            Some(&id) => id,
            None => {
                let id = self
                    .writer
                    .add_schema(M::NAME, "ros2msg", schema_of::<M>().as_bytes())?;
                self.schemas.insert(M::NAME, id);
                id
            }
        };
        let id = self
            .writer
            .add_channel(schema, topic, "cdr", &BTreeMap::new())?;
        Ok(Channel { id })
    }

    /// Writes `message` on `channel` at log time `log_ns` (ns; also its
    /// publish time).
    pub fn write<M: RosMessage>(
        &mut self,
        channel: Channel,
        log_ns: u64,
        message: &M,
    ) -> Result<(), RecordError> {
        self.write_encoded(channel, log_ns, &cdr::encode(message)?)
    }

    /// Writes an already encoded message (header and CDR body), as
    /// received from DDS.
    pub fn write_encoded(
        &mut self,
        channel: Channel,
        log_ns: u64,
        data: &[u8],
    ) -> Result<(), RecordError> {
        let seq = self.sequence.entry(channel.id).or_insert(0);
        *seq += 1;
        let header = mcap::records::MessageHeader {
            channel_id: channel.id,
            sequence: *seq,
            log_time: log_ns,
            publish_time: log_ns,
        };
        self.writer.write_to_known_channel(&header, data)?;
        self.messages += 1;
        Ok(())
    }

    /// Writes the summary and footer and returns the sink.
    pub fn finish(mut self) -> Result<W, RecordError> {
        self.writer.finish()?;
        Ok(self.writer.into_inner())
    }
}
