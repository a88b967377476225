//! `view.html` of a sweep directory: the summary's per-point tables and
//! the runs table, each run with the `formctl run` command that
//! regenerates it (runs keep no directories of their own), drawn by
//! [`formctl_viz::viewer::sweep_html`].

use super::plan::Plan;
use super::summary::{Tally, description, engines_line, measured_table, predicted_table};
use super::table::{RunRow, header};
use formctl_viz::viewer::{SweepPage, SweepRow, SweepTable};

/// The base scenario's file in a sweep directory (see
/// [`super::SweepDefinition::base_toml`]).
pub const BASE_FILE: &str = "base.toml";

/// At most this many runs are listed on the page (the first, in run
/// order); `runs.csv` has them all.
pub const MAX_PAGE_RUNS: usize = 5_000;

/// `arg` as one shell word: as it is when it holds only characters no
/// shell treats specially, else in single quotes.
pub fn shell_word(arg: &str) -> String {
    let plain = !arg.is_empty()
        && arg
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-.,:/=+@%".contains(c));
    if plain {
        arg.to_string()
    } else {
        format!("'{}'", arg.replace('\'', r"'\''"))
    }
}

/// The command that regenerates run `k` with every output of `formctl run`,
/// run in the sweep directory: `formctl run base.toml --set KEY=VALUE ...
/// --out run-K`, the overrides those of the run, in order.
pub fn run_command(plan: &Plan, k: u64) -> String {
    let mut words = vec!["formctl".to_string(), "run".into(), BASE_FILE.into()];
    for set in plan.definition.run_overrides(k) {
        words.push("--set".into());
        words.push(shell_word(&set));
    }
    words.push("--out".into());
    words.push(format!("run-{k}"));
    words.join(" ")
}

fn table((columns, cells): (Vec<String>, Vec<Vec<String>>), title: &str) -> SweepTable {
    SweepTable {
        title: title.into(),
        columns,
        rows: cells
            .into_iter()
            .map(|cells| SweepRow {
                cells,
                link: None,
                command: None,
            })
            .collect(),
    }
}

/// The page of the finished rows: what the sweep is, the figures drawn
/// (`figures`, PNG names), the measured and the predicted table per grid
/// point as `summary.md` has them, and the first [`MAX_PAGE_RUNS`] runs
/// with the columns of `runs.csv` but `wall_time_s` (so the page is the
/// same bytes for the same sweep, sharded or not) and each run's command.
pub fn sweep_page(plan: &Plan, rows: &[RunRow], complete: bool, figures: &[String]) -> SweepPage {
    page_of_tally(plan, &Tally::from_rows(plan, rows), complete, figures)
}

/// [`sweep_page`] from a [`Tally`] of the rows (which keeps the first
/// [`MAX_PAGE_RUNS`]).
pub fn page_of_tally(plan: &Plan, tally: &Tally, complete: bool, figures: &[String]) -> SweepPage {
    let def = &plan.definition;
    let stats = tally.point_stats();
    let rows = &tally.first;
    let total = tally.rows as usize;
    let mut notes = Vec::new();
    if !complete {
        notes.push(format!(
            "INCOMPLETE: {} of {} runs finished (the sweep was interrupted); every number below is over the finished runs only.",
            total,
            plan.runs()
        ));
    }
    notes.push(description(plan).replace('`', ""));
    for w in &plan.warnings {
        notes.push(format!("Warning, {} run(s): {}", w.runs, w.first));
    }
    let keys: Vec<String> = def.vary.iter().map(|v| v.key.clone()).collect();
    let mut columns = header(&keys);
    columns.pop(); // wall_time_s, the one machine-dependent column
    let listed = rows.len().min(MAX_PAGE_RUNS);
    notes.push(format!("Engines: {}.", engines_line(plan, tally)));
    notes.push(format!(
        "Runs keep no directories: each run's command, run in this directory, regenerates it with every output of formctl run (trajectory, errors, metrics, figures, animation and viewer); {BASE_FILE} is the sweep's base scenario, and the run measures what its row says, bit for bit. runs.csv has every column of every run, wall_time_s included.{}",
        if listed < total {
            format!(" The first {listed} of {total} runs are listed here.")
        } else {
            String::new()
        }
    ));
    let runs = SweepTable {
        title: "Runs".into(),
        columns,
        rows: rows[..listed]
            .iter()
            .map(|r| {
                let mut cells = r.fields();
                cells.pop();
                SweepRow {
                    cells,
                    link: None,
                    command: Some(run_command(plan, r.run)),
                }
            })
            .collect(),
    };
    SweepPage {
        title: format!("Sweep {}", def.name().unwrap_or("sweep")),
        notes,
        figures: figures.to_vec(),
        tables: vec![
            table(measured_table(plan, &stats), "Measured, per grid point"),
            table(
                predicted_table(plan, &stats, false),
                "What the theorems predict, beside what was measured",
            ),
            runs,
        ],
    }
}
