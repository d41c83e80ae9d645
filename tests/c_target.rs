//! The emitted C, compiled by the system C compiler, against the native implementation.

use camgen::cbuild::{CBuild, compiler};
use camgen::params::{GenArgs, RealKind};
use camgen::plan::Plan;
use camgen::scenario::{count_values, first_mismatch, run_native_for, standard};

fn plan(args: GenArgs) -> Plan {
    Plan::new(&args.resolve().expect("valid parameters"))
}

#[test]
fn smoke() {
    assert!(compiler().is_some());
    let p = plan(GenArgs {
        buffer: Some(200),
        slice: Some(50),
        ref_models: Some(3),
        ..Default::default()
    });
    let build = CBuild::new(&p, false).unwrap_or_else(|e| panic!("{e}"));
    for sc in standard(&p, 3, 1).unwrap() {
        let native = run_native_for(&p, &sc);
        let c = build.run(&sc).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(first_mismatch(&native, &c, "C"), None, "{}", sc.name);
        eprintln!("{}: {} values", sc.name, count_values(&native));
    }
    let _ = RealKind::Real;
}
