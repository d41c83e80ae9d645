//! The native reference implementation, generic over REAL (`f32`) and LREAL (`f64`).
//!
//! Each struct mirrors one generated block variable for variable ([`Differencer`] is
//! `<Prefix>_Diff`, [`Oriv`] is `<Prefix>_Oriv`, [`Sampler`] and [`Buffer`] are
//! `<Prefix>_Sampler` and `<Prefix>_Buffer`, [`Assess`] is `<Prefix>_Assess`, [`Monitor`] is
//! `<Prefix>_Monitor`), so that [`Dump`] can name every state word as the ST does.
//!
//! # The canonical operation order
//!
//! The native code, the ST templates and the C templates all follow this, to the letter; it is
//! what makes them agree bit for bit. All arithmetic is in the block's float type F (REAL or
//! LREAL), one IEEE operation at a time, no fused multiply-add. Indices are 0-based.
//!
//! **No trap.** No operation may raise FE_INVALID or FE_DIVBYZERO, and none FE_OVERFLOW for
//! accepted samples. A value that may be NaN meets only `=` first (`x = x` is FALSE only for
//! NaN and is a quiet predicate); ordered comparisons and arithmetic follow only when it is a
//! number. "x within L" means `x = x AND ABS(x) <= L` (C: one helper `<prefix>_within`).
//! Every quotient is bounded before it is formed, by a multiplication test on its operands.
//! GUARD is 2^58 (REAL) or 2^120 (LREAL); SAMPLE_LIMIT is the largest power of two L with
//! N (2^D L)^2 <= GUARD, so a difference is within 2^D L and the energy sum, R and rho stay
//! within GUARD without a check.
//!
//! **Sums.** Every inner product `sum_k a[k] * b[k]` starts from `0.0` and adds the products in
//! increasing index order: `acc := 0.0; acc := acc + a[0]*b[0]; acc := acc + a[1]*b[1]; ...`.
//! A combination with a constant or another term is made after the sum, as written below.
//!
//! **Differencer** (per sample x with flag `boundary`):
//! 1. shift `Tau[i] := Tau[i-1]` for i = D down to 1, then `Tau[0] := x`;
//! 2. `Run := 1` if boundary, else `Run := Run + 1` while `Run < D + 1`;
//! 3. `Valid := Run = D + 1`;
//! 4. if valid, `Y := Tau[0] - C(D,1)*Tau[1] + C(D,2)*Tau[2] - ... (+/-) Tau[D]`, left to right:
//!    each term i >= 1 is `C(D,i)*Tau[i]` (just `Tau[i]` when C(D,i) = 1), added when i is even
//!    and subtracted when odd; else `Y := 0.0`.
//!
//! **ORIV** (per call with `Restart`, y, `Valid`):
//! 1. if Restart: `History := 0`, `Run := 0`, `P := psi*I`, `R := 0`, `Rho := 0`, `Theta := 0`,
//!    `Updates := 0`, `Fault := FALSE`;
//! 2. if not Valid: `Run := 0` (the window starts again); stop;
//! 3. if Fault: stop (no updates until the next restart);
//! 4. shift `History[i] := History[i-1]` for i = D+m down to 1, `History[0] := y`;
//!    `Run := Run + 1` while `Run < D + m + 1`; if `Run = D + m + 1`, update:
//! 5. `phi[j] := -History[1+j]` (j < n), `z[k] := -History[D+1+k]` (k < m);
//! 6. `zz := sum z[k]*z[k]`, `zr := sum z[k]*Rho[k]` (one loop over k, two accumulators);
//! 7. `eta[j] := sum_k R[k,j]*z[k]`; unless every eta[j] is within GUARD: `Fault := TRUE`, stop;
//! 8. `pe[i] := sum_j P[i,j]*eta[j]`, `pp[i] := sum_j P[i,j]*phi[j]`; unless all within GUARD:
//!    fault, stop;
//! 9. `s11 := sum eta[i]*pe[i]`, `s12 := sum eta[i]*pp[i]`, `s21 := sum phi[i]*pe[i]`,
//!    `s22 := sum phi[i]*pp[i]` (one loop over i); then `s11 := s11 - zz`, `s12 := s12 + 1.0`,
//!    `s21 := s21 + 1.0` (S = Lambda + Phi^T P Phi); unless the four are within GUARD: fault, stop;
//! 10. `det := s11*s22 - s12*s21`; `Scale := ABS(det)`, `Scale := 1.0` if it is above 1.0,
//!     `Lim := GUARD * Scale`; if `det = 0` or any `ABS(s_ij) > Lim`: fault, stop (so every
//!     entry of S^-1 = adj(S) / det is within GUARD and no division is by zero);
//! 11. `i11 := s22/det`, `i12 := -s12/det`, `i21 := -s21/det`, `i22 := s11/det`;
//! 12. `k0[i] := pe[i]*i11 + pp[i]*i21`, `k1[i] := pe[i]*i12 + pp[i]*i22` (K = P Phi S^-1);
//! 13. `r0 := zr - sum eta[j]*Theta[j]`, `r1 := y - sum phi[j]*Theta[j]` (one loop, two sums);
//!     unless every k0[i], k1[i] and r0, r1 are within GUARD: fault, stop;
//! 14. `Theta[i] := Theta[i] + (k0[i]*r0 + k1[i]*r1)`;
//! 15. `ep[j] := sum_i eta[i]*P[i,j]`, `fp[j] := sum_i phi[i]*P[i,j]` (old P); unless every
//!     Theta[i] (of step 14), ep[j] and fp[j] is within GUARD: fault, stop;
//! 16. `P[i,j] := P[i,j] - (k0[i]*ep[j] + k1[i]*fp[j])`; unless every P[i,j] is within GUARD:
//!     fault, stop;
//! 17. `R[k,j] := R[k,j] + z[k]*phi[j]`, `Rho[k] := Rho[k] + z[k]*y` (no check needed, see
//!     SAMPLE_LIMIT); `Updates := Updates + 1`.
//!
//! **Sampler** (fast task): every call first advances `Buf.Ticks` (wrapping from COUNT_MAX to
//! 0), enabled or not. Disabled, it sets `Pos := 0` and `Overrun := FALSE` (a buffer never has
//! a gap). Enabled, if `Pos = 0` and the bank is still `Full`, the sample is dropped
//! (`Dropped + 1`, and `Overruns + 1` on the first dropped sample of a run, `Overrun := TRUE`);
//! else `Overrun := FALSE`, it is written at `[Bank, Pos]`, and when the bank is complete it is
//! marked `Full`, and writing moves to the other bank at 0. Counters saturate at COUNT_MAX.
//!
//! **Assess** (the end-of-model logic, called by the monitor):
//! - `Finish := FALSE`, once per monitor call: `Result := ERR_NONE`; enabled: rising Acknowledge
//!   clears `Latched` and `Above`; rising Relearn forgets the reference (`RefValid := FALSE`,
//!   `RefCount := 0`, `RefSum := 0`, `RefEnergySum := 0`) and clears `Latched` and `Above`;
//!   rising LoadReference copies `ExtReference` and `ExtEnergy` when they are plausible, else
//!   `Result := ERR_REFERENCE`; disabled: `Quiet := FALSE`. The previous command values are
//!   stored in both cases.
//! - `Finish := TRUE`, once per finished buffer, with the buffer's Theta, ORIV fault and
//!   updates, `SumSq` and `Terms`: an ORIV fault gives `Result := ERR_NUMERIC`, no update
//!   `ERR_NO_UPDATES`; otherwise `MeanSq := SumSq / Terms` (Updates > 0, so Terms > 0), and the
//!   buffer carries no excitation (`Quiet := TRUE`, no model) when `SumSq = 0` or, with a
//!   reference, `MeanSq < EXCITATION_MIN * RefEnergy`. Else `Model := Theta`, `Taken := TRUE`,
//!   `ModelCount + 1` (saturating). While learning, `RefSum[i] := RefSum[i] + Model[i]`,
//!   `RefEnergySum := RefEnergySum + MeanSq`, and after R models `RefModel[i] := RefSum[i] / R`,
//!   `RefEnergy := RefEnergySum / R`; an implausible result is `ERR_REFERENCE` and relearning;
//!   the indices, NRMSE and energy are 0. Monitoring (one loop over i):
//!   `Delta := Model[i] - RefModel[i]`, `Mag := ABS(RefModel[i])`,
//!   `Indices[i] := ABS(Delta) / Mag` if `ABS(Delta) <= INDEX_LIMIT * Mag` else INDEX_LIMIT,
//!   `Num := Num + Delta*Delta`, `Den := Den + RefModel[i]*RefModel[i]`; then
//!   `Nrmse := SQRT(Num / Den)` if `Num <= INDEX_LIMIT_SQ * Den` else INDEX_LIMIT,
//!   `Energy := MeanSq / RefEnergy` if `MeanSq <= INDEX_LIMIT * RefEnergy` else INDEX_LIMIT;
//!   `Above := Above + 1` (saturating at C) if `Nrmse > Threshold`, else `Above := 0`; the
//!   fault latches when `Above = C`.
//! - Both: the reference, its energy and validity and the latched fault are copied to outputs.
//! - **Plausible** reference: every coefficient a number with `0 < |a_i| <= C(n, i)` (the bound
//!   of a stable AR(n) polynomial, computed as `CoefMax := CoefMax * (n - i) / (i + 1)` from
//!   1.0, exact), then `sum a_i*a_i >= REF_NORM_MIN_SQ`, and the energy a number in (0, GUARD].
//!   So the indices, NRMSE and energy quotients have a divisor bounded away from 0.
//!
//! **Monitor** (slow task), one call:
//! 1. staleness: `Elapsed := Buf.Ticks - LastTicks` (modulo the wrap at COUNT_MAX),
//!    `LastTicks := Buf.Ticks`, `Age := Age + Elapsed` saturating at COUNT_MAX;
//! 2. `Assess` with `Finish := FALSE` and the commands; enabled, a non-zero `Assess.Result`
//!    becomes `ErrorCode`; disabled: `Pos := 0`, `ErrorCode := ERR_NONE`, nothing else;
//! 3. a Threshold that is not a number in (0, THRESHOLD_MAX] sets `ERR_THRESHOLD` and nothing is
//!    processed (the error clears when the threshold is good again);
//! 4. at most S samples of the `Full` bank `Bank` are processed: a sample not within
//!    SAMPLE_LIMIT sets `ERR_SAMPLE` and releases the bank at once (the next starts fresh);
//!    otherwise at `Pos = 0` `SumSq := 0`, `Terms := 0`; the differencer gets the sample with
//!    `boundary OR Pos = 0`, ORIV gets `Restart := Pos = 0`, and a valid difference adds
//!    `SumSq := SumSq + Y*Y`, `Terms + 1` (the energy sum);
//! 5. after the N-th sample: `Assess` with `Finish := TRUE`; `ErrorCode := Assess.Result`,
//!    `Age := 0` when it took a model; the bank is released and the other one is next;
//! 6. outputs: `Error := Enable AND ErrorCode <> 0`, `Busy := Enable AND NOT Error`,
//!    `Valid := Busy AND ModelCount > 0 AND Age <= STALE_AGE` (3 N sampler calls), `State`
//!    (disabled, else no excitation, else monitoring with a reference, else learning), and
//!    copies of the assess block's model, reference, indices, NRMSE, fault, updates and
//!    energies and of the buffer's counters.

#![allow(clippy::needless_range_loop)] // index loops mirror the ST and C statement for statement
#![allow(clippy::eq_op)] // `x == x` is the quiet NaN test the ST and C make, on purpose

mod assess;
mod diff;
mod fifo;
pub mod gate;
mod inline;
mod monitor;
mod oriv;
mod real;
mod sampler;
mod shift;
mod state;

pub use assess::Assess;
pub use diff::Differencer;
pub use fifo::{FifoMonitor, FifoSampler, Outputs, Ring, Track};
pub use inline::Inline;
pub use monitor::{Monitor, MonitorInputs};
pub use oriv::Oriv;
pub use real::Real;
pub use sampler::{Buffer, COUNT_MAX, Sampler};
pub use shift::ShiftRegister;
pub use state::Dump;
