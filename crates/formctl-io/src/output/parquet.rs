//! `trajectory.parquet` (feature `parquet`; without it, a clear error).

use super::OutputError;
#[cfg(feature = "parquet")]
use super::io_err;
use formctl_sim::Recording;
#[cfg(feature = "parquet")]
use std::fs::File;
use std::path::Path;

/// The trajectory as Parquet: columns `t` (double), `agent` (int32), `x`,
/// `y` (double), one row per agent per record, agent 0 the target.
#[cfg(feature = "parquet")]
pub fn write_trajectory_parquet(path: &Path, rec: &Recording) -> Result<(), OutputError> {
    use parquet::data_type::{DoubleType, Int32Type};
    use parquet::file::properties::WriterProperties;
    use parquet::file::writer::SerializedFileWriter;
    use parquet::schema::parser::parse_message_type;
    use std::sync::Arc;
    let robot = rec.robot.as_ref();
    let message = if robot.is_some() {
        "message trajectory { REQUIRED DOUBLE t; REQUIRED INT32 agent; REQUIRED DOUBLE x; REQUIRED DOUBLE y; OPTIONAL DOUBLE axle_x; OPTIONAL DOUBLE axle_y; OPTIONAL DOUBLE theta; }"
    } else {
        "message trajectory { REQUIRED DOUBLE t; REQUIRED INT32 agent; REQUIRED DOUBLE x; REQUIRED DOUBLE y; }"
    };
    let schema =
        Arc::new(parse_message_type(message).map_err(|e| OutputError::Unsupported(e.to_string()))?);
    let perr = |e: parquet::errors::ParquetError| OutputError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let file = File::create(path).map_err(io_err(path))?;
    let mut writer =
        SerializedFileWriter::new(file, schema, Arc::new(WriterProperties::builder().build()))
            .map_err(perr)?;
    let rows = rec.len() * (rec.agents + 1);
    let mut t = Vec::with_capacity(rows);
    let mut agent = Vec::with_capacity(rows);
    let mut x = Vec::with_capacity(rows);
    let mut y = Vec::with_capacity(rows);
    // Unicycles: the axle and heading columns, null on the target's rows.
    let (mut ax, mut ay, mut th, mut def) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for r in 0..rec.len() {
        t.push(rec.t[r]);
        agent.push(0i32);
        x.push(rec.target[r].x);
        y.push(rec.target[r].y);
        def.push(0i16);
        for i in 0..rec.agents {
            let p = rec.position(r, i);
            t.push(rec.t[r]);
            agent.push(i as i32 + 1);
            x.push(p.x);
            y.push(p.y);
            if let Some(rb) = robot {
                let k = r * rec.agents + i;
                ax.push(rb.axle[k].x);
                ay.push(rb.axle[k].y);
                th.push(rb.theta[k]);
                def.push(1i16);
            }
        }
    }
    let mut group = writer.next_row_group().map_err(perr)?;
    let mut col = 0;
    while let Some(mut c) = group.next_column().map_err(perr)? {
        match col {
            1 => c
                .typed::<Int32Type>()
                .write_batch(&agent, None, None)
                .map_err(perr)?,
            k @ 4..=6 => c
                .typed::<DoubleType>()
                .write_batch(
                    match k {
                        4 => &ax,
                        5 => &ay,
                        _ => &th,
                    },
                    Some(&def),
                    None,
                )
                .map_err(perr)?,
            k => c
                .typed::<DoubleType>()
                .write_batch(
                    match k {
                        0 => &t,
                        2 => &x,
                        _ => &y,
                    },
                    None,
                    None,
                )
                .map_err(perr)?,
        };
        c.close().map_err(perr)?;
        col += 1;
    }
    group.close().map_err(perr)?;
    writer.close().map_err(perr)?;
    Ok(())
}

/// Without the `parquet` feature: a clear error.
#[cfg(not(feature = "parquet"))]
pub fn write_trajectory_parquet(_path: &Path, _rec: &Recording) -> Result<(), OutputError> {
    Err(OutputError::Unsupported(
        "this formctl was built without Parquet support: rebuild with `--features parquet` (cargo install --path crates/formctl-cli --features parquet)".into(),
    ))
}
