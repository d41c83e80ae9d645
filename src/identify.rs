//! One model from a whole trace: the differencer and ORIV run over it without buffering, as in
//! the paper's simulation (SPEC.md section 5). The monitor does the same per buffer.

use crate::native::{Differencer, Oriv, Real};
use crate::plan::Plan;

/// The estimate after the whole trace.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    /// theta = [a1 .. an], widened to f64.
    pub theta: Vec<f64>,
    /// ORIV updates made.
    pub updates: u32,
    /// A numerical fault stopped the updates.
    pub fault: bool,
}

/// Runs the differencer and ORIV of `plan` in float type F over `torque` (each sample rounded
/// to F), with `boundary` flags (TRUE on the first sample of a new cam segment).
pub fn identify<F: Real>(plan: &Plan, torque: &[f64], boundary: &[bool]) -> Estimate {
    let mut diff = Differencer::<F>::new(plan);
    let mut oriv = Oriv::<F>::new(plan);
    for (t, (&x, &b)) in torque.iter().zip(boundary).enumerate() {
        diff.step(F::from_f64(x), b || t == 0);
        oriv.step(t == 0, diff.y, diff.valid);
    }
    Estimate {
        theta: oriv.theta.iter().map(|x| x.to_f64()).collect(),
        updates: oriv.updates,
        fault: oriv.fault,
    }
}

/// NRMSE = ||theta - truth|| / ||truth||, in f64.
pub fn nrmse(theta: &[f64], truth: &[f64]) -> f64 {
    let num: f64 = theta
        .iter()
        .zip(truth)
        .map(|(a, b)| (a - b) * (a - b))
        .sum();
    let den: f64 = truth.iter().map(|b| b * b).sum();
    (num / den).sqrt()
}

/// The D-th differences of a trace in f64, None where not valid (a window spanning a segment
/// boundary, or the first D samples).
pub fn differences(plan: &Plan, torque: &[f64], boundary: &[bool]) -> Vec<Option<f64>> {
    let mut diff = Differencer::<f64>::new(plan);
    torque
        .iter()
        .zip(boundary)
        .enumerate()
        .map(|(t, (&x, &b))| {
            diff.step(x, b || t == 0);
            diff.valid.then_some(diff.y)
        })
        .collect()
}
