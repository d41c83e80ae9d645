//! Electric-cam profiles: piecewise polynomials `q(p)` of the master position.
//!
//! Units: master position `p` in degrees, slave position `q` in degrees, so `dq/dp` is
//! deg/deg (dimensionless), `d2q/dp2` is deg/deg^2 and `d3q/dp3` deg/deg^3. Every derivative
//! in this module is taken with respect to the *master position*, never time.
//!
//! Each segment between via-points `i` and `i+1` is a polynomial of degree `d`:
//! - `d = 3` matches position and velocity at both ends (the via-points' `acc`/`jerk` unused),
//! - `d = 5` also acceleration (`jerk` unused),
//! - `d = 7` also jerk.
//!
//! The profile is cyclic with period `last.master - first.master` (the last via-point's master
//! position when the first is at 0, as in the paper): `p` is wrapped into
//! `[first.master, last.master)` before evaluation. Segments are half-open: a master
//! position exactly on an inner via-point belongs to the segment that *starts* there.
//! Nothing requires the slave to return to its start (a non-returning cam simply jumps
//! at the wrap).

use super::error::SimError;
use nalgebra::{DMatrix, DVector};

/// A cam via-point: master position and the slave's position and derivatives there.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ViaPoint {
    /// Master position, degrees.
    pub master: f64,
    /// Slave position, degrees.
    pub slave: f64,
    /// dq/dp, deg/deg.
    pub vel: f64,
    /// d2q/dp2, deg/deg^2 (used for degree 5 and 7).
    pub acc: f64,
    /// d3q/dp3, deg/deg^3 (used for degree 7).
    pub jerk: f64,
}

impl ViaPoint {
    /// A via-point at rest: zero velocity, acceleration and jerk.
    pub fn rest(master: f64, slave: f64) -> Self {
        ViaPoint {
            master,
            slave,
            ..Default::default()
        }
    }
}

/// One polynomial piece on `[p0, p0 + h)`, in the normalised variable `u = (p - p0) / h`:
/// `q = sum_j coeffs[j] * u^j` (degrees).
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// Master position where the segment starts, degrees.
    pub p0: f64,
    /// Master length of the segment, degrees (> 0).
    pub h: f64,
    /// Coefficients in `u`, lowest power first; `degree + 1` of them.
    pub coeffs: Vec<f64>,
}

impl Segment {
    /// (q, dq/du, d2q/du2, d3q/du3) at `u`, by Horner's rule.
    fn eval_u(&self, u: f64) -> [f64; 4] {
        let c = &self.coeffs;
        let mut d = [0.0f64; 4];
        for j in (0..c.len()).rev() {
            // Derivatives first, so each uses the previous lower-order value.
            d[3] = d[3] * u + 3.0 * d[2];
            d[2] = d[2] * u + 2.0 * d[1];
            d[1] = d[1] * u + d[0];
            d[0] = d[0] * u + c[j];
        }
        d
    }

    /// (q, dq/dp, d2q/dp2, d3q/dp3) at master position `p` (no wrapping; degrees).
    pub fn eval(&self, p: f64) -> [f64; 4] {
        let u = (p - self.p0) / self.h;
        let d = self.eval_u(u);
        let h = self.h;
        [d[0], d[1] / h, d[2] / (h * h), d[3] / (h * h * h)]
    }
}

/// Value of the cam at one master position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CamPoint {
    /// Slave position, degrees.
    pub q: f64,
    /// dq/dp, deg/deg.
    pub dq: f64,
    /// d2q/dp2, deg/deg^2.
    pub ddq: f64,
    /// d3q/dp3, deg/deg^3.
    pub dddq: f64,
    /// Index of the segment within the cycle.
    pub segment: usize,
    /// Which repetition of the cam (floor of `(p - first.master) / period`).
    pub cycle: i64,
}

/// A cyclic cam profile: via-points joined by polynomial segments of one degree.
#[derive(Debug, Clone, PartialEq)]
pub struct CamProfile {
    via: Vec<ViaPoint>,
    degree: u32,
    segments: Vec<Segment>,
}

fn factorial_ratio(j: usize, k: usize) -> f64 {
    // j! / (j - k)!, for k <= j.
    ((j - k + 1)..=j).fold(1.0, |acc, x| acc * x as f64)
}

impl CamProfile {
    /// Builds the profile, solving each segment's coefficients.
    pub fn new(via: Vec<ViaPoint>, degree: u32) -> Result<Self, SimError> {
        if !matches!(degree, 3 | 5 | 7) {
            return Err(SimError::UnsupportedDegree(degree));
        }
        if via.len() < 2 {
            return Err(SimError::TooFewViaPoints(via.len()));
        }
        for (i, v) in via.iter().enumerate() {
            let vals = [v.master, v.slave, v.vel, v.acc, v.jerk];
            if vals.iter().any(|x| !x.is_finite()) {
                return Err(SimError::NonFiniteViaPoint { index: i });
            }
            if i > 0 && v.master <= via[i - 1].master {
                return Err(SimError::MasterNotIncreasing { index: i });
            }
        }
        let n = degree as usize + 1; // unknowns
        let m = n / 2; // constraints per end: 2, 3 or 4
        let mut segments = Vec::with_capacity(via.len() - 1);
        for (s, w) in via.windows(2).enumerate() {
            let (a, b) = (w[0], w[1]);
            let h = b.master - a.master;
            if !(h > 0.0 && h.is_finite()) {
                return Err(SimError::MasterNotIncreasing { index: s + 1 });
            }
            let ends = |v: &ViaPoint| [v.slave, v.vel * h, v.acc * h * h, v.jerk * h * h * h];
            let (ra, rb) = (ends(&a), ends(&b));
            let mut mat = DMatrix::<f64>::zeros(n, n);
            let mut rhs = DVector::<f64>::zeros(n);
            for k in 0..m {
                // k-th derivative in u at u = 0: k! c_k.
                mat[(k, k)] = factorial_ratio(k, k);
                rhs[k] = ra[k];
                // k-th derivative at u = 1: sum_{j >= k} j!/(j-k)! c_j.
                for j in k..n {
                    mat[(m + k, j)] = factorial_ratio(j, k);
                }
                rhs[m + k] = rb[k];
            }
            let sol = mat
                .lu()
                .solve(&rhs)
                .ok_or(SimError::SingularSegment { segment: s })?;
            if sol.iter().any(|x| !x.is_finite()) {
                return Err(SimError::SingularSegment { segment: s });
            }
            segments.push(Segment {
                p0: a.master,
                h,
                coeffs: sol.iter().copied().collect(),
            });
        }
        Ok(CamProfile {
            via,
            degree,
            segments,
        })
    }

    /// SPEC example (1): slave 0 -> 360 deg over master 0 -> 180 deg, back to 0 deg at master
    /// 360 deg, zero velocity and acceleration at every via-point, degree 5.
    pub fn paper() -> Self {
        CamProfile::new(
            vec![
                ViaPoint::rest(0.0, 0.0),
                ViaPoint::rest(180.0, 360.0),
                ViaPoint::rest(360.0, 0.0),
            ],
            5,
        )
        .expect("the paper cam is valid")
    }

    /// The via-points as given.
    pub fn via_points(&self) -> &[ViaPoint] {
        &self.via
    }

    /// Polynomial degree of every segment (3, 5 or 7).
    pub fn degree(&self) -> u32 {
        self.degree
    }

    /// The solved segments, in master order.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Master position of the first via-point, degrees.
    pub fn start(&self) -> f64 {
        self.via[0].master
    }

    /// Cycle length in master degrees: `last.master - first.master`.
    pub fn period(&self) -> f64 {
        self.via[self.via.len() - 1].master - self.via[0].master
    }

    /// Wraps `p` into one cycle: (cycle number, segment index, wrapped master position).
    pub fn locate(&self, p: f64) -> (i64, usize, f64) {
        let p0 = self.start();
        let period = self.period();
        let x = p - p0;
        let mut cycle = (x / period).floor();
        let mut local = x - cycle * period;
        if local >= period {
            local -= period;
            cycle += 1.0;
        }
        if local < 0.0 {
            local += period;
            cycle -= 1.0;
        }
        let pw = p0 + local;
        // First segment whose successor starts after pw, i.e. the last with p0 <= pw.
        let idx = self.segments.partition_point(|s| s.p0 <= pw);
        let seg = idx.saturating_sub(1).min(self.segments.len() - 1);
        (cycle as i64, seg, pw)
    }

    /// Evaluates the cam at any master position `p` (degrees), wrapping cyclically.
    pub fn eval(&self, p: f64) -> CamPoint {
        let (cycle, segment, pw) = self.locate(p);
        let [q, dq, ddq, dddq] = self.segments[segment].eval(pw);
        CamPoint {
            q,
            dq,
            ddq,
            dddq,
            segment,
            cycle,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_cam_midpoint_and_ends() {
        let cam = CamProfile::paper();
        assert_eq!(cam.period(), 360.0);
        let a = cam.eval(0.0);
        assert!(a.q.abs() < 1e-12 && a.dq.abs() < 1e-12 && a.ddq.abs() < 1e-12);
        let m = cam.eval(90.0);
        assert!((m.q - 180.0).abs() < 1e-9);
        let b = cam.eval(180.0);
        assert_eq!(b.segment, 1);
        assert!((b.q - 360.0).abs() < 1e-9);
        // Wraps: 360 + 90 is the same as 90.
        let w = cam.eval(450.0);
        assert_eq!(w.cycle, 1);
        assert!((w.q - m.q).abs() < 1e-9);
        let neg = cam.eval(-270.0);
        assert_eq!(neg.cycle, -1);
        assert!((neg.q - m.q).abs() < 1e-9);
    }
}
