//! The resolved scenario as TOML.
//!
//! Written by hand rather than through serde so that the layout is fixed
//! (one point per line, sections in file order) and every float goes out in
//! Rust's shortest round-trip form (`{:?}`), which TOML reads back to the
//! same bits. The output depends only on what the scenario holds, so
//! resolving a resolved file reproduces it byte for byte.

use std::fmt::Write as _;

use formctl_core::Vec2;
use formctl_sim::initial::initial_headings;
use formctl_sim::variants::{Barrier, Phases, RobotModel};
use formctl_sim::{FormationSpec, Mode, Region, TargetMotion};

use super::{RandomSpec, Scenario};

/// A finite float as TOML (the scenario holds no others).
fn float(x: f64) -> String {
    format!("{x:?}")
}

/// A TOML basic string.
fn string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for ch in s.chars() {
        match ch {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            '\r' => out.push_str("\\r"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn point(p: Vec2) -> String {
    format!("[{}, {}]", float(p.x), float(p.y))
}

/// `[a, b, ...]` on one line, formatted as it is written.
fn floats(v: &[f64]) -> impl std::fmt::Display + '_ {
    struct Floats<'a>(&'a [f64]);
    impl std::fmt::Display for Floats<'_> {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("[")?;
            for (k, x) in self.0.iter().enumerate() {
                if k > 0 {
                    f.write_str(", ")?;
                }
                write!(f, "{x:?}")?;
            }
            f.write_str("]")
        }
    }
    Floats(v)
}

/// A multi-line array, one entry per line, written as it goes (a million
/// points are never one string).
fn lines(o: &mut Out<'_>, key: &str, items: impl IntoIterator<Item = String>) {
    let _ = writeln!(o, "{key} = [");
    for item in items {
        let _ = writeln!(o, "    {item},");
    }
    o.push_str("]\n");
}

/// Where the resolved file goes: a byte sink written as the text is made
/// (a buffered file, or a `Vec` for [`resolved_toml`]), so a scenario of
/// 10^6 agents is never held as one string. Its `push_str`/`push` mirror
/// `String`'s; the first I/O error is kept and returned at the end.
struct Out<'a> {
    w: &'a mut dyn std::io::Write,
    error: Option<std::io::Error>,
}

impl Out<'_> {
    fn push_str(&mut self, s: &str) {
        if self.error.is_none()
            && let Err(e) = self.w.write_all(s.as_bytes())
        {
            self.error = Some(e);
        }
    }

    fn push(&mut self, c: char) {
        self.push_str(c.encode_utf8(&mut [0; 4]));
    }
}

impl std::fmt::Write for Out<'_> {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        self.push_str(s);
        Ok(())
    }
}

fn random(r: &RandomSpec) -> String {
    let region = match r.region {
        Region::Square { half_width } => {
            format!("region = \"square\", half_width = {}", float(half_width))
        }
        Region::Disk { radius } => format!("region = \"disk\", radius = {}", float(radius)),
    };
    format!("{{ {region}, seed = {}, stream = {} }}", r.seed, r.stream)
}

pub(super) fn resolved_toml(s: &Scenario) -> String {
    let mut bytes = Vec::new();
    // Writing to a Vec cannot fail, and every piece written is a &str.
    let _ = write_resolved_toml(s, &mut bytes);
    String::from_utf8(bytes).unwrap_or_default()
}

/// [`resolved_toml`] written to `w` as it is made: the sections in file
/// order, each with every key it holds.
pub(super) fn write_resolved_toml(s: &Scenario, w: &mut dyn std::io::Write) -> std::io::Result<()> {
    let mut o = Out { w, error: None };
    for section in [
        write_header,
        write_controller,
        write_formation,
        write_topology,
        write_target,
        write_initial,
        write_simulation,
        write_stresses,
        write_robot,
        write_safety,
        write_ros2,
        write_output,
    ] {
        section(&mut o, s);
    }
    match o.error {
        Some(e) => Err(e),
        None => o.w.flush(),
    }
}

/// The comment on what the file is, and `name`.
fn write_header(o: &mut Out<'_>, s: &Scenario) {
    let _ = writeln!(
        o,
        "# Scenario {} resolved by formctl: formation presets as points, the graph",
        string(s.name())
    );
    o.push_str("# as explicit measures, initial positions and every default written out.\n");
    if let Some(g) = s.generated_from() {
        let _ = writeln!(o, "# Initial positions drawn from {}.", random(&g));
    }
    o.push('\n');
    let _ = writeln!(o, "name = {}", string(s.name()));
}

/// `[controller]`: the gains and the law's variant.
fn write_controller(o: &mut Out<'_>, s: &Scenario) {
    let g = s.gains();
    let _ = write!(
        o,
        "\n[controller]\nlambda = {}\ngamma = {}\nmu = {}\nc = {}\n",
        float(g.lambda()),
        float(g.gamma()),
        float(g.mu()),
        float(g.c())
    );
    let law = &s.variants().law;
    let _ = writeln!(o, "angle_error = {}", string(law.angle_error.name()));
    let _ = writeln!(o, "compensate_hold = {}", law.compensate_hold);
    if let Some(v) = law.max_speed {
        let _ = writeln!(o, "max_speed = {}", float(v));
    }
}

/// `[formation]` as its spec holds it (presets as points).
fn write_formation(o: &mut Out<'_>, s: &Scenario) {
    o.push_str("\n[formation]\n");
    match s.formation_spec() {
        FormationSpec::Points(points) => lines(o, "points", points.iter().map(|&p| point(p))),
        FormationSpec::Polar { radii, angles } => {
            let _ = writeln!(o, "radii = {}", floats(radii));
            let _ = writeln!(o, "angles = {}", floats(angles));
        }
        FormationSpec::Spacings { radii, spacing } => {
            let _ = writeln!(o, "radii = {}", floats(radii));
            lines(
                o,
                "spacing",
                spacing
                    .iter()
                    .map(|&(i, j, d)| format!("[{}, {}, {}]", i + 1, j + 1, float(d))),
            );
        }
    }
}

/// `[topology]` as explicit measures.
fn write_topology(o: &mut Out<'_>, s: &Scenario) {
    o.push_str(
        "\n[topology]\n# [i, j, a_ij]: agent i measures agent j with weight a_ij (agents 1..N).\n",
    );
    lines(
        o,
        "measures",
        s.topology()
            .edges()
            .iter()
            .map(|e| format!("[{}, {}, {}]", e.i + 1, e.j + 1, float(e.weight))),
    );
}

/// `[target]`: the motion and its keys.
fn write_target(o: &mut Out<'_>, s: &Scenario) {
    o.push_str("\n[target]\n");
    match s.target().motion() {
        TargetMotion::Static { start } => {
            let _ = write!(o, "motion = \"static\"\nstart = {}\n", point(*start));
        }
        TargetMotion::Linear { start, velocity } => {
            let _ = write!(
                o,
                "motion = \"linear\"\nstart = {}\nvelocity = {}\n",
                point(*start),
                point(*velocity)
            );
        }
        TargetMotion::Sine {
            start,
            speed,
            amplitude,
            omega,
        } => {
            let _ = write!(
                o,
                "motion = \"sine\"\nstart = {}\nspeed = {}\namplitude = {}\nomega = {}\n",
                point(*start),
                float(*speed),
                float(*amplitude),
                float(*omega)
            );
        }
        TargetMotion::Circle {
            center,
            radius,
            omega,
            phase,
        } => {
            let _ = write!(
                o,
                "motion = \"circle\"\ncenter = {}\nradius = {}\nomega = {}\nphase = {}\n",
                point(*center),
                float(*radius),
                float(*omega),
                float(*phase)
            );
        }
        TargetMotion::Waypoints { points, speed } => {
            o.push_str("motion = \"waypoints\"\n");
            lines(o, "points", points.iter().map(|&p| point(p)));
            let _ = writeln!(o, "speed = {}", float(*speed));
        }
    }
}

/// `[initial]`: the positions (and the unicycles' headings) as numbers.
fn write_initial(o: &mut Out<'_>, s: &Scenario) {
    o.push_str("\n[initial]\n");
    lines(
        o,
        "positions",
        s.initial_positions().iter().map(|&p| point(p)),
    );
    if let Some(seed) = s.seed() {
        let _ = writeln!(o, "seed = {seed}");
    }
    if let Some(g) = s.generated_from() {
        let _ = writeln!(o, "generated_from = {}", random(&g));
    }
    if let RobotModel::Unicycle { headings, .. } = &s.variants().robot {
        let resolved = initial_headings(headings, s.initial_positions(), s.target().position(0.0));
        // Written as the resolved numbers whatever their origin (facing the
        // target, drawn, given), as the positions are.
        let _ = writeln!(o, "headings = {}", floats(&resolved));
    }
}

/// `[simulation]`, with the sampling's keys.
fn write_simulation(o: &mut Out<'_>, s: &Scenario) {
    let sim = s.simulation();
    o.push_str("\n[simulation]\n");
    let _ = writeln!(o, "mode = {}", string(sim.mode.name()));
    let _ = writeln!(o, "duration = {}", float(sim.duration));
    if let Some(h) = s.period() {
        let note = if matches!(sim.mode, Mode::Continuous { .. }) {
            "  # used when the mode is switched to sampled"
        } else {
            ""
        };
        let _ = writeln!(o, "period = {}{note}", float(h));
    }
    let _ = writeln!(o, "output_interval = {}", float(sim.output_interval));
    let _ = writeln!(o, "rtol = {}", float(s.rtol()));
    let _ = writeln!(o, "atol = {}", float(s.atol()));
    let _ = writeln!(o, "tolerance = {}", float(sim.tolerance));
    let _ = writeln!(o, "runaway_factor = {}", float(sim.runaway_factor));
    let _ = writeln!(o, "method = {}", string(sim.method.name()));
    let _ = writeln!(o, "max_steps = {}", sim.max_steps);
    let _ = writeln!(o, "engine = {}", string(sim.engine.name()));
    let v = s.variants();
    let sampling = &v.sampling;
    let _ = writeln!(o, "delay = {}", float(sampling.delay));
    match &sampling.phases {
        Phases::Aligned => o.push_str("phases = \"aligned\"\n"),
        Phases::Random => o.push_str("phases = \"random\"\n"),
        Phases::Given(p) => {
            let _ = writeln!(o, "phases = {}", floats(p));
        }
    }
    let _ = writeln!(o, "jitter = {}", float(sampling.jitter));
    if sampling.phases == Phases::Random || sampling.jitter > 0.0 || sampling.seed != 0 {
        let _ = writeln!(o, "sampling_seed = {}", sampling.seed);
    }
    if let (RobotModel::Unicycle { stepping, .. }, Mode::Sampled { .. }) = (&v.robot, sim.mode) {
        let _ = writeln!(o, "stepping = {}", string(stepping.name()));
    }
}

/// `[noise]` and every `[[events]]`.
fn write_stresses(o: &mut Out<'_>, s: &Scenario) {
    let v = s.variants();
    if let Some(n) = &v.noise {
        let _ = write!(
            o,
            "\n[noise]\nbearing = {}\nrange = {}\ntarget_velocity = {}\nseed = {}\ninterval = {}\n",
            float(n.bearing),
            float(n.range),
            float(n.target_velocity),
            n.seed,
            float(n.interval)
        );
    }
    for ev in &v.events {
        let _ = write!(
            o,
            "\n[[events]]\nt = {}\nagent = {}\nkind = {}\n",
            float(ev.t),
            ev.agent + 1,
            string(ev.kind.name())
        );
    }
}

/// `[robot]` for unicycles: a profile's testbed values, or the keys given.
fn write_robot(o: &mut Out<'_>, s: &Scenario) {
    let v = s.variants();
    if let RobotModel::Unicycle {
        robot,
        testbed: Some(t),
        ..
    } = &v.robot
    {
        // The testbed's values (the robot's own limits are these, less the
        // margin): reading them back rebuilds the same robot.
        let tb = &t.testbed;
        o.push_str("\n[robot]\nmodel = \"unicycle\"\n");
        let _ = writeln!(o, "profile = {}", string(tb.profile.name()));
        let _ = writeln!(o, "projection = {}", float(robot.projection()));
        let _ = writeln!(o, "max_linear = {}", float(tb.max_linear));
        let _ = writeln!(o, "max_angular = {}", float(tb.max_angular));
        let _ = writeln!(o, "wheel_radius = {}", float(tb.wheel_radius));
        let _ = writeln!(o, "axle_length = {}", float(tb.axle_length));
        let _ = writeln!(o, "max_wheel_speed = {}", float(tb.max_wheel_speed));
        let _ = writeln!(o, "limit_margin = {}", float(t.margin));
    } else if let RobotModel::Unicycle { robot, .. } = &v.robot {
        o.push_str("\n[robot]\nmodel = \"unicycle\"\n");
        let _ = writeln!(o, "projection = {}", float(robot.projection()));
        if robot.max_linear().is_finite() {
            let _ = writeln!(o, "max_linear = {}", float(robot.max_linear()));
        }
        if robot.max_angular().is_finite() {
            let _ = writeln!(o, "max_angular = {}", float(robot.max_angular()));
        }
        if let Some(w) = robot.wheels() {
            let _ = writeln!(o, "wheel_radius = {}", float(w.wheel_radius));
            let _ = writeln!(o, "axle_length = {}", float(w.axle_length));
            if let Some(m) = w.max_wheel_speed {
                let _ = writeln!(o, "max_wheel_speed = {}", float(m));
            }
        }
    }
}

/// `[safety]` with a barrier.
fn write_safety(o: &mut Out<'_>, s: &Scenario) {
    let v = s.variants();
    if let Some(safety) = &v.safety {
        o.push_str("\n[safety]\n");
        let _ = writeln!(o, "barrier = {}", string(safety.barrier.name()));
        let _ = writeln!(o, "safety_radius = {}", float(safety.safety_radius));
        let _ = writeln!(o, "barrier_gain = {}", float(safety.gain));
        if safety.magnitude_limit.is_finite() {
            let _ = writeln!(o, "magnitude_limit = {}", float(safety.magnitude_limit));
        }
        if let Some(a) = &safety.arena {
            let _ = writeln!(
                o,
                "arena = {}",
                floats(&[a.x_min, a.x_max, a.y_min, a.y_max])
            );
        }
        if let Barrier::Local { sensing_radius } = safety.barrier {
            let _ = writeln!(o, "sensing_radius = {}", float(sensing_radius));
        }
        let _ = writeln!(o, "max_iterations = {}", safety.max_iterations);
    }
}

/// `[output]`.
fn write_output(o: &mut Out<'_>, s: &Scenario) {
    let out = s.output();
    o.push_str("\n[output]\n");
    let _ = writeln!(o, "fps = {}", out.fps);
    let _ = writeln!(o, "animation_seconds = {}", float(out.seconds));
    let _ = writeln!(o, "animation_size = {}", out.size);
}

/// `[ros2]`, only when it differs from the defaults (so files without the
/// table resolve as before), every key written then.
fn write_ros2(o: &mut Out<'_>, s: &Scenario) {
    let r = s.ros2();
    if *r == super::Ros2Settings::defaults(s.agents()) {
        return;
    }
    o.push_str("\n[ros2]\n");
    let names: Vec<String> = r.robots.iter().map(|n| string(n)).collect();
    let _ = writeln!(o, "robots = [{}]", names.join(", "));
    let _ = writeln!(o, "pose_topic = {}", string(&r.pose_topic));
    let _ = writeln!(o, "pose_type = {}", string(r.pose_type.name()));
    let _ = writeln!(o, "cmd_topic = {}", string(&r.cmd_topic));
    let _ = writeln!(o, "stamped = {}", r.stamped);
    let _ = writeln!(o, "target = {}", string(r.target.name()));
    let _ = writeln!(o, "target_topic = {}", string(&r.target_topic));
    if let Some(d) = r.domain_id {
        let _ = writeln!(o, "domain_id = {d}");
    }
    if r.stale_after.is_finite() {
        let _ = writeln!(o, "stale_after = {}", float(r.stale_after));
    } else {
        o.push_str("stale_after = inf\n");
    }
}
