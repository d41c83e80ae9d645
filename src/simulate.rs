//! `camgen simulate --paper`: the paper's simulation (SPEC.md section 5) through the native
//! implementation, one model per seed from the whole 25,000-sample trace.

use std::fmt::Write;

use crate::cli::{SimulateArgs, UsageError};
use crate::identify::{identify, nrmse};
use crate::params::{GenArgs, Params, RealKind};
use crate::plan::Plan;
use crate::sim::{PAPER_THETA, paper_trace};

/// One seed's result.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PaperRun {
    /// The noise seed.
    pub seed: u64,
    /// The estimate [a1, a2].
    pub theta: Vec<f64>,
    /// NRMSE against [1.058, 0.81].
    pub nrmse: f64,
}

/// The paper's identification parameters: n = 2, q = 2, D = 4 (psi as given or default).
pub fn paper_params(psi: Option<f64>, real: RealKind) -> Result<Params, UsageError> {
    Ok(GenArgs {
        order: Some(2),
        q: Some(2),
        diff_order: Some(4),
        psi,
        real: Some(real),
        ..Default::default()
    }
    .resolve()?)
}

/// Runs the paper simulation for one seed.
pub fn paper_run(plan: &Plan, seed: u64) -> PaperRun {
    let trace = paper_trace(seed);
    let est = match plan.params.real {
        RealKind::Lreal => identify::<f64>(plan, &trace.torque, &trace.boundary),
        RealKind::Real => identify::<f32>(plan, &trace.torque, &trace.boundary),
    };
    PaperRun {
        seed,
        nrmse: nrmse(&est.theta, &PAPER_THETA),
        theta: est.theta,
    }
}

/// The median of some values (mean of the middle two for an even count).
pub fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let h = v.len() / 2;
    if v.len() % 2 == 1 {
        v[h]
    } else {
        (v[h - 1] + v[h]) / 2.0
    }
}

/// The `simulate --paper` job.
pub fn run_paper(args: &SimulateArgs) -> Result<String, UsageError> {
    let plan = Plan::new(&paper_params(args.psi, args.real)?);
    let seeds: Vec<u64> = match (args.seed, args.seeds) {
        (Some(s), _) => vec![s],
        (None, k) => (0..k.unwrap_or(20)).collect(),
    };
    let runs: Vec<PaperRun> = seeds.iter().map(|&s| paper_run(&plan, s)).collect();
    let med = median(&runs.iter().map(|r| r.nrmse).collect::<Vec<_>>());
    if args.json {
        let obj = serde_json::json!({ "runs": runs, "median_nrmse": med });
        return Ok(format!("{obj}\n"));
    }
    let mut out = String::new();
    let _ = writeln!(
        out,
        "paper simulation: n = 2, q = 2, D = 4, psi = {}, {}; true theta = [{}, {}]",
        plan.params.psi,
        plan.params.real.st_name(),
        PAPER_THETA[0],
        PAPER_THETA[1]
    );
    let _ = writeln!(
        out,
        "{:>6}  {:>12}  {:>12}  {:>10}",
        "seed", "a1", "a2", "nrmse"
    );
    for r in &runs {
        let _ = writeln!(
            out,
            "{:>6}  {:>12.6}  {:>12.6}  {:>10.6}",
            r.seed, r.theta[0], r.theta[1], r.nrmse
        );
    }
    let _ = writeln!(out, "median nrmse over {} seed(s): {med:.6}", runs.len());
    Ok(out)
}
