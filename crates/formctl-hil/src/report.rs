//! What `hil.json` says of each agent's link and firmware.

use formctl_wire::Stats;
use serde_json::{Value, json};
use std::time::Duration;

/// Minimum, mean and maximum of a series.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Summary {
    /// Values seen.
    pub count: u64,
    /// Their sum.
    pub sum: f64,
    /// The smallest.
    pub min: f64,
    /// The largest.
    pub max: f64,
}

impl Summary {
    /// Adds one value.
    pub fn add(&mut self, x: f64) {
        if self.count == 0 {
            (self.min, self.max) = (x, x);
        }
        self.count += 1;
        self.sum += x;
        self.min = self.min.min(x);
        self.max = self.max.max(x);
    }

    /// The mean (`None` when empty).
    pub fn mean(&self) -> Option<f64> {
        (self.count > 0).then(|| self.sum / self.count as f64)
    }

    /// `{count, min, mean, max}`, each scaled by `k`.
    pub fn to_json(&self, k: f64) -> Value {
        match self.mean() {
            None => json!({"count": 0}),
            Some(m) => json!({
                "count": self.count,
                "min": self.min * k,
                "mean": m * k,
                "max": self.max * k,
            }),
        }
    }
}

/// One agent's counters, host side, and the firmware's own.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentCounts {
    /// The agent (1-based).
    pub agent: usize,
    /// Frames sent to the firmware (retries and injected ones included).
    pub sent: u64,
    /// Frames received from it.
    pub received: u64,
    /// Received frames that did not decode (CRC, COBS, length, body).
    pub bad: u64,
    /// Error frames received (the firmware refusing a frame).
    pub error_frames: u64,
    /// Round-trip times (s).
    pub round_trips: Summary,
    /// SysTick ticks per control step, as the firmware counted them.
    pub ticks: Summary,
    /// The firmware's counters at the end (`None` if it did not answer).
    pub firmware: Option<Stats>,
    /// The width of the firmware's arithmetic (its `Configured` answer):
    /// 64, or 32 for an `f32` build (`None` before it answered).
    pub float_bits: Option<u8>,
}

impl AgentCounts {
    /// No traffic yet.
    pub fn new(agent: usize) -> Self {
        AgentCounts {
            agent,
            sent: 0,
            received: 0,
            bad: 0,
            error_frames: 0,
            round_trips: Summary::default(),
            ticks: Summary::default(),
            firmware: None,
            float_bits: None,
        }
    }

    pub(crate) fn round_trip(&mut self, d: Duration) {
        self.round_trips.add(d.as_secs_f64());
    }

    pub(crate) fn step_ticks(&mut self, ticks: u32) {
        if ticks > 0 {
            self.ticks.add(f64::from(ticks));
        }
    }

    /// The agent's entry of `hil.json`; `instructions_per_tick`: what a
    /// tick is in instructions (QEMU with `-icount`), `None` on a board.
    pub fn to_json(&self, instructions_per_tick: Option<f64>) -> Value {
        let firmware = self.firmware.map(|s| {
            json!({
                "frames_received": s.received,
                "frames_bad": s.bad,
                "frames_sent": s.sent,
                "stack_peak_bytes": s.stack_peak,
                "stack_size_bytes": s.stack_size,
            })
        });
        json!({
            "agent": self.agent,
            "frames_sent": self.sent,
            "frames_received": self.received,
            "frames_bad": self.bad,
            "error_frames": self.error_frames,
            "round_trip_us": self.round_trips.to_json(1e6),
            "ticks_per_step": self.ticks.to_json(1.0),
            "instructions_per_step": instructions_per_tick
                .map(|k| self.ticks.to_json(k))
                .unwrap_or(Value::Null),
            "firmware": firmware,
            "float_bits": self.float_bits,
        })
    }
}
