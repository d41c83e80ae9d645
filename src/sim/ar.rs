//! AR(n) noise: `A(z^-1) e(t) = w(t)`, `A(z^-1) = 1 + a1 z^-1 + ... + an z^-n`,
//! with `theta = [a1, ..., an]` (SPEC section 1).

use super::error::SimError;

/// AR coefficients `theta = [a1, ..]` of `A(z^-1) = prod (1 - pole z^-1)` for the given poles.
///
/// Each `(radius, angle_rad)` is one pole `radius * e^{i angle}`:
/// - an angle of exactly `0.0` or `pi` (`std::f64::consts::PI`) is a single *real* pole
///   `radius * cos(angle)` (that is `+radius` or `-radius`), contributing one coefficient;
/// - any other angle stands for the complex-conjugate *pair* `radius * e^{+-i angle}`,
///   contributing the factor `1 - 2 r cos(angle) z^-1 + r^2 z^-2`
///   (`a1 = -2 r cos(angle)`, `a2 = r^2` for a single pair).
///
/// `cos` is [`libm::cos`], so the result is the same on every platform.
/// Example: `ar_from_poles(&[(0.9, 0.7 * PI)])` is `[1.05801.., 0.81]`.
pub fn ar_from_poles(poles: &[(f64, f64)]) -> Vec<f64> {
    // poly[0] = 1 (coefficient of z^0), poly[i] = a_i.
    let mut poly = vec![1.0f64];
    for &(r, w) in poles {
        let factor: Vec<f64> = if w == 0.0 || w == std::f64::consts::PI {
            vec![1.0, -(r * libm::cos(w))]
        } else {
            vec![1.0, -2.0 * r * libm::cos(w), r * r]
        };
        let mut out = vec![0.0f64; poly.len() + factor.len() - 1];
        for (i, &a) in poly.iter().enumerate() {
            for (j, &b) in factor.iter().enumerate() {
                out[i + j] += a * b;
            }
        }
        poly = out;
    }
    poly.split_off(1)
}

/// True when every coefficient is finite and every root of `A` lies strictly inside the
/// unit circle (Schur–Cohn step-down: all reflection coefficients of magnitude < 1).
/// An empty `theta` (white noise) is stable.
pub fn ar_is_stable(theta: &[f64]) -> bool {
    if theta.iter().any(|x| !x.is_finite()) {
        return false;
    }
    let mut a: Vec<f64> = theta.to_vec();
    while let Some(&k) = a.last() {
        if k.abs() >= 1.0 {
            return false;
        }
        let m = a.len();
        let denom = 1.0 - k * k;
        // a_i <- (a_i - k a_{m-i}) / (1 - k^2), i = 1..m-1 (1-based).
        let next: Vec<f64> = (0..m - 1)
            .map(|i| (a[i] - k * a[m - 2 - i]) / denom)
            .collect();
        if next.iter().any(|x| !x.is_finite()) {
            return false;
        }
        a = next;
    }
    true
}

/// The AR filter's state: past outputs, most recent first.
#[derive(Debug, Clone, PartialEq)]
pub struct ArFilter {
    theta: Vec<f64>,
    /// `history[i]` is `e(t-1-i)`.
    history: Vec<f64>,
}

impl ArFilter {
    /// Zero initial state, keeping `memory.max(theta.len())` past outputs (give a larger
    /// `memory` when the coefficients will later be swapped for a longer vector).
    pub fn new(theta: &[f64], memory: usize) -> Result<Self, SimError> {
        if !ar_is_stable(theta) {
            return Err(SimError::UnstableAr { which: "healthy" });
        }
        Ok(ArFilter {
            theta: theta.to_vec(),
            history: vec![0.0; memory.max(theta.len())],
        })
    }

    /// Replaces the coefficients (the past outputs are kept).
    pub fn set_theta(&mut self, theta: &[f64]) -> Result<(), SimError> {
        if !ar_is_stable(theta) {
            return Err(SimError::UnstableAr { which: "fault" });
        }
        self.theta = theta.to_vec();
        if self.history.len() < theta.len() {
            self.history.resize(theta.len(), 0.0);
        }
        Ok(())
    }

    /// One step: `e(t) = w(t) - a1 e(t-1) - ... - an e(t-n)`, summed in that order
    /// (starting from `w(t)`); returns `e(t)`.
    pub fn step(&mut self, w: f64) -> f64 {
        let mut e = w;
        for (a, past) in self.theta.iter().zip(self.history.iter()) {
            e -= a * past;
        }
        if !self.history.is_empty() {
            self.history.rotate_right(1);
            self.history[0] = e;
        }
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn paper_poles_give_paper_theta() {
        let th = ar_from_poles(&[(0.9, 0.7 * PI)]);
        assert_eq!(th.len(), 2);
        assert!((th[0] - 1.058).abs() < 5e-4, "{th:?}");
        assert!((th[1] - 0.81).abs() < 1e-12, "{th:?}");
    }

    #[test]
    fn real_poles_and_products() {
        assert_eq!(ar_from_poles(&[(0.5, 0.0)]), vec![-0.5]);
        assert_eq!(ar_from_poles(&[(0.5, PI)]), vec![0.5]);
        // (1 - 0.5 z^-1)(1 + 0.5 z^-1) = 1 - 0.25 z^-2
        let th = ar_from_poles(&[(0.5, 0.0), (0.5, PI)]);
        assert_eq!(th, vec![0.0, -0.25]);
        assert!(ar_from_poles(&[]).is_empty());
    }

    #[test]
    fn stability() {
        assert!(ar_is_stable(&[]));
        assert!(ar_is_stable(&[1.058, 0.81]));
        assert!(ar_is_stable(&ar_from_poles(&[
            (0.9, 0.7 * PI),
            (0.95, 0.1),
            (0.3, 0.0)
        ])));
        assert!(!ar_is_stable(&[-1.0])); // root at 1
        assert!(!ar_is_stable(&[0.0, 1.0])); // roots at +-i
        assert!(!ar_is_stable(&ar_from_poles(&[(1.01, 0.5)])));
        assert!(!ar_is_stable(&ar_from_poles(&[(0.5, 0.2), (1.2, 0.0)])));
        assert!(!ar_is_stable(&[f64::NAN]));
    }

    #[test]
    fn filter_recursion() {
        let mut f = ArFilter::new(&[0.5], 1).unwrap();
        assert_eq!(f.step(1.0), 1.0);
        assert_eq!(f.step(0.0), -0.5);
        assert_eq!(f.step(0.0), 0.25);
    }
}
