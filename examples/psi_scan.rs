use camgen::{
    identify::identify, oracle::batch_iv, params::RealKind, plan::Plan, sim::paper_trace,
    simulate::paper_params,
};
fn main() {
    for scale in [1e-3, 1.0, 1e3] {
        for psi in [1e2, 1e4, 1e6, 1e8, 1e10, 1e12] {
            let plan = Plan::new(&paper_params(Some(psi), RealKind::Lreal).unwrap());
            let t = paper_trace(0);
            let tor: Vec<f64> = t.torque.iter().map(|x| x * scale).collect();
            let e = identify::<f64>(&plan, &tor, &t.boundary);
            let e32 = identify::<f32>(&plan, &tor, &t.boundary);
            let b = batch_iv(&plan, &tor, &t.boundary).unwrap();
            let rel = camgen::identify::nrmse(&e.theta, &b);
            let rel32 = camgen::identify::nrmse(&e32.theta, &b);
            println!(
                "scale {scale:e} psi {psi:e}: rel64 {rel:.3e} rel32 {rel32:.3e} {:?} {:?}",
                e.theta, e32.fault
            );
        }
    }
}
