//! Regression pin of the paper trace's bits.
//!
//! These values were taken from this crate's own output (commit of this file), not from an
//! independent reference: they guard the *stability* of the stream (seeding, draw order,
//! burn-in, summation order, libm's log), so that emitted ST/C verified against one trace
//! stays verified. A deliberate change of the generator must update them and say so.

use camgen::sim::paper_trace;

fn fnv1a(xs: &[f64]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for x in xs {
        for b in x.to_bits().to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x100000001b3);
        }
    }
    h
}

#[test]
fn paper_trace_seed_1_bits_are_stable() {
    let t = paper_trace(1);
    assert_eq!(t.torque[0].to_bits(), 0x3f3d029a7c400595);
    assert_eq!(t.torque[1].to_bits(), 0x3fea850a4d17c4e6);
    assert_eq!(t.torque[24_999].to_bits(), 0x3fea8a24e1da2188);
    assert_eq!(fnv1a(&t.torque), 0x5977ee97dbcb54f7);
}
