//! Helpers shared by the CLI tests: running the real binary, scratch
//! directories, the shipped scenarios, JSON and CSV readers.

use serde_json::Value;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

/// What one invocation of `formctl` produced.
#[derive(Debug)]
pub struct Output {
    /// The exit code (`-1` if killed by a signal).
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

impl Output {
    /// Panics with the whole output unless the exit code is `code`; also
    /// checks that the process did not panic.
    #[track_caller]
    pub fn expect_code(&self, code: i32) -> &Self {
        assert_eq!(
            self.code, code,
            "expected exit code {code}, got {}\n--- stdout\n{}\n--- stderr\n{}",
            self.code, self.stdout, self.stderr
        );
        self.no_panic()
    }

    /// Panics if stdout or stderr shows a Rust panic.
    #[track_caller]
    pub fn no_panic(&self) -> &Self {
        assert!(
            !self.stderr.contains("panicked") && !self.stdout.contains("panicked"),
            "formctl panicked:\n--- stdout\n{}\n--- stderr\n{}",
            self.stdout,
            self.stderr
        );
        self
    }

    /// Panics unless stderr contains every fragment.
    #[track_caller]
    pub fn stderr_has(&self, fragments: &[&str]) -> &Self {
        for f in fragments {
            assert!(
                self.stderr.contains(f),
                "stderr does not contain {f:?}:\n{}",
                self.stderr
            );
        }
        self
    }

    /// stdout parsed as JSON.
    #[track_caller]
    pub fn json(&self) -> Value {
        serde_json::from_str(&self.stdout).unwrap_or_else(|e| {
            panic!(
                "stdout is not JSON ({e}):\n{}\n--- stderr\n{}",
                self.stdout, self.stderr
            )
        })
    }
}

/// The path of the `formctl` binary built for these tests.
pub fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_formctl")
}

/// Runs `formctl` with `args` in `cwd` (the crate directory if `None`).
pub fn formctl_in<S: AsRef<std::ffi::OsStr>>(cwd: Option<&Path>, args: &[S]) -> Output {
    let mut cmd = Command::new(bin());
    cmd.args(args);
    cmd.current_dir(cwd.unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR"))));
    // Never a terminal here, but make sure no colour or width surprises.
    cmd.env("NO_COLOR", "1");
    let out = cmd.output().expect("cannot start formctl");
    Output {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// Runs `formctl` with `args`.
pub fn formctl<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Output {
    formctl_in(None, args)
}

/// The workspace's `scenarios/` directory.
pub fn scenarios_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

/// A shipped scenario by file stem (`paper-sampled`).
pub fn shipped(stem: &str) -> PathBuf {
    let p = scenarios_dir().join(format!("{stem}.toml"));
    assert!(p.is_file(), "no shipped scenario {}", p.display());
    p
}

/// A scratch directory unique to a test and this process, removed when
/// dropped unless the test is failing (so that its files can be looked at).
pub struct Scratch {
    pub dir: PathBuf,
}

impl Scratch {
    /// A fresh, empty directory named after the test.
    pub fn new(test: &str) -> Scratch {
        let dir =
            std::env::temp_dir().join(format!("formctl-cli-test-{}-{test}", std::process::id()));
        if dir.exists() {
            std::fs::remove_dir_all(&dir).expect("cannot clear the scratch directory");
        }
        std::fs::create_dir_all(&dir).expect("cannot create the scratch directory");
        Scratch { dir }
    }

    /// A path inside the scratch directory (not created).
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Writes a file inside the scratch directory and returns its path.
    pub fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.path(name);
        std::fs::write(&p, text).expect("cannot write a scratch file");
        p
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

/// A valid three-agent scenario, small and fast, that the bad-input tests
/// break one key at a time. Line numbers matter to the syntax tests:
/// `lambda` is on line 4.
pub const BASE: &str = r#"name = "t-base"

[controller]
lambda = 0.5
gamma = 1.0
mu = -1.0
c = 1.1

[formation]
radii = [1.0, 1.5, 2.0]
angles = [0.0, 2.0, 4.0]

[topology]
measures = [[1, 2], [2, 3], [3, 1]]

[target]
motion = "static"
start = [0.0, 0.0]

[initial]
positions = [[1.0, 0.5], [-1.0, 1.0], [0.5, -2.0]]

[simulation]
mode = "continuous"
duration = 1.0
"#;

/// [`BASE`] with the first occurrence of `old` replaced by `new` (which
/// must be there: a typo in a test must not silently test the base).
#[track_caller]
pub fn base_with(old: &str, new: &str) -> String {
    assert!(BASE.contains(old), "the base scenario has no {old:?}");
    BASE.replacen(old, new, 1)
}

/// The keys of a JSON object.
#[track_caller]
pub fn keys(v: &Value) -> BTreeSet<String> {
    v.as_object()
        .unwrap_or_else(|| panic!("not a JSON object: {v}"))
        .keys()
        .cloned()
        .collect()
}

/// A set of strings.
pub fn set(items: &[&str]) -> BTreeSet<String> {
    items.iter().map(|s| s.to_string()).collect()
}

/// Panics unless the object `v` has exactly the keys `expected`.
#[track_caller]
pub fn assert_keys(v: &Value, expected: &[&str], what: &str) {
    assert_eq!(keys(v), set(expected), "the keys of {what}: {v:#}");
}

/// Reads a JSON file.
#[track_caller]
pub fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{} is not JSON: {e}", path.display()))
}

/// A CSV file as its header and rows of fields (no quoting: formctl writes
/// numbers only).
pub struct Csv {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Csv {
    /// Reads a CSV file.
    #[track_caller]
    pub fn read(path: &Path) -> Csv {
        let text = std::fs::read_to_string(path)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
        let mut lines = text.lines();
        let header = lines
            .next()
            .unwrap_or_else(|| panic!("{} is empty", path.display()))
            .split(',')
            .map(str::to_string)
            .collect::<Vec<_>>();
        let rows: Vec<Vec<String>> = lines
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect();
        for (k, r) in rows.iter().enumerate() {
            assert_eq!(
                r.len(),
                header.len(),
                "{} row {} has {} fields, the header {}",
                path.display(),
                k + 1,
                r.len(),
                header.len()
            );
        }
        Csv { header, rows }
    }

    /// The index of a column.
    #[track_caller]
    pub fn column(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header))
    }

    /// A field as a number.
    #[track_caller]
    pub fn num(&self, row: usize, col: usize) -> f64 {
        let f = &self.rows[row][col];
        f.parse()
            .unwrap_or_else(|_| panic!("row {row} column {col}: {f:?} is not a number"))
    }
}

/// The largest difference of a coordinate between two `trajectory.csv`
/// files, which must hold the same rows (the same times and agents).
#[track_caller]
pub fn largest_position_difference(a: &Path, b: &Path) -> f64 {
    let (a, b) = (Csv::read(a), Csv::read(b));
    assert_eq!(a.header, ["t", "agent", "x", "y"]);
    assert_eq!(a.header, b.header);
    assert_eq!(a.rows.len(), b.rows.len(), "the same rows");
    let mut d = 0.0f64;
    for r in 0..a.rows.len() {
        assert_eq!(a.rows[r][..2], b.rows[r][..2], "row {r}: time and agent");
        for c in [2, 3] {
            d = d.max((a.num(r, c) - b.num(r, c)).abs());
        }
    }
    d
}

/// Whether two floats agree to round-off.
pub fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
}

/// A JSON number, or a panic naming `what`.
#[track_caller]
pub fn f(v: &Value, what: &str) -> f64 {
    v.as_f64()
        .unwrap_or_else(|| panic!("{what} is not a number: {v}"))
}

/// The PNG file signature.
pub const PNG_SIGNATURE: &[u8] = b"\x89PNG\r\n\x1a\n";
