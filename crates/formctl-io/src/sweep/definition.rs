//! `sweep.toml`: the base scenario document and the sweep over it, read
//! from a scenario file (or an earlier `sweep.toml`) with the command line's
//! `--set`, `--mode`, `--vary` and `--seeds`, and written back so that
//! running it again gives the same bytes.

use super::spec::{self, Seeds, Shard, Spacing, Vary};
use crate::scenario::{ScenarioError, ScenarioErrors, apply_override, apply_overrides};
use toml::{Table, Value};

/// Keys `[sweep]` may hold. Only `vary` and `seeds` are read back; the
/// others record the outcome and are ignored when the file is run again.
const SWEEP_KEYS: &[&str] = &[
    "formctl_version",
    "rule",
    "points",
    "runs",
    "seeds",
    "vary",
    "shard",
    "complete",
    "runs_done",
];

/// A sweep: the base scenario document and what varies.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepDefinition {
    /// The base scenario as a raw TOML document, with the command line's
    /// `--set` and `--mode` folded in and `simulation.mode` written out.
    /// Each run's scenario is this document with the run's overrides (see
    /// [`SweepDefinition::run_overrides`]), validated like `formctl run`.
    pub base: Table,
    /// The varied keys, in the order of their `--vary` (the grid is their
    /// cartesian product, the last key varying fastest).
    pub vary: Vec<Vary>,
    /// `--seeds A..B`, if given.
    pub seeds: Option<Seeds>,
}

/// What the command line says about a sweep.
#[derive(Debug, Clone, Default)]
pub struct SweepArgs {
    /// `--set KEY=VALUE`, in order.
    pub sets: Vec<String>,
    /// `--mode`, as `continuous` or `sampled`.
    pub mode: Option<String>,
    /// `--vary KEY=SPEC`, in order.
    pub vary: Vec<String>,
    /// `--seeds A..B`.
    pub seeds: Option<String>,
}

/// What a written `sweep.toml` (or a shard's `sweep.K-of-N.toml`) records
/// besides the definition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SweepStatus {
    /// The shard, in a shard's file.
    pub shard: Option<Shard>,
    /// Whether every run (of the shard) finished.
    pub complete: bool,
    /// How many runs finished.
    pub runs_done: u64,
}

impl SweepDefinition {
    /// Reads a sweep from the text of a scenario file or a `sweep.toml`,
    /// with the command line's arguments. A `[sweep]` table in the file
    /// gives varied keys and seeds; a `--vary` of the same key replaces
    /// the file's values, a new key is appended, and `--seeds` replaces the
    /// file's seeds. Every error names its key (`--vary`, `--seeds`, the
    /// varied key, or the scenario key).
    pub fn parse(text: &str, args: &SweepArgs) -> Result<SweepDefinition, ScenarioErrors> {
        let mut base = apply_overrides(text, &[])?;
        let file_sweep = base.remove("sweep");
        let mut errors = Vec::new();
        for s in &args.sets {
            if let Err(e) = apply_override(&mut base, s) {
                errors.push(e);
            }
        }
        if let Some(m) = &args.mode
            && let Err(e) = apply_override(&mut base, &format!("simulation.mode={m}"))
        {
            errors.push(e);
        }
        let (mut vary, mut seeds) = match &file_sweep {
            None => (Vec::new(), None),
            Some(Value::Table(t)) => match read_sweep_table(&base, t) {
                Ok(v) => v,
                Err(e) => {
                    errors.extend(e);
                    (Vec::new(), None)
                }
            },
            Some(_) => {
                errors.push(ScenarioError::new("sweep", "must be a table [sweep]"));
                (Vec::new(), None)
            }
        };
        let mut given: Vec<String> = Vec::new();
        for arg in &args.vary {
            match spec::parse_vary(&base, arg) {
                Ok(v) if given.contains(&v.key) => errors.push(ScenarioError::new(
                    v.key.clone(),
                    "is varied twice: give each key one --vary",
                )),
                Ok(v) => {
                    given.push(v.key.clone());
                    match vary.iter_mut().find(|w| w.key == v.key) {
                        Some(w) => *w = v,
                        None => vary.push(v),
                    }
                }
                Err(e) => errors.push(e),
            }
        }
        if let Some(s) = &args.seeds {
            match spec::parse_seeds(s) {
                Ok(s) => seeds = Some(s),
                Err(e) => errors.push(e),
            }
        }
        if !errors.is_empty() {
            return Err(ScenarioErrors(errors));
        }
        Ok(SweepDefinition { base, vary, seeds })
    }

    /// Grid points: the product of the value counts (1 with nothing
    /// varied).
    pub fn points(&self) -> u64 {
        self.vary
            .iter()
            .map(|v| v.values.len() as u64)
            .fold(1u64, |a, b| a.saturating_mul(b))
    }

    /// Seeds per grid point (1 without `--seeds`).
    pub fn seeds_per_point(&self) -> u64 {
        self.seeds.map_or(1, |s| s.count())
    }

    /// Every run: points times seeds.
    pub fn runs(&self) -> u64 {
        self.points().saturating_mul(self.seeds_per_point())
    }

    /// The value index of every varied key at grid point `p` (the last key
    /// varies fastest).
    pub fn point_indices(&self, mut p: u64) -> Vec<usize> {
        let mut idx = vec![0; self.vary.len()];
        for (slot, v) in idx.iter_mut().zip(&self.vary).rev() {
            let n = v.values.len() as u64;
            *slot = (p % n) as usize;
            p /= n;
        }
        idx
    }

    /// Run `k`'s grid point and seed: point `k / S`, seed `A + k % S` with
    /// `S` seeds per point (no seed without `--seeds`).
    pub fn run_point(&self, k: u64) -> (u64, Option<u64>) {
        let s = self.seeds_per_point();
        (k / s, self.seeds.map(|seeds| seeds.start + k % s))
    }

    /// Run `k`'s overrides, in the order they are applied to the base: each
    /// varied key of its point, then `initial.random.seed`.
    pub fn run_overrides(&self, k: u64) -> Vec<String> {
        let (p, seed) = self.run_point(k);
        let mut out: Vec<String> = self
            .point_indices(p)
            .iter()
            .zip(&self.vary)
            .map(|(&i, v)| v.assignment(i))
            .collect();
        if let Some(s) = seed {
            out.push(format!("initial.random.seed={s}"));
        }
        out
    }

    /// The scenario's name.
    pub fn name(&self) -> Option<&str> {
        self.base.get("name").and_then(Value::as_str)
    }

    /// The base document split into its top-level values and its tables
    /// (TOML writes the values first).
    fn base_parts(&self) -> (Table, Table) {
        let mut top = Table::new();
        let mut tables = Table::new();
        for (k, v) in &self.base {
            if v.is_table() {
                tables.insert(k.clone(), v.clone());
            } else {
                top.insert(k.clone(), v.clone());
            }
        }
        (top, tables)
    }

    /// The text of `base.toml`: the base scenario document alone, a
    /// scenario file `formctl run` reads; with run `k`'s overrides
    /// ([`SweepDefinition::run_overrides`]) as `--set` it runs run `k`.
    pub fn base_toml(&self) -> String {
        let (top, tables) = self.base_parts();
        let mut out = String::from(BASE_HEADER);
        out.push_str(&toml::to_string(&top).unwrap_or_default());
        out.push('\n');
        out.push_str(&toml::to_string(&tables).unwrap_or_default());
        out
    }

    /// The text of `sweep.toml` (or of a shard's file, with `status.shard`).
    /// The layout is fixed and floats are written in their shortest
    /// round-trip form, so [`SweepDefinition::parse`] of the text gives the
    /// same definition and writing it again the same bytes.
    pub fn to_toml(&self, status: &SweepStatus) -> String {
        let mut sweep = Table::new();
        sweep.insert(
            "formctl_version".into(),
            Value::String(env!("CARGO_PKG_VERSION").into()),
        );
        sweep.insert("rule".into(), Value::String(RULE.into()));
        sweep.insert("points".into(), Value::Integer(self.points() as i64));
        sweep.insert("runs".into(), Value::Integer(self.runs() as i64));
        if let Some(s) = self.seeds {
            let mut t = Table::new();
            t.insert("start".into(), Value::Integer(s.start as i64));
            t.insert("end".into(), Value::Integer(s.end as i64));
            sweep.insert("seeds".into(), Value::Table(t));
        }
        if let Some(sh) = status.shard {
            sweep.insert(
                "shard".into(),
                Value::String(format!("{}/{}", sh.index, sh.count)),
            );
        }
        sweep.insert("complete".into(), Value::Boolean(status.complete));
        sweep.insert("runs_done".into(), Value::Integer(status.runs_done as i64));
        let vary: Vec<Value> = self
            .vary
            .iter()
            .map(|v| {
                let mut t = Table::new();
                t.insert("key".into(), Value::String(v.key.clone()));
                t.insert("spacing".into(), Value::String(v.spacing.as_str().into()));
                t.insert("values".into(), Value::Array(v.values.clone()));
                Value::Table(t)
            })
            .collect();
        if !vary.is_empty() {
            sweep.insert("vary".into(), Value::Array(vary));
        }
        let (top, tables) = self.base_parts();
        let mut wrapped = Table::new();
        wrapped.insert("sweep".into(), Value::Table(sweep));
        let mut out = String::from(HEADER);
        out.push_str(&toml::to_string(&top).unwrap_or_default());
        out.push('\n');
        out.push_str(&toml::to_string(&wrapped).unwrap_or_default());
        out.push_str("\n# The base scenario (the file's, with --set and --mode folded in).\n");
        out.push_str(&toml::to_string(&tables).unwrap_or_default());
        out
    }
}

const HEADER: &str = "\
# A sweep resolved by formctl. `formctl sweep THIS_FILE` runs it again and
# gives the same bytes (runs.csv's wall_time_s excepted).
";

const BASE_HEADER: &str = "\
# The base scenario of a sweep (its sweep.toml's, with --set and --mode folded
# in). `formctl run base.toml --set KEY=VALUE ...` with a run's overrides runs
# that run; view.html lists each run's command.
";

/// How run `k` is made, as `sweep.toml` records it.
pub const RULE: &str = "run k is grid point k / S with seed A + k % S (S = B - A seeds of --seeds A..B; no seed without --seeds); grid point p takes value p_i of each varied key i, the last key varying fastest; the run's scenario is the base document below with each varied key set to its value, in order, then initial.random.seed set to the seed (the stream stays as the base has it), validated like formctl run";

/// The status recorded in a `sweep.toml` text (`None` when the file has
/// no `[sweep]` table or the status keys cannot be read).
pub fn read_status(text: &str) -> Option<SweepStatus> {
    let table: Table = text.parse().ok()?;
    let sweep = table.get("sweep")?.as_table()?;
    let shard = match sweep.get("shard") {
        None => None,
        Some(v) => Some(spec::parse_shard(v.as_str()?).ok()?),
    };
    Some(SweepStatus {
        shard,
        complete: sweep.get("complete")?.as_bool()?,
        runs_done: sweep.get("runs_done")?.as_integer()? as u64,
    })
}

fn read_sweep_table(
    base: &Table,
    t: &Table,
) -> Result<(Vec<Vary>, Option<Seeds>), Vec<ScenarioError>> {
    let mut errors = Vec::new();
    for k in t.keys() {
        if !SWEEP_KEYS.contains(&k.as_str()) {
            errors.push(ScenarioError::new(
                format!("sweep.{k}"),
                format!("unknown key: [sweep] holds {}", SWEEP_KEYS.join(", ")),
            ));
        }
    }
    let seeds = match t.get("seeds") {
        None => None,
        Some(v) => {
            let get = |k: &str| {
                v.as_table()
                    .and_then(|t| t.get(k))
                    .and_then(Value::as_integer)
            };
            match (get("start"), get("end")) {
                (Some(a), Some(b)) => match spec::parse_seeds(&format!("{a}..{b}")) {
                    Ok(s) => Some(s),
                    Err(e) => {
                        errors.push(ScenarioError::new("sweep.seeds", e.message));
                        None
                    }
                },
                _ => {
                    errors.push(ScenarioError::new(
                        "sweep.seeds",
                        "must be { start = A, end = B }, whole numbers",
                    ));
                    None
                }
            }
        }
    };
    let mut vary: Vec<Vary> = Vec::new();
    if let Some(v) = t.get("vary") {
        let Some(items) = v.as_array() else {
            errors.push(ScenarioError::new(
                "sweep.vary",
                "must be an array of tables [[sweep.vary]]",
            ));
            return Err(errors);
        };
        for (k, item) in items.iter().enumerate() {
            let field = format!("sweep.vary[{k}]");
            let Some(item) = item.as_table() else {
                errors.push(ScenarioError::new(field, "must be a table"));
                continue;
            };
            let key = item.get("key").and_then(Value::as_str);
            let values = item.get("values").and_then(Value::as_array);
            let spacing = item
                .get("spacing")
                .and_then(Value::as_str)
                .and_then(Spacing::parse);
            let (Some(key), Some(values), Some(spacing)) = (key, values, spacing) else {
                errors.push(ScenarioError::new(
                    field,
                    "needs key (a string), spacing (\"list\", \"linear\" or \"log\") and values (an array)",
                ));
                continue;
            };
            if vary.iter().any(|w| w.key == key) {
                errors.push(ScenarioError::new(
                    key,
                    "is varied twice: give each key one [[sweep.vary]]",
                ));
                continue;
            }
            match Vary::list(base, key, values.clone()) {
                Ok(v) => vary.push(Vary { spacing, ..v }),
                Err(e) => errors.push(e),
            }
        }
    }
    if errors.is_empty() {
        Ok((vary, seeds))
    } else {
        Err(errors)
    }
}
