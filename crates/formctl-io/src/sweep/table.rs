//! `runs.csv` (or `runs.parquet`): one row per run, in run order, and the
//! reader `merge` uses for the shards.

use crate::output::OutputError;
use formctl_sim::RunReport;
use std::path::Path;

/// The fixed columns after `run` and the varied keys' columns.
pub const COLUMNS: [&str; 13] = [
    "seed",
    "converged",
    "convergence_time",
    "final_radial_error_max",
    "final_spacing_error_max",
    "min_pair_distance",
    "min_pair_t",
    "diverged",
    "diverged_t",
    "winding_ok",
    "steps",
    "engine",
    "wall_time_s",
];

/// The columns of a sweep over `keys`: `run`, one per varied key, then
/// [`COLUMNS`].
pub fn header(keys: &[String]) -> Vec<String> {
    let mut h = vec!["run".to_string()];
    h.extend(keys.iter().cloned());
    h.extend(COLUMNS.iter().map(|c| c.to_string()));
    h
}

/// One run's row.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRow {
    /// The run's index `k`.
    pub run: u64,
    /// The varied keys' values, as written (see `spec::display`).
    pub values: Vec<String>,
    /// `initial.random.seed` of the run (`None` for explicit positions
    /// without a recorded seed).
    pub seed: Option<u64>,
    /// Whether it converged: both errors below the tolerance from some
    /// recorded time to the end, and no divergence.
    pub converged: bool,
    /// The convergence time (s), when it converged.
    pub convergence_time: Option<f64>,
    /// `max_i |rho_i - R_i|` at the end.
    pub final_radial_error_max: f64,
    /// `max_k |alphahat_k - d_k|` at the end (rad).
    pub final_spacing_error_max: f64,
    /// The smallest distance between two agents over the recorded states.
    pub min_pair_distance: Option<f64>,
    /// When it occurred (s).
    pub min_pair_t: Option<f64>,
    /// Why the run diverged (`agent N: reason`), if it did.
    pub diverged: Option<String>,
    /// When it diverged (s).
    pub diverged_t: Option<f64>,
    /// Whether every cycle's initial winding matches the formation.
    pub winding_ok: bool,
    /// Solver steps (continuous) or holds (sampled).
    pub steps: u64,
    /// The engine that ran it: `ensemble` (one run per SIMD lane, see
    /// `formctl_sim::engine::ensemble`), `fast` or `reference`. The
    /// ensemble gives the fast engine's numbers bit for bit.
    pub engine: String,
    /// Wall-clock time of the run (s): the one machine-dependent column.
    pub wall_time_s: f64,
}

impl RunRow {
    /// The row of a finished run.
    pub fn new(
        run: u64,
        values: Vec<String>,
        seed: Option<u64>,
        winding_ok: bool,
        report: &RunReport,
        wall_time_s: f64,
    ) -> RunRow {
        let m = &report.metrics;
        let d = report.divergence.as_ref();
        let convergence_time = if d.is_none() {
            m.convergence_time
        } else {
            None
        };
        RunRow {
            run,
            values,
            seed,
            converged: convergence_time.is_some(),
            convergence_time,
            final_radial_error_max: m.radial_error_max,
            final_spacing_error_max: m.spacing_error_max,
            min_pair_distance: m.min_pair_distance.map(|p| p.value),
            min_pair_t: m.min_pair_distance.map(|p| p.t),
            diverged: d.map(|d| match d.agent {
                Some(a) => format!("agent {a}: {}", d.reason),
                None => d.reason.clone(),
            }),
            diverged_t: d.map(|d| d.t),
            winding_ok,
            steps: report.solver.steps,
            engine: report.engine.to_string(),
            wall_time_s,
        }
    }

    /// The fields as `runs.csv` writes them.
    pub fn fields(&self) -> Vec<String> {
        let opt = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
        let mut f = vec![self.run.to_string()];
        f.extend(self.values.iter().cloned());
        f.extend([
            self.seed.map(|s| s.to_string()).unwrap_or_default(),
            self.converged.to_string(),
            opt(self.convergence_time),
            self.final_radial_error_max.to_string(),
            self.final_spacing_error_max.to_string(),
            opt(self.min_pair_distance),
            opt(self.min_pair_t),
            self.diverged.clone().unwrap_or_default(),
            opt(self.diverged_t),
            self.winding_ok.to_string(),
            self.steps.to_string(),
            self.engine.clone(),
            self.wall_time_s.to_string(),
        ]);
        f
    }
}

fn io(path: &Path, e: impl std::fmt::Display) -> OutputError {
    OutputError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// `runs.csv` written as rows come: the header of [`header`], then each
/// row's fields (formatted by the caller, [`RunRow::fields`]).
pub struct RowWriter {
    path: std::path::PathBuf,
    w: csv::Writer<std::fs::File>,
}

impl RowWriter {
    /// Creates the file and writes the header for `keys`.
    pub fn create(path: &Path, keys: &[String]) -> Result<RowWriter, OutputError> {
        let mut w = csv::Writer::from_path(path).map_err(|e| io(path, e))?;
        w.write_record(header(keys)).map_err(|e| io(path, e))?;
        Ok(RowWriter {
            path: path.to_path_buf(),
            w,
        })
    }

    /// Writes one row's fields.
    pub fn write(&mut self, fields: &[String]) -> Result<(), OutputError> {
        self.w.write_record(fields).map_err(|e| io(&self.path, e))
    }

    /// Flushes what is buffered.
    pub fn finish(mut self) -> Result<(), OutputError> {
        self.w.flush().map_err(|e| io(&self.path, e))
    }
}

/// Writes `runs.csv`: the header of [`header`], one row per run.
pub fn write_csv(path: &Path, keys: &[String], rows: &[RunRow]) -> Result<(), OutputError> {
    let mut w = csv::Writer::from_path(path).map_err(|e| io(path, e))?;
    w.write_record(header(keys)).map_err(|e| io(path, e))?;
    for r in rows {
        w.write_record(r.fields()).map_err(|e| io(path, e))?;
    }
    w.flush().map_err(|e| io(path, e))
}

fn parse_f64(s: &str) -> Result<f64, String> {
    s.parse().map_err(|_| format!("`{s}` is not a number"))
}

fn parse_opt(s: &str) -> Result<Option<f64>, String> {
    if s.is_empty() {
        Ok(None)
    } else {
        parse_f64(s).map(Some)
    }
}

fn parse_bool(s: &str) -> Result<bool, String> {
    match s {
        "true" => Ok(true),
        "false" => Ok(false),
        _ => Err(format!("`{s}` is not true or false")),
    }
}

fn parse_engine(s: &str) -> Result<String, String> {
    match s {
        "ensemble" | "fast" | "reference" => Ok(s.to_string()),
        _ => Err(format!(
            "`{s}` is not an engine (ensemble, fast or reference)"
        )),
    }
}

fn parse_u64(s: &str) -> Result<u64, String> {
    s.parse()
        .map_err(|_| format!("`{s}` is not a whole number"))
}

/// Reads a `runs.csv` written for `keys`; errors name the file, the line
/// and the column.
pub fn read_csv(path: &Path, keys: &[String]) -> Result<Vec<RunRow>, String> {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_path(path)
        .map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
    let want = header(keys);
    let got: Vec<String> = r
        .headers()
        .map_err(|e| format!("`{}`: {e}", path.display()))?
        .iter()
        .map(str::to_string)
        .collect();
    if got != want {
        return Err(format!(
            "`{}` has the columns {} but this sweep writes {}",
            path.display(),
            got.join(","),
            want.join(",")
        ));
    }
    let k = keys.len();
    let mut rows = Vec::new();
    for (line, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| format!("`{}`: {e}", path.display()))?;
        let at = |col: usize, e: String| {
            format!(
                "`{}` line {}, column {}: {e}",
                path.display(),
                line + 2,
                want[col]
            )
        };
        let f = |col: usize| rec.get(col).unwrap_or("");
        rows.push(RunRow {
            run: parse_u64(f(0)).map_err(|e| at(0, e))?,
            values: (1..=k).map(|c| f(c).to_string()).collect(),
            seed: if f(k + 1).is_empty() {
                None
            } else {
                Some(parse_u64(f(k + 1)).map_err(|e| at(k + 1, e))?)
            },
            converged: parse_bool(f(k + 2)).map_err(|e| at(k + 2, e))?,
            convergence_time: parse_opt(f(k + 3)).map_err(|e| at(k + 3, e))?,
            final_radial_error_max: parse_f64(f(k + 4)).map_err(|e| at(k + 4, e))?,
            final_spacing_error_max: parse_f64(f(k + 5)).map_err(|e| at(k + 5, e))?,
            min_pair_distance: parse_opt(f(k + 6)).map_err(|e| at(k + 6, e))?,
            min_pair_t: parse_opt(f(k + 7)).map_err(|e| at(k + 7, e))?,
            diverged: Some(f(k + 8).to_string()).filter(|s| !s.is_empty()),
            diverged_t: parse_opt(f(k + 9)).map_err(|e| at(k + 9, e))?,
            winding_ok: parse_bool(f(k + 10)).map_err(|e| at(k + 10, e))?,
            steps: parse_u64(f(k + 11)).map_err(|e| at(k + 11, e))?,
            engine: parse_engine(f(k + 12)).map_err(|e| at(k + 12, e))?,
            wall_time_s: parse_f64(f(k + 13)).map_err(|e| at(k + 13, e))?,
        });
    }
    Ok(rows)
}

/// One column's data, for the Parquet writer.
#[cfg(feature = "parquet")]
enum ColumnData {
    Long(Vec<Option<i64>>),
    Double(Vec<Option<f64>>),
    Bool(Vec<bool>),
    Text(Vec<Option<String>>),
}

/// Writes `runs.parquet`: the columns of [`header`]; a varied key's
/// column is DOUBLE when every value is a number (`numeric`), UTF8
/// otherwise; empty fields are nulls.
#[cfg(feature = "parquet")]
pub fn write_parquet(
    path: &Path,
    keys: &[String],
    numeric: &[bool],
    rows: &[RunRow],
) -> Result<(), OutputError> {
    use parquet::basic::{LogicalType, Repetition, Type as Physical};
    use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
    use parquet::file::properties::WriterProperties;
    use parquet::file::writer::SerializedFileWriter;
    use parquet::schema::types::Type;
    use std::sync::Arc;
    let perr = |e: parquet::errors::ParquetError| io(path, e);
    let mut columns: Vec<(String, ColumnData)> = vec![(
        "run".into(),
        ColumnData::Long(rows.iter().map(|r| Some(r.run as i64)).collect()),
    )];
    for (c, key) in keys.iter().enumerate() {
        let data = if numeric.get(c).copied().unwrap_or(false) {
            ColumnData::Double(rows.iter().map(|r| r.values[c].parse().ok()).collect())
        } else {
            ColumnData::Text(rows.iter().map(|r| Some(r.values[c].clone())).collect())
        };
        columns.push((key.clone(), data));
    }
    let d = |f: fn(&RunRow) -> Option<f64>| ColumnData::Double(rows.iter().map(f).collect());
    columns.extend([
        (
            "seed".into(),
            ColumnData::Long(rows.iter().map(|r| r.seed.map(|s| s as i64)).collect()),
        ),
        (
            "converged".into(),
            ColumnData::Bool(rows.iter().map(|r| r.converged).collect()),
        ),
        ("convergence_time".into(), d(|r| r.convergence_time)),
        (
            "final_radial_error_max".into(),
            d(|r| Some(r.final_radial_error_max)),
        ),
        (
            "final_spacing_error_max".into(),
            d(|r| Some(r.final_spacing_error_max)),
        ),
        ("min_pair_distance".into(), d(|r| r.min_pair_distance)),
        ("min_pair_t".into(), d(|r| r.min_pair_t)),
        (
            "diverged".into(),
            ColumnData::Text(rows.iter().map(|r| r.diverged.clone()).collect()),
        ),
        ("diverged_t".into(), d(|r| r.diverged_t)),
        (
            "winding_ok".into(),
            ColumnData::Bool(rows.iter().map(|r| r.winding_ok).collect()),
        ),
        (
            "steps".into(),
            ColumnData::Long(rows.iter().map(|r| Some(r.steps as i64)).collect()),
        ),
        (
            "engine".into(),
            ColumnData::Text(rows.iter().map(|r| Some(r.engine.clone())).collect()),
        ),
        ("wall_time_s".into(), d(|r| Some(r.wall_time_s))),
    ]);
    // Columns that are never empty are REQUIRED, the others OPTIONAL.
    let required = |name: &str| {
        matches!(
            name,
            "run" | "converged" | "winding_ok" | "steps" | "engine" | "wall_time_s"
        )
    };
    let mut fields = Vec::new();
    for (name, data) in &columns {
        let physical = match data {
            ColumnData::Long(_) => Physical::INT64,
            ColumnData::Double(_) => Physical::DOUBLE,
            ColumnData::Bool(_) => Physical::BOOLEAN,
            ColumnData::Text(_) => Physical::BYTE_ARRAY,
        };
        let mut b =
            Type::primitive_type_builder(name, physical).with_repetition(if required(name) {
                Repetition::REQUIRED
            } else {
                Repetition::OPTIONAL
            });
        if matches!(data, ColumnData::Text(_)) {
            b = b.with_logical_type(Some(LogicalType::String));
        }
        fields.push(Arc::new(b.build().map_err(perr)?));
    }
    let schema = Arc::new(
        Type::group_type_builder("runs")
            .with_fields(fields)
            .build()
            .map_err(perr)?,
    );
    let file = std::fs::File::create(path).map_err(|e| io(path, e))?;
    let mut writer =
        SerializedFileWriter::new(file, schema, Arc::new(WriterProperties::builder().build()))
            .map_err(perr)?;
    let mut group = writer.next_row_group().map_err(perr)?;
    let mut k = 0;
    while let Some(mut col) = group.next_column().map_err(perr)? {
        let (name, data) = &columns[k];
        let opt = !required(name);
        fn levels<T: Clone>(v: &[Option<T>]) -> (Vec<T>, Vec<i16>) {
            (
                v.iter().flatten().cloned().collect(),
                v.iter().map(|x| i16::from(x.is_some())).collect(),
            )
        }
        match data {
            ColumnData::Long(v) => {
                let (vals, defs) = levels(v);
                col.typed::<Int64Type>()
                    .write_batch(&vals, opt.then_some(&defs[..]), None)
                    .map_err(perr)?;
            }
            ColumnData::Double(v) => {
                let (vals, defs) = levels(v);
                col.typed::<DoubleType>()
                    .write_batch(&vals, opt.then_some(&defs[..]), None)
                    .map_err(perr)?;
            }
            ColumnData::Bool(v) => {
                col.typed::<BoolType>()
                    .write_batch(v, None, None)
                    .map_err(perr)?;
            }
            ColumnData::Text(v) => {
                let (vals, defs) = levels(v);
                let vals: Vec<ByteArray> =
                    vals.iter().map(|s| ByteArray::from(s.as_str())).collect();
                col.typed::<ByteArrayType>()
                    .write_batch(&vals, opt.then_some(&defs[..]), None)
                    .map_err(perr)?;
            }
        }
        col.close().map_err(perr)?;
        k += 1;
    }
    group.close().map_err(perr)?;
    writer.close().map_err(perr)?;
    Ok(())
}

/// Without the `parquet` feature: a clear error.
#[cfg(not(feature = "parquet"))]
pub fn write_parquet(
    _path: &Path,
    _keys: &[String],
    _numeric: &[bool],
    _rows: &[RunRow],
) -> Result<(), OutputError> {
    Err(OutputError::Unsupported(
        "this formctl was built without Parquet support: rebuild with `--features parquet`".into(),
    ))
}

/// Reads a `runs.parquet` written for `keys` (varied values come back as
/// text; `merge` takes them from the definition).
#[cfg(feature = "parquet")]
pub fn read_parquet(path: &Path, keys: &[String]) -> Result<Vec<RunRow>, String> {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;
    let e = |m: String| format!("`{}`: {m}", path.display());
    let file = std::fs::File::open(path).map_err(|x| e(x.to_string()))?;
    let reader = SerializedFileReader::new(file).map_err(|x| e(x.to_string()))?;
    let want = header(keys);
    let got: Vec<String> = reader
        .metadata()
        .file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    if got != want {
        return Err(e(format!(
            "has the columns {} but this sweep writes {}",
            got.join(","),
            want.join(",")
        )));
    }
    let num = |f: &Field| -> Result<Option<f64>, String> {
        match f {
            Field::Null => Ok(None),
            Field::Double(x) => Ok(Some(*x)),
            other => Err(format!("{other} is not a number")),
        }
    };
    let long = |f: &Field| -> Result<Option<u64>, String> {
        match f {
            Field::Null => Ok(None),
            Field::Long(x) => Ok(Some(*x as u64)),
            other => Err(format!("{other} is not a whole number")),
        }
    };
    let boolean = |f: &Field| -> Result<bool, String> {
        match f {
            Field::Bool(b) => Ok(*b),
            other => Err(format!("{other} is not true or false")),
        }
    };
    let k = keys.len();
    let mut rows = Vec::new();
    for (line, row) in reader
        .get_row_iter(None)
        .map_err(|x| e(x.to_string()))?
        .enumerate()
    {
        let row = row.map_err(|x| e(x.to_string()))?;
        let f: Vec<&Field> = row.get_column_iter().map(|(_, f)| f).collect();
        let at = |c: usize, m: String| e(format!("row {line}, column {}: {m}", want[c]));
        let need = |c: usize, v: Option<f64>| v.ok_or_else(|| at(c, "is empty".into()));
        rows.push(RunRow {
            run: long(f[0])
                .map_err(|m| at(0, m))?
                .ok_or_else(|| at(0, "is empty".into()))?,
            values: (1..=k)
                .map(|c| match f[c] {
                    Field::Str(s) => s.clone(),
                    Field::Double(x) => x.to_string(),
                    other => other.to_string(),
                })
                .collect(),
            seed: long(f[k + 1]).map_err(|m| at(k + 1, m))?,
            converged: boolean(f[k + 2]).map_err(|m| at(k + 2, m))?,
            convergence_time: num(f[k + 3]).map_err(|m| at(k + 3, m))?,
            final_radial_error_max: need(k + 4, num(f[k + 4]).map_err(|m| at(k + 4, m))?)?,
            final_spacing_error_max: need(k + 5, num(f[k + 5]).map_err(|m| at(k + 5, m))?)?,
            min_pair_distance: num(f[k + 6]).map_err(|m| at(k + 6, m))?,
            min_pair_t: num(f[k + 7]).map_err(|m| at(k + 7, m))?,
            diverged: match f[k + 8] {
                Field::Null => None,
                Field::Str(s) => Some(s.clone()),
                other => return Err(at(k + 8, format!("{other} is not text"))),
            },
            diverged_t: num(f[k + 9]).map_err(|m| at(k + 9, m))?,
            winding_ok: boolean(f[k + 10]).map_err(|m| at(k + 10, m))?,
            steps: long(f[k + 11])
                .map_err(|m| at(k + 11, m))?
                .ok_or_else(|| at(k + 11, "is empty".into()))?,
            engine: match f[k + 12] {
                Field::Str(s) => parse_engine(s).map_err(|m| at(k + 12, m))?,
                other => return Err(at(k + 12, format!("{other} is not text"))),
            },
            wall_time_s: need(k + 13, num(f[k + 13]).map_err(|m| at(k + 13, m))?)?,
        });
    }
    Ok(rows)
}

/// Without the `parquet` feature: a clear error.
#[cfg(not(feature = "parquet"))]
pub fn read_parquet(path: &Path, _keys: &[String]) -> Result<Vec<RunRow>, String> {
    Err(format!(
        "`{}`: this formctl was built without Parquet support: rebuild with `--features parquet`",
        path.display()
    ))
}
