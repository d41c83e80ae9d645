//! Hot loops compiled for AVX where the CPU has it, chosen at run time, so one binary runs on
//! any x86_64 and is faster where it can be.
//!
//! The bits do not change: AVX encodes the same IEEE operations (three operands instead of a
//! copy and an update, four f64 lanes instead of two, each lane on its own), and nothing is
//! fused: FMA is not enabled and Rust never contracts a product and a sum. The callers'
//! tests compare the two builds bit for bit (`oriv::avx_and_baseline_updates_are_the_same`,
//! `suitability::periodic_matches_the_loop_per_lag`).
//!
//! Measured (callgrind and GNU time, README *Performance*): the ORIV update takes a fifth fewer
//! instructions, and `camgen analyze` took 6 % less time side by side.

/// Proof that the CPU runs AVX instructions: made only by [`Avx::detect`].
#[derive(Clone, Copy, Debug)]
pub struct Avx(());

impl Avx {
    /// The token where the CPU has AVX (never off x86_64).
    pub fn detect() -> Option<Avx> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            return Some(Avx(()));
        }
        None
    }

    /// `f()`, compiled for AVX. Only what is inlined into it is: mark the closure and what it
    /// calls `#[inline(always)]` (callgrind shows the closure's instructions under `run_avx`).
    #[inline(always)]
    pub fn run<R>(self, f: impl FnOnce() -> R) -> R {
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: an `Avx` exists only where the CPU has AVX (`detect`), the one
            // requirement of calling a `target_feature(enable = "avx")` function.
            unsafe { run_avx(f) }
        }
        #[cfg(not(target_arch = "x86_64"))]
        f()
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn run_avx<R>(f: impl FnOnce() -> R) -> R {
    f()
}

/// `f()` through [`Avx::run`] with a token, as it is without.
#[inline(always)]
pub fn run<R>(avx: Option<Avx>, f: impl FnOnce() -> R) -> R {
    match avx {
        Some(a) => a.run(f),
        None => f(),
    }
}
