//! # formctl-hil
//!
//! Firmware in the loop: `formctl-sim`'s sampled reference engine with
//! every agent's command computed by a robot's firmware
//! ([`formctl_sim::engine::source`]). One [`Link`] per agent carries the
//! formctl-wire protocol (docs/wire.md): to a firmware under QEMU
//! ([`qemu`]), on a board over a serial port ([`link::serial`]), or to the
//! firmware's code in this process ([`link::InProcess`]).
//!
//! [`Hil`] configures every firmware once, then, at each sample, sends
//! agent i its local measurements and waits for its command, with a
//! timeout per request. A reply that does not decode, or an error frame
//! saying the request arrived damaged (CRC, COBS, length, body), is counted
//! and the request sent again (at most [`RETRIES`] times): **the run goes
//! on**. No answer in time, a closed link, another protocol version, or a
//! refusal of the configuration or of a measurement **stops the run**: the
//! engine's report names the agent and the time, and [`Hil::failure`] says
//! what happened.

pub mod config;
pub mod link;
pub mod qemu;
pub mod report;

use formctl_core::{LimitFlags, UnicycleCommand, Vec2};
use formctl_sim::engine::source::{CommandSource, Reading, SourcedCommand};
use formctl_wire::message::ConfigField;
use formctl_wire::{
    ErrorKind, FirmwareMessage, Heading, HostMessage, MAX_FRAME, Measurement, VERSION, WireError,
    decode, encode,
};
pub use link::Link;
pub use report::AgentCounts;
use std::time::{Duration, Instant};

/// How many times a damaged request or reply is sent again.
pub const RETRIES: usize = 3;

/// Why the loop stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// The agent (1-based).
    pub agent: usize,
    /// The step index (`None`: while configuring).
    pub step: Option<u64>,
    /// The time (s).
    pub t: f64,
    /// What happened.
    pub reason: String,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.step {
            Some(k) => write!(
                f,
                "agent {} at step {k} (t = {} s): {}",
                self.agent, self.t, self.reason
            ),
            None => write!(f, "agent {} while configuring: {}", self.agent, self.reason),
        }
    }
}

/// The firmwares of a run, one link per agent.
pub struct Hil {
    links: Vec<Box<dyn Link>>,
    timeout: Duration,
    counts: Vec<AgentCounts>,
    failure: Option<Failure>,
    corrupt: Option<(usize, u64)>,
}

/// What one exchange ended with, before it is told to the engine.
type Exchange = Result<FirmwareMessage, String>;

fn refusal(kind: ErrorKind, detail: u32) -> String {
    match kind {
        ErrorKind::Version => format!(
            "the firmware refused protocol version {detail}: it speaks another version than this formctl's {VERSION}"
        ),
        ErrorKind::BadConfig => format!(
            "the firmware refused the configuration: {}",
            ConfigField::name_of(detail)
        ),
        ErrorKind::Capacity => format!(
            "{detail} neighbours sent, more than the firmware holds ({})",
            formctl_wire::MAX_NEIGHBOURS
        ),
        ErrorKind::NotConfigured => "the firmware was not configured (did it restart?)".into(),
        ErrorKind::BadMeasurement => format!(
            "the firmware refused the measurement (detail {detail}: neighbour count, missing heading, or not finite / on the target)"
        ),
        other => format!("the firmware refused the frame ({other:?}, detail {detail})"),
    }
}

/// Whether an error frame says the request was damaged on the way (worth
/// sending again).
fn in_transit(kind: ErrorKind) -> bool {
    matches!(
        kind,
        ErrorKind::Length | ErrorKind::Cobs | ErrorKind::Crc | ErrorKind::Body
    )
}

impl Hil {
    /// The loop over `links` (agent i's at index i), `timeout` per request.
    pub fn new(links: Vec<Box<dyn Link>>, timeout: Duration) -> Self {
        let counts = (1..=links.len()).map(AgentCounts::new).collect();
        Hil {
            links,
            timeout,
            counts,
            failure: None,
            corrupt: None,
        }
    }

    /// For tests: before agent `agent`'s (0-based) request at step `step`,
    /// send a copy of it with one bit flipped; the firmware must answer it
    /// with an error frame, and the run goes on.
    pub fn inject_corruption(&mut self, agent: usize, step: u64) {
        self.corrupt = Some((agent, step));
    }

    /// Per-agent counters.
    pub fn counts(&self) -> &[AgentCounts] {
        &self.counts
    }

    /// What stopped the loop, if anything did.
    pub fn failure(&self) -> Option<&Failure> {
        self.failure.as_ref()
    }

    /// Configures every firmware for `sim`; the first refusal is returned
    /// (and kept as [`Hil::failure`]).
    pub fn configure(&mut self, sim: &formctl_sim::Simulation) -> Result<(), Failure> {
        for i in 0..self.links.len() {
            let outcome =
                config::of_agent(sim, i).and_then(|c| self.exchange(i, &HostMessage::Configure(c)));
            let failure = |reason| Failure {
                agent: i + 1,
                step: None,
                t: 0.0,
                reason,
            };
            match outcome {
                Ok(FirmwareMessage::Configured { float_bits, .. }) => {
                    self.counts[i].float_bits = Some(float_bits);
                }
                Ok(other) => return Err(self.fail(failure(format!("unexpected answer {other:?}")))),
                Err(reason) => return Err(self.fail(failure(reason))),
            }
        }
        Ok(())
    }

    fn fail(&mut self, f: Failure) -> Failure {
        self.failure.get_or_insert(f).clone()
    }

    /// Asks every firmware for its counters (stack painting included) and
    /// keeps them; a firmware that does not answer is left without.
    pub fn collect_stats(&mut self) {
        for i in 0..self.links.len() {
            if let Ok(FirmwareMessage::Stats(s)) = self.exchange(i, &HostMessage::Stats) {
                self.counts[i].firmware = Some(s);
            }
        }
    }

    /// One request to agent i and its answer, with the retries.
    fn exchange(&mut self, i: usize, message: &HostMessage) -> Exchange {
        let mut frame = [0u8; MAX_FRAME];
        let n = encode(message, &mut frame).map_err(|e| e.to_string())?;
        let mut last = String::new();
        for _ in 0..=RETRIES {
            let started = Instant::now();
            let reply = self.send_and_wait(i, &frame[..n])?;
            self.counts[i].round_trip(started.elapsed());
            match reply {
                FirmwareMessage::Error(e) if in_transit(e.kind) => {
                    last = refusal(e.kind, e.detail);
                }
                FirmwareMessage::Error(e) => return Err(refusal(e.kind, e.detail)),
                other => return Ok(other),
            }
        }
        Err(format!("{} attempts failed; the last: {last}", RETRIES + 1))
    }

    /// Sends one frame and reads the answer, counting; a reply that does
    /// not decode is counted and turned into a CRC error (sent again).
    fn send_and_wait(&mut self, i: usize, frame: &[u8]) -> Exchange {
        self.links[i]
            .send(frame)
            .map_err(|e| format!("cannot send: {e}"))?;
        self.counts[i].sent += 1;
        self.wait(i)
    }

    /// The next answer of agent i's firmware, counted.
    fn wait(&mut self, i: usize) -> Exchange {
        let link = &mut self.links[i];
        let c = &mut self.counts[i];
        let deadline = Instant::now() + self.timeout;
        let got = link
            .recv(deadline)
            .map_err(|e| format!("link failed: {e}"))?;
        let Some(mut bytes) = got else {
            return Err(format!(
                "the firmware did not answer within {} ms",
                self.timeout.as_millis()
            ));
        };
        c.received += 1;
        match decode::<FirmwareMessage>(&mut bytes) {
            Ok(FirmwareMessage::Error(e)) => {
                c.error_frames += 1;
                Ok(FirmwareMessage::Error(e))
            }
            Ok(m) => Ok(m),
            Err(WireError::Version { found }) => Err(format!(
                "the firmware speaks protocol version {found}, this formctl speaks {VERSION}"
            )),
            Err(_) => {
                // A damaged reply: counted, and the request sent again.
                c.bad += 1;
                Ok(FirmwareMessage::Error(formctl_wire::ErrorFrame {
                    kind: ErrorKind::Crc,
                    detail: 0,
                    bad_frames: 0,
                }))
            }
        }
    }

    /// The injected corruption of agent i's request at `step`, if due: a
    /// copy with one bit flipped, which the firmware must refuse.
    fn maybe_corrupt(&mut self, i: usize, step: u64, message: &HostMessage) -> Result<(), String> {
        if self.corrupt != Some((i, step)) {
            return Ok(());
        }
        self.corrupt = None;
        let mut frame = [0u8; MAX_FRAME];
        let n = encode(message, &mut frame).map_err(|e| e.to_string())?;
        // A bit of the first data byte after the COBS code (never 0x00).
        frame[1] ^= if frame[1] == 0x01 { 0x02 } else { 0x01 };
        match self.send_and_wait(i, &frame[..n])? {
            FirmwareMessage::Error(e) if in_transit(e.kind) => Ok(()),
            other => Err(format!(
                "the firmware accepted a corrupted frame: {other:?}"
            )),
        }
    }
}

fn measurement(r: &Reading<'_>) -> Result<Measurement, String> {
    let pair = |v: Vec2| [v.x, v.y];
    let pairs: Vec<[f64; 2]> = r.neighbours.iter().map(|&v| pair(v)).collect();
    let neighbours = formctl_wire::Bounded::from_slice(&pairs).ok_or_else(|| {
        format!(
            "{} neighbours, more than the firmware holds ({})",
            pairs.len(),
            formctl_wire::MAX_NEIGHBOURS
        )
    })?;
    Ok(Measurement {
        step: u32::try_from(r.step).map_err(|_| "more than 2^32 steps".to_string())?,
        t: r.t,
        target: pair(r.measurement.target),
        target_velocity: pair(r.measurement.target_velocity),
        neighbours,
        heading: r.heading.map(|h| Heading {
            theta: h.theta,
            frame: [h.frame.cos(), h.frame.sin()],
        }),
    })
}

impl Hil {
    /// Sends agent i's request without waiting (the injected corruption
    /// first, answered before); `Err` when it could not be sent.
    fn post(&mut self, r: &Reading<'_>) -> Result<(HostMessage, Instant), String> {
        let m = HostMessage::Measure(measurement(r)?);
        self.maybe_corrupt(r.agent, r.step, &m)?;
        let mut frame = [0u8; MAX_FRAME];
        let n = encode(&m, &mut frame).map_err(|e| e.to_string())?;
        let started = Instant::now();
        self.links[r.agent]
            .send(&frame[..n])
            .map_err(|e| format!("cannot send: {e}"))?;
        self.counts[r.agent].sent += 1;
        Ok((m, started))
    }

    /// The answer to a request [`Hil::post`]ed at `started`; a damaged one
    /// is asked again through [`Hil::exchange`].
    fn collect(&mut self, i: usize, m: &HostMessage, started: Instant) -> Exchange {
        let reply = self.wait(i)?;
        self.counts[i].round_trip(started.elapsed());
        match reply {
            FirmwareMessage::Error(e) if in_transit(e.kind) => self.exchange(i, m),
            FirmwareMessage::Error(e) => Err(refusal(e.kind, e.detail)),
            other => Ok(other),
        }
    }

    /// The command of one answer, or why there is none.
    fn command_of(&mut self, r: &Reading<'_>, outcome: Exchange) -> Result<SourcedCommand, String> {
        let i = r.agent;
        let answer = match outcome {
            Ok(FirmwareMessage::Command(c)) if u64::from(c.step) == r.step => {
                self.counts[i].step_ticks(c.ticks);
                Ok(match (c.unicycle, r.heading) {
                    (Some(u), Some(_)) => SourcedCommand::Unicycle(UnicycleCommand {
                        v: u.v,
                        omega: u.omega,
                        limits: LimitFlags(u.limits),
                    }),
                    _ => SourcedCommand::Local(Vec2::new(c.velocity[0], c.velocity[1])),
                })
            }
            Ok(other) => Err(format!("unexpected answer {other:?}")),
            Err(reason) => Err(reason),
        };
        answer.map_err(|reason| {
            self.fail(Failure {
                agent: i + 1,
                step: Some(r.step),
                t: r.t,
                reason,
            })
            .reason
        })
    }
}

impl CommandSource for Hil {
    fn command(&mut self, r: &Reading<'_>) -> Result<SourcedCommand, String> {
        let outcome = self
            .post(r)
            .and_then(|(m, started)| self.collect(r.agent, &m, started));
        self.command_of(r, outcome)
    }

    /// Every firmware gets its request before any answer is read, so they
    /// compute at once; the answers are then read in agent order.
    fn commands(&mut self, readings: &[Reading<'_>]) -> Vec<Result<SourcedCommand, String>> {
        let posted: Vec<_> = readings.iter().map(|r| self.post(r)).collect();
        let mut out = Vec::with_capacity(readings.len());
        for (r, p) in readings.iter().zip(posted) {
            if self.failure.is_some() {
                out.push(Err("stopped: another agent failed first".into()));
                continue;
            }
            let outcome = p.and_then(|(m, started)| self.collect(r.agent, &m, started));
            out.push(self.command_of(r, outcome));
        }
        out
    }
}
