//! RNG: known-answer vectors and distribution sanity.
//!
//! The vectors were computed once from an independent transcription of the published
//! reference C code (Vigna's `splitmix64.c` and `xoshiro256starstar.c`), not from this crate.

use camgen::sim::{Rng, splitmix64};

#[test]
fn splitmix64_seed_zero_reference() {
    let mut s = 0;
    assert_eq!(splitmix64(&mut s), 0xe220a8397b1dcdaf);
    assert_eq!(splitmix64(&mut s), 0x6e789e6aa1b965f4);
}

#[test]
fn seeded_stream_known_answers() {
    let mut r = Rng::new(0);
    for e in [
        0x99ec5f36cb75f2b4u64,
        0xbf6e1f784956452a,
        0x1a5f849d4933e6e0,
        0x6aa594f1262d2d2c,
        0xbba5ad4a1f842e59,
    ] {
        assert_eq!(r.next_u64(), e);
    }
    let mut r = Rng::new(42);
    for e in [
        0x15780b2e0c2ec716u64,
        0x6104d9866d113a7e,
        0xae17533239e499a1,
        0xecb8ad4703b360a1,
        0xfde6dc7fe2ec5e64,
    ] {
        assert_eq!(r.next_u64(), e);
    }
}

#[test]
fn uniform_known_answers() {
    let mut r = Rng::new(0);
    assert_eq!(r.uniform(), 0.6012629994179048);
    assert_eq!(r.uniform(), 0.7477740925472398);
    let mut r = Rng::new(42);
    assert_eq!(r.uniform(), 0.08386297105988216);
    assert_eq!(r.uniform(), 0.3789802506626686);
}

#[test]
fn normal_known_answers() {
    // Reference: the same transcription of the reference generators, polar method with a
    // *correctly rounded* natural log (checked against 60-digit decimal arithmetic).
    let reference: [f64; 6] = [
        0.5981026483626094,
        1.4634599192204392,
        -0.8950525532379914,
        -0.1880627660388742,
        -2.415606685712082,
        1.1072094167289706,
    ];
    // Pinned bits of this crate (musl's log via `libm`). The first pair equals the
    // reference exactly; the second pair's s = 0x3fe50ffdbb1f065e is a case where musl's log
    // is 1 ulp from the correctly rounded value (see `libm_log_is_musl_not_platform`), which
    // moves those two deviates by 2 ulp. The third pair equals the reference again.
    let pinned: [u64; 6] = [
        0x3fe323a82a4bc9e5,
        0x3ff76a54f2c0effa,
        0xbfeca445408b789c,
        0xbfc81270d2ddbad6,
        0xc003532999190f0a,
        0x3ff1b72138aac960,
    ];
    let mut r = Rng::new(0);
    for (p, e) in pinned.iter().zip(reference) {
        let x = r.normal();
        assert_eq!(x.to_bits(), *p, "{x} vs pinned {}", f64::from_bits(*p));
        let ulps = (x.to_bits() as i64 - e.to_bits() as i64).abs();
        assert!(ulps <= 2, "{x} is {ulps} ulp from the reference {e}");
    }
}

#[test]
fn libm_log_is_musl_not_platform() {
    // ln(0x3fe50ffdbb1f065e) = -0.41824333851401992630667922822817989...; the correctly
    // rounded double is 0xbfdac47fb52c0131 (what glibc returns), musl/libm returns the
    // neighbour 0xbfdac47fb52c0132 (within its documented < 1 ulp). The simulator's normals
    // are defined with libm's value on every platform.
    let s = f64::from_bits(0x3fe50ffdbb1f065e);
    assert_eq!(libm::log(s).to_bits(), 0xbfdac47fb52c0132);
}

#[test]
fn uniform_range_and_mean() {
    let mut r = Rng::new(7);
    let n = 100_000;
    let mut sum = 0.0;
    for _ in 0..n {
        let u = r.uniform();
        assert!((0.0..1.0).contains(&u));
        sum += u;
    }
    let mean = sum / n as f64;
    // std of the mean is sqrt(1/12/n) ~ 9.1e-4.
    assert!((mean - 0.5).abs() < 5e-3, "mean {mean}");
}

#[test]
fn normal_mean_and_variance() {
    let mut r = Rng::new(12345);
    let n = 100_000;
    let xs: Vec<f64> = (0..n).map(|_| r.normal()).collect();
    let mean = xs.iter().sum::<f64>() / n as f64;
    let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64;
    let m4 = xs.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n as f64;
    // std of the mean ~ 3.2e-3; std of the variance ~ sqrt(2/n) ~ 4.5e-3.
    assert!(mean.abs() < 0.02, "mean {mean}");
    assert!((var - 1.0).abs() < 0.03, "var {var}");
    // Kurtosis of a normal is 3 (std of estimate ~ sqrt(96/n) ~ 0.03).
    assert!(
        (m4 / (var * var) - 3.0).abs() < 0.2,
        "kurtosis {}",
        m4 / (var * var)
    );
}

#[test]
fn determinism_and_seed_dependence() {
    let a: Vec<u64> = {
        let mut r = Rng::new(99);
        (0..100).map(|_| r.next_u64()).collect()
    };
    let b: Vec<u64> = {
        let mut r = Rng::new(99);
        (0..100).map(|_| r.next_u64()).collect()
    };
    let c: Vec<u64> = {
        let mut r = Rng::new(100);
        (0..100).map(|_| r.next_u64()).collect()
    };
    assert_eq!(a, b);
    assert_ne!(a, c);
}
