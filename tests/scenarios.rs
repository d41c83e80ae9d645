//! What the built-in scenarios reach, read from the native record streams (the executors are
//! compared against these bit for bit elsewhere): every ErrorID and State at the defaults, no
//! NaN or infinite output anywhere, and standstill handled as a state, not a fault.

mod common;

use std::collections::BTreeSet;

use camgen::native::{Differencer, Oriv, Real};
use camgen::params::{GenArgs, Params, RealKind};
use camgen::plan::{
    ERR_NONE, ERR_NUMERIC, ERR_REFERENCE, ERROR_CODES, Plan, STATE_DISABLED, STATE_LEARNING,
    STATE_MONITORING, STATE_NO_EXCITATION,
};
use camgen::scenario::{Record, eta_beyond_guard, faults, run_native_for, singular, standard};

fn params(real: RealKind) -> Params {
    GenArgs {
        real: Some(real),
        ..Default::default()
    }
    .resolve()
    .unwrap()
}

fn value(r: &Record, path: &str) -> u64 {
    r.values
        .iter()
        .find(|(p, _)| p == path)
        .unwrap_or_else(|| panic!("{path} not recorded"))
        .1
}

fn outputs(records: &[Record]) -> impl Iterator<Item = &Record> {
    records.iter().filter(|r| r.kind == "outputs")
}

/// The float outputs of a record, decoded.
fn reals(r: &Record, real: RealKind) -> Vec<(String, f64)> {
    let names = [
        "Model",
        "ReferenceModel",
        "Indices",
        "Nrmse",
        "Energy",
        "ReferenceEnergy",
    ];
    r.values
        .iter()
        .filter(|(p, _)| names.contains(&p.split('[').next().unwrap()))
        .map(|(p, b)| {
            let x = match real {
                RealKind::Lreal => f64::from_bits(*b),
                RealKind::Real => f32::from_bits(*b as u32) as f64,
            };
            (p.clone(), x)
        })
        .collect()
}

#[test]
fn faults_scenario_reaches_every_error_and_state() {
    for real in [RealKind::Lreal, RealKind::Real] {
        let plan = Plan::new(&params(real));
        let scenarios = standard(&plan, 2, 1).unwrap();
        let faults = scenarios.iter().find(|s| s.name == "faults").unwrap();
        let rec = run_native_for(&plan, faults);
        let errors: BTreeSet<i64> = outputs(&rec).map(|r| value(r, "ErrorID") as i64).collect();
        let states: BTreeSet<i64> = outputs(&rec).map(|r| value(r, "State") as i64).collect();
        let mut want: BTreeSet<i64> = ERROR_CODES.iter().map(|e| e.code as i64).collect();
        want.insert(ERR_NONE as i64);
        assert_eq!(errors, want, "{real:?}: error codes reached");
        let all_states: BTreeSet<i64> = [
            STATE_DISABLED,
            STATE_LEARNING,
            STATE_MONITORING,
            STATE_NO_EXCITATION,
        ]
        .into_iter()
        .map(i64::from)
        .collect();
        assert_eq!(states, all_states, "{real:?}: states reached");
        // Saturation: the preset counters reach COUNT_MAX and stay there.
        let last = outputs(&rec).last().unwrap();
        for c in ["ModelCount", "Overruns", "Dropped"] {
            assert_eq!(value(last, c), u32::MAX as u64, "{real:?}: {c} saturates");
        }
        // Staleness: Valid went FALSE while enabled without error, and came back.
        let stale = outputs(&rec)
            .any(|r| value(r, "Busy") == 1 && value(r, "Valid") == 0 && value(r, "ModelCount") > 0);
        assert!(stale, "{real:?}: a stale model made Valid FALSE");
        assert_eq!(
            value(last, "Valid"),
            1,
            "{real:?}: fresh models make it valid again"
        );
        // The refused learned reference (preset sums) is followed by a learned one.
        let first_ref_error = outputs(&rec)
            .position(|r| value(r, "ErrorID") == ERR_REFERENCE.code as u64)
            .unwrap();
        let learned = outputs(&rec)
            .position(|r| value(r, "ReferenceValid") == 1)
            .unwrap();
        assert!(first_ref_error < learned);
    }
}

#[test]
fn standstill_is_a_state_not_a_fault() {
    for real in [RealKind::Lreal, RealKind::Real] {
        let plan = Plan::new(&params(real));
        let scenarios = standard(&plan, 2, 1).unwrap();
        let faults = scenarios.iter().find(|s| s.name == "faults").unwrap();
        let rec = run_native_for(&plan, faults);
        let outs: Vec<&Record> = outputs(&rec).collect();
        let quiet: Vec<usize> = (0..outs.len())
            .filter(|&i| value(outs[i], "State") == STATE_NO_EXCITATION as u64)
            .collect();
        assert!(!quiet.is_empty());
        // No fault while quiet, and monitoring again on the next healthy buffer.
        for &i in &quiet {
            assert_eq!(value(outs[i], "Fault"), 0);
            assert_eq!(value(outs[i], "ErrorID"), 0);
        }
        let after = *quiet.last().unwrap() + 1;
        assert_eq!(value(outs[after], "State"), STATE_MONITORING as u64);
        let count_before = value(outs[quiet[0]], "ModelCount");
        assert_eq!(
            value(outs[*quiet.last().unwrap()], "ModelCount"),
            count_before,
            "a quiet buffer makes no model"
        );
    }
}

#[test]
fn no_output_is_ever_nan_or_infinite() {
    for real in [RealKind::Lreal, RealKind::Real] {
        for (n, q, d) in common::GRID {
            let mut p = common::grid_params(n, q, d, real);
            p = GenArgs {
                order: Some(p.order() as i64),
                q: Some(p.q() as i64),
                poly_degree: Some(d),
                real: Some(real),
                buffer: Some(1_000),
                slice: Some(128),
                ref_models: Some(3),
                ..Default::default()
            }
            .resolve()
            .unwrap();
            let plan = Plan::new(&p);
            for sc in standard(&plan, 2, 7).unwrap() {
                for r in outputs(&run_native_for(&plan, &sc)) {
                    for (path, x) in reals(r, real) {
                        assert!(
                            x.is_finite(),
                            "{real:?} {n}/{q}/{d} {}: {path} = {x}",
                            sc.name
                        );
                    }
                }
            }
        }
    }
}

/// The events scenario reaches what it claims: a NaN and an infinite sample (ERR_SAMPLE), a bad
/// threshold (ERR_THRESHOLD), a refused external reference (ERR_REFERENCE), the disabled state.
#[test]
fn events_scenario_reaches_the_codes_it_claims() {
    use camgen::plan::{ERR_SAMPLE, ERR_THRESHOLD};
    for real in [RealKind::Lreal, RealKind::Real] {
        let plan = Plan::new(&params(real));
        let scenarios = standard(&plan, 2, 1).unwrap();
        let events = scenarios.iter().find(|s| s.name == "events").unwrap();
        let rec = run_native_for(&plan, events);
        let errors: BTreeSet<i64> = outputs(&rec).map(|r| value(r, "ErrorID") as i64).collect();
        for code in [ERR_SAMPLE.code, ERR_THRESHOLD.code, ERR_REFERENCE.code] {
            assert!(
                errors.contains(&(code as i64)),
                "{real:?}: {code:#x} not reached"
            );
        }
        assert!(outputs(&rec).any(|r| value(r, "State") == STATE_DISABLED as u64));
        assert!(
            outputs(&rec).any(|r| value(r, "Fault") == 1),
            "the low threshold latches"
        );
    }
}

/// What the ORIV update the next valid `y` would make meets, recomputed from the state in the
/// canonical operation order.
struct NextUpdate {
    /// Every eta_j within GUARD (the first check).
    eta_within: bool,
    /// Every (P eta)_i, (P phi)_i and S_ij within GUARD (the next two checks).
    s_within: bool,
    /// S11, S12, S21, S22.
    s: [f64; 4],
    /// det S.
    det: f64,
}

fn next_update<F: Real>(o: &Oriv<F>, plan: &Plan) -> NextUpdate {
    let (n, m) = (plan.n, plan.m);
    let g = F::from_f64(plan.limits.guard);
    let within = |x: &F| x.abs() <= g;
    // After the push, History[1 + j] is today's History[j].
    let phi: Vec<F> = (0..n).map(|j| -o.history.words()[j]).collect();
    let z: Vec<F> = (0..m)
        .map(|k| -o.history.words()[plan.lag - 1 + k])
        .collect();
    let mut zz = F::ZERO;
    for k in 0..m {
        zz = zz + z[k] * z[k];
    }
    let eta: Vec<F> = (0..n)
        .map(|j| {
            let mut acc = F::ZERO;
            for k in 0..m {
                acc = acc + o.r[k * n + j] * z[k];
            }
            acc
        })
        .collect();
    let times_p = |v: &[F]| -> Vec<F> {
        (0..n)
            .map(|i| {
                let mut acc = F::ZERO;
                for j in 0..n {
                    acc = acc + o.p[i * n + j] * v[j];
                }
                acc
            })
            .collect()
    };
    let (pe, pp) = (times_p(&eta), times_p(&phi));
    let dot = |a: &[F], b: &[F]| {
        let mut acc = F::ZERO;
        for i in 0..n {
            acc = acc + a[i] * b[i];
        }
        acc
    };
    let s = [
        dot(&eta, &pe) - zz,
        dot(&eta, &pp) + F::ONE,
        dot(&phi, &pe) + F::ONE,
        dot(&phi, &pp),
    ];
    NextUpdate {
        eta_within: eta.iter().all(within),
        s_within: pe.iter().chain(&pp).chain(&s).all(within),
        s: s.map(|x| x.to_f64()),
        det: (s[0] * s[3] - s[1] * s[2]).to_f64(),
    }
}

/// Runs one buffer through the native differencer and ORIV; returns the updates made and what
/// the update that faulted met.
fn first_fault<F: Real>(plan: &Plan, torque: &[f64], boundary: &[bool]) -> (u32, NextUpdate) {
    let mut diff = Differencer::<F>::new(plan);
    let mut oriv = Oriv::<F>::new(plan);
    for (i, (&x, &b)) in torque.iter().zip(boundary).enumerate() {
        diff.step(F::from_f64(x), b || i == 0);
        let next = next_update(&oriv, plan);
        oriv.step(i == 0, diff.y, diff.valid);
        if oriv.fault {
            return (oriv.updates, next);
        }
    }
    panic!("the buffer made no numerical fault");
}

fn first_fault_for(plan: &Plan, (torque, boundary): (Vec<f64>, Vec<bool>)) -> (u32, NextUpdate) {
    match plan.params.real() {
        RealKind::Lreal => first_fault::<f64>(plan, &torque, &boundary),
        RealKind::Real => first_fault::<f32>(plan, &torque, &boundary),
    }
}

fn label(plan: &Plan) -> String {
    format!(
        "{} n={} q={} D={} N={}",
        plan.params.real().flag(),
        plan.n,
        plan.params.q(),
        plan.d,
        plan.params.buffer()
    )
}

/// The defaults, the grid and the small grid the ST and C comparisons run, in LREAL and REAL.
fn test_plans() -> Vec<Plan> {
    let mut plans = Vec::new();
    for real in [RealKind::Lreal, RealKind::Real] {
        plans.push(Plan::new(&params(real)));
        for (n, q, d) in common::GRID {
            plans.push(Plan::new(&common::grid_params(n, q, d, real)));
            plans.push(common::small(n, q, d, real));
        }
    }
    plans
}

/// The singular buffer faults at its second update through the conditioning check alone: eta,
/// P eta, P phi and every S_ij within GUARD, det S not 0, max |S_ij| > GUARD min(|det|, 1).
#[test]
fn a_nearly_singular_s_is_refused_by_the_conditioning_check() {
    for plan in &test_plans() {
        let label = label(plan);
        let buffer = singular(plan).expect("the plan leaves room for a singular S");
        let (updates, next) = first_fault_for(plan, buffer);
        let g = plan.limits.guard;
        let max = next.s.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        eprintln!(
            "{label}: S = {:?}, det = {:e}, max |S| / GUARD = {:e}",
            next.s,
            next.det,
            max / g
        );
        assert_eq!(updates, 1, "{label}: the second update faults");
        assert!(next.eta_within && next.s_within, "{label}: within GUARD");
        assert!(next.det != 0.0, "{label}: det S is not 0");
        assert!(
            max > g * next.det.abs().min(1.0),
            "{label}: S is ill-conditioned"
        );
    }
}

/// The eta buffer faults at its second update on eta beyond GUARD. It is reachable wherever
/// the ST and C comparisons run it (LREAL everywhere, REAL at N = 1000), not everywhere.
#[test]
fn large_instruments_after_an_update_put_eta_beyond_guard() {
    let mut reached = 0;
    for plan in &test_plans() {
        let label = label(plan);
        let Some(buffer) = eta_beyond_guard(plan) else {
            assert!(
                plan.params.real() == RealKind::Real && plan.params.buffer() == 10_000,
                "{label}: no room for eta beyond GUARD"
            );
            continue;
        };
        let (updates, next) = first_fault_for(plan, buffer);
        assert_eq!(updates, 1, "{label}: the second update faults");
        assert!(!next.eta_within, "{label}: on eta");
        reached += 1;
    }
    assert!(reached >= 16, "{reached} plans reach it");
}

/// In the faults scenario every crafted fault is a separate ERR_NUMERIC, besides the white
/// noise's (which leaves GUARD at a later check).
#[test]
fn the_faults_scenario_reports_each_numerical_fault() {
    for plan in &test_plans() {
        let label = label(plan);
        let sc = faults(plan, 3).unwrap();
        let rec = run_native_for(plan, &sc);
        let mut runs = 0;
        let mut prev = 0;
        for r in outputs(&rec) {
            let e = value(r, "ErrorID");
            if e == ERR_NUMERIC.code as u64 && prev != e {
                runs += 1;
            }
            prev = e;
        }
        let crafted = [singular(plan).is_some(), eta_beyond_guard(plan).is_some()];
        let want = 1 + crafted.iter().filter(|&&c| c).count();
        assert_eq!(runs, want, "{label}: separate numerical faults");
    }
}
