//! Cam profiles: via-point constraints, cyclic evaluation, validation.

use camgen::sim::{CamProfile, SimError, ViaPoint};

fn check_constraints(cam: &CamProfile) {
    let d = cam.degree();
    let via = cam.via_points();
    for (s, seg) in cam.segments().iter().enumerate() {
        assert_eq!(seg.coeffs.len(), d as usize + 1);
        for (v, p) in [(via[s], seg.p0), (via[s + 1], seg.p0 + seg.h)] {
            let [q, dq, ddq, dddq] = seg.eval(p);
            let scale = 1.0 + v.slave.abs();
            assert!(
                (q - v.slave).abs() < 1e-9 * scale,
                "seg {s} pos {q} vs {}",
                v.slave
            );
            assert!(
                (dq - v.vel).abs() < 1e-9 * (1.0 + v.vel.abs()),
                "seg {s} vel"
            );
            if d >= 5 {
                assert!(
                    (ddq - v.acc).abs() < 1e-9 * (1.0 + v.acc.abs()),
                    "seg {s} acc"
                );
            }
            if d >= 7 {
                assert!(
                    (dddq - v.jerk).abs() < 1e-9 * (1.0 + v.jerk.abs()),
                    "seg {s} jerk"
                );
            }
        }
    }
}

fn general_via() -> Vec<ViaPoint> {
    vec![
        ViaPoint {
            master: 0.0,
            slave: 10.0,
            vel: 0.5,
            acc: -0.01,
            jerk: 1e-4,
        },
        ViaPoint {
            master: 40.0,
            slave: 90.0,
            vel: 2.0,
            acc: 0.02,
            jerk: -2e-4,
        },
        ViaPoint {
            master: 100.0,
            slave: 200.0,
            vel: 0.0,
            acc: 0.0,
            jerk: 0.0,
        },
        ViaPoint {
            master: 250.0,
            slave: -30.0,
            vel: -1.0,
            acc: 0.005,
            jerk: 3e-5,
        },
        ViaPoint {
            master: 360.0,
            slave: 10.0,
            vel: 0.5,
            acc: -0.01,
            jerk: 1e-4,
        },
    ]
}

#[test]
fn constraints_met_for_each_degree() {
    for d in [3, 5, 7] {
        check_constraints(&CamProfile::new(general_via(), d).unwrap());
    }
    check_constraints(&CamProfile::paper());
}

#[test]
fn paper_cam_is_the_quintic_rest_to_rest() {
    // Rest-to-rest quintic: q = H (10u^3 - 15u^4 + 6u^5).
    let cam = CamProfile::paper();
    assert_eq!(cam.degree(), 5);
    assert_eq!(cam.period(), 360.0);
    for i in 0..=36 {
        let p = i as f64 * 10.0;
        let (u, h, sign, base) = if p < 180.0 {
            (p / 180.0, 360.0, 1.0, 0.0)
        } else {
            ((p - 180.0) / 180.0, 360.0, -1.0, 360.0)
        };
        let s = 10.0 * u.powi(3) - 15.0 * u.powi(4) + 6.0 * u.powi(5);
        let expect = base + sign * h * s;
        let got = cam.eval(p).q;
        assert!((got - expect).abs() < 1e-9, "p {p}: {got} vs {expect}");
    }
}

#[test]
fn degree_three_uses_cubic_hermite() {
    // Degree 3 ignores acc: a rest-to-rest cubic is H (3u^2 - 2u^3).
    let cam = CamProfile::new(
        vec![ViaPoint::rest(0.0, 0.0), ViaPoint::rest(100.0, 50.0)],
        3,
    )
    .unwrap();
    let c = cam.eval(25.0);
    let u: f64 = 0.25;
    assert!((c.q - 50.0 * (3.0 * u * u - 2.0 * u.powi(3))).abs() < 1e-12);
    assert!((c.ddq - 50.0 * (6.0 - 12.0 * u) / 1e4).abs() < 1e-15);
}

#[test]
fn cyclic_wrap_and_segments() {
    let cam = CamProfile::new(general_via(), 5).unwrap();
    for &p in &[5.0, 77.0, 123.4, 300.0] {
        let a = cam.eval(p);
        for c in [-3i64, -1, 1, 7] {
            let b = cam.eval(p + c as f64 * 360.0);
            assert_eq!(b.cycle, c);
            assert_eq!(b.segment, a.segment);
            assert!((b.q - a.q).abs() < 1e-9 && (b.ddq - a.ddq).abs() < 1e-9);
        }
    }
    assert_eq!(cam.eval(39.999).segment, 0);
    assert_eq!(cam.eval(40.0).segment, 1);
    assert_eq!(cam.eval(359.999).segment, 3);
    assert_eq!(cam.eval(360.0).segment, 0);
    assert_eq!(cam.eval(360.0).cycle, 1);
}

#[test]
fn nonzero_start_master() {
    let via = vec![
        ViaPoint::rest(30.0, 0.0),
        ViaPoint::rest(90.0, 10.0),
        ViaPoint::rest(130.0, 0.0),
    ];
    let cam = CamProfile::new(via, 5).unwrap();
    assert_eq!(cam.period(), 100.0);
    let a = cam.eval(60.0);
    let b = cam.eval(160.0);
    let c = cam.eval(-40.0);
    assert_eq!((a.cycle, b.cycle, c.cycle), (0, 1, -1));
    assert!((a.q - b.q).abs() < 1e-12 && (a.q - c.q).abs() < 1e-12);
    assert!((a.q - 5.0).abs() < 1e-9);
}

#[test]
fn bad_profiles_are_errors() {
    let ok = general_via();
    assert_eq!(
        CamProfile::new(ok.clone(), 4),
        Err(SimError::UnsupportedDegree(4))
    );
    assert_eq!(
        CamProfile::new(ok.clone(), 0),
        Err(SimError::UnsupportedDegree(0))
    );
    assert_eq!(
        CamProfile::new(ok.clone(), 9),
        Err(SimError::UnsupportedDegree(9))
    );
    assert_eq!(
        CamProfile::new(vec![], 5),
        Err(SimError::TooFewViaPoints(0))
    );
    assert_eq!(
        CamProfile::new(vec![ViaPoint::rest(0.0, 0.0)], 5),
        Err(SimError::TooFewViaPoints(1))
    );
    let mut dup = ok.clone();
    dup[2].master = dup[1].master;
    assert_eq!(
        CamProfile::new(dup, 5),
        Err(SimError::MasterNotIncreasing { index: 2 })
    );
    let mut dec = ok.clone();
    dec[3].master = 10.0;
    assert_eq!(
        CamProfile::new(dec, 3),
        Err(SimError::MasterNotIncreasing { index: 3 })
    );
    let mut nan = ok.clone();
    nan[1].acc = f64::NAN;
    assert_eq!(
        CamProfile::new(nan, 5),
        Err(SimError::NonFiniteViaPoint { index: 1 })
    );
    let mut inf = ok;
    inf[0].master = f64::NEG_INFINITY;
    assert_eq!(
        CamProfile::new(inf, 7),
        Err(SimError::NonFiniteViaPoint { index: 0 })
    );
    // Errors print a readable message.
    assert!(
        SimError::UnsupportedDegree(4)
            .to_string()
            .contains("3, 5 or 7")
    );
}
