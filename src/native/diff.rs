//! The differencer: y(t) = sum_{i=0..D} (-1)^i C(D, i) tau(t - i), valid once D + 1 samples of
//! one segment (and one buffer) have been seen.
//!
//! With the transient gate (`--gate`) the block has a third input, `Restart`: TRUE when the gate
//! shut out the previous call's difference. The window then restarts at the previous sample, as a
//! boundary flag on that sample would have restarted it (`Run := 2`: the previous sample and this
//! one), so y is valid again on the D-th sample after the shut one. The gate decides only after this block has
//! computed y, and IEC lets nothing outside an FB write its state: the decision reaches the block
//! as an input of its next call (a restart of the same call would need a second call or a write
//! of `Diff.Run` from outside). Run becomes 1 on the shut sample when a boundary flag is there
//! and 2 one call later with Restart: every later Y and Valid is the same.

use super::real::Real;
use super::shift::ShiftRegister;
use super::state::Dump;
use crate::plan::Plan;

/// Mirrors the generated `<Prefix>_Diff` block.
#[derive(Clone, Debug)]
pub struct Differencer<F: Real> {
    /// D.
    d: usize,
    /// tau(t) .. tau(t - D); `Tau[0]` is the newest.
    pub tau: ShiftRegister<F>,
    /// Samples since the last segment start, saturating at D + 1.
    pub run: i32,
    /// Output y(t) (0.0 while not valid).
    pub y: F,
    /// Output: y(t) is a valid difference.
    pub valid: bool,
}

impl<F: Real> Differencer<F> {
    /// A zero-initialised differencer, as a PLC instance starts.
    pub fn new(plan: &Plan) -> Self {
        let d = plan.d;
        assert!((1..=MAX_D).contains(&d), "D = {d} outside 1..={MAX_D}");
        for (k, t) in plan.diff_terms.iter().enumerate() {
            // The terms `difference::<D>` is compiled with are the plan's.
            let (c, negative) = term(d, k + 1);
            assert_eq!(
                (t.index, t.magnitude, t.negative),
                (k + 1, (c != 1).then_some(c as i64), negative)
            );
        }
        Differencer {
            d,
            tau: ShiftRegister::new(plan.tau_len),
            run: 0,
            y: F::ZERO,
            valid: false,
        }
    }

    /// D, the difference order.
    #[inline]
    pub fn order(&self) -> usize {
        self.d
    }

    /// One sample. `boundary` is TRUE on the first sample of a new segment (or buffer).
    #[inline]
    pub fn step(&mut self, x: F, boundary: bool) {
        self.step_restart(x, boundary, false);
    }

    /// One sample with the gate's `restart` input: TRUE when the previous difference was shut
    /// out, so the window restarts at the previous sample (`boundary` takes precedence).
    #[inline]
    pub fn step_restart(&mut self, x: F, boundary: bool, restart: bool) {
        self.y = if self.advance(x, boundary, restart) {
            let tau = self.tau.words();
            match self.d {
                1 => difference::<F, 1>(tau),
                2 => difference::<F, 2>(tau),
                3 => difference::<F, 3>(tau),
                4 => difference::<F, 4>(tau),
                5 => difference::<F, 5>(tau),
                6 => difference::<F, 6>(tau),
                7 => difference::<F, 7>(tau),
                d => unreachable!("D = {d} (checked in Differencer::new)"),
            }
        } else {
            F::ZERO
        };
    }

    /// [`Differencer::step`] compiled for this block's D (`D == self.d`), so a caller that runs
    /// many samples chooses the D once, not per sample.
    #[inline(always)]
    pub fn step_d<const D: usize>(&mut self, x: F, boundary: bool) {
        debug_assert_eq!(D, self.d);
        self.y = if self.advance(x, boundary, false) {
            difference::<F, D>(self.tau.words())
        } else {
            F::ZERO
        };
    }

    /// The shift, the window count and `Valid`; true when y is to be computed.
    #[inline(always)]
    fn advance(&mut self, x: F, boundary: bool, restart: bool) -> bool {
        // Tau[i] := Tau[i - 1], i = D down to 1; Tau[0] := x.
        self.tau.push(x);
        if boundary {
            self.run = 1;
        } else if restart {
            // WINDOW >= 2 (D >= 1): the previous sample and this one.
            self.run = 2;
        } else if self.run < self.tau.size() as i32 {
            self.run += 1;
        }
        self.valid = self.run == self.tau.size() as i32;
        self.valid
    }
}

/// The largest D ([`crate::params::DIFF_ORDER`]).
const MAX_D: usize = 7;

/// Term k of the D-th difference (the factor of `Tau[k]`): C(D, k) and whether it is negative.
fn term(d: usize, k: usize) -> (u64, bool) {
    TERMS[d][k]
}

/// `TERMS[D][k]`: C(D, k) and (-1)^k < 0, for D up to [`MAX_D`], evaluated by the compiler.
const TERMS: [[(u64, bool); MAX_D + 1]; MAX_D + 1] = {
    let mut t = [[(0, false); MAX_D + 1]; MAX_D + 1];
    let mut d = 0;
    while d <= MAX_D {
        let mut c = 1u64;
        let mut k = 0;
        while k <= d {
            t[d][k] = (c, k % 2 == 1);
            c = c * (d - k) as u64 / (k + 1) as u64;
            k += 1;
        }
        d += 1;
    }
    t
};

/// `Tau[0] - 4.0 * Tau[1] + 6.0 * Tau[2] ... + Tau[D]` (D = 4) as the ST and C print it, term by
/// term in order, a factor of 1 not multiplied; compiled per D, so the terms are constants.
#[inline(always)]
fn difference<F: Real, const D: usize>(tau: &[F]) -> F {
    let tau = &tau[..=D];
    let mut y = tau[0];
    for k in 1..=D {
        let (c, negative) = term(D, k);
        let t = if c == 1 {
            tau[k]
        } else {
            F::from_f64(c as f64) * tau[k]
        };
        y = if negative { y - t } else { y + t };
    }
    y
}

impl<F: Real> Dump for Differencer<F> {
    fn dump(&self, prefix: &str, out: &mut Vec<(String, u64)>) {
        out.push((format!("{prefix}Y"), self.y.bits()));
        out.push((format!("{prefix}Valid"), self.valid as u64));
        for (i, t) in self.tau.words().iter().enumerate() {
            out.push((format!("{prefix}Tau[{i}]"), t.bits()));
        }
        out.push((format!("{prefix}Run"), self.run as i64 as u64));
    }
}
