//! The tolerance oracle: the batch IV estimate of the paper's eq. 16, theta = R^+ rho with
//! R = sum z phi^T and rho = sum z y over exactly the windows where ORIV updates, solved by
//! nalgebra's pseudo-inverse. Never in the bit-exact path: its summation order differs.

use nalgebra::{DMatrix, DVector};

use crate::identify::differences;
use crate::plan::Plan;

/// Batch IV over a whole trace in f64 (same validity rules as [`crate::identify::identify`]).
/// Returns None when there was no update window or the pseudo-inverse failed.
pub fn batch_iv(plan: &Plan, torque: &[f64], boundary: &[bool]) -> Option<Vec<f64>> {
    let (n, m, w) = (plan.n, plan.m, plan.window);
    let mut hist: Vec<f64> = Vec::with_capacity(w);
    let mut r = DMatrix::<f64>::zeros(m, n);
    let mut rho = DVector::<f64>::zeros(m);
    let mut updates = 0usize;
    for y in differences(plan, torque, boundary) {
        let Some(y) = y else {
            hist.clear();
            continue;
        };
        hist.insert(0, y);
        hist.truncate(w);
        if hist.len() == w {
            let phi = DVector::from_iterator(n, (0..n).map(|j| -hist[1 + j]));
            let z = DVector::from_iterator(m, (0..m).map(|k| -hist[plan.lag + k]));
            r += &z * phi.transpose();
            rho += &z * hist[0];
            updates += 1;
        }
    }
    if updates == 0 {
        return None;
    }
    let pinv = r.pseudo_inverse(1e-300).ok()?;
    Some((pinv * rho).iter().copied().collect())
}
