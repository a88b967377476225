//! The documentation states what the shipped files hold.

use formctl_scenario::scenario::{PAPER_CONTINUOUS, parse_scenario};
use formctl_sim::{InitialSpec, Region};
use std::path::Path;

fn read(rel: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("cannot read {}: {e}", p.display()))
}

/// docs/scenario.md's example is `paper-continuous.toml` without its
/// comments: the same scenario once resolved.
#[test]
fn the_scenario_docs_example_is_the_shipped_paper_scenario() {
    let docs = read("docs/scenario.md");
    let example = docs
        .split("## Example\n\n```toml\n")
        .nth(1)
        .and_then(|t| t.split("```").next())
        .expect("docs/scenario.md has a ## Example TOML block");
    let shipped = parse_scenario(PAPER_CONTINUOUS).unwrap();
    let documented = parse_scenario(example).unwrap();
    assert_eq!(documented.to_resolved_toml(), shipped.to_resolved_toml());
    // And the table of shipped scenarios quotes its square.
    let InitialSpec::Random {
        region: Region::Square { half_width },
        seed,
        ..
    } = shipped.initial_spec()
    else {
        panic!("paper-continuous.toml starts in a random square");
    };
    let row = docs
        .lines()
        .find(|l| l.starts_with("| `paper-continuous.toml` |"))
        .expect("the shipped-scenarios table lists paper-continuous.toml");
    assert!(
        row.contains(&format!("half-width {half_width}, seed {seed}")),
        "{row}"
    );
}
