//! VAR_GLOBAL / VAR_EXTERNAL: the generated library with camgen's `--example` wiring (a global
//! buffer shared by a fast and a slow PROGRAM) runs in the interpreter and matches native Rust.

use camgen::emit::st::{emit_example, emit_st};
use camgen::native::{Buffer, Monitor, MonitorInputs, Sampler};
use camgen::params::GenArgs;
use camgen::plan::Plan;
use camgen::scenario::signal_config;
use camgen::st::{Machine, Value, compile};

fn small_plan() -> Plan {
    Plan::new(
        &GenArgs {
            buffer: Some(1000),
            slice: Some(200),
            ref_models: Some(2),
            ..Default::default()
        }
        .resolve()
        .unwrap(),
    )
}

#[test]
fn example_programs_share_the_global_buffer() {
    let plan = small_plan();
    let text = emit_st(&plan).unwrap() + &emit_example(&plan).unwrap();
    let program = compile(&text)
        .unwrap_or_else(|ds| panic!("{}", ds.iter().map(|d| d.to_string()).collect::<String>()));
    let mut m = Machine::new(&program);
    let n = &plan.names;
    let fast = m.alloc(&n.fast_task).unwrap();
    let slow = m.alloc(&n.slow_task).unwrap();
    let buf = m.global(&format!("{}_Buf", plan.params.name)).unwrap();
    let torque = m.path(fast, "SlaveTorque").unwrap();
    let segment = m.path(fast, "SegmentStart").unwrap();
    let full0 = m.path(buf, "Full[0]").unwrap();
    // The VAR_EXTERNAL leads to the same global.
    assert_eq!(
        m.path(fast, &format!("{}_Buf.Full[0]", plan.params.name)),
        Ok(full0)
    );
    let count = m.path(slow, "Monitor.ModelCount").unwrap();
    let healthy = m.path(slow, "Healthy").unwrap();

    let samples = 8 * plan.params.buffer;
    let t = signal_config(&plan, samples, 3, None).generate().unwrap();
    let mut nbuf = Buffer::<f64>::new(&plan);
    let mut sampler = Sampler::default();
    let mut monitor = Monitor::<f64>::new(&plan);
    let inputs = MonitorInputs::<f64>::enabled(&plan);
    let mut saw_full = false;
    for (k, (&x, &b)) in t.torque.iter().zip(&t.boundary).enumerate() {
        m.write(torque, Value::LReal(x)).unwrap();
        m.write(segment, Value::Bool(b)).unwrap();
        m.call(fast, &[]).unwrap();
        sampler.step(&mut nbuf, true, x, b);
        saw_full |= m.read(full0) == Value::Bool(true);
        if (k + 1) % 10 == 0 {
            m.call(slow, &[]).unwrap();
            monitor.step(&mut nbuf, &inputs);
            assert_eq!(m.read(count), Value::UDInt(monitor.model_count), "tick {k}");
        }
    }
    assert!(
        saw_full,
        "the fast program never filled a bank of the global"
    );
    assert!(
        monitor.model_count >= 5,
        "only {} models",
        monitor.model_count
    );
    for (i, want) in monitor.model.iter().enumerate() {
        let got = m.read(m.path(slow, &format!("Monitor.Model[{i}]")).unwrap());
        assert_eq!(got, Value::LReal(*want), "Model[{i}]");
    }
    assert_eq!(
        m.read(healthy),
        Value::Bool(monitor.valid && monitor.reference_valid && !monitor.fault)
    );
    // The global is not part of either program's dump.
    assert!(m.dump(fast).iter().all(|(p, _)| !p.contains("_Buf")));
}

#[test]
fn var_external_must_match_a_global() {
    let ok = "VAR_GLOBAL G : DINT := 5; END_VAR
        PROGRAM P VAR_EXTERNAL G : DINT; END_VAR VAR X : DINT; END_VAR X := G; G := G + 1; END_PROGRAM";
    let prog = compile(ok).unwrap();
    let mut m = Machine::new(&prog);
    let p = m.alloc("P").unwrap();
    let q = m.alloc("P").unwrap();
    m.call(p, &[]).unwrap();
    m.call(q, &[]).unwrap();
    assert_eq!(m.read(m.path(q, "X").unwrap()), Value::DInt(6));
    let g = m.global("g").unwrap();
    assert_eq!(m.read(m.path(g, "").unwrap()), Value::DInt(7));
    assert!(m.global("H").is_err());

    let code = |src: &str| compile(src).unwrap_err()[0].code();
    let missing = "PROGRAM P VAR_EXTERNAL G : DINT; END_VAR END_PROGRAM";
    assert_eq!(code(missing), "E010");
    let after = "PROGRAM P VAR_EXTERNAL G : DINT; END_VAR END_PROGRAM VAR_GLOBAL G : DINT; END_VAR";
    assert_eq!(code(after), "E010");
    let mismatch =
        "VAR_GLOBAL G : DINT; END_VAR PROGRAM P VAR_EXTERNAL G : LREAL; END_VAR END_PROGRAM";
    assert_eq!(code(mismatch), "E012");
    let twice = "VAR_GLOBAL G : DINT; END_VAR VAR_GLOBAL G : DINT; END_VAR";
    assert_eq!(code(twice), "E011");
    let init =
        "VAR_GLOBAL G : DINT; END_VAR PROGRAM P VAR_EXTERNAL G : DINT := 1; END_VAR END_PROGRAM";
    assert_eq!(code(init), "E019");
    let constant = "VAR_GLOBAL CONSTANT G : DINT := 1; END_VAR
        PROGRAM P VAR_EXTERNAL G : DINT; END_VAR G := 2; END_PROGRAM";
    assert_eq!(code(constant), "E015");
}
