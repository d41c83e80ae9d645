//! The paper's simulation (SPEC section 5): cam of example (1) repeated 100 times, master
//! 1440 deg/s, Ts = 1 ms, J = 0.0044 kg m^2, AR(2) noise with theta = [1.058, 0.81]
//! (poles 0.9 e^{+-i 0.7 pi}), driving-noise variance 1e-8.

use super::cam::CamProfile;
use super::signal::{Trace, TraceConfig};

/// Healthy AR coefficients as printed in the paper (eq. 24), rounded to 3 decimals;
/// the exact value from the poles is `ar_from_poles(&[(0.9, 0.7 * PI)])` = [1.05801.., 0.81].
pub const PAPER_THETA: [f64; 2] = [1.058, 0.81];
/// Pole radius of the paper's AR(2) (eq. 25).
pub const PAPER_POLE_RADIUS: f64 = 0.9;
/// Pole angle of the paper's AR(2), rad (eq. 25).
pub const PAPER_POLE_ANGLE: f64 = 0.7 * std::f64::consts::PI;
/// Master speed, deg/s.
pub const PAPER_MASTER_SPEED_DEG_S: f64 = 1440.0;
/// Sampling time, s.
pub const PAPER_TS: f64 = 0.001;
/// Inertia J, kg m^2.
pub const PAPER_INERTIA: f64 = 0.0044;
/// Variance of the white driving noise w.
pub const PAPER_NOISE_VARIANCE: f64 = 1e-8;
/// Number of cam cycles simulated.
pub const PAPER_CYCLES: usize = 100;
/// Samples per cam cycle: 360 deg / (1440 deg/s * 1 ms) = 250.
pub const PAPER_SAMPLES_PER_CYCLE: usize = 250;
/// Total samples: 100 cycles * 250 = 25,000.
pub const PAPER_SAMPLES: usize = PAPER_CYCLES * PAPER_SAMPLES_PER_CYCLE;

/// The configuration of the paper's simulation with the given seed (no fault).
pub fn paper_config(seed: u64) -> TraceConfig {
    TraceConfig {
        cam: CamProfile::paper(),
        master_speed_deg_s: PAPER_MASTER_SPEED_DEG_S,
        ts: PAPER_TS,
        inertia: PAPER_INERTIA,
        samples: PAPER_SAMPLES,
        ar: PAPER_THETA.to_vec(),
        noise_variance: PAPER_NOISE_VARIANCE,
        seed,
        fault: None,
    }
}

/// The paper's simulated trace (25,000 samples) for `seed`.
pub fn paper_trace(seed: u64) -> Trace {
    paper_config(seed)
        .generate()
        .expect("the paper configuration is valid")
}
