//! The CSV tables: `trajectory.csv`, `robot.csv` and `errors.csv`, and
//! the error series they share with the Python module.

use super::{OutputError, io_err};
use crate::scenario::Scenario;
use formctl_sim::{Edge, Recording};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// `t,agent,x,y`, one row per agent per record, agent 0 the target. For
/// unicycles `x, y` are the controlled points (the law's agents) and three
/// columns follow, `axle_x,axle_y,theta` (empty on the target's rows).
pub fn write_trajectory_csv(path: &Path, rec: &Recording) -> Result<(), OutputError> {
    let file = File::create(path).map_err(io_err(path))?;
    let mut w = BufWriter::new(file);
    let e = io_err(path);
    let robot = rec.robot.as_ref();
    if robot.is_some() {
        writeln!(w, "t,agent,x,y,axle_x,axle_y,theta").map_err(&e)?;
    } else {
        writeln!(w, "t,agent,x,y").map_err(&e)?;
    }
    let target_tail = if robot.is_some() { ",,," } else { "" };
    for r in 0..rec.len() {
        let t = rec.t[r];
        let p0 = rec.target[r];
        writeln!(w, "{t},0,{},{}{target_tail}", p0.x, p0.y).map_err(&e)?;
        for i in 0..rec.agents {
            // An agent that left the run has no rows from then on.
            if !rec.is_active(r, i) {
                continue;
            }
            let p = rec.position(r, i);
            match robot {
                None => writeln!(w, "{t},{},{},{}", i + 1, p.x, p.y).map_err(&e)?,
                Some(rb) => {
                    let k = r * rec.agents + i;
                    let a = rb.axle[k];
                    writeln!(
                        w,
                        "{t},{},{},{},{},{},{}",
                        i + 1,
                        p.x,
                        p.y,
                        a.x,
                        a.y,
                        rb.theta[k]
                    )
                    .map_err(&e)?
                }
            }
        }
    }
    w.flush().map_err(&e)
}

/// Unicycles' `robot.csv`: `t,agent,v,omega,wheel_right,wheel_left,
/// at_linear,at_angular,at_wheel`, one row per robot per record: the
/// command after the limits (length/s, rad/s), the wheel speeds (rad/s,
/// empty without wheels) and which limits were active (0 or 1). Nothing is
/// written for single integrators.
pub fn write_robot_csv(path: &Path, rec: &Recording) -> Result<bool, OutputError> {
    let Some(rb) = rec.robot.as_ref() else {
        return Ok(false);
    };
    let file = File::create(path).map_err(io_err(path))?;
    let mut w = BufWriter::new(file);
    let e = io_err(path);
    writeln!(
        w,
        "t,agent,v,omega,wheel_right,wheel_left,at_linear,at_angular,at_wheel"
    )
    .map_err(&e)?;
    for r in 0..rec.len() {
        for i in 0..rec.agents {
            let k = r * rec.agents + i;
            let (wr, wl) = match rb.wheel_speeds(k) {
                Some((a, b)) => (a.to_string(), b.to_string()),
                None => (String::new(), String::new()),
            };
            let f = formctl_core::LimitFlags(rb.limits[k]);
            let bit = |b| u8::from(f.has(b));
            writeln!(
                w,
                "{},{},{},{},{wr},{wl},{},{},{}",
                rec.t[r],
                i + 1,
                rb.v[k],
                rb.omega[k],
                bit(formctl_core::LimitFlags::LINEAR),
                bit(formctl_core::LimitFlags::ANGULAR),
                bit(formctl_core::LimitFlags::WHEEL)
            )
            .map_err(&e)?;
        }
    }
    w.flush().map_err(&e)?;
    Ok(true)
}

/// The minimum pairwise distance of record r (`None` above the pairwise
/// limit).
pub(super) fn min_pair(rec: &Recording, r: usize) -> Option<f64> {
    formctl_sim::engine::metrics::closest_active_pair(
        rec.agents,
        |i| rec.position(r, i),
        |i| rec.is_active(r, i),
    )
    .map(|(d, _, _)| d)
}

/// Agent i's radial error `|p_i - p_0| - R_i` in record r, as `errors.csv`
/// writes it; `None` once the agent has left the run.
pub fn radial_error(rec: &Recording, r: usize, i: usize, radius: f64) -> Option<f64> {
    rec.is_active(r, i)
        .then(|| (rec.position(r, i) - rec.target[r]).norm() - radius)
}

/// Edge k's spacing error in record r as the law forms it (the angle-error
/// mode's error of `alphahat_ij` against `d_ij`), as `errors.csv` writes it;
/// `None` once either end has left the run.
pub fn spacing_error(rec: &Recording, r: usize, k: usize, edge: &Edge, d: f64) -> Option<f64> {
    (rec.is_active(r, edge.i) && rec.is_active(r, edge.j))
        .then(|| rec.angle_error.error(rec.alphahat(r, k), d))
}

/// The error series of a recording, record-major, with the numbers
/// `errors.csv` writes ([`radial_error`], [`spacing_error`], the closest
/// pair) and NaN where it leaves a cell empty: `radial[r * N + i]`,
/// `spacing[r * E + k]`, `min_pair_distance[r]`. (The Python module's
/// arrays.)
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorSeries {
    /// `rho_i - R_i`, `radial[r * N + i]`.
    pub radial: Vec<f64>,
    /// The spacing error of edge k, `spacing[r * E + k]`.
    pub spacing: Vec<f64>,
    /// The minimum pairwise distance of each record.
    pub min_pair_distance: Vec<f64>,
}

impl ErrorSeries {
    /// The series of `rec` against the scenario's formation.
    pub fn of(rec: &Recording, scenario: &Scenario) -> ErrorSeries {
        let problem = scenario.problem();
        let radii = problem.formation().radii();
        let spacing = problem.formation().spacing();
        let edges = problem.topology().edges();
        let mut out = ErrorSeries {
            radial: Vec::with_capacity(rec.len() * radii.len()),
            spacing: Vec::with_capacity(rec.len() * spacing.len()),
            min_pair_distance: Vec::with_capacity(rec.len()),
        };
        for r in 0..rec.len() {
            for (i, radius) in radii.iter().enumerate() {
                out.radial
                    .push(radial_error(rec, r, i, *radius).unwrap_or(f64::NAN));
            }
            for (k, d) in spacing.iter().enumerate() {
                out.spacing
                    .push(spacing_error(rec, r, k, &edges[k], *d).unwrap_or(f64::NAN));
            }
            out.min_pair_distance
                .push(min_pair(rec, r).unwrap_or(f64::NAN));
        }
        out
    }
}

/// `t`, `radial_error_<i>` per agent, `spacing_error_<i>_<j>` per edge,
/// `min_pair_distance` (empty when fewer than two agents are left).
pub fn write_errors_csv(
    path: &Path,
    rec: &Recording,
    scenario: &Scenario,
) -> Result<(), OutputError> {
    let file = File::create(path).map_err(io_err(path))?;
    let mut w = BufWriter::new(file);
    let e = io_err(path);
    let problem = scenario.problem();
    let radii = problem.formation().radii();
    let spacing = problem.formation().spacing();
    let edges = problem.topology().edges();
    // The header is streamed too: for a million agents it is ~50 MB, which
    // a `String` built first would hold (and double while growing).
    w.write_all(b"t").map_err(&e)?;
    for i in 0..rec.agents {
        write!(w, ",radial_error_{}", i + 1).map_err(&e)?;
    }
    for ed in edges {
        write!(w, ",spacing_error_{}_{}", ed.i + 1, ed.j + 1).map_err(&e)?;
    }
    w.write_all(b",min_pair_distance\n").map_err(&e)?;
    // Streamed cell by cell (a swarm's row is millions of cells). The
    // spacing error is the one the law forms (the angle-error mode's); an
    // agent that left, and its edges, have empty cells from then on.
    let cell = |w: &mut BufWriter<File>, v: Option<f64>| match v {
        Some(v) => write!(w, ",{v}"),
        None => w.write_all(b","),
    };
    for r in 0..rec.len() {
        write!(w, "{}", rec.t[r]).map_err(&e)?;
        for (i, radius) in radii.iter().enumerate() {
            cell(&mut w, radial_error(rec, r, i, *radius)).map_err(&e)?;
        }
        for (k, d) in spacing.iter().enumerate() {
            cell(&mut w, spacing_error(rec, r, k, &edges[k], *d)).map_err(&e)?;
        }
        w.write_all(b",").map_err(&e)?;
        if let Some(m) = min_pair(rec, r) {
            write!(w, "{m}").map_err(&e)?;
        }
        w.write_all(b"\n").map_err(&e)?;
    }
    w.flush().map_err(&e)
}
