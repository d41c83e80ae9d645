//! Torque traces: ideal torque shape, segment boundaries, AR noise statistics, faults,
//! determinism and configuration errors.

use camgen::sim::*;
use std::f64::consts::PI;

fn d4(x: &[f64], k: usize) -> f64 {
    // (1 - z^-1)^4 x at k, summed in index order.
    x[k] - 4.0 * x[k - 1] + 6.0 * x[k - 2] - 4.0 * x[k - 3] + x[k - 4]
}

fn autocorr(x: &[f64], lags: usize) -> Vec<f64> {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let c: Vec<f64> = (0..=lags)
        .map(|l| {
            x.iter()
                .zip(&x[l..])
                .map(|(a, b)| (a - mean) * (b - mean))
                .sum::<f64>()
                / n
        })
        .collect();
    c.iter().map(|v| v / c[0]).collect()
}

/// Yule-Walker AR(2) estimate from rho1, rho2, in the sign convention of A(z^-1).
fn yule_walker2(r: &[f64]) -> [f64; 2] {
    let (r1, r2) = (r[1], r[2]);
    let det = 1.0 - r1 * r1;
    let phi1 = (r1 - r1 * r2) / det;
    let phi2 = (r2 - r1 * r1) / det;
    [-phi1, -phi2]
}

#[test]
fn paper_constants() {
    assert_eq!(PAPER_SAMPLES, 25_000);
    assert_eq!(PAPER_SAMPLES_PER_CYCLE, 250);
    let th = ar_from_poles(&[(PAPER_POLE_RADIUS, PAPER_POLE_ANGLE)]);
    assert!((th[0] - PAPER_THETA[0]).abs() < 5e-4 && (th[1] - PAPER_THETA[1]).abs() < 1e-12);
    let t = paper_trace(1);
    assert_eq!(t.torque.len(), PAPER_SAMPLES);
    assert_eq!(t.boundary.len(), PAPER_SAMPLES);
    assert_eq!(t.ideal.len(), PAPER_SAMPLES);
    assert_eq!(t.noise.len(), PAPER_SAMPLES);
}

#[test]
fn boundaries_every_half_cycle() {
    let t = paper_trace(3);
    assert!(!t.boundary[0]);
    let flagged: Vec<usize> = (0..t.boundary.len()).filter(|&k| t.boundary[k]).collect();
    // Via-points at master 180 and 360 deg, i.e. every 125 samples.
    let expect: Vec<usize> = (1..200).map(|j| 125 * j).collect();
    assert_eq!(flagged, expect);
}

#[test]
fn ideal_torque_units_and_peak() {
    // Quintic rest-to-rest over h = 180 deg, H = 360 deg: max |d2q/dp2| = H/h^2 * 10/sqrt(3)
    // at u = 1/2 -+ sqrt(3)/6; tau = J * d2q/dp2 * Vp^2 * pi/180.
    let t = paper_trace(1);
    let peak = t.ideal.iter().fold(0.0f64, |a, &x| a.max(x.abs()));
    let exact = PAPER_INERTIA * 360.0 / (180.0 * 180.0) * 10.0 / 3f64.sqrt()
        * PAPER_MASTER_SPEED_DEG_S.powi(2)
        * PI
        / 180.0;
    assert!((exact - 10.2158).abs() < 1e-3, "{exact}");
    // Sampled peak is a little below the continuous one.
    assert!(
        peak <= exact * (1.0 + 1e-12) && peak > 0.999 * exact,
        "{peak} vs {exact}"
    );
    // Sample-by-sample formula.
    let cfg = paper_config(1);
    let cam = CamProfile::paper();
    for k in [0usize, 17, 62, 125, 200, 24_999] {
        let c = cam.eval(cfg.master_position(k));
        let want = PAPER_INERTIA * (c.ddq * ((1440.0 * 1440.0) * (PI / 180.0)));
        assert_eq!(t.ideal[k], want);
    }
    // Torque is exactly ideal + noise.
    for k in 0..t.torque.len() {
        assert_eq!(t.torque[k], t.ideal[k] + t.noise[k]);
    }
}

#[test]
fn fourth_difference_kills_ideal_torque_away_from_boundaries() {
    let t = paper_trace(1);
    let scale = t.ideal.iter().fold(0.0f64, |a, &x| a.max(x.abs()));
    let mut near_max = 0.0f64;
    let mut away = 0;
    for k in 4..t.ideal.len() {
        let y = d4(&t.ideal, k);
        let spans = (k - 3..=k).any(|j| t.boundary[j]);
        if spans {
            near_max = near_max.max(y.abs());
        } else {
            away += 1;
            assert!(y.abs() < 1e-9 * scale, "k {k}: d4 = {y}");
        }
    }
    assert!(away > 24_000);
    // A jump in jerk at every via-point shows up in the windows that span it.
    assert!(near_max > 1e-4 * scale, "near-boundary d4 only {near_max}");
    // ...in every boundary's windows.
    for b in (0..t.boundary.len()).filter(|&k| t.boundary[k]) {
        let m = (b..(b + 4).min(t.ideal.len()))
            .map(|k| d4(&t.ideal, k).abs())
            .fold(0.0f64, f64::max);
        assert!(m > 1e-4 * scale, "boundary {b}: {m}");
    }
}

#[test]
fn ar_noise_matches_yule_walker() {
    let mut cfg = paper_config(2024);
    cfg.samples = 200_000;
    let t = cfg.generate().unwrap();
    let r = autocorr(&t.noise, 2);
    let (a1, a2) = (PAPER_THETA[0], PAPER_THETA[1]);
    let rho1 = -a1 / (1.0 + a2);
    let rho2 = -a1 * rho1 - a2;
    assert!((r[1] - rho1).abs() < 0.01, "rho1 {} vs {rho1}", r[1]);
    assert!((r[2] - rho2).abs() < 0.01, "rho2 {} vs {rho2}", r[2]);
    let est = yule_walker2(&r);
    assert!(
        (est[0] - a1).abs() < 0.01 && (est[1] - a2).abs() < 0.01,
        "{est:?}"
    );
    // Stationary variance gamma0 = (1 + a2) / ((1 - a2) ((1 + a2)^2 - a1^2)) sigma_w^2.
    let g0 = (1.0 + a2) / ((1.0 - a2) * ((1.0 + a2).powi(2) - a1 * a1)) * PAPER_NOISE_VARIANCE;
    let n = t.noise.len() as f64;
    let var = t.noise.iter().map(|x| x * x).sum::<f64>() / n;
    assert!((var / g0 - 1.0).abs() < 0.05, "var {var} vs {g0}");
    // Burn-in: the first samples already have the stationary spread.
    let head = t.noise[..5000].iter().map(|x| x * x).sum::<f64>() / 5000.0;
    assert!((head / g0 - 1.0).abs() < 0.25, "head var {head} vs {g0}");
}

#[test]
fn white_noise_when_no_ar() {
    let mut cfg = paper_config(9);
    cfg.ar = vec![];
    cfg.samples = 50_000;
    let t = cfg.generate().unwrap();
    let r = autocorr(&t.noise, 2);
    assert!(r[1].abs() < 0.02 && r[2].abs() < 0.02, "{r:?}");
    let var = t.noise.iter().map(|x| x * x).sum::<f64>() / 50_000.0;
    assert!((var / PAPER_NOISE_VARIANCE - 1.0).abs() < 0.03, "{var}");
}

#[test]
fn fault_switches_coefficients() {
    let fault_theta = ar_from_poles(&[(0.8, 0.3 * PI)]);
    let mut healthy = paper_config(77);
    healthy.samples = 120_000;
    let mut faulty = healthy.clone();
    faulty.fault = Some(Fault {
        start: 20_000,
        ar: fault_theta.clone(),
    });
    let h = healthy.generate().unwrap();
    let f = faulty.generate().unwrap();
    // Identical up to the fault, different after; ideal torque unaffected.
    assert_eq!(h.torque[..20_000], f.torque[..20_000]);
    assert_ne!(h.torque[20_000], f.torque[20_000]);
    assert_eq!(h.ideal, f.ideal);
    assert_eq!(h.boundary, f.boundary);
    let est = yule_walker2(&autocorr(&f.noise[21_000..], 2));
    assert!(
        (est[0] - fault_theta[0]).abs() < 0.02 && (est[1] - fault_theta[1]).abs() < 0.02,
        "{est:?} vs {fault_theta:?}"
    );
    // A fault of another order (AR(3)) works too.
    let mut third = healthy.clone();
    third.samples = 1000;
    third.fault = Some(Fault {
        start: 0,
        ar: ar_from_poles(&[(0.5, 1.0), (0.7, 0.0)]),
    });
    assert!(
        third
            .generate()
            .unwrap()
            .noise
            .iter()
            .all(|x| x.is_finite())
    );
}

#[test]
fn deterministic_in_seed() {
    let a = paper_trace(5);
    let b = paper_trace(5);
    let c = paper_trace(6);
    let bits = |t: &Trace| t.torque.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a.boundary, b.boundary);
    assert_ne!(bits(&a), bits(&c));
    assert_eq!(a.ideal, c.ideal);
    let differing = a.noise.iter().zip(&c.noise).filter(|(x, y)| x != y).count();
    assert!(differing > 24_900);
}

#[test]
fn bad_configurations_are_errors() {
    let base = paper_config(1);
    let check = |f: &dyn Fn(&mut TraceConfig), want: &dyn Fn(&SimError) -> bool| {
        let mut c = base.clone();
        f(&mut c);
        let e = c.generate().expect_err("should be rejected");
        assert!(want(&e), "{e:?}");
        assert!(!e.to_string().is_empty());
    };
    use SimError::*;
    fn param(n: &'static str) -> impl Fn(&SimError) -> bool {
        move |e| matches!(e, SimError::InvalidParameter { name, .. } if *name == n)
    }
    check(&|c| c.ts = 0.0, &|e| param("ts")(e));
    check(&|c| c.ts = -1e-3, &|e| param("ts")(e));
    check(&|c| c.ts = f64::NAN, &|e| param("ts")(e));
    check(&|c| c.inertia = 0.0, &|e| param("inertia")(e));
    check(&|c| c.inertia = f64::INFINITY, &|e| param("inertia")(e));
    check(&|c| c.noise_variance = -1e-8, &|e| {
        param("noise_variance")(e)
    });
    check(&|c| c.noise_variance = f64::NAN, &|e| {
        param("noise_variance")(e)
    });
    check(&|c| c.master_speed_deg_s = f64::INFINITY, &|e| {
        param("master_speed_deg_s")(e)
    });
    check(&|c| c.ar = vec![-1.0], &|e| {
        matches!(e, UnstableAr { which: "healthy" })
    });
    check(&|c| c.ar = vec![0.0, 1.2], &|e| {
        matches!(e, UnstableAr { which: "healthy" })
    });
    check(&|c| c.ar = vec![f64::NAN, 0.1], &|e| {
        matches!(e, UnstableAr { .. })
    });
    check(
        &|c| {
            c.fault = Some(Fault {
                start: 10,
                ar: vec![2.0, 1.5],
            })
        },
        &|e| matches!(e, UnstableAr { which: "fault" }),
    );
    check(
        &|c| {
            c.fault = Some(Fault {
                start: c.samples,
                ar: vec![0.1],
            })
        },
        &|e| matches!(e, FaultOutOfRange { .. }),
    );
    // Edge cases that are fine.
    let mut c = base.clone();
    c.samples = 0;
    assert!(c.generate().unwrap().torque.is_empty());
    c.samples = 10;
    c.noise_variance = 0.0;
    let t = c.generate().unwrap();
    assert_eq!(t.torque, t.ideal);
    c.master_speed_deg_s = -1440.0;
    assert!(c.generate().is_ok());
}
