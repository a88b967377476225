//! The report of `check` for a terminal: one line per finding, each made
//! by one step below.

use super::{CheckReport, SafetyCheck};
use formctl_sim::TheoremBounds;
use formctl_sim::analysis::SampledEquilibrium;
use formctl_sim::testbed::TestbedFit;
use formctl_sim::variants::Barrier;

/// A number rounded for reading: six significant digits, trailing zeros
/// dropped.
pub fn short(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return format!("{v}");
    }
    let digits = (5 - libm::floor(libm::log10(v.abs())) as i32).clamp(0, 15) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The robot line: the model, and for a profile its testbed and margin.
pub(super) fn describe_model(model: &formctl_sim::variants::RobotModel) -> Option<String> {
    let formctl_sim::variants::RobotModel::Unicycle { robot, testbed, .. } = model else {
        return None;
    };
    let line = describe_robot(robot);
    Some(match testbed {
        Some(t) => line.replacen(
            "unicycle: ",
            &format!(
                "unicycle, the {} profile (each limit {}% below the testbed's): ",
                t.testbed.profile.name(),
                short(100.0 * t.margin)
            ),
            1,
        ),
        None => line,
    })
}

/// One line on a unicycle model: projection, limits, wheels (rounded for
/// reading; the resolved scenario has every digit).
fn describe_robot(u: &formctl_core::Unicycle) -> String {
    let lim = |v: f64, unit: &str| {
        if v.is_finite() {
            format!("{} {unit}", short(v))
        } else {
            "none".into()
        }
    };
    let wheels = match u.wheels() {
        None => "no wheels modelled".to_string(),
        Some(w) => format!(
            "wheels r = {}, axle {}, max wheel speed {}",
            short(w.wheel_radius),
            short(w.axle_length),
            w.max_wheel_speed
                .map_or("none".to_string(), |m| format!("{} rad/s", short(m)))
        ),
    };
    format!(
        "unicycle: projection l = {}, max |v| {}, max |omega| {}, {wheels}; metrics are the controlled points'",
        short(u.projection()),
        lim(u.max_linear(), "/s"),
        lim(u.max_angular(), "rad/s")
    )
}

impl SafetyCheck {
    fn describe(&self) -> String {
        let s = &self.safety;
        let radius = if self.radius == s.safety_radius {
            format!("points kept {} apart", short(self.radius))
        } else {
            format!(
                "points kept {} apart (safety_radius {} + projection {})",
                short(self.radius),
                short(s.safety_radius),
                short(self.radius - s.safety_radius)
            )
        };
        let clip = if s.magnitude_limit.is_finite() {
            format!(", commands first clipped to {}", short(s.magnitude_limit))
        } else {
            String::new()
        };
        let arena = s.arena.map_or(String::new(), |a| {
            format!(
                ", arena [{}, {}] x [{}, {}]",
                short(a.x_min),
                short(a.x_max),
                short(a.y_min),
                short(a.y_max)
            )
        });
        let sensing = match s.barrier {
            Barrier::Local { sensing_radius } => {
                format!(
                    ", each agent sensing others within {}",
                    short(sensing_radius)
                )
            }
            Barrier::Centralized => String::new(),
        };
        let closest = self.formation_closest.map_or(String::new(), |(d, i, j)| {
            format!(
                "; the formation's closest pair, agents {i} and {j}, is {} apart",
                short(d)
            )
        });
        format!(
            "{} barrier: {radius}, gain {}{clip}{arena}{sensing}{closest}",
            s.barrier.name(),
            short(s.gain)
        )
    }
}

fn describe_testbed(fit: &TestbedFit) -> String {
    let verdict = if fit.fits() { "fits" } else { "does NOT fit" };
    let starts = match (
        fit.starts_outside.is_empty(),
        fit.starts_too_close.is_empty(),
    ) {
        (true, true) => "starts inside the arena, none too close".to_string(),
        (false, _) => format!("{} start(s) outside the arena", fit.starts_outside.len()),
        (true, false) => format!("{} pair(s) start too close", fit.starts_too_close.len()),
    };
    let path = if fit.path_margin >= 0.0 {
        format!(
            "the turning formation stays {} m inside the walls",
            short(fit.path_margin)
        )
    } else {
        format!(
            "the turning formation leaves the arena by {} m",
            short(-fit.path_margin)
        )
    };
    let steps = if fit.whole_duration {
        format!(
            "{} steps of {} s",
            fit.iterations,
            short(fit.testbed.time_step)
        )
    } else {
        format!(
            "{} whole steps of {} s (the testbed's), to t = {}",
            fit.iterations,
            short(fit.testbed.time_step),
            short(fit.iterations as f64 * fit.testbed.time_step)
        )
    };
    format!(
        "{}: {verdict} ({} robots of at most {}; {starts}; {path}; turning {} rad/s {} the {} rad/s the wheels allow); {steps}",
        fit.testbed.profile.name(),
        fit.robots,
        formctl_core::Testbed::MAX_ROBOTS,
        short(fit.turn_rate_needed),
        if fit.wheels_keep_up() { "<" } else { ">=" },
        short(fit.turn_rate_allowed)
    )
}

impl CheckReport {
    /// The report for a terminal.
    pub fn to_text(&self) -> String {
        let mut lines = self.header();
        lines.extend(self.admissibility());
        lines.extend(self.spanning_tree_line());
        if let Some(b) = &self.bounds {
            lines.extend(self.bounds_lines(b));
        }
        lines.extend(self.variant_boundary.as_ref().map(|(label, hb)| {
            format!("  this law       {label}: locally stable for h < {hb:.6}")
        }));
        lines.extend(
            self.winding
                .as_ref()
                .map(|w| format!("  winding        {}", w.explain())),
        );
        lines.extend(self.modes_lines());
        lines.extend(self.robots_lines());
        lines.extend(self.warnings.iter().map(|w| format!("  warning {w}")));
        lines.push(self.verdict());
        lines.into_iter().map(|l| l + "\n").collect()
    }

    /// The scenario's name (or that it is invalid), then every error.
    fn header(&self) -> Vec<String> {
        let name = match &self.name {
            Some(n) => format!("scenario `{n}`"),
            None => "scenario: invalid".to_string(),
        };
        let errors = self
            .errors
            .iter()
            .map(|e| format!("  error   {}: {}", e.field, e.message));
        std::iter::once(name).chain(errors).collect()
    }

    /// Definition 1: whether the formation is admissible.
    fn admissibility(&self) -> Option<String> {
        self.admissible.map(|a| {
            format!(
                "  formation      {}",
                if a {
                    "admissible (Definition 1)"
                } else {
                    "NOT admissible (Definition 1)"
                }
            )
        })
    }

    /// The graph's spanning tree: its possible roots (1-based), or the
    /// agents the best root does not reach.
    fn spanning_tree_line(&self) -> Option<String> {
        let st = self.spanning_tree.as_ref()?;
        if st.exists {
            let roots: Vec<usize> = st.roots.iter().map(|r| r + 1).collect();
            Some(format!(
                "  spanning tree  yes; possible roots: {}",
                formctl_sim::error::fmt_list(&roots)
            ))
        } else {
            let (root, unreachable) = st.best_root.as_ref()?;
            let u: Vec<usize> = unreachable.iter().map(|k| k + 1).collect();
            Some(format!(
                "  spanning tree  NONE: from agent {} (the best root) agents {} are unreachable",
                root + 1,
                formctl_sim::error::fmt_list(&u)
            ))
        }
    }

    /// Theorems 1 and 2, the period against `h_max`, the true boundary,
    /// the sampled loop's equilibrium and the rotation `lambda mu c`.
    fn bounds_lines(&self, b: &TheoremBounds) -> Vec<String> {
        let mut lines = theorem_lines(b);
        lines.extend(self.period.map(|h| period_line(b, h)));
        lines.extend(self.stability_boundary.map(|hb| {
            format!(
                "  true boundary  the exact hold map's relative equilibrium is locally stable for h < {hb:.6} (Theorem 2's bound is {:.1}x smaller)",
                hb / b.h_max
            )
        }));
        lines.extend(
            self.boundary_skipped
                .as_ref()
                .map(|why| format!("  true boundary  not computed: {why}")),
        );
        lines.extend(
            self.equilibrium
                .as_ref()
                .map(|eq| sampled_loop_line(eq, self.compensated)),
        );
        lines.push(format!(
            "  rotation       lambda mu c = {} rad/s, {}",
            b.rotation_rate,
            b.direction
                .map(|d| d.as_str())
                .unwrap_or("not turning (c = 0)")
        ));
        lines
    }

    /// The angle-error modes: what each trial reached, or why none ran.
    fn modes_lines(&self) -> Vec<String> {
        let mut lines = Vec::new();
        if let Some(modes) = &self.modes {
            let parts: Vec<String> = modes
                .iter()
                .map(|m| {
                    format!(
                        "{} {}",
                        m.angle_error.name(),
                        if m.diverged {
                            "diverges".to_string()
                        } else if m.reaches_formation {
                            "reaches it".to_string()
                        } else {
                            format!(
                                "does not (spacing error {:.3} rad left)",
                                m.spacing_error_max
                            )
                        }
                    )
                })
                .collect();
            lines.push(format!(
                "  angle errors   from this start, run for the duration (formation reached: errors below 0.05): {}",
                parts.join("; ")
            ));
        }
        lines.extend(
            self.modes_skipped
                .as_ref()
                .map(|why| format!("  angle errors   not simulated: {why}")),
        );
        lines
    }

    /// The robots: their model, the barrier, the testbed's fit and the
    /// engine a run uses.
    fn robots_lines(&self) -> Vec<String> {
        let mut lines = Vec::new();
        lines.extend(self.robot.as_ref().map(|r| format!("  robot          {r}")));
        lines.extend(
            self.safety
                .as_ref()
                .map(|sc| format!("  safety         {}", sc.describe())),
        );
        lines.extend(
            self.testbed
                .as_ref()
                .map(|fit| format!("  testbed        {}", describe_testbed(fit))),
        );
        lines.extend(self.engine.as_ref().map(|(name, why)| {
            format!(
                "  engine         {name}{}",
                why.as_ref()
                    .map(|w| format!(" (the fast engine does not cover {w})"))
                    .unwrap_or_default()
            )
        }));
        lines
    }

    /// The last line: ok (with how many warnings), or how many errors.
    fn verdict(&self) -> String {
        if self.ok() {
            if self.warnings.is_empty() {
                "ok".into()
            } else {
                format!("ok, with {} warning(s)", self.warnings.len())
            }
        } else {
            format!("{} error(s)", self.errors.len())
        }
    }
}

/// Theorem 1 (`c > c_min = |mu| d_max`, and `M`) and Theorem 2's `h_max`.
fn theorem_lines(b: &TheoremBounds) -> Vec<String> {
    vec![
        format!(
            "  Theorem 1      c = {} {} c_min = |mu| d_max = {}  ({}); M = {}",
            b.c,
            if b.c_satisfied { ">" } else { "<=" },
            b.c_min,
            if b.c_satisfied {
                "satisfied"
            } else {
                "NOT satisfied"
            },
            b.m
        ),
        format!(
            "  Theorem 2      h_max = min(1/(2 gamma lambda R^2 M), 1/(lambda mu^2 d_max)) = min({:.6}, {:.6}) = {:.6}",
            b.h_max_radial, b.h_max_spacing, b.h_max
        ),
    ]
}

/// The sampling period `h` against Theorem 2's `h_max`.
fn period_line(b: &TheoremBounds, h: f64) -> String {
    format!(
        "  period         h = {h} {} h_max{}",
        if b.period_within_h_max(h) { "<" } else { ">=" },
        if b.period_within_h_max(h) {
            " (within Theorem 2)"
        } else {
            " (outside Theorem 2's sufficient bound)"
        }
    )
}

/// Where the sampled loop settles: `rho*_i > R_i` by the largest radial
/// offset, or `R_i` itself with the hold compensated; how fast it turns.
fn sampled_loop_line(eq: &SampledEquilibrium, compensated: bool) -> String {
    let worst = eq.radial_offset.iter().cloned().fold(0.0, f64::max);
    if compensated {
        format!(
            "  sampled loop   with the hold compensated, settles at R_i itself (uncompensated it would settle up to {worst:.3e} above); turns {:.6} rad per sample, {:.6} rad/s",
            eq.angle_per_sample, eq.rotation_rate
        )
    } else {
        format!(
            "  sampled loop   settles at rho*_i > R_i, not at R_i (largest offset {worst:.3e}); turns {:.6} rad per sample, {:.6} rad/s",
            eq.angle_per_sample, eq.rotation_rate
        )
    }
}
