//! The one SIMD abstraction of the fast engines.
//!
//! Kernels are written as plain loops over blocks of [`LANES`] `f64`s
//! (`[f64; LANES]`, or a multiple of it up to [`MAX_BLOCK`], [`Block`]:
//! the sampled engine's swarms use several vectors per block), with
//! branch-free bodies, which LLVM vectorises. A
//! kernel is a value implementing [`Kernel`]; [`SimdLevel::run`] calls it
//! from a function compiled for the chosen instruction set, so the same
//! source becomes AVX-512, AVX2 or portable (SSE2 on x86-64) code, chosen at
//! run time from what the CPU has.
//!
//! **The level never changes a result.** Rust does not contract `a * b + c`
//! into a fused multiply-add, every operation the kernels use (`+ - * /`,
//! `sqrt`, `floor`, comparisons, selects, bit casts) is exactly rounded
//! whatever the vector width, and the transcendental functions are the
//! branch-free ones of [`super::math`], evaluated by the same code in every
//! lane and in the scalar tail. So every level gives the same bits; the
//! tests run each available level and compare.
//!
//! The engines take the best level the CPU has, but AVX2 rather than
//! AVX-512 for a run of one block of agents ([`SimdLevel::for_len`]: its
//! step is a chain of latencies, and 512-bit divisions take longer).
//! `FORMCTL_SIMD=portable|avx2|avx512` forces a level (capped at what the
//! CPU supports) whatever the size, for tests and for measuring what SIMD
//! buys.

/// The block width of the kernels: 8 doubles, one AVX-512 register or two
/// AVX2 registers.
pub const LANES: usize = 8;

/// The widest block a kernel uses (the sampled engine's swarms at
/// AVX-512, see `fast::sampled::run`): arrays loaded in blocks are padded
/// to a multiple of it.
pub const MAX_BLOCK: usize = 4 * LANES;

/// A block of `B` lanes (a multiple of [`LANES`], at most [`MAX_BLOCK`]).
pub type Block<const B: usize> = [f64; B];

/// One block of [`LANES`].
pub type Lanes = Block<LANES>;

/// The instruction sets a kernel can be compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SimdLevel {
    /// The target's baseline (SSE2 on x86-64; whatever the target has
    /// elsewhere).
    Portable,
    /// AVX2 with FMA available (FMA is never used implicitly; see the module
    /// notes).
    Avx2,
    /// AVX-512 (F, DQ, VL).
    Avx512,
}

/// A computation to be compiled for each [`SimdLevel`]. `run` must be
/// `#[inline(always)]`, as must everything it calls that should be
/// vectorised, so that it is compiled inside the level's function.
pub trait Kernel {
    /// What the kernel returns.
    type Output;
    /// Runs it.
    fn run(self) -> Self::Output;
}

impl SimdLevel {
    /// Every level, lowest first.
    pub const ALL: [SimdLevel; 3] = [SimdLevel::Portable, SimdLevel::Avx2, SimdLevel::Avx512];

    /// `"portable"`, `"avx2"` or `"avx512"`.
    pub fn name(self) -> &'static str {
        match self {
            SimdLevel::Portable => "portable",
            SimdLevel::Avx2 => "avx2",
            SimdLevel::Avx512 => "avx512",
        }
    }

    /// Whether this CPU can run code of this level.
    pub fn is_supported(self) -> bool {
        match self {
            SimdLevel::Portable => true,
            #[cfg(target_arch = "x86_64")]
            // The level's functions are compiled with FMA enabled too.
            SimdLevel::Avx2 => {
                std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "x86_64")]
            SimdLevel::Avx512 => {
                std::is_x86_feature_detected!("avx512f")
                    && std::is_x86_feature_detected!("avx512dq")
                    && std::is_x86_feature_detected!("avx512vl")
                    && std::is_x86_feature_detected!("avx2")
                    && std::is_x86_feature_detected!("fma")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// Every level this CPU supports, lowest first.
    pub fn supported() -> Vec<SimdLevel> {
        Self::ALL.into_iter().filter(|l| l.is_supported()).collect()
    }

    /// The best supported level, or the one `FORMCTL_SIMD` names (lowered
    /// to the best supported one if the CPU lacks it). Detected once.
    pub fn detect() -> SimdLevel {
        Self::detected().0
    }

    /// [`SimdLevel::detect`], and whether `FORMCTL_SIMD` named the level.
    fn detected() -> (SimdLevel, bool) {
        static LEVEL: std::sync::OnceLock<(SimdLevel, bool)> = std::sync::OnceLock::new();
        *LEVEL.get_or_init(|| {
            let best = Self::ALL
                .into_iter()
                .rev()
                .find(|l| l.is_supported())
                .unwrap_or(SimdLevel::Portable);
            match std::env::var("FORMCTL_SIMD").ok().as_deref() {
                Some("portable") => (SimdLevel::Portable, true),
                Some("avx2") => (best.min(SimdLevel::Avx2), true),
                Some("avx512") => (best, true),
                _ => (best, false),
            }
        })
    }

    /// The level the engines use now: the one [`set_override`] set, else
    /// [`SimdLevel::detect`].
    pub fn current() -> SimdLevel {
        match OVERRIDE.load(std::sync::atomic::Ordering::Relaxed) {
            1 => SimdLevel::Portable,
            2 => SimdLevel::Avx2,
            3 => SimdLevel::Avx512,
            _ => SimdLevel::detect(),
        }
    }

    /// The level for a run whose kernels work on `len` lanes (agents, or
    /// state components) and are latency-bound up to `latency_max` of
    /// them: [`SimdLevel::current`], but AVX2 instead of AVX-512 for such a
    /// small run, unless a level was forced ([`set_override`],
    /// `FORMCTL_SIMD`), which is then used whatever the size.
    ///
    /// A small run's step is a chain of dependent operations on one or two
    /// vectors, and on AVX-512 its divisions and square roots take longer
    /// in a 512-bit register (about 23 cycles against 13-15 in a 256-bit
    /// one on recent Xeons). Measured here (interleaved runs pinned to one
    /// core, AVX-512 -> AVX2): the continuous baseline's N = 7 125-135 ->
    /// 107-113 µs and the paper's continuous run 2.37 -> 2.04-2.18 ms;
    /// sampled N = 7 and the paper's sampled run within the noise;
    /// from 12 agents on, AVX-512 as fast or faster. Since the level never
    /// changes a result, the choice is speed only.
    pub fn for_len(len: usize, latency_max: usize) -> SimdLevel {
        let forced = OVERRIDE.load(std::sync::atomic::Ordering::Relaxed) != 0 || Self::detected().1;
        Self::current().capped_for(forced, len <= latency_max)
    }

    /// [`SimdLevel::for_len`]'s rule: AVX-512 becomes AVX2 for a
    /// latency-bound run unless the level was forced.
    fn capped_for(self, forced: bool, latency_bound: bool) -> SimdLevel {
        if self == SimdLevel::Avx512 && latency_bound && !forced {
            SimdLevel::Avx2
        } else {
            self
        }
    }

    /// Runs `kernel` compiled for this level. Falls back to the portable
    /// code when the CPU does not support the level (so it is always safe).
    #[inline(always)]
    pub fn run<K: Kernel>(self, kernel: K) -> K::Output {
        #[cfg(target_arch = "x86_64")]
        {
            if self == SimdLevel::Avx512 && self.is_supported() {
                // SAFETY: the CPU supports every feature the function enables.
                return unsafe { run_avx512(kernel) };
            }
            if self == SimdLevel::Avx2 && self.is_supported() {
                // SAFETY: as above.
                return unsafe { run_avx2(kernel) };
            }
        }
        kernel.run()
    }
}

static OVERRIDE: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(0);

/// Makes every engine use `level` from now on, process-wide (`None`: back to
/// detection). For tests and benchmarks that compare levels; since the level
/// never changes a result, other runs are affected in speed only.
pub fn set_override(level: Option<SimdLevel>) {
    let v = match level {
        None => 0,
        Some(SimdLevel::Portable) => 1,
        Some(SimdLevel::Avx2) => 2,
        Some(SimdLevel::Avx512) => 3,
    };
    OVERRIDE.store(v, std::sync::atomic::Ordering::Relaxed);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
unsafe fn run_avx512<K: Kernel>(kernel: K) -> K::Output {
    kernel.run()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_avx2<K: Kernel>(kernel: K) -> K::Output {
    kernel.run()
}

/// Applies `f` to a slice block by block: full blocks of [`LANES`] directly,
/// the last partial block through a zero-padded copy, so every element is
/// computed by the same (vectorised) code.
#[inline(always)]
pub fn map_blocks<const IN: usize, const OUT: usize>(
    len: usize,
    inputs: [&[f64]; IN],
    outputs: [&mut [f64]; OUT],
    mut f: impl FnMut(&[Lanes; IN], &mut [Lanes; OUT]),
) {
    let mut outputs = outputs;
    let mut start = 0;
    let mut inb = [[0.0; LANES]; IN];
    let mut outb = [[0.0; LANES]; OUT];
    while start < len {
        let width = LANES.min(len - start);
        for (b, s) in inb.iter_mut().zip(inputs.iter()) {
            if width < LANES {
                *b = [0.0; LANES];
            }
            b[..width].copy_from_slice(&s[start..start + width]);
        }
        f(&inb, &mut outb);
        for (b, s) in outb.iter().zip(outputs.iter_mut()) {
            s[start..start + width].copy_from_slice(&b[..width]);
        }
        start += width;
    }
}

#[cfg(test)]
mod tests {
    use super::SimdLevel;

    #[test]
    fn only_an_unforced_avx512_gives_way_to_avx2_on_a_small_run() {
        for level in SimdLevel::ALL {
            for forced in [false, true] {
                // A large run keeps its level.
                assert_eq!(level.capped_for(forced, false), level);
                let small = level.capped_for(forced, true);
                let want = if level == SimdLevel::Avx512 && !forced {
                    SimdLevel::Avx2
                } else {
                    level
                };
                assert_eq!(small, want, "{level:?}, forced {forced}");
            }
        }
    }
}
