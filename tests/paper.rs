//! The paper's simulation (SPEC.md section 5) and the batch IV oracle (paper eq. 16).

use camgen::identify::{identify, nrmse};
use camgen::oracle::batch_iv;
use camgen::params::{PSI_DEFAULT, RealKind};
use camgen::plan::Plan;
use camgen::sim::paper_trace;
use camgen::simulate::{median, paper_params, paper_run};

fn median_over_20(real: RealKind) -> f64 {
    let plan = Plan::new(&paper_params(None, real).unwrap());
    let v: Vec<f64> = (0..20).map(|s| paper_run(&plan, s).nrmse).collect();
    median(&v)
}

#[test]
fn lreal_median_nrmse_over_20_seeds_is_at_most_0_015() {
    let m = median_over_20(RealKind::Lreal);
    assert!(m <= 0.015, "median NRMSE {m}");
}

#[test]
fn real_median_nrmse_over_20_seeds_is_at_most_0_015() {
    let m = median_over_20(RealKind::Real);
    assert!(m <= 0.015, "median NRMSE {m}");
}

/// Recursive (f64) vs batch IV over the same windows, relative to the batch estimate.
fn recursive_vs_batch(scale: f64, psi: f64) -> f64 {
    let plan = Plan::new(&paper_params(Some(psi), RealKind::Lreal).unwrap());
    let t = paper_trace(0);
    let torque: Vec<f64> = t.torque.iter().map(|x| x * scale).collect();
    let rec = identify::<f64>(&plan, &torque, &t.boundary);
    assert!(!rec.fault);
    let batch = batch_iv(&plan, &torque, &t.boundary).expect("update windows");
    nrmse(&rec.theta, &batch)
}

#[test]
fn recursive_matches_batch_at_the_default_psi() {
    let rel = recursive_vs_batch(1.0, PSI_DEFAULT);
    assert!(rel < 1e-6, "relative difference {rel:e}");
}

#[test]
fn small_psi_is_visibly_regularised() {
    // The check above can fail: with psi too small the prior pulls theta towards 0.
    let rel = recursive_vs_batch(1.0, 1e4);
    assert!(rel > 1e-3, "relative difference {rel:e}");
}

#[test]
fn signals_of_other_scales_need_psi_scaled_by_one_over_scale_to_the_fourth() {
    // A torque 1000 times larger: the default psi is more than enough.
    assert!(recursive_vs_batch(1e3, PSI_DEFAULT) < 1e-6);
    // 1000 times smaller: (R^T R)^-1 grows by 1e12, so psi must too.
    assert!(recursive_vs_batch(1e-3, PSI_DEFAULT) > 0.5);
    let rel = recursive_vs_batch(1e-3, PSI_DEFAULT * 1e12);
    assert!(rel < 1e-6, "relative difference {rel:e}");
}
