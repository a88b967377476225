//! The writers: what they write reads back as the recording.

use formctl_io::output::{write_errors_csv, write_trajectory_csv};
use formctl_io::scenario::paper_scenario;
use formctl_sim::Recording;

fn recorded() -> (formctl_io::scenario::Scenario, Recording) {
    let s = paper_scenario(true);
    let sim = formctl_io::runner::simulation(&s).unwrap();
    let mut rec = Recording::default();
    sim.run(&mut rec).unwrap();
    (s, rec)
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("formctl-io-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn trajectory_csv_reads_back_bit_for_bit() {
    let (_, rec) = recorded();
    let dir = scratch("csv");
    let path = dir.join("trajectory.csv");
    write_trajectory_csv(&path, &rec).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,agent,x,y"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), rec.len() * (rec.agents + 1));
    for (k, row) in rows.iter().enumerate() {
        let (r, a) = (k / (rec.agents + 1), k % (rec.agents + 1));
        assert_eq!(row[0].to_bits(), rec.t[r].to_bits());
        assert_eq!(row[1] as usize, a);
        let p = if a == 0 {
            rec.target[r]
        } else {
            rec.position(r, a - 1)
        };
        assert_eq!(
            (row[2].to_bits(), row[3].to_bits()),
            (p.x.to_bits(), p.y.to_bits())
        );
    }
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn errors_csv_is_the_recording_minus_the_formation() {
    let (s, rec) = recorded();
    let dir = scratch("errors");
    let path = dir.join("errors.csv");
    write_errors_csv(&path, &rec, &s).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let n = rec.agents;
    let edges = s.problem().topology().edges();
    assert_eq!(header.len(), 1 + n + edges.len() + 1);
    assert_eq!(header[0], "t");
    assert_eq!(header[n + edges.len() + 1], "min_pair_distance");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), rec.len(), "one row per record");
    let radii = s.problem().formation().radii();
    let spacing = s.problem().formation().spacing();
    for (r, v) in rows.iter().enumerate() {
        assert_eq!(v[0].to_bits(), rec.t[r].to_bits(), "row {r}: t");
        for i in 0..n {
            let expected = (rec.position(r, i) - rec.target[r]).norm() - radii[i];
            assert_eq!(
                v[1 + i].to_bits(),
                expected.to_bits(),
                "row {r}: agent {}",
                i + 1
            );
        }
        for (k, d) in spacing.iter().enumerate() {
            assert_eq!(
                v[1 + n + k].to_bits(),
                (rec.alphahat(r, k) - d).to_bits(),
                "row {r}: edge {k}"
            );
        }
        // The closest pair of the record, by brute force here.
        let mut closest = f64::INFINITY;
        for i in 0..n {
            for j in i + 1..n {
                closest = closest.min((rec.position(r, i) - rec.position(r, j)).norm());
            }
        }
        assert_eq!(
            v[1 + n + spacing.len()],
            closest,
            "row {r}: min_pair_distance"
        );
    }
    std::fs::remove_dir_all(dir).ok();
}

/// With the `parquet` feature (the default): the Parquet trajectory holds
/// the recording, row for row and bit for bit, under the columns `t,
/// agent, x, y` (DOUBLE, INT32, DOUBLE, DOUBLE). `scripts/test-all` fails
/// when this test did not run.
#[cfg(feature = "parquet")]
#[test]
fn trajectory_parquet_reads_back() {
    use parquet::basic::Type as Physical;
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;
    let (_, rec) = recorded();
    assert!(rec.len() > 100 && rec.agents == 7);
    let dir = scratch("parquet");
    let path = dir.join("trajectory.parquet");
    formctl_io::output::write_trajectory_parquet(&path, &rec).unwrap();
    let reader = SerializedFileReader::new(std::fs::File::open(&path).unwrap()).unwrap();
    let schema = reader.metadata().file_metadata().schema_descr();
    let columns: Vec<(String, Physical)> = schema
        .columns()
        .iter()
        .map(|c| (c.name().to_string(), c.physical_type()))
        .collect();
    assert_eq!(
        columns,
        [
            ("t".to_string(), Physical::DOUBLE),
            ("agent".to_string(), Physical::INT32),
            ("x".to_string(), Physical::DOUBLE),
            ("y".to_string(), Physical::DOUBLE),
        ]
    );
    assert_eq!(
        reader.metadata().file_metadata().num_rows(),
        (rec.len() * (rec.agents + 1)) as i64
    );
    let mut count = 0;
    for (k, row) in reader.get_row_iter(None).unwrap().enumerate() {
        let row = row.unwrap();
        let (r, a) = (k / (rec.agents + 1), k % (rec.agents + 1));
        let cols: Vec<&Field> = row.get_column_iter().map(|(_, f)| f).collect();
        let p = if a == 0 {
            rec.target[r]
        } else {
            rec.position(r, a - 1)
        };
        assert_eq!(cols[0], &Field::Double(rec.t[r]));
        assert_eq!(cols[1], &Field::Int(a as i32));
        assert_eq!(cols[2], &Field::Double(p.x));
        assert_eq!(cols[3], &Field::Double(p.y));
        count += 1;
    }
    assert_eq!(count, rec.len() * (rec.agents + 1));
    std::fs::remove_dir_all(dir).ok();
}

/// `metrics.json` as the run writes it (streamed, the per-agent arrays
/// straight from the metrics) is byte for byte the pretty-printed value
/// that `metrics_json` builds (what Python's `res.metrics` and the viewer
/// get), on a run that converges, one that diverges (a non-finite number
/// becomes `null`) and the resolved scenario streamed the same way.
#[test]
fn streamed_metrics_and_scenario_are_the_built_ones() {
    use formctl_io::output::{metrics_json, write_json, write_metrics_json};
    let dir = scratch("stream");
    for (k, sets) in [vec![], vec!["simulation.period=0.3".to_string()]]
        .into_iter()
        .enumerate()
    {
        let s = formctl_io::scenario::parse_scenario_with_overrides(
            formctl_io::scenario::PAPER_SAMPLED,
            &sets,
        )
        .unwrap();
        let sim = formctl_io::runner::simulation(&s).unwrap();
        let report = sim.run(&mut formctl_sim::engine::NoObserver).unwrap();
        assert_eq!(report.divergence.is_some(), k == 1, "run {k}");
        let (a, b) = (
            dir.join(format!("a{k}.json")),
            dir.join(format!("b{k}.json")),
        );
        write_metrics_json(&a, &s, &report, 0.25).unwrap();
        let built = metrics_json(&s, &report, 0.25);
        write_json(&b, &built).unwrap();
        let streamed = std::fs::read(&a).unwrap();
        assert_eq!(
            String::from_utf8_lossy(&streamed),
            String::from_utf8_lossy(&std::fs::read(&b).unwrap())
        );
        let back: serde_json::Value = serde_json::from_slice(&streamed).unwrap();
        assert_eq!(back["final"]["radius"].as_array().unwrap().len(), 7);
        assert_eq!(back["final"]["spacing_error"].as_array().unwrap().len(), 7);
        let mut text = Vec::new();
        s.write_resolved_toml(&mut text).unwrap();
        assert_eq!(String::from_utf8(text).unwrap(), s.to_resolved_toml());
    }
}
