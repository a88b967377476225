//! `run.mcap`: a finished run as a ROS 2 recording, log time = simulation
//! time (ns from t = 0). At every record:
//!
//! * `/<ns>/pose` (geometry_msgs/PoseStamped, frame `world`), one per robot
//!   still present: a unicycle's axle with its heading as a yaw quaternion,
//!   a single integrator's position (identity orientation);
//! * `/formation/target` (PoseStamped): the target;
//! * `/tf` (tf2_msgs/TFMessage): `world` to each robot (child frame `<ns>`);
//! * `/formation/markers` (visualization_msgs/MarkerArray): the target, the
//!   desired formation around it, the graph's edges, and with `[safety]`
//!   each point's safety circle;
//! * `/formation/errors` ([`errors_message`]).

use crate::msg::{
    ColorRGBA, Float64MultiArray, Header, Marker, MarkerArray, MultiArrayDimension,
    MultiArrayLayout, Point, Pose, PoseStamped, TFMessage, Time, Transform, TransformStamped,
    Vector3, nanos,
};
use crate::record::{Channel, RecordError, Recorder};
use formctl_core::Vec2;
use formctl_io::output::{ErrorSeries, safety_radius};
use formctl_io::scenario::Scenario;
use formctl_sim::Recording;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

/// The frame every pose is expressed in.
pub const WORLD: &str = "world";

/// The labels of the errors message: `errors.csv`'s column names,
/// `radial_error_<i>` for each agent then `spacing_error_<i>_<j>` for each
/// edge, 1-based.
pub fn error_labels(scenario: &Scenario) -> Vec<String> {
    let problem = scenario.problem();
    let radial = (1..=problem.agents()).map(|i| format!("radial_error_{i}"));
    let spacing = problem
        .topology()
        .edges()
        .iter()
        .map(|e| format!("spacing_error_{}_{}", e.i + 1, e.j + 1));
    radial.chain(spacing).collect()
}

/// The formation's errors as std_msgs/Float64MultiArray: a standard type
/// every viewer plots (Foxglove and PlotJuggler by index). One dimension
/// of size N + E whose label is `labels` joined by commas: the radial
/// errors `rho_i - R_i` (length) of the N agents, then the spacing errors
/// (rad) of the E edges as the law forms them, in `errors.csv`'s order;
/// NaN where `errors.csv` leaves a cell empty.
pub fn errors_message(labels: &[String], radial: &[f64], spacing: &[f64]) -> Float64MultiArray {
    let n = (radial.len() + spacing.len()) as u32;
    Float64MultiArray {
        layout: MultiArrayLayout {
            dim: vec![MultiArrayDimension {
                label: labels.join(","),
                size: n,
                stride: n,
            }],
            data_offset: 0,
        },
        data: radial.iter().chain(spacing).copied().collect(),
    }
}

/// The robots' namespaces: `[ros2] robots`, by default `robot1`..`robotN`.
pub fn namespaces(scenario: &Scenario) -> Vec<String> {
    scenario.ros2().robots.clone()
}

/// A header in frame `world` at `stamp`.
pub fn world_header(stamp: Time) -> Header {
    Header {
        stamp,
        frame_id: WORLD.into(),
    }
}

fn color(r: f32, g: f32, b: f32, a: f32) -> ColorRGBA {
    ColorRGBA { r, g, b, a }
}

fn point(p: Vec2) -> Point {
    Point {
        x: p.x,
        y: p.y,
        z: 0.0,
    }
}

fn marker(stamp: Time, ns: &str, id: i32, kind: i32, scale: f64, c: ColorRGBA) -> Marker {
    Marker {
        header: world_header(stamp),
        ns: ns.into(),
        id,
        r#type: kind,
        action: Marker::ADD,
        pose: Pose::planar(0.0, 0.0, 0.0),
        scale: Vector3 {
            x: scale,
            y: scale,
            z: scale,
        },
        color: c,
        ..Marker::default()
    }
}

/// What the markers of one state need beyond the state.
pub struct MarkerScene {
    /// The desired positions relative to the target, `R_i (cos d_i, sin d_i)`.
    pub desired: Vec<Vec2>,
    /// The graph's edges `(j, i)`: agent i measures agent j (0-based).
    pub edges: Vec<(usize, usize)>,
    /// The barrier's distance between two points (`None` without one).
    pub safety_distance: Option<f64>,
    /// Marker sizes (length): a tenth of the formation's largest radius.
    pub size: f64,
}

impl MarkerScene {
    /// The scene of a scenario.
    pub fn of(scenario: &Scenario) -> Self {
        let problem = scenario.problem();
        MarkerScene {
            desired: problem.formation().points(),
            edges: problem
                .topology()
                .edges()
                .iter()
                .map(|e| (e.j, e.i))
                .collect(),
            safety_distance: safety_radius(scenario).map(|s| s.distance),
            size: 0.1 * problem.formation().r_max(),
        }
    }

    /// The markers of the state with the target at `p0` and the agents
    /// (controlled points) at `points` (`None`: not present). The desired
    /// formation is drawn around the target turned so that agent 1's
    /// desired point lies on agent 1's ray (the pattern itself turns).
    pub fn markers(&self, stamp: Time, p0: Vec2, points: &[Option<Vec2>]) -> MarkerArray {
        let mut out = vec![{
            let mut m = marker(
                stamp,
                "target",
                0,
                Marker::SPHERE,
                self.size,
                color(0.9, 0.1, 0.1, 1.0),
            );
            m.pose = Pose::planar(p0.x, p0.y, 0.0);
            m
        }];
        let turn = match (self.desired.first(), points.first().copied().flatten()) {
            (Some(q), Some(p)) => libm::atan2((p - p0).y, (p - p0).x) - libm::atan2(q.y, q.x),
            _ => 0.0,
        };
        let (s, c) = libm::sincos(turn);
        let mut desired = marker(
            stamp,
            "desired",
            0,
            Marker::SPHERE_LIST,
            self.size,
            color(0.5, 0.5, 0.5, 0.6),
        );
        desired.points = self
            .desired
            .iter()
            .map(|q| point(p0 + Vec2::new(c * q.x - s * q.y, s * q.x + c * q.y)))
            .collect();
        out.push(desired);
        let mut edges = marker(
            stamp,
            "edges",
            0,
            Marker::LINE_LIST,
            0.2 * self.size,
            color(0.2, 0.4, 0.9, 0.8),
        );
        for &(j, i) in &self.edges {
            if let (Some(Some(a)), Some(Some(b))) = (points.get(j), points.get(i)) {
                edges.points.push(point(*a));
                edges.points.push(point(*b));
            }
        }
        out.push(edges);
        if let Some(d) = self.safety_distance {
            for (i, p) in points.iter().enumerate() {
                let Some(p) = p else { continue };
                let mut m = marker(
                    stamp,
                    "safety",
                    i as i32,
                    Marker::CYLINDER,
                    d,
                    color(1.0, 0.6, 0.0, 0.3),
                );
                m.pose = Pose::planar(p.x, p.y, 0.0);
                m.scale.z = 0.01 * d;
                out.push(m);
            }
        }
        MarkerArray { markers: out }
    }
}

/// A robot's pose: a unicycle's axle and heading, else the agent's
/// position with heading 0.
fn robot_pose(rec: &Recording, r: usize, i: usize) -> Pose {
    match &rec.robot {
        Some(rb) => {
            let k = r * rec.agents + i;
            Pose::planar(rb.axle[k].x, rb.axle[k].y, rb.theta[k])
        }
        None => {
            let p = rec.position(r, i);
            Pose::planar(p.x, p.y, 0.0)
        }
    }
}

/// The channels of a run's recording.
struct RunChannels {
    poses: Vec<Channel>,
    target: Channel,
    tf: Channel,
    markers: Channel,
    errors: Channel,
}

impl RunChannels {
    fn new<W: std::io::Write + std::io::Seek>(
        out: &mut Recorder<W>,
        namespaces: &[String],
    ) -> Result<Self, RecordError> {
        let poses = namespaces
            .iter()
            .map(|ns| out.channel::<PoseStamped>(&format!("/{ns}/pose")))
            .collect::<Result<_, _>>()?;
        Ok(RunChannels {
            poses,
            target: out.channel::<PoseStamped>("/formation/target")?,
            tf: out.channel::<TFMessage>("/tf")?,
            markers: out.channel::<MarkerArray>("/formation/markers")?,
            errors: out.channel::<Float64MultiArray>("/formation/errors")?,
        })
    }
}

/// Writes `run.mcap` of `rec` (a run of `scenario`) to `path`; returns the
/// number of messages.
pub fn write_run_mcap(
    path: &Path,
    scenario: &Scenario,
    rec: &Recording,
) -> Result<u64, RecordError> {
    let file = File::create(path).map_err(mcap::McapError::from)?;
    let mut out = Recorder::new(BufWriter::new(file))?;
    let namespaces = namespaces(scenario);
    let ch = RunChannels::new(&mut out, &namespaces)?;
    let scene = MarkerScene::of(scenario);
    let labels = error_labels(scenario);
    let errors = ErrorSeries::of(rec, scenario);
    let (n, e) = (rec.agents, errors.spacing.len() / rec.len().max(1));
    for r in 0..rec.len() {
        let log = nanos(rec.t[r]);
        let stamp = Time::from_nanos(log);
        let mut tf = TFMessage::default();
        let mut points = Vec::with_capacity(n);
        for (i, ns) in namespaces.iter().enumerate() {
            if !rec.is_active(r, i) {
                points.push(None);
                continue;
            }
            points.push(Some(rec.position(r, i)));
            let pose = robot_pose(rec, r, i);
            let msg = PoseStamped {
                header: world_header(stamp),
                pose,
            };
            out.write(ch.poses[i], log, &msg)?;
            let p = pose.position;
            tf.transforms.push(TransformStamped {
                header: world_header(stamp),
                child_frame_id: ns.clone(),
                transform: Transform {
                    translation: Vector3 {
                        x: p.x,
                        y: p.y,
                        z: p.z,
                    },
                    rotation: pose.orientation,
                },
            });
        }
        let p0 = rec.target[r];
        let target = PoseStamped {
            header: world_header(stamp),
            pose: Pose::planar(p0.x, p0.y, 0.0),
        };
        out.write(ch.target, log, &target)?;
        out.write(ch.tf, log, &tf)?;
        out.write(ch.markers, log, &scene.markers(stamp, p0, &points))?;
        let radial = &errors.radial[r * n..(r + 1) * n];
        let spacing = &errors.spacing[r * e..(r + 1) * e];
        out.write(ch.errors, log, &errors_message(&labels, radial, spacing))?;
    }
    let messages = out.messages;
    let mut sink = out.finish()?;
    std::io::Write::flush(&mut sink).map_err(mcap::McapError::from)?;
    Ok(messages)
}
