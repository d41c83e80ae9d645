//! Vendor containers: PLCopen XML validated against the TC6 v2.01 schema; the ST taken back out of
//! every container, reassembled into a plain ST unit and run bit for bit against native; golden
//! snapshots; GUIDs, CDATA and name limits.

mod common;

use std::path::Path;
use std::process::Command;

use camgen::emit::container::Files;
use camgen::emit::plcopen;
use camgen::params::{GenArgs, Params, RealKind};
use camgen::plan::Plan;
use camgen::scenario::{count_values, first_mismatch, run_native_for, standard};
use camgen::st_exec::run_st;
use common::xml::{self, Node};

const SCHEMA: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/schemas/tc6_xml_v201.xsd"
);

/// A small configuration, so that every container runs all scenarios in seconds.
fn small(n: i64, q: i64, d: i64, real: RealKind) -> Plan {
    Plan::new(
        &GenArgs {
            order: Some(n),
            q: Some(q),
            poly_degree: Some(d),
            real: Some(real),
            buffer: Some(1_000),
            slice: Some(128),
            ref_models: Some(3),
            ..Default::default()
        }
        .resolve()
        .unwrap(),
    )
}

fn file<'a>(files: &'a Files, path: &str) -> &'a str {
    files
        .iter()
        .find(|(p, _)| p == path)
        .map(|(_, t)| t.as_str())
        .unwrap_or_else(|| {
            panic!(
                "no {path} among {:?}",
                files.iter().map(|f| &f.0).collect::<Vec<_>>()
            )
        })
}

/// Runs the standard scenarios through `st` (a reassembled plain ST unit) and native; returns the
/// number of scenarios and of values compared.
fn assert_bit_exact(plan: &Plan, st: &str, what: &str) -> (usize, usize) {
    let mut values = 0;
    let scenarios = standard(plan, 3, 1).unwrap();
    for sc in &scenarios {
        let native = run_native_for(plan, sc);
        let got = run_st(plan, st, sc).unwrap_or_else(|e| {
            panic!("{what}, {}: {}\n--- reassembled ST ---\n{st}", sc.name, e.0)
        });
        if let Some(m) = first_mismatch(&native, &got, what) {
            panic!(
                "{what}, {} ({}): {m}",
                sc.name,
                camgen::emit::st::command_line(plan)
            );
        }
        values += count_values(&native);
    }
    assert!(values > 1_000, "{what}: too little compared ({values})");
    (scenarios.len(), values)
}

fn round_trip_plans() -> Vec<Plan> {
    vec![
        small(2, 6, 5, RealKind::Lreal),
        small(2, 6, 5, RealKind::Real),
        small(3, 4, 7, RealKind::Lreal),
    ]
}

// ---------------------------------------------------------------------------------------------
// PLCopen XML

fn xmllint_validate(paths: &[std::path::PathBuf]) {
    assert!(
        Path::new(SCHEMA).is_file(),
        "the PLCopen TC6 v2.01 schema is missing: expected it at {SCHEMA} \
         (the shared/schemas folder beside the crate); the XML cannot be validated without it"
    );
    let out = Command::new("xmllint")
        .arg("--noout")
        .arg("--schema")
        .arg(SCHEMA)
        .args(paths)
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "xmllint could not be run ({e}): install it (Debian: apt-get install libxml2-utils); \
                 the PLCopen XML cannot be validated without it"
            )
        });
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "xmllint rejected the XML:\n{stderr}");
    let validates = stderr.matches(" validates").count();
    assert_eq!(validates, paths.len(), "xmllint output:\n{stderr}");
}

#[test]
fn plcopen_validates_against_the_tc6_schema() {
    let dir = tempfile::tempdir().unwrap();
    let mut configs: Vec<(String, Params)> = Vec::new();
    for real in [RealKind::Lreal, RealKind::Real] {
        configs.push((
            format!("default_{}", real.flag()),
            GenArgs {
                real: Some(real),
                ..Default::default()
            }
            .resolve()
            .unwrap(),
        ));
        for &(n, q, d) in &common::GRID {
            configs.push((
                common::grid_name(n, q, d, real),
                common::grid_params(n, q, d, real),
            ));
        }
    }
    let mut paths = Vec::new();
    for (name, params) in &configs {
        let files = plcopen::emit_plcopen(&Plan::new(params)).unwrap();
        assert_eq!(files.len(), 1);
        let path = dir.path().join(format!("{name}.xml"));
        std::fs::write(&path, &files[0].1).unwrap();
        paths.push(path);
    }
    xmllint_validate(&paths);
    println!(
        "xmllint: {} PLCopen XML files valid against tc6_xml_v201.xsd",
        paths.len()
    );
}

#[test]
fn xmllint_really_rejects_a_broken_file() {
    let dir = tempfile::tempdir().unwrap();
    let plan = Plan::new(&Params::defaults());
    let text = plcopen::emit_plcopen(&plan).unwrap().remove(0).1;
    let broken = text.replacen("<dataTypes>", "<dataTypes><bogus/>", 1);
    let path = dir.path().join("broken.xml");
    std::fs::write(&path, broken).unwrap();
    let out = Command::new("xmllint")
        .args(["--noout", "--schema", SCHEMA])
        .arg(&path)
        .output()
        .expect("xmllint runs");
    assert!(!out.status.success());
}

fn plcopen_type(t: &Node) -> String {
    let e = t.elems().next().expect("a type element");
    match e.name.as_str() {
        "array" => {
            let dims: Vec<String> = e
                .all("dimension")
                .map(|d| format!("{}..{}", d.attr("lower").unwrap(), d.attr("upper").unwrap()))
                .collect();
            format!(
                "ARRAY[{}] OF {}",
                dims.join(", "),
                plcopen_type(e.child("baseType").unwrap())
            )
        }
        "derived" => e.attr("name").unwrap().to_string(),
        elementary => elementary.to_string(),
    }
}

fn plcopen_vars(list: &Node, out: &mut String) {
    for v in list.all("variable") {
        let init = v
            .child("initialValue")
            .map(|i| {
                format!(
                    " := {}",
                    i.child("simpleValue").unwrap().attr("value").unwrap()
                )
            })
            .unwrap_or_default();
        out.push_str(&format!(
            "    {} : {}{init};\n",
            v.attr("name").unwrap(),
            plcopen_type(v.child("type").unwrap())
        ));
    }
}

/// Rebuilds a plain ST unit from the XML alone: declarations from `dataTypes` and each
/// `interface`, statements from each `body`.
fn st_from_plcopen(doc: &str) -> String {
    let root = xml::parse(doc);
    let types = root.child("types").unwrap();
    let mut st = String::new();
    for t in types.child("dataTypes").unwrap().all("dataType") {
        st.push_str(&format!("TYPE {} :\nSTRUCT\n", t.attr("name").unwrap()));
        plcopen_vars(
            t.child("baseType").unwrap().child("struct").unwrap(),
            &mut st,
        );
        st.push_str("END_STRUCT\nEND_TYPE\n\n");
    }
    for p in types.child("pous").unwrap().all("pou") {
        assert_eq!(p.attr("pouType"), Some("functionBlock"));
        st.push_str(&format!("FUNCTION_BLOCK {}\n", p.attr("name").unwrap()));
        for list in p.child("interface").unwrap().elems() {
            let keyword = match (
                list.name.as_str(),
                list.attr("constant"),
                list.attr("retain"),
            ) {
                ("inputVars", None, None) => "VAR_INPUT",
                ("outputVars", None, None) => "VAR_OUTPUT",
                ("inOutVars", None, None) => "VAR_IN_OUT",
                ("tempVars", None, None) => "VAR_TEMP",
                ("localVars", None, None) => "VAR",
                ("localVars", Some("true"), None) => "VAR CONSTANT",
                ("localVars", None, Some("true")) => "VAR RETAIN",
                other => panic!("unexpected variable list {other:?}"),
            };
            st.push_str(keyword);
            st.push('\n');
            plcopen_vars(list, &mut st);
            st.push_str("END_VAR\n");
        }
        let xhtml = p
            .child("body")
            .unwrap()
            .child("ST")
            .unwrap()
            .child("xhtml")
            .unwrap();
        assert_eq!(xhtml.attr("xmlns"), Some("http://www.w3.org/1999/xhtml"));
        st.push_str(&xhtml.text());
        st.push_str("\nEND_FUNCTION_BLOCK\n\n");
    }
    st
}

#[test]
fn plcopen_interface_and_bodies_run_bit_exact() {
    for plan in round_trip_plans() {
        let files = plcopen::emit_plcopen(&plan).unwrap();
        let st = st_from_plcopen(file(&files, &format!("{}.xml", plan.params.name)));
        let (s, v) = assert_bit_exact(&plan, &st, "PLCopen");
        println!(
            "PLCopen {}: {s} scenarios, {v} values bit-exact",
            camgen::emit::st::command_line(&plan)
        );
    }
}

#[test]
#[ignore]
fn dump_for_review() {
    let plan = small(2, 6, 5, RealKind::Lreal);
    let out = Path::new("/tmp/camgen-review");
    let _ = std::fs::create_dir_all(out);
    for (p, t) in plcopen::emit_plcopen(&plan).unwrap() {
        std::fs::write(out.join(p), t).unwrap();
    }
}
