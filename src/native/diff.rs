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
    /// Per term of [`Plan::diff_terms`], i.e. of `Tau[1]` .. `Tau[D]` in order: its magnitude
    /// as F (None when it is 1) and sign.
    terms: Vec<(Option<F>, bool)>,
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
        Differencer {
            terms: plan
                .diff_terms
                .iter()
                .enumerate()
                .map(|(k, t)| {
                    assert_eq!(t.index, k + 1, "the terms follow Tau[1] .. Tau[D]");
                    (t.magnitude.map(|c| F::from_f64(c as f64)), t.negative)
                })
                .collect(),
            tau: ShiftRegister::new(plan.tau_len),
            run: 0,
            y: F::ZERO,
            valid: false,
        }
    }

    /// One sample. `boundary` is TRUE on the first sample of a new segment (or buffer).
    pub fn step(&mut self, x: F, boundary: bool) {
        self.step_restart(x, boundary, false);
    }

    /// One sample with the gate's `restart` input: TRUE when the previous difference was shut
    /// out, so the window restarts at the previous sample (`boundary` takes precedence).
    pub fn step_restart(&mut self, x: F, boundary: bool, restart: bool) {
        // Tau[i] := Tau[i - 1], i = D down to 1; Tau[0] := x.
        self.tau.push(x);
        if boundary {
            self.run = 1;
        } else if restart {
            // WINDOW >= 2 (D >= 1): the previous sample and this one.
            self.run = 2;
        } else if self.run < self.tau.len() as i32 {
            self.run += 1;
        }
        self.valid = self.run == self.tau.len() as i32;
        self.y = if self.valid {
            // As the ST and C print it: Tau[0] - 4.0 * Tau[1] + 6.0 * Tau[2] ... + Tau[D].
            let tau = self.tau.words();
            let mut y = tau[0];
            for (&(mag, negative), &tau) in self.terms.iter().zip(&tau[1..]) {
                let t = match mag {
                    Some(c) => c * tau,
                    None => tau,
                };
                y = if negative { y - t } else { y + t };
            }
            y
        } else {
            F::ZERO
        };
    }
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
