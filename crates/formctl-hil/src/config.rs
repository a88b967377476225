//! Each agent's `Configure` message, from the simulation.

use formctl_sim::Simulation;
use formctl_wire::message::Edge;
use formctl_wire::{AngleErrorMode, Bounded, Config, MAX_NEIGHBOURS, RobotConfig, WheelsConfig};

/// Agent i's (0-based) configuration: gains, `R_i`, its edges' `(a_ij,
/// d_ij)` in the topology's order (the order of its measurements), the
/// law's variants and the robot.
pub fn of_agent(sim: &Simulation, i: usize) -> Result<Config, String> {
    let problem = sim.problem();
    let topology = problem.topology();
    let spacing = problem.formation().spacing();
    let edges: Vec<Edge> = topology
        .edge_range(i)
        .map(|k| Edge {
            weight: topology.edges()[k].weight,
            spacing: spacing[k],
        })
        .collect();
    let edges = Bounded::from_slice(&edges).ok_or_else(|| {
        format!(
            "agent {} measures {} neighbours; the firmware holds at most {MAX_NEIGHBOURS}",
            i + 1,
            edges.len()
        )
    })?;
    let g = problem.gains();
    let law = sim.variants().law;
    let angle_error = match law.angle_error {
        formctl_core::AngleError::Continuous => AngleErrorMode::Continuous,
        formctl_core::AngleError::Wrapped => AngleErrorMode::Wrapped,
        formctl_core::AngleError::Shortest => AngleErrorMode::Shortest,
    };
    let robot = sim.variants().robot.unicycle().map(|u| RobotConfig {
        projection: u.projection(),
        max_linear: u.max_linear(),
        max_angular: u.max_angular(),
        wheels: u.wheels().map(|w| WheelsConfig {
            wheel_radius: w.wheel_radius,
            axle_length: w.axle_length,
            max_wheel_speed: w.max_wheel_speed,
        }),
    });
    Ok(Config {
        agent: u16::try_from(i + 1).map_err(|_| "more than 65535 agents".to_string())?,
        gains: [g.lambda(), g.gamma(), g.mu(), g.c()],
        radius: problem.formation().radii()[i],
        edges,
        angle_error,
        compensate_hold: sim.config().mode.period().filter(|_| law.compensate_hold),
        max_speed: law.max_speed,
        robot,
    })
}
