//! The ensemble engine: many small formations at once, one run per SIMD
//! lane.
//!
//! One run of a few agents is one chain of dependent operations per step
//! (an `atan2`, a `tanh`, a division), so it is bound by latency, not by
//! the CPU's throughput (BENCHMARKS.md). A study is thousands of such runs.
//! Here [`RUNS`] runs that share a shape (the agent count, the graph, the
//! mode and the angle-error mode; gains, formation, weights, speed limit,
//! period, duration and target may differ) are packed so that each lane
//! holds one run: for agent `i` a block of its `x` over the runs, the same
//! for `y` and every edge's `alphahat`. Every operation is then
//! elementwise over a block, every load a whole vector, and one run's
//! chain of latencies is hidden behind the others'.
//!
//! * **Sampled** ([`sampled`]): the runs step in lockstep, sample `k` of
//!   every run at once; a run that lands on the target, runs away or ends
//!   is masked from then on (its lane keeps computing, its state is no
//!   longer stored) and reported at its own time.
//! * **Continuous** ([`continuous`]): each lane has its own adaptive
//!   Dormand-Prince 5(4) step (its own size, acceptance, error norm, dense
//!   output at its record times); a lane whose run ends takes the next run
//!   of its batch.
//!
//! **Exactness.** A lane computes the single-run fast engine's operations
//! in the same order (the lane functions of `fast::lanes` are shared; the
//! integrator's combinations, error norm and dense output are written in
//! its order, the norm summed in its eight interleaved partial sums), so
//! every run's report is the single-run engine's, bit for bit, whatever
//! the SIMD level, the lane it lands in or the runs beside it; only
//! [`RunReport::engine`] says `"ensemble"`. The tests compare the two.
//!
//! [`uncovered`] says which runs it takes: those the fast engine covers
//! (so every exclusion of [`fast::uncovered`] carries over), of at most
//! [`MAX_AGENTS`] agents, and in continuous mode with our Dormand-Prince,
//! the continuous angle error, no speed limit and no waypoint corners.

mod continuous;
mod metrics;
mod sampled;

use super::fast;
use super::simd::{Block, Kernel, SimdLevel};
use super::{RunReport, Simulation};
use crate::config::{EngineChoice, Method, Mode};
use crate::error::SimError;
use crate::variants::AngleError;
use std::sync::atomic::{AtomicBool, Ordering};

/// Runs per block: one AVX-512 register of `f64`, two AVX2 ones.
pub const RUNS: usize = 8;

/// The most agents a run on the ensemble may have. From about two blocks
/// of agents on, one run fills the SIMD lanes by itself and its step is no
/// longer a single chain, so the single-run engine does as well; and an
/// ensemble's state grows as agents x runs (see BENCHMARKS.md).
pub const MAX_AGENTS: usize = 32;

/// Runs a continuous batch takes through its [`RUNS`] lanes: a lane whose
/// run ends takes the next, so lanes whose runs take fewer steps do not
/// wait for the slowest one.
pub const CONTINUOUS_BATCH: usize = 4 * RUNS;

/// Why the ensemble does not take `sim` (`None` when it does).
pub fn uncovered(sim: &Simulation) -> Option<String> {
    if let Some(what) = fast::uncovered(sim) {
        return Some(format!("the fast engine does not cover {what}"));
    }
    if sim.config().engine == EngineChoice::Reference {
        return Some("simulation.engine = \"reference\"".into());
    }
    let n = sim.problem().agents();
    if n > MAX_AGENTS {
        return Some(format!(
            "{n} agents, more than the ensemble's {MAX_AGENTS} (one run fills the SIMD lanes)"
        ));
    }
    if let Mode::Continuous { .. } = sim.config().mode {
        if sim.config().method != Method::Dopri5 {
            return Some(format!(
                "simulation.method = \"{}\" (the ensemble integrates by formctl's Dormand-Prince 5(4))",
                sim.config().method.name()
            ));
        }
        let v = &sim.variants().law;
        if v.angle_error != AngleError::Continuous {
            return Some(format!(
                "controller.angle_error = \"{}\" in continuous mode (its branch switches are located run by run)",
                v.angle_error.name()
            ));
        }
        if v.max_speed.is_some() {
            return Some(
                "a speed limit in continuous mode (the clipped law depends on the target's velocity at each stage)".into(),
            );
        }
        if !sim.target().breakpoints(sim.config().duration).is_empty() {
            return Some(
                "a waypoint target's corners in continuous mode (the integration restarts at each)"
                    .into(),
            );
        }
    }
    None
}

/// Whether `a` and `b` may share a batch (both covered, see [`uncovered`]):
/// the same mode, agent count, graph and angle-error mode; in continuous
/// mode also the same target, duration and record times (shared by the
/// lanes' records).
pub fn fits(a: &Simulation, b: &Simulation) -> bool {
    let (ca, cb) = (a.config(), b.config());
    let same_graph = {
        let (ea, eb) = (
            a.problem().topology().edges(),
            b.problem().topology().edges(),
        );
        a.problem().agents() == b.problem().agents()
            && ea.len() == eb.len()
            && ea.iter().zip(eb).all(|(x, y)| (x.i, x.j) == (y.i, y.j))
    };
    let shared = same_graph
        && ca.mode.name() == cb.mode.name()
        && a.variants().law.angle_error == b.variants().law.angle_error;
    match ca.mode {
        Mode::Sampled { .. } => shared,
        Mode::Continuous { .. } => {
            shared
                && a.target() == b.target()
                && ca.duration == cb.duration
                && ca.output_interval == cb.output_interval
        }
    }
}

/// How many runs like `sim` one batch takes: [`RUNS`] in sampled mode,
/// [`CONTINUOUS_BATCH`] in continuous mode.
pub fn batch_size(sim: &Simulation) -> usize {
    match sim.config().mode {
        Mode::Sampled { .. } => RUNS,
        Mode::Continuous { .. } => CONTINUOUS_BATCH,
    }
}

/// Runs a batch of simulations that [`fits`] together, each covered by the
/// ensemble (see [`uncovered`]; at most [`batch_size`] of them): their
/// reports in order, or `None` when `cancel` was set before they finished.
/// A run the ensemble cannot take is refused (its entry an error).
pub fn run(
    sims: &[&Simulation],
    cancel: Option<&AtomicBool>,
) -> Option<Vec<Result<RunReport, SimError>>> {
    let Some(first) = sims.first() else {
        return Some(Vec::new());
    };
    let refused = |s: &Simulation| {
        let why = uncovered(s).or_else(|| {
            (!fits(first, s)).then(|| "a run of another shape than the batch's first".into())
        });
        why.map(|why| SimError::Unsupported {
            field: "simulation.engine".into(),
            reason: format!("the ensemble engine does not take this run: {why}"),
        })
    };
    if let Some(e) = sims.iter().find_map(|s| refused(s)) {
        return Some(sims.iter().map(|_| Err(e.clone())).collect());
    }
    let level = SimdLevel::current();
    match first.config().mode {
        Mode::Sampled { .. } => sims
            .chunks(RUNS)
            .map(|chunk| level.run(sampled::Batch::<RUNS>::new(chunk, cancel)))
            .try_fold(Vec::with_capacity(sims.len()), |mut all, part| {
                all.extend(part?);
                Some(all)
            }),
        Mode::Continuous { .. } => level.run(continuous::Batch::<RUNS>::new(sims, cancel)),
    }
}

/// Marks one iteration of a loop over agents, edges or state components
/// whose body works on whole blocks of lanes. Without it LLVM, having
/// unrolled the body's loop over the lanes, vectorises the outer loop
/// instead, across components with strided loads and inserts (seen in the
/// continuous ensemble's combinations and dense output: a third of its
/// time in scalar loads); a compiler fence (no instruction: it only keeps
/// the compiler from merging iterations) leaves each iteration's block
/// operations as the level's vectors.
#[inline(always)]
fn per_block() {
    std::sync::atomic::compiler_fence(std::sync::atomic::Ordering::SeqCst);
}

/// A lane mask as bits: all ones in the lanes `on`, zeros elsewhere.
#[inline(always)]
fn mask<const L: usize>(on: &[bool; L]) -> [u64; L] {
    std::array::from_fn(|l| u64::from(on[l]).wrapping_neg())
}

/// `new` in the lanes of `mask`, `old` in the others, by their bits: a
/// blend of the level's vectors (a select on a `bool` per lane stayed
/// scalar).
#[inline(always)]
fn blend<const L: usize>(mask: &[u64; L], new: &Block<L>, old: &Block<L>) -> Block<L> {
    let mut out = [0.0; L];
    for l in 0..L {
        out[l] = f64::from_bits((new[l].to_bits() & mask[l]) | (old[l].to_bits() & !mask[l]));
    }
    out
}

/// The graph every lane of a batch shares, as the lane loops read it:
/// edge `k` is agent `src[k]` measuring agent `dst[k]`, agent `i`'s edges
/// are `offsets[i]..offsets[i + 1]`, and `one_edge_each` when edge `k` is
/// agent `k`'s only one (the paper's ring: the two passes fuse).
struct Graph {
    n: usize,
    src: Vec<usize>,
    dst: Vec<usize>,
    offsets: Vec<usize>,
    one_edge_each: bool,
}

impl Graph {
    /// The graph of `sim` (every run of a batch has it, see [`fits`]).
    fn of(sim: &Simulation) -> Graph {
        let t = sim.problem().topology();
        let (n, edges) = (t.agents(), t.edges());
        Graph {
            n,
            src: edges.iter().map(|e| e.i).collect(),
            dst: edges.iter().map(|e| e.j).collect(),
            offsets: t.offsets().to_vec(),
            one_edge_each: edges.len() == n && edges.iter().enumerate().all(|(k, e)| e.i == k),
        }
    }
}

/// Whether every weight of every run is 1 (the lanes then multiply by
/// none).
fn unit_weights(sims: &[&Simulation]) -> bool {
    sims.iter().all(|s| {
        s.problem()
            .topology()
            .edges()
            .iter()
            .all(|e| e.weight == 1.0)
    })
}

/// Whether the batch was cancelled (checked every few steps).
fn cancelled(cancel: Option<&AtomicBool>) -> bool {
    cancel.is_some_and(|c| c.load(Ordering::Relaxed))
}

// A batch is a [`Kernel`], so that the whole of it is compiled for the
// SIMD level (its blocks of [`RUNS`] lanes are then that level's vectors).
impl<const L: usize> Kernel for sampled::Batch<'_, L> {
    type Output = Option<Vec<Result<RunReport, SimError>>>;
    #[inline(always)]
    fn run(self) -> Self::Output {
        self.run_all()
    }
}

impl<const L: usize> Kernel for continuous::Batch<'_, L> {
    type Output = Option<Vec<Result<RunReport, SimError>>>;
    #[inline(always)]
    fn run(self) -> Self::Output {
        self.run_all()
    }
}
