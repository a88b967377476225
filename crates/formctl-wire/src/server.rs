//! The firmware's side of the protocol: one robot's controller.
//!
//! A [`Server`] holds what robot i keeps between control steps: its
//! validated configuration and one [`ContinuousAngle`] per neighbour (the
//! trackers that keep `alphahat_ij` continuous), in fixed storage of
//! [`MAX_NEIGHBOURS`]. [`Server::handle`] takes one frame and writes the
//! answer: the command, or an [`ErrorFrame`] for anything it refuses (bad
//! frame, bad configuration, too many neighbours, a measurement that does
//! not fit). Every refusal is counted; nothing panics.
//!
//! Each step rebuilds `formctl-core`'s [`AgentController`] over the stored
//! trackers ([`AgentController::resume`] after the first step), so the law,
//! the compensated hold, the saturation and the unicycle mapping are the
//! core's own code, not a copy.

use crate::frame::{WireError, decode, encode};
use crate::message::{
    AngleErrorMode, Command, Config, ConfigField, ErrorFrame, ErrorKind, FirmwareMessage,
    HostMessage, Measurement, Stats, UnicycleReply,
};
use crate::{MAX_FRAME, MAX_NEIGHBOURS};
use formctl_core::{
    AgentController, AngleError, ContinuousAngle, CoreError, Float, Gains, LocalFrame,
    LocalMeasurement, NeighbourSpec, Unicycle, Vec2, Wheels,
};

/// A value off the wire (`f64`) in the law's [`Float`]: itself in the
/// default build, rounded to nearest in the firmware's `f32` build.
#[allow(clippy::unnecessary_cast)]
#[inline]
fn narrow(x: f64) -> Float {
    x as Float
}

/// A value of the law's [`Float`] for the wire (`f64`): exact either way.
#[allow(clippy::unnecessary_cast)]
#[inline]
fn widen(x: Float) -> f64 {
    x as f64
}

/// A wire pair `[x, y]` as the law's vector.
fn vector(p: [f64; 2]) -> Vec2 {
    Vec2::new(narrow(p[0]), narrow(p[1]))
}

/// How the firmware times a control step (its SysTick, say).
pub trait StepTimer {
    /// Marks the start of a step.
    fn start(&mut self);
    /// The ticks since [`StepTimer::start`].
    fn stop(&mut self) -> u32;
}

/// No timer: every step takes 0 ticks.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoTimer;

impl StepTimer for NoTimer {
    fn start(&mut self) {}
    fn stop(&mut self) -> u32 {
        0
    }
}

/// A configuration, validated.
#[derive(Debug, Clone, Copy)]
struct Active {
    config: Config,
    gains: Gains,
    robot: Option<Unicycle>,
}

/// One robot's controller behind the protocol.
#[derive(Debug)]
pub struct Server {
    active: Option<Active>,
    specs: [NeighbourSpec; MAX_NEIGHBOURS],
    angles: [ContinuousAngle; MAX_NEIGHBOURS],
    started: bool,
    stats: Stats,
    stack_probe: fn() -> (u32, u32),
}

fn refuse(kind: ErrorKind, detail: u32) -> (ErrorKind, u32) {
    (kind, detail)
}

fn wire_kind(e: WireError) -> (ErrorKind, u32) {
    match e {
        WireError::Length { found } => refuse(ErrorKind::Length, found as u32),
        WireError::Cobs => refuse(ErrorKind::Cobs, 0),
        WireError::Crc { found, .. } => refuse(ErrorKind::Crc, u32::from(found)),
        WireError::Version { found } => refuse(ErrorKind::Version, u32::from(found)),
        WireError::Body | WireError::TooLong => refuse(ErrorKind::Body, 0),
    }
}

fn config_field(e: CoreError) -> u32 {
    let field = match e {
        CoreError::InvalidGain { field, .. } => field,
        _ => "",
    };
    let f = match field {
        "lambda" | "gamma" | "mu" | "c" => ConfigField::Gains,
        "radius" => ConfigField::Radius,
        "weight" | "spacing" => ConfigField::Edge,
        "period" => ConfigField::CompensateHold,
        "max_speed" => ConfigField::MaxSpeed,
        _ => ConfigField::Robot,
    };
    f as u32
}

fn mode(m: AngleErrorMode) -> AngleError {
    match m {
        AngleErrorMode::Continuous => AngleError::Continuous,
        AngleErrorMode::Wrapped => AngleError::Wrapped,
        AngleErrorMode::Shortest => AngleError::Shortest,
    }
}

fn robot_of(config: &Config) -> Result<Option<Unicycle>, CoreError> {
    let Some(r) = config.robot else {
        return Ok(None);
    };
    let mut robot = Unicycle::new(
        narrow(r.projection),
        narrow(r.max_linear),
        narrow(r.max_angular),
    )?;
    if let Some(w) = r.wheels {
        robot = robot.with_wheels(Wheels {
            wheel_radius: narrow(w.wheel_radius),
            axle_length: narrow(w.axle_length),
            max_wheel_speed: w.max_wheel_speed.map(narrow),
        })?;
    }
    Ok(Some(robot))
}

/// The law's controller of `config` over `specs` and `angles`.
fn controller<'a>(
    config: &Config,
    gains: Gains,
    specs: &'a [NeighbourSpec],
    angles: &'a mut [ContinuousAngle],
) -> Result<AgentController<'a>, CoreError> {
    let mut law = AgentController::new(gains, narrow(config.radius), specs, angles)?
        .with_angle_error(mode(config.angle_error));
    if let Some(h) = config.compensate_hold {
        law = law.with_hold_compensation(narrow(h))?;
    }
    if let Some(s) = config.max_speed {
        law = law.with_max_speed(narrow(s))?;
    }
    Ok(law)
}

impl Server {
    /// A server with no configuration yet.
    pub fn new() -> Self {
        Server {
            active: None,
            specs: [NeighbourSpec {
                weight: 1.0,
                spacing: 0.0,
            }; MAX_NEIGHBOURS],
            angles: [ContinuousAngle::start(0.0); MAX_NEIGHBOURS],
            started: false,
            stats: Stats::default(),
            stack_probe: || (0, 0),
        }
    }

    /// The same server, reporting `probe()`'s `(peak, size)` of the stack
    /// (bytes) in its counters (the firmware's stack painting).
    pub fn with_stack_probe(mut self, probe: fn() -> (u32, u32)) -> Self {
        self.stack_probe = probe;
        self
    }

    /// The counters.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    /// The answer to a frame of `len` bytes that overflowed the
    /// firmware's buffer (dropped whole): a [`ErrorKind::Length`] error
    /// frame into `out`; returns its length.
    pub fn refuse_overlong(&mut self, len: usize, out: &mut [u8]) -> usize {
        self.stats.received = self.stats.received.wrapping_add(1);
        self.reply(Err(refuse(ErrorKind::Length, len as u32)), out)
    }

    /// One frame (without its `0x00`) in, the answer written to `out`
    /// (`0x00` included, at least [`MAX_FRAME`] bytes); returns the
    /// answer's length (0: nothing to answer, for an empty frame, which a
    /// host may send to resynchronise).
    pub fn handle(&mut self, frame: &mut [u8], out: &mut [u8], timer: &mut dyn StepTimer) -> usize {
        if frame.is_empty() {
            return 0;
        }
        self.stats.received = self.stats.received.wrapping_add(1);
        let answer = match decode::<HostMessage>(frame) {
            Ok(message) => self.answer(&message, timer),
            Err(e) => Err(wire_kind(e)),
        };
        self.reply(answer, out)
    }

    fn reply(
        &mut self,
        answer: Result<FirmwareMessage, (ErrorKind, u32)>,
        out: &mut [u8],
    ) -> usize {
        let reply = match answer {
            Ok(m) => m,
            Err((kind, detail)) => {
                self.stats.bad = self.stats.bad.wrapping_add(1);
                FirmwareMessage::Error(ErrorFrame {
                    kind,
                    detail,
                    bad_frames: self.stats.bad,
                })
            }
        };
        if out.len() < MAX_FRAME {
            return 0;
        }
        self.stats.sent = self.stats.sent.wrapping_add(1);
        // Every reply fits in MAX_FRAME (the tests encode the largest).
        encode(&reply, out).unwrap_or(0)
    }

    /// The answer to a decoded message, or the refusal.
    pub fn answer(
        &mut self,
        message: &HostMessage,
        timer: &mut dyn StepTimer,
    ) -> Result<FirmwareMessage, (ErrorKind, u32)> {
        match message {
            HostMessage::Configure(c) => self.configure(c),
            HostMessage::Measure(m) => self.step(m, timer).map(FirmwareMessage::Command),
            HostMessage::Stats => {
                (self.stats.stack_peak, self.stats.stack_size) = (self.stack_probe)();
                Ok(FirmwareMessage::Stats(self.stats))
            }
        }
    }

    fn configure(&mut self, config: &Config) -> Result<FirmwareMessage, (ErrorKind, u32)> {
        self.active = None;
        self.started = false;
        let edges = &config.edges;
        if edges.overflowed() {
            return Err(refuse(ErrorKind::Capacity, edges.declared() as u32));
        }
        let n = edges.as_slice().len();
        for (spec, e) in self.specs.iter_mut().zip(edges.as_slice()) {
            *spec = NeighbourSpec {
                weight: narrow(e.weight),
                spacing: narrow(e.spacing),
            };
        }
        let [lambda, gamma, mu, c] = config.gains;
        let bad = |e| refuse(ErrorKind::BadConfig, config_field(e));
        let gains =
            Gains::new(narrow(lambda), narrow(gamma), narrow(mu), narrow(c)).map_err(bad)?;
        controller(config, gains, &self.specs[..n], &mut self.angles[..n]).map_err(bad)?;
        let robot = robot_of(config)
            .map_err(|_| refuse(ErrorKind::BadConfig, ConfigField::Robot as u32))?;
        self.active = Some(Active {
            config: *config,
            gains,
            robot,
        });
        Ok(FirmwareMessage::Configured {
            agent: config.agent,
            neighbours: n as u8,
            capacity: MAX_NEIGHBOURS as u8,
            float_bits: formctl_core::FLOAT_BITS,
        })
    }

    fn step(
        &mut self,
        m: &Measurement,
        timer: &mut dyn StepTimer,
    ) -> Result<Command, (ErrorKind, u32)> {
        let Some(active) = self.active else {
            return Err(refuse(ErrorKind::NotConfigured, 0));
        };
        if m.neighbours.overflowed() {
            return Err(refuse(ErrorKind::Capacity, m.neighbours.declared() as u32));
        }
        let n = active.config.edges.as_slice().len();
        let given = m.neighbours.as_slice();
        let heading = match (active.robot, m.heading) {
            (Some(_), None) => return Err(refuse(ErrorKind::BadMeasurement, 1)),
            (_, h) => h,
        };
        if given.len() != n {
            return Err(refuse(ErrorKind::BadMeasurement, given.len() as u32));
        }
        timer.start();
        let mut points = [Vec2::ZERO; MAX_NEIGHBOURS];
        for (p, q) in points.iter_mut().zip(given) {
            *p = vector(*q);
        }
        let bad = |_| refuse(ErrorKind::BadMeasurement, 0);
        let mut law = controller(
            &active.config,
            active.gains,
            &self.specs[..n],
            &mut self.angles[..n],
        )
        .map_err(bad)?;
        if self.started {
            law = law.resume();
        }
        let measurement = LocalMeasurement {
            target: vector(m.target),
            target_velocity: vector(m.target_velocity),
        };
        let local = law.command(&measurement, &points[..n]).map_err(bad)?;
        self.started = true;
        let unicycle = match (active.robot, heading) {
            (Some(robot), Some(h)) => {
                // The law's command in the common frame, then (v, omega)
                // and the limits: the engine's own order of operations.
                let frame = LocalFrame::from_cos_sin(narrow(h.frame[0]), narrow(h.frame[1]));
                let c = robot.command(narrow(h.theta), frame.to_global(local.velocity));
                Some(UnicycleReply {
                    v: widen(c.v),
                    omega: widen(c.omega),
                    limits: c.limits.0,
                })
            }
            _ => None,
        };
        let ticks = timer.stop();
        Ok(Command {
            step: m.step,
            velocity: [widen(local.velocity.x), widen(local.velocity.y)],
            spacing_factor: widen(local.spacing_factor),
            unicycle,
            ticks,
        })
    }
}

impl Default for Server {
    fn default() -> Self {
        Self::new()
    }
}
