//! The emitted C, compiled by the system C compiler, against the native implementation: every
//! output after every monitor call and the whole state after every bank, by bit pattern.
//!
//! A missing C compiler fails these tests (CI installs gcc); it never skips them.

mod common;

use std::process::Command;

use camgen::cbuild::{CBuild, compiler};
use camgen::emit::c::emit_c;
use camgen::literal::c_real;
use camgen::params::{Buffering, GenArgs, RealKind};
use camgen::plan::{ERR_REFERENCE, ERR_SAMPLE, ERR_THRESHOLD, Plan, STATE_MONITORING};
use camgen::scenario::{Record, count_values, first_mismatch, run_native_for, standard};

fn plan(args: GenArgs) -> Plan {
    Plan::new(&args.resolve().expect("valid parameters"))
}

/// A grid point with small buffers, so every scenario runs in well under a second.
fn small(n: i64, q: i64, d: i64, real: RealKind) -> Plan {
    plan(GenArgs {
        order: Some(n),
        q: Some(q),
        poly_degree: Some(d),
        buffer: Some(200),
        slice: Some(50),
        ref_models: Some(3),
        real: Some(real),
        ..Default::default()
    })
}

fn build(plan: &Plan, sanitize: bool) -> CBuild {
    assert!(
        compiler().is_some(),
        "no C compiler: set CC or install gcc; the C target cannot be checked without one"
    );
    CBuild::new(plan, sanitize).unwrap_or_else(|e| panic!("{e}"))
}

fn last_u64(records: &[Record], path: &str) -> u64 {
    records
        .iter()
        .rev()
        .find_map(|r| r.values.iter().find(|(p, _)| p == path).map(|v| v.1))
        .unwrap_or_else(|| panic!("{path} never recorded"))
}

/// Runs every standard scenario natively and compiled, asserts bit equality, returns the number
/// of values compared.
fn compare(plan: &Plan, c: &CBuild, buffers: usize, only: Option<&[&str]>) -> usize {
    let mut compared = 0;
    for sc in standard(plan, buffers, 7).expect("scenario signals") {
        if only.is_some_and(|names| !names.contains(&sc.name.as_str())) {
            continue;
        }
        let native = run_native_for(plan, &sc);
        let from_c = c.run(&sc).unwrap_or_else(|e| panic!("{e}"));
        let label = format!("C ({}, {})", plan.params.real().flag(), sc.name);
        if let Some(m) = first_mismatch(&native, &from_c, &label) {
            panic!("n={} q={} D={}: {m}", plan.n, plan.params.q(), plan.d);
        }
        assert!(
            last_u64(&native, "ModelCount") > 0,
            "{}: no model was identified",
            sc.name
        );
        compared += count_values(&native);
    }
    compared
}

#[test]
fn grid_lreal_bit_exact() {
    for (n, q, d) in common::GRID {
        let p = small(n, q, d, RealKind::Lreal);
        let values = compare(&p, &build(&p, false), 3, None);
        eprintln!("lreal n={n} q={q} d={d}: {values} values bit-exact");
    }
}

#[test]
fn grid_real_bit_exact() {
    for (n, q, d) in common::GRID {
        let p = small(n, q, d, RealKind::Real);
        let values = compare(&p, &build(&p, false), 3, None);
        eprintln!("real n={n} q={q} d={d}: {values} values bit-exact");
    }
}

/// CONFIRM = 2: the exceedance count and what Acknowledge does to it reach the outputs (the
/// events scenario has a faulty model right after an acknowledge); every scenario, native vs C.
#[test]
fn confirm_two_bit_exact() {
    for real in [RealKind::Lreal, RealKind::Real] {
        let p = plan(GenArgs {
            confirm: Some(2),
            ..small(2, 6, 5, real).params.args()
        });
        let values = compare(&p, &build(&p, false), 3, None);
        eprintln!("confirm 2 {}: {values} values bit-exact", real.flag());
    }
}

/// The transient gate (`--gate G`): every scenario, native vs trapped C, and it shuts in each.
#[test]
fn gate_on_grid_bit_exact() {
    for plan in common::gated_grid() {
        let c = camgen::verify::Executor::c(&plan).unwrap_or_else(|e| panic!("{e}"));
        let values = common::assert_gate_bit_exact(&plan, c);
        eprintln!(
            "{}: {values} values bit-exact",
            camgen::emit::st::command_line(&plan)
        );
    }
}

#[test]
fn default_configuration_bit_exact() {
    for real in [RealKind::Lreal, RealKind::Real] {
        let p = plan(GenArgs {
            real: Some(real),
            ..Default::default()
        });
        let values = compare(&p, &build(&p, false), 2, None);
        eprintln!("default {}: {values} values bit-exact", real.flag());
    }
}

#[test]
fn sanitizers_run_fault_and_events_clean() {
    for real in [RealKind::Lreal, RealKind::Real] {
        let p = small(2, 6, 5, real);
        compare(&p, &build(&p, true), 2, Some(&["fault", "events"]));
    }
}

/// Every AR order 1..=8 and every difference order 1..=7 (`common::every_order`), the healthy
/// and fault scenarios, native vs compiled C.
#[test]
fn every_order_and_difference_order_bit_exact() {
    for real in [RealKind::Lreal, RealKind::Real] {
        for p in common::every_order(real) {
            let values = compare(&p, &build(&p, false), 2, Some(&["healthy", "fault"]));
            assert!(values > 1000, "n={} D={}: too little compared", p.n, p.d);
        }
    }
}

/// The fifo and inline C (blocks.c with fifo_in.c and fifo_out.c) against native on every
/// standard scenario of their mode (fifo adds `starved`), LREAL and REAL, small buffers: the
/// `modes` tests compare them too, through bigger runs; this one takes seconds, so the mutation
/// check runs it first.
#[test]
fn fifo_and_inline_bit_exact() {
    for mode in [Buffering::Fifo, Buffering::Inline] {
        for real in [RealKind::Lreal, RealKind::Real] {
            let p = plan(GenArgs {
                buffering: Some(mode),
                ..small(2, 6, 4, real).params.args()
            });
            let values = compare(&p, &build(&p, false), 3, None);
            eprintln!("{mode:?} {real:?}: {values} values bit-exact");
        }
    }
}

/// The events scenario reaches the exceptional paths the bit-exact comparison is meant to cover.
#[test]
fn events_scenario_exercises_the_error_paths() {
    let p = small(2, 6, 5, RealKind::Lreal);
    let events = standard(&p, 2, 7)
        .unwrap()
        .into_iter()
        .find(|s| s.name == "events")
        .unwrap();
    let records = run_native_for(&p, &events);
    let seen = |path: &str, value: u64| {
        records
            .iter()
            .any(|r| r.values.iter().any(|(q, v)| q == path && *v == value))
    };
    for code in [ERR_SAMPLE.code, ERR_THRESHOLD.code, ERR_REFERENCE.code] {
        assert!(seen("ErrorID", code as u64), "ErrorID {code:#x} never seen");
    }
    assert!(seen("State", STATE_MONITORING as u64));
    assert!(seen("Fault", 1));
    // Two overruns: the sampler disabled between two runs of drops ends the first.
    assert!(seen("Overruns", 2));
}

/// The emitted files of the golden configurations (default N, S, R) are reviewed as snapshots.
#[test]
fn golden_snapshots() {
    for (name, params) in common::golden_configs() {
        let files = emit_c(&Plan::new(&params)).unwrap();
        assert_eq!(files[0].0, "CamHealth.h");
        assert_eq!(files[1].0, "CamHealth.c");
        insta::with_settings!({snapshot_path => "../golden", prepend_module_to_snapshot => false}, {
            insta::assert_snapshot!(format!("c_{name}.h"), common::redact_version(&files[0].1));
            insta::assert_snapshot!(format!("c_{name}.c"), common::redact_version(&files[1].1));
        });
    }
}

/// The fifo and inline modes at the defaults, as snapshots.
#[test]
fn golden_snapshots_of_the_buffering_modes() {
    for mode in [Buffering::Fifo, Buffering::Inline] {
        let files = emit_c(&mode_plan(mode, RealKind::Lreal)).unwrap();
        let m = mode.flag();
        insta::with_settings!({snapshot_path => "../golden", prepend_module_to_snapshot => false}, {
            insta::assert_snapshot!(format!("c_{m}.h"), common::redact_version(&files[0].1));
            insta::assert_snapshot!(format!("c_{m}.c"), common::redact_version(&files[1].1));
        });
    }
}

/// With the transient gate (`--gate 8`, what tune writes) in every buffering mode, as snapshots:
/// the Gate block, Track's `Frozen` input and `Gated` output, each monitor's `Gated`.
#[test]
fn golden_snapshots_with_the_gate() {
    for mode in [Buffering::Banks, Buffering::Fifo, Buffering::Inline] {
        let files = emit_c(&plan(GenArgs {
            buffering: Some(mode),
            gate: Some(8.0),
            ..Default::default()
        }))
        .unwrap();
        let m = mode.flag();
        insta::with_settings!({snapshot_path => "../golden", prepend_module_to_snapshot => false}, {
            insta::assert_snapshot!(format!("c_{m}_gate.h"), common::redact_version(&files[0].1));
            insta::assert_snapshot!(format!("c_{m}_gate.c"), common::redact_version(&files[1].1));
        });
    }
}

fn mode_plan(mode: Buffering, real: RealKind) -> Plan {
    plan(GenArgs {
        buffering: Some(mode),
        real: Some(real),
        ..Default::default()
    })
}

/// A program that wires the fifo blocks (or the inline block) as the header says and runs
/// them on a few windows of a deterministic signal; it prints the model count.
fn mode_main(plan: &Plan) -> String {
    let p = &plan.params.name();
    let (real, n) = (
        camgen::emit::c::real_type(plan.params.real()),
        plan.params.buffer(),
    );
    let wiring = match plan.params.buffering() {
        Buffering::Fifo => format!(
            "static struct {p}_Ring ring;\nstatic struct {p}_FifoIn in;\nstatic struct {p}_FifoOut out;\n\n\
             static void run(long t, {real} torque)\n{{\n    in.Ring = &ring;\n    out.Ring = &ring;\n\
             \x20   in.Enable = true;\n    in.Torque = torque;\n    in.Boundary = false;\n    {p}_FifoIn(&in);\n\
             \x20   if (t % 10 == 9) {{\n        out.Enable = true;\n        out.Threshold = {u}_THRESHOLD_DEFAULT;\n\
             \x20       {p}_FifoOut(&out);\n    }}\n}}\n\nstatic unsigned long models(void)\n{{\n    return (unsigned long)out.ModelCount;\n}}\n",
            u = p.to_uppercase()
        ),
        _ => format!(
            "static struct {p}_Inline blk;\n\nstatic void run(long t, {real} torque)\n{{\n    (void)t;\n\
             \x20   blk.Enable = true;\n    blk.Threshold = {u}_THRESHOLD_DEFAULT;\n    blk.Sampling = true;\n\
             \x20   blk.Torque = torque;\n    blk.Boundary = false;\n    {p}_Inline(&blk);\n}}\n\n\
             static unsigned long models(void)\n{{\n    return (unsigned long)blk.ModelCount;\n}}\n",
            u = p.to_uppercase()
        ),
    };
    format!(
        "#include <stdbool.h>\n#include <stdio.h>\n\n#include \"{p}.h\"\n\n{wiring}\n\
         int main(void)\n{{\n    long t;\n    {real} x = ({real})0.0;\n    {real} y = ({real})0.0;\n    {real} e;\n\
         \x20   unsigned long state = 1u;\n\n    for (t = 0; t < {total}; t++) {{\n\
         \x20       state = state * 1103515245u + 12345u;\n\
         \x20       e = ({real})((long)((state >> 16) & 1023u) - 512) / ({real})4096.0;\n\
         \x20       y = ({real})1.6 * x - ({real})0.8 * y + e;\n        x = y;\n        run(t, y);\n    }}\n\
         \x20   printf(\"%lu\\n\", models());\n    return 0;\n}}\n",
        total = 3 * n + 10
    )
}

/// The fifo and inline C builds warning-free with gcc (or `$CC`) and clang under the strict
/// flags, for both float types, and makes models.
#[test]
fn the_buffering_modes_build_warning_free_with_gcc_and_clang() {
    use camgen::cbuild::{Compiler, compile_with};
    let mut compilers = vec![Compiler::from_env().unwrap()];
    let clang = Compiler {
        program: "clang".into(),
        args: Vec::new(),
    };
    if clang.runs() {
        compilers.push(clang);
    } else {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI: clang is not installed"
        );
        eprintln!("clang is not installed: the clang build was NOT checked");
    }
    for cc in &compilers {
        for mode in [Buffering::Fifo, Buffering::Inline] {
            for real in [RealKind::Lreal, RealKind::Real] {
                let plan = plan(GenArgs {
                    buffering: Some(mode),
                    real: Some(real),
                    buffer: Some(1000),
                    ref_models: Some(1),
                    ..Default::default()
                });
                let dir = tempfile::tempdir().unwrap();
                let exe = compile_with(
                    cc,
                    &plan,
                    dir.path(),
                    "main.c",
                    &mode_main(&plan),
                    "modes",
                    &[],
                )
                .unwrap_or_else(|e| panic!("{} {mode:?} {real:?}: {e}", cc.line()));
                let out = Command::new(&exe).output().unwrap();
                assert!(out.status.success());
                let models: u64 = String::from_utf8_lossy(&out.stdout).trim().parse().unwrap();
                assert!(
                    models >= 2,
                    "{} {mode:?} {real:?}: {models} models",
                    cc.line()
                );
            }
        }
    }
}

#[test]
fn emission_is_deterministic_and_unescaped() {
    let p = plan(GenArgs::default());
    let a = emit_c(&p).unwrap();
    assert_eq!(a, emit_c(&p).unwrap());
    let c = &a[1].1;
    assert!(c.contains("i < CAMHEALTH_ORDER") && c.contains("&&"));
    assert!(!c.contains("&lt;") && !c.contains("&amp;") && !c.contains("&#"));
}

#[test]
fn prefix_names_files_and_identifiers() {
    let p = plan(GenArgs {
        name: Some("Press".into()),
        ..Default::default()
    });
    let files = emit_c(&p).unwrap();
    assert_eq!(files[0].0, "Press.h");
    assert!(files[0].1.contains("#define PRESS_BUFFER_SIZE 10000"));
    assert!(
        files[0]
            .1
            .contains("void Press_Monitor(struct Press_Monitor* inst);")
    );
    assert!(!files[1].1.contains("CamHealth"));
}

#[test]
fn literals_round_trip() {
    for x in [
        0.1,
        1e10,
        1e30,
        10.0,
        4.0,
        0.0,
        1.0,
        f64::MAX,
        f32::MAX as f64,
        35.0,
    ] {
        let d = c_real(x, RealKind::Lreal);
        assert!(d.contains('.') || d.contains('e'), "{d}");
        assert_eq!(d.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{d}");
        if !(x as f32).is_finite() {
            continue;
        }
        let f = c_real(x, RealKind::Real);
        let digits = f.strip_suffix('f').expect("float literals end in f");
        assert!(digits.contains('.') || digits.contains('e'), "{f}");
        assert_eq!(
            digits.parse::<f32>().unwrap().to_bits(),
            (x as f32).to_bits()
        );
    }
}
