//! The figures: trajectories, errors, topology and the wheel speeds, as
//! PNG and SVG.

use super::{OutputError, min_pair, safety_radius};
use crate::scenario::Scenario;
use formctl_sim::Recording;
use formctl_viz::plot::{self, ErrorFigure, ImageFormat, TopologyFigure, TrajectoryFigure};
use std::path::{Path, PathBuf};

/// The figures draw at most this many agents (every k-th beyond, as the
/// animation does: [`formctl_viz::animation::MAX_ANIMATED_AGENTS`]), and
/// the graph figure is drawn only up to this many agents (a graph of more
/// nodes is not readable).
pub const MAX_FIGURE_AGENTS: usize = formctl_viz::animation::MAX_ANIMATED_AGENTS;

/// Draws the three figures (`trajectories`, `errors`, `topology`) as PNG
/// and SVG into `dir`; returns the paths written. Above
/// [`MAX_FIGURE_AGENTS`] agents every k-th agent is drawn (the titles say
/// so) and `topology` is not drawn.
pub fn write_figures(
    dir: &Path,
    scenario: &Scenario,
    rec: &Recording,
    title: &str,
) -> Result<Vec<PathBuf>, OutputError> {
    let n = rec.agents;
    // A swarm is drawn by every k-th agent (and the edges those agents
    // measure), as the animation and the viewer draw it; the titles say so.
    let stride = n.div_ceil(MAX_FIGURE_AGENTS).max(1);
    let shown: Vec<usize> = (0..n).step_by(stride).collect();
    let note;
    let title = if stride > 1 {
        note = format!("{title}; every {stride}th of {n} agents drawn");
        note.as_str()
    } else {
        title
    };
    let mut figures = vec![
        trajectory_figure(scenario, rec, &shown, stride, title)?,
        error_figure(scenario, rec, &shown, stride, title)?,
    ];
    if n <= MAX_FIGURE_AGENTS {
        figures.push(topology_figure(scenario)?);
    }
    if let Some(rb) = rec.robot.as_ref() {
        let panels = wheel_panels(rec, rb);
        let (ww, wh) = plot::WHEEL_SPEED_SIZE;
        figures.push(plot::render_wheel_speeds(
            &plot::WheelSpeedFigure {
                title,
                t: &rec.t,
                panels: &panels,
            },
            ww,
            wh,
        )?);
    }
    // Each figure is drawn once; the PNG is its SVG rasterised.
    let mut written = Vec::new();
    for format in [ImageFormat::Png, ImageFormat::Svg] {
        for fig in &figures {
            let p = dir.join(format!("{}.{}", fig.name, format.extension()));
            fig.write(&p, format)?;
            written.push(p);
        }
    }
    Ok(written)
}

/// The path of agent `i` (0-based) over the records.
fn path_of(rec: &Recording, i: usize) -> Vec<(f64, f64)> {
    (0..rec.len())
        .map(|r| {
            let p = rec.position(r, i);
            (p.x, p.y)
        })
        .collect()
}

/// `trajectories`: the `shown` agents' paths, the target's, and the desired
/// shape (every `stride`-th point) around the target's final position; for
/// unicycles, their axles and headings too.
fn trajectory_figure(
    scenario: &Scenario,
    rec: &Recording,
    shown: &[usize],
    stride: usize,
    title: &str,
) -> Result<plot::Figure, OutputError> {
    let agents: Vec<Vec<(f64, f64)>> = shown.iter().map(|&i| path_of(rec, i)).collect();
    let target: Vec<(f64, f64)> = rec.target.iter().map(|p| (p.x, p.y)).collect();
    let desired = desired_final(scenario, rec, stride);
    let traj = TrajectoryFigure {
        title,
        agents: &agents,
        target: &target,
        desired_final: &desired,
        safety: safety_radius(scenario),
    };
    let (tw, th) = plot::TRAJECTORY_SIZE;
    let Some(rb) = rec.robot.as_ref() else {
        return Ok(plot::render_trajectories(&traj, tw, th)?);
    };
    let n = rec.agents;
    let axles: Vec<Vec<(f64, f64)>> = shown
        .iter()
        .map(|&i| {
            (0..rec.len())
                .map(|r| {
                    let a = rb.axle[r * n + i];
                    (a.x, a.y)
                })
                .collect()
        })
        .collect();
    // Headings at 16 regular instants (and the last).
    let every = (rec.len() / 16).max(1);
    let headings: Vec<Vec<(f64, f64, f64)>> = shown
        .iter()
        .map(|&i| {
            (0..rec.len())
                .filter(|r| r % every == 0 || r + 1 == rec.len())
                .map(|r| {
                    let k = r * n + i;
                    (rb.axle[k].x, rb.axle[k].y, rb.theta[k])
                })
                .collect()
        })
        .collect();
    Ok(plot::render_robot_trajectories(
        &traj,
        &plot::RobotOverlay {
            axles: &axles,
            headings: &headings,
        },
        tw,
        th,
    )?)
}

/// The desired shape's every `stride`-th point around the target's final
/// position. The pattern turns: it is rotated as the agents settled (agent
/// 1's angle `atan2(p_1 - p_0) - atan2(c_1)`), so the reader compares shapes.
fn desired_final(scenario: &Scenario, rec: &Recording, stride: usize) -> Vec<(f64, f64)> {
    let last_target = rec.target.last().copied().unwrap_or_default();
    let points = scenario.problem().formation().points();
    let turn = match (points.first(), rec.len().checked_sub(1)) {
        (Some(first), Some(r)) => {
            let p = rec.position(r, 0) - last_target;
            p.y.atan2(p.x) - first.y.atan2(first.x)
        }
        _ => 0.0,
    };
    let (s, c) = turn.sin_cos();
    points
        .iter()
        .step_by(stride)
        .map(|q| {
            (
                last_target.x + c * q.x - s * q.y,
                last_target.y + s * q.x + c * q.y,
            )
        })
        .collect()
}

/// `errors`: the `shown` agents' radial errors `|p_i - p_0| - R_i`, the
/// spacing errors `alphahat_ij - d_ij` of the edges they measure (at most
/// `4 MAX_FIGURE_AGENTS`), and every pair's distance up to 64 agents (the
/// closest pair's beyond).
fn error_figure(
    scenario: &Scenario,
    rec: &Recording,
    shown: &[usize],
    stride: usize,
    title: &str,
) -> Result<plot::Figure, OutputError> {
    let n = rec.agents;
    let problem = scenario.problem();
    let radial: Vec<(String, Vec<f64>)> = shown
        .iter()
        .map(|&i| {
            let r_i = problem.formation().radii()[i];
            (
                format!("agent {}", i + 1),
                (0..rec.len())
                    .map(|r| (rec.position(r, i) - rec.target[r]).norm() - r_i)
                    .collect(),
            )
        })
        .collect();
    let spacing: Vec<(String, Vec<f64>)> = problem
        .topology()
        .edges()
        .iter()
        .enumerate()
        .filter(|(_, e)| e.i % stride == 0)
        .take(4 * MAX_FIGURE_AGENTS)
        .map(|(k, e)| {
            let d = problem.formation().spacing()[k];
            (
                format!("{}→{}", e.i + 1, e.j + 1),
                (0..rec.len()).map(|r| rec.alphahat(r, k) - d).collect(),
            )
        })
        .collect();
    let mut pairs: Vec<(String, Vec<f64>)> = Vec::new();
    let mut min_pair_series: Vec<f64> = Vec::new();
    if n <= 64 {
        for i in 0..n {
            for j in (i + 1)..n {
                pairs.push((
                    format!("{}–{}", i + 1, j + 1),
                    (0..rec.len())
                        .map(|r| (rec.position(r, i) - rec.position(r, j)).norm())
                        .collect(),
                ));
            }
        }
    } else {
        min_pair_series = (0..rec.len())
            .map(|r| min_pair(rec, r).unwrap_or(f64::NAN))
            .collect();
    }
    let (ew, eh) = plot::ERROR_SIZE;
    Ok(plot::render_errors(
        &ErrorFigure {
            title,
            t: &rec.t,
            radial: &radial,
            spacing: &spacing,
            pairs: &pairs,
            min_pair: &min_pair_series,
        },
        ew,
        eh,
    )?)
}

/// `topology`: who measures whom, the agents at the formation's points.
fn topology_figure(scenario: &Scenario) -> Result<plot::Figure, OutputError> {
    let problem = scenario.problem();
    let edges: Vec<(usize, usize, f64)> = problem
        .topology()
        .edges()
        .iter()
        .map(|e| (e.i, e.j, e.weight))
        .collect();
    let layout: Vec<(f64, f64)> = problem
        .formation()
        .points()
        .iter()
        .map(|q| (q.x, q.y))
        .collect();
    let (gw, gh) = plot::TOPOLOGY_SIZE;
    Ok(plot::render_topology(
        &TopologyFigure {
            title: &format!("{} — who measures whom", scenario.name()),
            positions: &layout,
            target: (0.0, 0.0),
            edges: &edges,
        },
        gw,
        gh,
    )?)
}

/// The panels of `wheel_speeds.{png,svg}`: with wheels, the right and
/// the left wheel speeds of every robot (rad/s) against `+-max_wheel_speed`;
/// without, `v` against `+-max_linear` and `omega` against `+-max_angular`.
fn wheel_panels(
    rec: &Recording,
    rb: &formctl_sim::engine::RobotRecording,
) -> Vec<plot::WheelPanel> {
    let n = rec.agents;
    let series = |f: &dyn Fn(usize) -> f64| -> Vec<(String, Vec<f64>)> {
        (0..n)
            .map(|i| {
                (
                    format!("robot {}", i + 1),
                    (0..rec.len()).map(|r| f(r * n + i)).collect(),
                )
            })
            .collect()
    };
    let pm = |v: f64| vec![v, -v];
    match rb.model.wheels() {
        Some(w) => {
            let lim = pm(w.max_wheel_speed.unwrap_or(f64::INFINITY));
            let wheel = |k: usize, right: bool| {
                rb.wheel_speeds(k)
                    .map(|(a, b)| if right { a } else { b })
                    .unwrap_or(f64::NAN)
            };
            vec![
                plot::WheelPanel {
                    caption: "right wheel speed (rad/s)".into(),
                    series: series(&|k| wheel(k, true)),
                    limits: lim.clone(),
                },
                plot::WheelPanel {
                    caption: "left wheel speed (rad/s)".into(),
                    series: series(&|k| wheel(k, false)),
                    limits: lim,
                },
            ]
        }
        None => vec![
            plot::WheelPanel {
                caption: "linear speed v".into(),
                series: series(&|k| rb.v[k]),
                limits: pm(rb.model.max_linear()),
            },
            plot::WheelPanel {
                caption: "angular speed ω (rad/s)".into(),
                series: series(&|k| rb.omega[k]),
                limits: pm(rb.model.max_angular()),
            },
        ],
    }
}
