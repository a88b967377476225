//! What the node does with the poses it receives, apart from DDS: each
//! pose checked (finite, frame `world`), then kept as the robot's latest
//! and, for lockstep, filed under the step its stamp names. Every store is
//! bounded: one latest pose per robot and at most [`MAX_PENDING`] steps
//! ahead.

use crate::msg::{Header, Pose as PoseMsg};
use crate::run_mcap::WORLD;
use formctl_core::Pose;
use std::collections::BTreeMap;
use std::time::Instant;

/// How many future steps a robot's poses are kept for (lockstep).
pub const MAX_PENDING: usize = 64;

/// Poses refused, by reason.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Refused {
    /// NaN or infinite coordinates or orientation.
    pub non_finite: u64,
    /// A frame other than `world`.
    pub unknown_frame: u64,
    /// A stamp that is not a whole step (lockstep), or a step already past.
    pub off_step: u64,
    /// Messages that did not decode.
    pub undecodable: u64,
    /// Pending steps dropped because a robot ran too far ahead.
    pub overflow: u64,
}

impl Refused {
    /// All refused poses.
    pub fn total(&self) -> u64 {
        self.non_finite + self.unknown_frame + self.off_step + self.undecodable + self.overflow
    }
}

/// A robot's planar pose from a pose message: the position, the heading
/// from the quaternion; `None` when a value is not finite.
pub fn planar(pose: &PoseMsg) -> Option<Pose> {
    let p = pose.position;
    let q = pose.orientation;
    let all = [p.x, p.y, p.z, q.x, q.y, q.z, q.w];
    if all.iter().any(|v| !v.is_finite()) {
        return None;
    }
    Some(Pose::new(p.x, p.y, q.to_yaw()))
}

/// The step a stamp names when it is `k h` to within a thousandth of `h`.
pub fn step_of(stamp_ns: u64, period_ns: f64) -> Option<u64> {
    let k = (stamp_ns as f64 / period_ns).round();
    ((stamp_ns as f64 - k * period_ns).abs() <= 1e-3 * period_ns).then_some(k as u64)
}

/// A robot's latest accepted pose.
#[derive(Debug, Clone, Copy)]
pub struct Latest {
    /// The pose.
    pub pose: Pose,
    /// Its stamp (ns).
    pub stamp_ns: u64,
    /// When it arrived.
    pub received: Instant,
}

/// The poses of every robot the node listens to.
pub struct Intake {
    period_ns: f64,
    /// Latest accepted pose per robot.
    pub latest: Vec<Option<Latest>>,
    pending: Vec<BTreeMap<u64, Pose>>,
    /// Poses refused so far.
    pub refused: Refused,
    /// Poses accepted so far.
    pub accepted: u64,
}

/// What an accepted pose means for lockstep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Filed {
    /// Kept for step k.
    Step(u64),
    /// The stamp of a step already computed: answer it again.
    Repeat(u64),
    /// Refused (counted).
    Refused,
}

impl Intake {
    /// An intake for `robots` robots sampled every `period` seconds.
    pub fn new(robots: usize, period: f64) -> Self {
        Intake {
            period_ns: period * 1e9,
            latest: vec![None; robots],
            pending: vec![BTreeMap::new(); robots],
            refused: Refused::default(),
            accepted: 0,
        }
    }

    /// Checks robot i's pose message; the pose when it is finite and in
    /// frame `world` (else counted and `None`).
    pub fn check(&mut self, header: &Header, pose: &PoseMsg) -> Option<Pose> {
        if header.frame_id != WORLD {
            self.refused.unknown_frame += 1;
            return None;
        }
        match planar(pose) {
            Some(p) => Some(p),
            None => {
                self.refused.non_finite += 1;
                None
            }
        }
    }

    /// Robot i's pose message, received now: checked, kept as the latest
    /// and, for lockstep, filed under its step (`next` the step the node
    /// waits for; steps before it were computed).
    pub fn receive(&mut self, i: usize, header: &Header, msg: &PoseMsg, next: u64) -> Filed {
        let Some(pose) = self.check(header, msg) else {
            return Filed::Refused;
        };
        self.accepted += 1;
        let stamp_ns = header.stamp.nanos();
        self.latest[i] = Some(Latest {
            pose,
            stamp_ns,
            received: Instant::now(),
        });
        let Some(k) = step_of(stamp_ns, self.period_ns) else {
            self.refused.off_step += 1;
            return Filed::Refused;
        };
        if k + 1 == next {
            return Filed::Repeat(k);
        }
        if k < next {
            self.refused.off_step += 1;
            return Filed::Refused;
        }
        let pending = &mut self.pending[i];
        pending.insert(k, pose);
        while pending.len() > MAX_PENDING {
            pending.pop_last();
            self.refused.overflow += 1;
        }
        Filed::Step(k)
    }

    /// Whether every robot in `robots` holds a pose for step k.
    pub fn ready(&self, robots: impl IntoIterator<Item = usize>, k: u64) -> bool {
        robots.into_iter().all(|i| self.pending[i].contains_key(&k))
    }

    /// Robot i's pose for step k, removing it and every earlier one.
    pub fn take(&mut self, i: usize, k: u64) -> Option<Pose> {
        let pending = &mut self.pending[i];
        let pose = pending.remove(&k);
        *pending = pending.split_off(&k);
        pose
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::{Point, Quaternion, Time};

    fn header(frame: &str, ns: u64) -> Header {
        Header {
            stamp: Time::from_nanos(ns),
            frame_id: frame.into(),
        }
    }

    fn pose(x: f64) -> PoseMsg {
        PoseMsg {
            position: Point { x, y: 1.0, z: 0.0 },
            orientation: Quaternion::yaw(0.5),
        }
    }

    #[test]
    fn bad_poses_are_counted_and_ignored() {
        let mut intake = Intake::new(2, 0.1);
        assert_eq!(
            intake.receive(0, &header("map", 0), &pose(1.0), 0),
            Filed::Refused
        );
        assert_eq!(
            intake.receive(0, &header("world", 0), &pose(f64::NAN), 0),
            Filed::Refused
        );
        assert_eq!(
            intake.receive(0, &header("world", 0), &pose(f64::INFINITY), 0),
            Filed::Refused
        );
        assert_eq!(intake.refused.unknown_frame, 1);
        assert_eq!(intake.refused.non_finite, 2);
        assert!(intake.latest[0].is_none());
        // 0.05 s is not a whole step of 0.1 s.
        assert_eq!(
            intake.receive(0, &header("world", 50_000_000), &pose(1.0), 0),
            Filed::Refused
        );
        assert_eq!(intake.refused.off_step, 1);
    }

    #[test]
    fn lockstep_waits_for_every_robot_and_answers_repeats() {
        let mut intake = Intake::new(2, 0.1);
        assert_eq!(
            intake.receive(0, &header("world", 0), &pose(1.0), 0),
            Filed::Step(0)
        );
        assert!(!intake.ready(0..2, 0));
        assert_eq!(
            intake.receive(1, &header("world", 0), &pose(2.0), 0),
            Filed::Step(0)
        );
        assert!(intake.ready(0..2, 0));
        assert_eq!(intake.take(1, 0).unwrap().x, 2.0);
        // Step 0 computed: its stamp again is a repeat, step 1 is filed.
        assert_eq!(
            intake.receive(1, &header("world", 0), &pose(2.0), 1),
            Filed::Repeat(0)
        );
        assert_eq!(
            intake.receive(1, &header("world", 100_000_000), &pose(3.0), 1),
            Filed::Step(1)
        );
        let yaw = intake.latest[1].unwrap().pose.theta;
        assert!((yaw - 0.5).abs() < 1e-15);
    }

    #[test]
    fn a_robot_far_ahead_cannot_grow_the_queue() {
        let mut intake = Intake::new(1, 0.1);
        for k in 0..(MAX_PENDING as u64 + 10) {
            intake.receive(0, &header("world", k * 100_000_000), &pose(1.0), 0);
        }
        assert_eq!(intake.pending[0].len(), MAX_PENDING);
        assert_eq!(intake.refused.overflow, 10);
    }
}
