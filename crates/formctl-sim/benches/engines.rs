//! Engine benchmarks (filled with the engines).
fn main() {}
