//! `--suggest-order`: AR order by AIC on the differenced signal, and a psi for its scale.
//!
//! The D-th difference y of the trace is taken with the differencer (f64), differences whose
//! window spans a segment boundary left out. For every order n in 1..=8 an AR(n) model
//! `y(t) = -a1 y(t-1) - ... - an y(t-n) + e(t)` is fitted by least squares (nalgebra) over the
//! same set of times — those with y(t-8) .. y(t) all valid — so the AICs compare like with like:
//! `AIC(n) = N ln(sigma_n^2) + 2 n`, `sigma_n^2` the mean squared residual (normal equations
//! solved by nalgebra's Cholesky factorisation).
//!
//! A caution, shown with the table: on a differenced signal the least-squares AIC is biased towards
//! the highest order. y = (1 - z^-1)^D / A(z^-1) w has its MA roots on the unit circle, so no
//! finite AR model whitens it and every extra lag lowers sigma^2 (on the paper's AR(2) trace it
//! picks 8). For comparison the table also gives, per order, the batch IV estimate of the
//! paper's eq. 16 (the plan's q) and the AIC of its residual `v = A(z^-1) y` (= `D(z^-1) w` at
//! the true order, variance 70 sigma_w^2 for D = 4); that residual also keeps falling with the
//! order (the redundant coefficients are only weakly identified), so it is no reliable selector
//! either. Read the table for the knee (where sigma^2 stops falling steeply), not only the minimum.
//!
//! psi: the recursion equals batch IV only when P(0) = psi I dwarfs (R^T R)^-1, which scales as
//! 1/sigma_y^4. The default 1e10 suits the paper's simulation, so the suggestion is
//! `psi = 1e10 * (sigma_paper^2 / sigma_y^2)^2`, sigma_paper^2 the variance of the 4th difference
//! of `sim::paper_trace(0)`, clamped to the accepted range.

use nalgebra::{DMatrix, DVector};

use serde::Serialize;

use crate::native::Differencer;
use crate::params::{GenArgs, PSI_DEFAULT, PSI_RANGE};
use crate::plan::Plan;

/// The highest order tried.
pub const MAX_ORDER: usize = 8;

/// One order's fit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OrderFit {
    /// AR order n.
    pub order: usize,
    /// Least-squares theta = [a1 .. an].
    pub theta: Vec<f64>,
    /// Mean squared residual.
    pub sigma2: f64,
    /// N ln(sigma^2) + 2n.
    pub aic: f64,
    /// Batch IV theta (paper eq. 16, the plan's q) of this order, if it could be computed.
    pub iv_theta: Option<Vec<f64>>,
    /// Mean squared IV residual v = A(z^-1) y (which is D(z^-1) w at the true order).
    pub iv_sigma2: Option<f64>,
    /// N ln(iv_sigma2) + 2n.
    pub iv_aic: Option<f64>,
}

/// The suggestion.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OrderReport {
    /// Difference order used.
    pub diff_order: usize,
    /// Valid differences.
    pub valid_differences: usize,
    /// Rows of every fit (times with 8 valid past differences).
    pub rows: usize,
    /// Every order tried.
    pub fits: Vec<OrderFit>,
    /// The order with the lowest AIC.
    pub best_order: usize,
    /// The order with the lowest IV AIC (for comparison; see the module documentation).
    pub iv_best_order: Option<usize>,
    /// Variance of the differenced trace.
    pub sigma_y2: f64,
    /// Variance of the 4th difference of the paper trace (seed 0).
    pub sigma_paper2: f64,
    /// The suggested psi (clamped).
    pub psi: f64,
    /// The unclamped value, when clamping changed it.
    pub psi_unclamped: f64,
}

/// Batch IV of order n with the plan's q and D.
fn iv_fit(plan: &Plan, n: usize, torque: &[f64], boundary: &[bool]) -> Option<Vec<f64>> {
    let p = GenArgs {
        order: Some(n as i64),
        q: Some(plan.params.q as i64),
        diff_order: Some(plan.d as i64),
        ..Default::default()
    }
    .resolve()
    .ok()?;
    crate::oracle::batch_iv(&Plan::new(&p), torque, boundary)
}

/// The valid differences of a trace, as (y, valid) per sample.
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

/// Mean of the squares about the mean, over the valid differences.
pub fn variance(y: &[Option<f64>]) -> (f64, usize) {
    let v: Vec<f64> = y.iter().flatten().copied().collect();
    if v.is_empty() {
        return (0.0, 0);
    }
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / v.len() as f64;
    (var, v.len())
}

/// Variance of the 4th difference of the paper's simulated trace (seed 0).
pub fn paper_sigma2() -> f64 {
    let plan = Plan::new(
        &GenArgs {
            diff_order: Some(4),
            ..Default::default()
        }
        .resolve()
        .expect("D = 4 is valid"),
    );
    let t = crate::sim::paper_trace(0);
    variance(&differences(&plan, &t.torque, &t.boundary)).0
}

/// psi for a differenced signal of variance `sigma_y2`: (clamped, unclamped).
pub fn suggest_psi(sigma_y2: f64, sigma_paper2: f64) -> (f64, f64) {
    let raw = PSI_DEFAULT * (sigma_paper2 / sigma_y2).powi(2);
    let clamped = if raw.is_nan() {
        PSI_RANGE.1
    } else {
        raw.clamp(PSI_RANGE.0, PSI_RANGE.1)
    };
    (clamped, raw)
}

/// Fits orders 1..=8 and suggests an order and psi. None when there are too few rows.
pub fn suggest(plan: &Plan, torque: &[f64], boundary: &[bool]) -> Option<OrderReport> {
    let y = differences(plan, torque, boundary);
    let (sigma_y2, valid) = variance(&y);
    // Rows: times t with y(t-8) .. y(t) all valid.
    let mut rows: Vec<usize> = Vec::new();
    let mut run = 0usize;
    for (t, v) in y.iter().enumerate() {
        run = if v.is_some() { run + 1 } else { 0 };
        if run > MAX_ORDER {
            rows.push(t);
        }
    }
    if rows.len() < 10 * MAX_ORDER
        || sigma_y2.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
    {
        return None;
    }
    let val = |t: usize| y[t].expect("row windows are valid");
    // Normal equations over lags 0..=8, accumulated once: G[i][j] = sum y(t-i) y(t-j).
    let k = MAX_ORDER + 1;
    let mut g = DMatrix::<f64>::zeros(k, k);
    for &t in &rows {
        for i in 0..k {
            let yi = val(t - i);
            for j in i..k {
                g[(i, j)] += yi * val(t - j);
            }
        }
    }
    for i in 0..k {
        for j in 0..i {
            g[(i, j)] = g[(j, i)];
        }
    }
    let mut fits = Vec::new();
    for n in 1..=MAX_ORDER {
        // Regressor -y(t-1-j): X^T X = G[1..=n, 1..=n], X^T b = -G[1..=n, 0].
        let xtx = g.view((1, 1), (n, n)).into_owned();
        let xtb = DVector::<f64>::from_iterator(n, (1..=n).map(|i| -g[(i, 0)]));
        let theta = xtx.cholesky()?.solve(&xtb);
        let mut rss = 0.0;
        for &t in &rows {
            let mut e = val(t);
            for j in 0..n {
                e += theta[j] * val(t - 1 - j);
            }
            rss += e * e;
        }
        let sigma2 = rss / rows.len() as f64;
        let aic = rows.len() as f64 * sigma2.ln() + 2.0 * n as f64;
        let iv_theta = iv_fit(plan, n, torque, boundary);
        let iv_sigma2 = iv_theta.as_ref().map(|th| {
            let mut rss = 0.0;
            for &t in &rows {
                let mut e = val(t);
                for (j, a) in th.iter().enumerate() {
                    e += a * val(t - 1 - j);
                }
                rss += e * e;
            }
            rss / rows.len() as f64
        });
        fits.push(OrderFit {
            order: n,
            theta: theta.iter().copied().collect(),
            sigma2,
            aic,
            iv_aic: iv_sigma2.map(|s2| rows.len() as f64 * s2.ln() + 2.0 * n as f64),
            iv_theta,
            iv_sigma2,
        });
    }
    let iv_best_order = fits
        .iter()
        .filter_map(|f| f.iv_aic.filter(|a| a.is_finite()).map(|a| (f.order, a)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(o, _)| o);
    let best_order = fits
        .iter()
        .min_by(|a, b| a.aic.total_cmp(&b.aic))
        .map(|f| f.order)?;
    let sigma_paper2 = paper_sigma2();
    let (psi, psi_unclamped) = suggest_psi(sigma_y2, sigma_paper2);
    Some(OrderReport {
        diff_order: plan.d,
        valid_differences: valid,
        rows: rows.len(),
        fits,
        best_order,
        iv_best_order,
        sigma_y2,
        sigma_paper2,
        psi,
        psi_unclamped,
    })
}

/// The AIC table and the suggestion, as text.
pub fn text(r: &OrderReport) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "order selection on the {}-th difference: {} valid differences, {} rows per fit",
        r.diff_order, r.valid_differences, r.rows
    );
    let _ = writeln!(
        out,
        "{:>5} {:>14} {:>16} {:>14} {:>16}",
        "order", "LS sigma^2", "LS AIC", "IV sigma^2", "IV AIC"
    );
    for f in &r.fits {
        let mut line = format!("{:>5} {:>14.6e} {:>16.1}", f.order, f.sigma2, f.aic);
        match (f.iv_sigma2, f.iv_aic) {
            (Some(s2), Some(a)) => {
                let _ = write!(line, " {s2:>14.6e} {a:>16.1}");
            }
            _ => {
                let _ = write!(line, " {:>14} {:>16}", "-", "-");
            }
        }
        if f.order == r.best_order {
            line.push_str("  <- lowest LS AIC");
        }
        if Some(f.order) == r.iv_best_order {
            line.push_str("  <- lowest IV AIC");
        }
        let _ = writeln!(out, "{line}");
    }
    let _ = writeln!(
        out,
        "suggested order: --order {} (lowest LS AIC); caution: on a differenced signal both AICs keep falling with the order (the MA part (1 - z^-1)^{} has unit roots), so look for the knee in sigma^2 too",
        r.best_order, r.diff_order
    );
    let clamp = if r.psi != r.psi_unclamped {
        format!(" (clamped from {:e})", r.psi_unclamped)
    } else {
        String::new()
    };
    let _ = writeln!(
        out,
        "suggested psi: --psi {:e}{clamp}  (sigma_y^2 = {:e}; paper trace, 4th difference: {:e}; psi = 1e10 * (sigma_paper^2 / sigma_y^2)^2)",
        r.psi, r.sigma_y2, r.sigma_paper2
    );
    out
}
