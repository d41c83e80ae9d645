//! Native vs interpreted ST, bit for bit, on the golden grid and all scenarios.

mod common;

use camgen::emit::st::emit_st;
use camgen::params::{GenArgs, RealKind};
use camgen::plan::{ERR_REFERENCE, ERR_SAMPLE, ERR_THRESHOLD, Plan};
use camgen::scenario::{Record, count_values, first_mismatch, run_native_for, standard};
use camgen::st_exec::run_st;

fn assert_bit_exact(plan: &Plan, buffers: usize, seed: u64) -> usize {
    bit_exact_values(plan, buffers, seed, None)
        .iter()
        .map(|(_, v)| v)
        .sum()
}

/// Runs the standard scenarios (those named in `only`, or all) natively and in strict ST,
/// panics at the first value that differs, and returns each scenario's count of values compared.
fn bit_exact_values(
    plan: &Plan,
    buffers: usize,
    seed: u64,
    only: Option<&[&str]>,
) -> Vec<(String, usize)> {
    let text = emit_st(plan).unwrap();
    let mut values = Vec::new();
    for sc in standard(plan, buffers, seed).unwrap() {
        if only.is_some_and(|names| !names.contains(&sc.name.as_str())) {
            continue;
        }
        let native = run_native_for(plan, &sc);
        let st = run_st(plan, &text, &sc).unwrap_or_else(|e| panic!("{}: {}", sc.name, e.0));
        if let Some(m) = first_mismatch(&native, &st, "ST") {
            panic!(
                "{} ({}): {m}",
                sc.name,
                camgen::emit::st::command_line(plan)
            );
        }
        values.push((sc.name.clone(), count_values(&native)));
    }
    values
}

#[test]
fn grid_lreal_and_real_all_scenarios() {
    for &(n, q, d) in &common::GRID {
        for real in [RealKind::Lreal, RealKind::Real] {
            let values = assert_bit_exact(&common::small(n, q, d, real), 4, 5);
            assert!(values > 10_000, "too little compared: {values}");
        }
    }
}

/// Every AR order 1..=8 and every difference order 1..=7 (`common::every_order`), the healthy
/// and fault scenarios, native vs strict ST.
#[test]
fn every_order_and_difference_order_healthy_and_fault() {
    for real in [RealKind::Lreal, RealKind::Real] {
        for plan in common::every_order(real) {
            let values = bit_exact_values(&plan, 2, 3, Some(&["healthy", "fault"]));
            assert_eq!(values.len(), 2);
            for (name, count) in values {
                assert!(count > 1000, "{name}: too little compared");
            }
        }
    }
}

/// CONFIRM = 2: a fault latches only after two faulty models in a row, so the confirm counter
/// (and what Acknowledge does to it) reaches the outputs; every scenario, native vs strict ST.
#[test]
fn confirm_two_all_scenarios() {
    for real in [RealKind::Lreal, RealKind::Real] {
        let base = common::small(2, 6, 5, real);
        let plan = Plan::new(
            &GenArgs {
                confirm: Some(2),
                ..base.params.args()
            }
            .resolve()
            .unwrap(),
        );
        let values = assert_bit_exact(&plan, 4, 5);
        assert!(values > 10_000, "too little compared: {values}");
    }
}

/// The transient gate (`--gate G`): every scenario, native vs strict-mode ST, and it shuts in each.
#[test]
fn gate_on_grid_all_scenarios() {
    for plan in common::gated_grid() {
        let st = camgen::verify::Executor::st(&plan).unwrap();
        let values = common::assert_gate_bit_exact(&plan, st);
        eprintln!(
            "{}: {values} values bit-exact",
            camgen::emit::st::command_line(&plan)
        );
    }
}

#[test]
fn default_configuration_twenty_buffers() {
    for real in [RealKind::Lreal, RealKind::Real] {
        let plan = Plan::new(
            &GenArgs {
                real: Some(real),
                ..Default::default()
            }
            .resolve()
            .unwrap(),
        );
        assert_bit_exact(&plan, 20, 1);
    }
}

/// The comparison can fail: a reassociated sum in the emitted text is caught.
#[test]
fn a_changed_operation_order_is_caught() {
    let plan = common::small(2, 6, 5, RealKind::Lreal);
    let text = emit_st(&plan).unwrap();
    let from = "Theta[i] := Theta[i] + (K0[i] * E0 + K1[i] * E1);";
    assert!(text.contains(from));
    let mutated = text.replace(from, "Theta[i] := (Theta[i] + K0[i] * E0) + K1[i] * E1;");
    let sc = &standard(&plan, 2, 5).unwrap()[0];
    let native = run_native_for(&plan, sc);
    let st = run_st(&plan, &mutated, sc).unwrap();
    let m = first_mismatch(&native, &st, "ST").expect("a mismatch");
    assert!(m.contains("native 0x") && m.contains("ST 0x"), "{m}");
}

fn seen(records: &[Record], path: &str, value: u64) -> bool {
    records
        .iter()
        .any(|r| r.values.iter().any(|(p, v)| p == path && *v == value))
}

/// The events scenario really takes every exceptional path it claims to.
#[test]
fn events_scenario_covers_every_path() {
    for real in [RealKind::Lreal, RealKind::Real] {
        let plan = common::small(2, 6, 5, real);
        let sc = standard(&plan, 2, 5).unwrap().remove(2);
        assert_eq!(sc.name, "events");
        let r = run_native_for(&plan, &sc);
        for code in [ERR_SAMPLE.code, ERR_THRESHOLD.code, ERR_REFERENCE.code] {
            assert!(
                seen(&r, "ErrorID", code as u64),
                "ErrorID {code:#x} never raised"
            );
        }
        assert!(seen(&r, "Fault", 1), "the fault never latched");
        assert!(
            seen(&r, "Busy", 0) && seen(&r, "State", 0),
            "never disabled"
        );
        assert!(
            r.iter()
                .any(|x| x.values.iter().any(|(p, v)| p == "Overruns" && *v > 0)),
            "no overrun"
        );
        assert!(
            seen(&r, "State", 2) && seen(&r, "State", 1),
            "no relearn after monitoring"
        );
    }
}
