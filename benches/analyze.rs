//! Throughput of `camgen analyze`'s core: the sampler and the monitor over a long trace, in LREAL
//! (f64) and REAL (f32), default parameters (n = 2, q = 6, D = 4, N = 10000, S = 500).
//!
//! `cargo bench --bench analyze` (no criterion: one warm-up run, then the best of three).
//! Set `CAMGEN_BENCH_SAMPLES` to change the trace length (default 2,000,000).

use std::time::Instant;

use camgen::analyze::{Progress, run_monitor};
use camgen::native::Real;
use camgen::params::Params;
use camgen::plan::Plan;
use camgen::scenario::signal_config;

fn time<F: Real>(plan: &Plan, torque: &[f64], boundary: &[bool]) -> (f64, usize) {
    let mut best = f64::INFINITY;
    let mut models = 0;
    for run in 0..4 {
        let start = Instant::now();
        let a = run_monitor::<F>(plan, torque, boundary, &mut Progress::hidden());
        let secs = start.elapsed().as_secs_f64();
        assert_eq!(a.overruns, 0);
        models = a.models.len();
        if run > 0 {
            best = best.min(secs);
        }
    }
    (best, models)
}

fn main() {
    let samples: usize = std::env::var("CAMGEN_BENCH_SAMPLES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2_000_000);
    let plan = Plan::new(&Params::defaults());
    let t0 = Instant::now();
    let trace = signal_config(&plan, samples, 1, Some((samples / 2, 0.8)))
        .generate()
        .expect("valid trace");
    println!(
        "trace: {samples} samples simulated in {:.2} s (not timed below)",
        t0.elapsed().as_secs_f64()
    );
    for (name, (secs, models)) in [
        (
            "LREAL (f64)",
            time::<f64>(&plan, &trace.torque, &trace.boundary),
        ),
        (
            "REAL (f32)",
            time::<f32>(&plan, &trace.torque, &trace.boundary),
        ),
    ] {
        println!(
            "analyze {name}: {samples} samples, {models} models in {secs:.3} s = {:.2} M samples/s",
            samples as f64 / secs / 1e6
        );
    }
}
