//! `formctl.RunResult`: one finished run, its recorded states as NumPy
//! arrays (copies owned by Python) and its metrics as a dict.

use crate::json;
use crate::scenario::{PyScenario, edge_array};
use formctl_io::output::{DataFormat, ErrorSeries};
use formctl_io::runner::{RunOptions, write_run};
use formctl_sim::{Recording, RunReport};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// What a run produced, computed without the GIL.
pub struct Finished {
    /// The engine's report.
    pub report: RunReport,
    /// Every recorded state.
    pub recording: Recording,
    /// The error series of `errors.csv`.
    pub errors: ErrorSeries,
    /// `metrics.json`.
    pub metrics: serde_json::Value,
    /// Wall-clock time of the simulation (s).
    pub wall_time_s: f64,
}

/// The result of formctl.run: R recorded states of N agents on E edges.
///
/// Arrays (float64 unless noted, copies owned by Python):
///   t                 (R,)       recorded times (s)
///   positions         (R, N, 2)  agents, global frame (agent k + 1 at [:, k]);
///                                NaN after an agent left the run
///   active            (R, N)     bool, whether each agent is in the run
///   target            (R, 2)     the target
///   alphahat          (R, E)     the continuous alphahat of each edge (rad)
///   radial_error      (R, N)     |p_i - p_0| - R_i
///   spacing_error     (R, E)     the law's spacing error, alphahat_ij - d_ij
///                                in the paper's mode (rad)
///   min_pair_distance (R,)       the distance of the closest pair of
///                                agents
///   edges             (E, 2)     int64, (i, j): agent i measures agent j,
///                                numbered 1..N
/// metrics is exactly metrics.json as a dict; save(dir) writes everything
/// `formctl run` writes. These are the numbers `formctl run` writes, bit
/// for bit.
#[pyclass(frozen, module = "formctl")]
pub struct RunResult {
    scenario: Py<PyScenario>,
    report: RunReport,
    recording: Recording,
    wall_time_s: f64,
    t: Py<PyArray1<f64>>,
    positions: Py<PyArray3<f64>>,
    active: Py<PyArray2<bool>>,
    target: Py<PyArray2<f64>>,
    alphahat: Py<PyArray2<f64>>,
    radial_error: Py<PyArray2<f64>>,
    spacing_error: Py<PyArray2<f64>>,
    min_pair_distance: Py<PyArray1<f64>>,
    edges: Py<PyArray2<i64>>,
    metrics: Py<PyDict>,
    /// Unicycles only: axle positions (R, N, 2), headings, v, omega (R, N).
    robot: Option<RobotArrays>,
}

/// The robot arrays of a unicycle run.
struct RobotArrays {
    axle: Py<PyArray3<f64>>,
    theta: Py<PyArray2<f64>>,
    v: Py<PyArray2<f64>>,
    omega: Py<PyArray2<f64>>,
}

fn shape_err(e: numpy::ndarray::ShapeError) -> PyErr {
    pyo3::exceptions::PyRuntimeError::new_err(format!("formctl: inconsistent recording: {e}"))
}

impl RunResult {
    /// Wraps a finished run of `scenario`.
    pub fn new(py: Python<'_>, scenario: PyScenario, f: Finished) -> PyResult<RunResult> {
        let rec = &f.recording;
        let r = rec.len();
        let n = scenario.inner().agents();
        let e = scenario.inner().topology().edges().len();
        let t = Array1::from(rec.t.clone()).into_pyarray(py);
        // An agent that left the run (an event) has no position from then
        // on: NaN, where trajectory.csv has no row.
        let mut xy = Vec::with_capacity(r * n * 2);
        let mut active = Vec::with_capacity(r * n);
        for k in 0..r {
            for i in 0..n {
                let here = rec.is_active(k, i);
                let p = rec.position(k, i);
                xy.extend(if here { [p.x, p.y] } else { [f64::NAN; 2] });
                active.push(here);
            }
        }
        let positions = Array3::from_shape_vec((r, n, 2), xy)
            .map_err(shape_err)?
            .into_pyarray(py);
        let active = Array2::from_shape_vec((r, n), active)
            .map_err(shape_err)?
            .into_pyarray(py);
        let target =
            Array2::from_shape_vec((r, 2), rec.target.iter().flat_map(|p| [p.x, p.y]).collect())
                .map_err(shape_err)?
                .into_pyarray(py);
        let alphahat = Array2::from_shape_vec((r, e), rec.alphahat.clone())
            .map_err(shape_err)?
            .into_pyarray(py);
        let radial_error = Array2::from_shape_vec((r, n), f.errors.radial)
            .map_err(shape_err)?
            .into_pyarray(py);
        let spacing_error = Array2::from_shape_vec((r, e), f.errors.spacing)
            .map_err(shape_err)?
            .into_pyarray(py);
        let min_pair_distance = Array1::from(f.errors.min_pair_distance).into_pyarray(py);
        let edges = edge_array(py, scenario.inner());
        let metrics = json::to_python(py, &f.metrics)?.cast_into::<PyDict>()?;
        let robot = match rec.robot.as_ref() {
            None => None,
            Some(rb) => {
                let per = |v: &[f64]| -> PyResult<Py<PyArray2<f64>>> {
                    Ok(Array2::from_shape_vec((r, n), v.to_vec())
                        .map_err(shape_err)?
                        .into_pyarray(py)
                        .unbind())
                };
                let axle = Array3::from_shape_vec(
                    (r, n, 2),
                    rb.axle.iter().flat_map(|p| [p.x, p.y]).collect(),
                )
                .map_err(shape_err)?
                .into_pyarray(py)
                .unbind();
                Some(RobotArrays {
                    axle,
                    theta: per(&rb.theta)?,
                    v: per(&rb.v)?,
                    omega: per(&rb.omega)?,
                })
            }
        };
        Ok(RunResult {
            scenario: Py::new(py, scenario)?,
            report: f.report,
            recording: f.recording,
            wall_time_s: f.wall_time_s,
            t: t.unbind(),
            positions: positions.unbind(),
            active: active.unbind(),
            target: target.unbind(),
            alphahat: alphahat.unbind(),
            radial_error: radial_error.unbind(),
            spacing_error: spacing_error.unbind(),
            min_pair_distance: min_pair_distance.unbind(),
            edges: edges.unbind(),
            metrics: metrics.unbind(),
            robot,
        })
    }
}

#[pymethods]
impl RunResult {
    /// Recorded times (s), shape (R,).
    #[getter]
    fn t(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.t.clone_ref(py)
    }

    /// Unicycles only (`[robot] model = "unicycle"`, else None): each
    /// robot's wheel-axle position, shape (R, N, 2), as trajectory.csv's
    /// axle_x, axle_y (positions are the controlled points).
    #[getter]
    fn axle(&self, py: Python<'_>) -> Option<Py<PyArray3<f64>>> {
        self.robot.as_ref().map(|r| r.axle.clone_ref(py))
    }

    /// Unicycles only, else None: headings theta (rad), shape (R, N).
    #[getter]
    fn theta(&self, py: Python<'_>) -> Option<Py<PyArray2<f64>>> {
        self.robot.as_ref().map(|r| r.theta.clone_ref(py))
    }

    /// Unicycles only, else None: the forward speed v after the limits
    /// (length/s), shape (R, N), as robot.csv has it.
    #[getter]
    fn v(&self, py: Python<'_>) -> Option<Py<PyArray2<f64>>> {
        self.robot.as_ref().map(|r| r.v.clone_ref(py))
    }

    /// Unicycles only, else None: the turn rate omega after the limits
    /// (rad/s), shape (R, N).
    #[getter]
    fn omega(&self, py: Python<'_>) -> Option<Py<PyArray2<f64>>> {
        self.robot.as_ref().map(|r| r.omega.clone_ref(py))
    }

    /// Agent positions in the global frame, shape (R, N, 2); agent k + 1
    /// is positions[:, k].
    #[getter]
    fn positions(&self, py: Python<'_>) -> Py<PyArray3<f64>> {
        self.positions.clone_ref(py)
    }

    /// Whether each agent is still in the run, shape (R, N), bool (an
    /// agent removed by an event is False from then on; its positions
    /// and errors are NaN there).
    #[getter]
    fn active(&self, py: Python<'_>) -> Py<PyArray2<bool>> {
        self.active.clone_ref(py)
    }

    /// The target's position, shape (R, 2).
    #[getter]
    fn target(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.target.clone_ref(py)
    }

    /// The continuous alphahat of each edge (rad), shape (R, E), edges in
    /// the order of `edges`.
    #[getter]
    fn alphahat(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.alphahat.clone_ref(py)
    }

    /// rho_i - R_i, shape (R, N).
    #[getter]
    fn radial_error(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.radial_error.clone_ref(py)
    }

    /// The spacing error the law forms (rad), shape (R, E): alphahat_ij -
    /// d_ij with the paper's continuous angle error, wrapped or shortest
    /// with `controller.angle_error`; as errors.csv writes it.
    #[getter]
    fn spacing_error(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.spacing_error.clone_ref(py)
    }

    /// The smallest distance between two agents at each record, shape (R,)
    /// (NaN where errors.csv leaves it empty: fewer than two agents left).
    #[getter]
    fn min_pair_distance(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.min_pair_distance.clone_ref(py)
    }

    /// The measurement graph, shape (E, 2), int64: (i, j) means agent i
    /// measures agent j, numbered 1..N.
    #[getter]
    fn edges(&self, py: Python<'_>) -> Py<PyArray2<i64>> {
        self.edges.clone_ref(py)
    }

    /// metrics.json as a dict: final errors, closest approach, convergence
    /// time, divergence (`False` or `{"t", "agent", "reason"}`), solver
    /// work, wall time.
    #[getter]
    fn metrics(&self, py: Python<'_>) -> Py<PyDict> {
        self.metrics.clone_ref(py)
    }

    /// The scenario that ran (with the `mode` given to run applied).
    #[getter]
    fn scenario(&self, py: Python<'_>) -> Py<PyScenario> {
        self.scenario.clone_ref(py)
    }

    /// "continuous" or "sampled".
    #[getter]
    fn mode(&self) -> &'static str {
        self.report.mode
    }

    /// The engine that ran it ("fast" or "reference").
    #[getter]
    fn engine(&self) -> &'static str {
        self.report.engine
    }

    /// Wall-clock time of the simulation alone (s).
    #[getter]
    fn wall_time_s(&self) -> f64 {
        self.wall_time_s
    }

    /// save(out, format="csv", plots=True, mcap=False) -> list[str]
    ///
    /// Writes everything `formctl run --out OUT` writes into the directory
    /// `out` (created if missing): scenario.toml, trajectory.csv (or
    /// .parquet with format="parquet"), errors.csv, metrics.json and,
    /// unless plots=False, the figures (PNG and SVG), animation.gif and
    /// view.html, and with mcap=True run.mcap (`formctl run --mcap`: the
    /// run as a ROS 2 recording). The same bytes as the command
    /// (metrics.json's wall_time_s measures this run). Returns the paths
    /// written. Releases the GIL while it writes.
    #[pyo3(signature = (out, format = "csv", plots = true, mcap = false))]
    fn save(
        &self,
        py: Python<'_>,
        out: PathBuf,
        format: &str,
        plots: bool,
        mcap: bool,
    ) -> PyResult<Vec<String>> {
        let format = match format {
            "csv" => DataFormat::Csv,
            "parquet" => DataFormat::Parquet,
            other => {
                return Err(PyValueError::new_err(format!(
                    "format: `{other}` is not a trajectory format: use \"csv\" or \"parquet\""
                )));
            }
        };
        let mcap_path = out.join("run.mcap");
        let opts = RunOptions { out, format, plots };
        let scenario = self.scenario.get();
        let mut files = py
            .detach(|| {
                write_run(
                    scenario.inner(),
                    &self.report,
                    &self.recording,
                    self.wall_time_s,
                    &opts,
                )
            })
            .map_err(|e| PyOSError::new_err(e.to_string()))?;
        if mcap {
            py.detach(|| {
                formctl_ros2::write_run_mcap(&mcap_path, scenario.inner(), &self.recording)
            })
            .map_err(|e| PyOSError::new_err(format!("{}: {e}", mcap_path.display())))?;
            files.push(mcap_path);
        }
        Ok(files.iter().map(|p| p.display().to_string()).collect())
    }

    /// The number of recorded states, R.
    fn __len__(&self) -> usize {
        self.recording.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "RunResult(scenario={:?}, mode={:?}, engine={:?}, records={}, diverged={})",
            self.scenario.get().inner().name(),
            self.report.mode,
            self.report.engine,
            self.recording.len(),
            self.report.divergence.is_some()
        )
    }
}
