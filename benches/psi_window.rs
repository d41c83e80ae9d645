//! Where psi works: the worst relative distance (over 5 seeds) between the recursive estimate and
//! the batch IV estimate on the paper's trace scaled by s, for REAL and LREAL and a range of psi.
//! `cargo bench --bench psi_window`. Small psi regularises (the prior pulls theta to 0), large
//! psi loses the covariance to cancellation; both edges move as 1/s^4.

use camgen::identify::{identify, nrmse};
use camgen::native::Real;
use camgen::oracle::batch_iv;
use camgen::params::RealKind;
use camgen::plan::Plan;
use camgen::sim::paper_trace;
use camgen::simulate::paper_params;

fn table<F: Real>(real: RealKind, psis: &[f64]) {
    println!(
        "{}: worst |theta - theta_batch| / |theta_batch| over seeds 0..5 ('fault' = ERR_NUMERIC)",
        real.st_name()
    );
    print!("{:>8}", "scale");
    for psi in psis {
        print!("{:>9}", format!("{psi:e}"));
    }
    println!();
    for scale in [1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0, 1e3] {
        print!("{:>8}", format!("{scale:e}"));
        for &psi in psis {
            let plan = Plan::new(&paper_params(Some(psi), real).unwrap());
            let mut worst = 0.0f64;
            let mut fault = false;
            for seed in 0..5 {
                let t = paper_trace(seed);
                let torque: Vec<f64> = t.torque.iter().map(|x| x * scale).collect();
                let rec = identify::<F>(&plan, &torque, &t.boundary);
                let batch = batch_iv(&plan, &torque, &t.boundary).unwrap();
                fault |= rec.fault;
                worst = worst.max(nrmse(&rec.theta, &batch));
            }
            if fault {
                print!("{:>9}", "fault");
            } else {
                print!("{:>9}", format!("{worst:.0e}"));
            }
        }
        println!();
    }
}

fn main() {
    table::<f64>(
        RealKind::Lreal,
        &[1e2, 1e6, 1e10, 1e14, 1e18, 1e22, 1e26, 1e30],
    );
    table::<f32>(
        RealKind::Real,
        &[1e2, 1e4, 1e6, 1e8, 1e10, 1e12, 1e14, 1e16, 2.8e17],
    );
}
