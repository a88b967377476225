//! One control cycle as a differential-drive robot runs it.
//!
//! The robot's sensors report, in its **body frame** (origin at the
//! controlled point `l` ahead of the wheel axle, x-axis along the heading):
//! the target's position and velocity, and each measured neighbour's
//! controlled point. The cycle turns them into `(v, omega)` and wheel
//! speeds with the robot's limits. Everything in `control_cycle` is what
//! the firmware does: no allocation, no `std`, the configuration and the
//! angle trackers in static storage the firmware owns. Only `main` prints
//! (with `std`), standing in for the motor driver.
//!
//! Run with `cargo run -p formctl-core --example firmware`.

use formctl_core::{
    AgentController, ContinuousAngle, CoreError, Gains, NeighbourSpec, Unicycle,
    UnicycleController, UnicycleOutput, Vec2,
};

/// This robot's part of the formation: it measures one neighbour (the
/// paper's ring), at desired angle `d_ij = 2 pi / 7` and weight 1.
const NEIGHBOURS: [NeighbourSpec; 1] = [NeighbourSpec {
    weight: 1.0,
    spacing: core::f64::consts::TAU / 7.0,
}];

/// What the sensors give at one instant (body frame of the controlled
/// point, metres and m/s).
struct Reading {
    target: Vec2,
    target_velocity: Vec2,
    neighbours: [Vec2; 1],
}

/// One cycle: measurements in, limited `(v, omega)` and wheel speeds out.
fn control_cycle(
    controller: &mut UnicycleController<'_>,
    reading: &Reading,
) -> Result<UnicycleOutput, CoreError> {
    let mut scratch = [Vec2::ZERO; 1];
    controller.command(
        reading.target,
        reading.target_velocity,
        &reading.neighbours,
        &mut scratch,
    )
}

fn main() -> Result<(), CoreError> {
    // The Robotarium scenario's gains (lambda mu c lowered so the GRITSbots
    // keep up, see scenarios/robotarium.toml) and R_i = 0.6 m.
    let gains = Gains::new(0.5, 1.0, -1.0, 1.1)?;
    let mut angles = [ContinuousAngle::start(0.0); 1];
    let law = AgentController::new(gains, 0.6, &NEIGHBOURS, &mut angles)?;
    let mut controller = UnicycleController::new(law, Unicycle::gritsbot());

    // Three cycles: the robot 0.9 m from the target, which lies behind and
    // to its left; the neighbour ahead.
    let readings = [
        Reading {
            target: Vec2::new(-0.5, 0.75),
            target_velocity: Vec2::new(0.01, 0.0),
            neighbours: [Vec2::new(0.4, 0.6)],
        },
        Reading {
            target: Vec2::new(-0.48, 0.74),
            target_velocity: Vec2::new(0.01, 0.0),
            neighbours: [Vec2::new(0.39, 0.58)],
        },
        Reading {
            target: Vec2::new(-0.46, 0.73),
            target_velocity: Vec2::new(0.01, 0.0),
            neighbours: [Vec2::new(0.38, 0.57)],
        },
    ];
    for (k, r) in readings.iter().enumerate() {
        let out = control_cycle(&mut controller, r)?;
        let (right, left) = out.wheels.unwrap_or((f64::NAN, f64::NAN));
        println!(
            "cycle {k}: v = {:.4} m/s, omega = {:.4} rad/s, wheels (right, left) = ({right:.3}, {left:.3}) rad/s, limits {:03b}",
            out.command.v, out.command.omega, out.command.limits.0
        );
    }
    Ok(())
}
