//! Portable seeded pseudo-random numbers.
//!
//! The generator is xoshiro256** (Blackman & Vigna, 2018), its 256-bit state filled with four
//! consecutive outputs of SplitMix64 started from the user's `u64` seed — the seeding that the
//! xoshiro authors recommend. Both are defined purely by 64-bit integer arithmetic, so the
//! integer stream is identical on every platform.
//!
//! [`Rng::uniform`] takes the top 53 bits of an output and scales them by 2^-53, which is exact
//! in IEEE-754 double precision. [`Rng::normal`] uses the Marsaglia polar method with
//! [`libm::log`] and `f64::sqrt`: `sqrt` is correctly rounded by IEEE-754 (so it is the same
//! everywhere), and `libm` is a pure-Rust port of musl's libm compiled into this crate, so its
//! logarithm gives the same bits on every machine and Rust version. `f64::ln` from std would
//! call the platform's libm and is *not* guaranteed to be reproducible; do not use it here.
//! All arithmetic is plain `+ - * /` (no fused multiply-add), so the same seed gives the same
//! bits everywhere.

/// One step of SplitMix64 (Steele, Lea & Flood 2014; Vigna's reference `splitmix64.c`):
/// advances `state` and returns the next output.
pub fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// xoshiro256** generator with a cached second normal deviate (the polar method makes two).
#[derive(Debug, Clone, PartialEq)]
pub struct Rng {
    s: [u64; 4],
    spare_normal: Option<f64>,
}

impl Rng {
    /// Seeds the state with four consecutive SplitMix64 outputs of `seed`.
    /// (SplitMix64 is a bijection of its counter, so the state is never all zero.)
    pub fn new(seed: u64) -> Self {
        let mut sm = seed;
        let s = [
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
        ];
        Rng {
            s,
            spare_normal: None,
        }
    }

    /// Builds a generator from a raw xoshiro256** state (must not be all zero; an all-zero
    /// state is replaced by the seeding of `Rng::new(0)`).
    pub fn from_state(s: [u64; 4]) -> Self {
        if s == [0; 4] {
            return Rng::new(0);
        }
        Rng {
            s,
            spare_normal: None,
        }
    }

    /// Next 64-bit output of xoshiro256** (reference `xoshiro256starstar.c`).
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform deviate in [0, 1): the top 53 bits of [`Rng::next_u64`] times 2^-53 (exact).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }

    /// Standard normal deviate (mean 0, variance 1), Marsaglia polar method.
    ///
    /// Draws `u = 2 U1 - 1`, `v = 2 U2 - 1` until `0 < s = u^2 + v^2 < 1`, then
    /// `m = sqrt(-2 log(s) / s)` (with [`libm::log`]) and returns `u * m`, keeping `v * m`
    /// for the next call. Calls alternate: odd calls draw uniforms, even calls return the spare.
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare_normal.take() {
            return z;
        }
        loop {
            let u = 2.0 * self.uniform() - 1.0;
            let v = 2.0 * self.uniform() - 1.0;
            let s = u * u + v * v;
            if s > 0.0 && s < 1.0 {
                let m = f64::sqrt(-2.0 * libm::log(s) / s);
                self.spare_normal = Some(v * m);
                return u * m;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_reference_seed_zero() {
        // Vigna's splitmix64.c with x = 0.
        let mut s = 0u64;
        assert_eq!(splitmix64(&mut s), 0xe220_a839_7b1d_cdaf);
        assert_eq!(splitmix64(&mut s), 0x6e78_9e6a_a1b9_65f4);
        assert_eq!(splitmix64(&mut s), 0x06c4_5d18_8009_454f);
        assert_eq!(splitmix64(&mut s), 0xf88b_b8a8_724c_81ec);
    }

    #[test]
    fn xoshiro_reference_state_1234() {
        // xoshiro256starstar.c with s = {1, 2, 3, 4}.
        let mut r = Rng::from_state([1, 2, 3, 4]);
        let expected: [u64; 10] = [
            11520,
            0,
            1509978240,
            1215971899390074240,
            1216172134540287360,
            607988272756665600,
            16172922978634559625,
            8476171486693032832,
            10595114339597558777,
            2904607092377533576,
        ];
        for e in expected {
            assert_eq!(r.next_u64(), e);
        }
    }
}
