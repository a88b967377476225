//! formctl's ROS 2 face, with no ROS installation: the ROS 2 messages it
//! speaks ([`msg`]) in ROS 2's serialized form ([`cdr`]), the one MCAP
//! writer ([`record`]), a run as an MCAP recording ([`run_mcap`]), and,
//! with the `dds` feature, the formation node over DDS ([`node`]), with
//! what it does to the poses it receives ([`intake`]) and which topics it
//! uses ([`topics`]).

pub mod cdr;
pub mod intake;
pub mod msg;
#[cfg(feature = "dds")]
pub mod node;
pub mod record;
#[cfg(feature = "dds")]
pub mod robots;
pub mod run_mcap;
pub mod topics;

pub use record::{RecordError, Recorder};
pub use run_mcap::write_run_mcap;
