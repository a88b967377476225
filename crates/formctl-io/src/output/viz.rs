//! The run as `formctl-viz` takes it, shared by the figures, the
//! animation and the viewer.

use crate::scenario::Scenario;
use formctl_sim::Recording;

/// The run as `formctl-viz` takes it: the desired shape as offsets from
/// the target, unicycles' headings (from `headings`, `theta` of every
/// record and robot, when the recording has no robot part: a run directory
/// read back) and the barrier's safety distance.
pub fn run_data<'a>(
    scenario: &Scenario,
    rec: &'a Recording,
    headings: Option<&'a [f64]>,
    formation: &'a [formctl_core::Vec2],
    title: &'a str,
) -> formctl_viz::RunData<'a> {
    let robots = scenario.variants().robot.unicycle().and_then(|robot| {
        let headings = rec
            .robot
            .as_ref()
            .map(|rb| rb.theta.as_slice())
            .or(headings)?;
        Some(formctl_viz::Robots {
            headings,
            projection: robot.projection(),
        })
    });
    formctl_viz::RunData {
        title,
        t: &rec.t,
        target: &rec.target,
        positions: &rec.positions,
        agents: rec.agents,
        formation,
        robots,
        safety: safety_radius(scenario),
    }
}

/// The barrier certificate's safety distance as the figures, the animation
/// and the viewer draw it: [`formctl_sim::variants::Variants::barrier_radius`]
/// (`D_s`, plus the projection for unicycles); `None` without a barrier.
pub fn safety_radius(scenario: &Scenario) -> Option<formctl_viz::SafetyRadius> {
    let v = scenario.variants();
    let safety = v.safety.as_ref()?;
    Some(formctl_viz::SafetyRadius {
        distance: v.barrier_radius()?,
        safety_radius: safety.safety_radius,
        projection: v.robot.unicycle().map(|r| r.projection()),
    })
}
