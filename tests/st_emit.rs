//! Golden snapshots of the emitted Structured Text, and its determinism.

mod common;

use camgen::emit::st::{ExampleForm, emit_example, emit_st};
use camgen::params::{Buffering, GenArgs, Params, RealKind};
use camgen::plan::Plan;

#[test]
fn golden_st_files() {
    for (name, params) in common::golden_configs() {
        let text = emit_st(&Plan::new(&params)).unwrap();
        insta::with_settings!({
            snapshot_path => "../golden",
            prepend_module_to_snapshot => false,
        }, {
            insta::assert_snapshot!(format!("st_{name}"), common::redact_version(&text));
        });
    }
}

#[test]
fn golden_example_program() {
    let plan = Plan::new(&Params::defaults());
    for (form, name) in [
        (ExampleForm::Standard, "st_example"),
        (ExampleForm::Gvl, "st_example_gvl"),
    ] {
        let text = emit_example(&plan, form).unwrap();
        insta::with_settings!({
            snapshot_path => "../golden",
            prepend_module_to_snapshot => false,
        }, {
            insta::assert_snapshot!(name, common::redact_version(&text));
        });
    }
}

/// The fifo and inline modes at the defaults: the library and both example forms.
#[test]
fn golden_buffering_modes() {
    for mode in [Buffering::Fifo, Buffering::Inline] {
        let plan = Plan::new(
            &GenArgs {
                buffering: Some(mode),
                ..Default::default()
            }
            .resolve()
            .unwrap(),
        );
        let m = mode.flag();
        for (name, text) in [
            (format!("st_{m}"), emit_st(&plan).unwrap()),
            (
                format!("st_example_{m}"),
                emit_example(&plan, ExampleForm::Standard).unwrap(),
            ),
            (
                format!("st_example_gvl_{m}"),
                emit_example(&plan, ExampleForm::Gvl).unwrap(),
            ),
        ] {
            insta::with_settings!({
                snapshot_path => "../golden",
                prepend_module_to_snapshot => false,
            }, {
                insta::assert_snapshot!(name, common::redact_version(&text));
            });
        }
    }
}

/// With the transient gate (`--gate 8`, what tune writes) in every buffering mode: the library.
#[test]
fn golden_gate_in_every_mode() {
    for mode in [Buffering::Banks, Buffering::Fifo, Buffering::Inline] {
        let plan = Plan::new(
            &GenArgs {
                buffering: Some(mode),
                gate: Some(8.0),
                ..Default::default()
            }
            .resolve()
            .unwrap(),
        );
        insta::with_settings!({
            snapshot_path => "../golden",
            prepend_module_to_snapshot => false,
        }, {
            insta::assert_snapshot!(format!("st_{}_gate", mode.flag()), common::redact_version(&emit_st(&plan).unwrap()));
        });
    }
}

#[test]
fn same_parameters_same_bytes() {
    for (_, params) in common::golden_configs() {
        let a = emit_st(&Plan::new(&params)).unwrap();
        let b = emit_st(&Plan::new(&params.clone())).unwrap();
        assert_eq!(a, b);
    }
}

#[test]
fn output_keeps_to_portable_st_basics() {
    for (name, params) in common::golden_configs() {
        let text = emit_st(&Plan::new(&params)).unwrap();
        assert!(text.is_ascii(), "{name}: non-ASCII output");
        assert!(!text.contains("//"), "{name}: a // comment");
        assert!(!text.contains("**"), "{name}: ** instead of EXPT");
        assert!(
            !text.contains('{'),
            "{name}: a pragma or an unrendered template tag"
        );
        assert!(
            !text.contains("&lt;") && !text.contains("&gt;"),
            "{name}: HTML-escaped"
        );
        assert!(text.contains("<= GUARD"), "{name}: bound checks lost");
        assert!(
            !text.contains("MAX_VALUE"),
            "{name}: no largest-value literal"
        );
        // Comments never nest: between an opener and its closer there is no other opener.
        let mut depth = 0;
        for (i, _) in text.char_indices() {
            if text[i..].starts_with("(*") {
                depth += 1;
                assert_eq!(depth, 1, "{name}: nested comment at byte {i}");
            } else if text[i..].starts_with("*)") {
                depth -= 1;
            }
        }
        assert_eq!(depth, 0);
        // The reference is retentive.
        assert!(text.contains("VAR RETAIN\n    RefModel"), "{name}");
    }
}

/// No dead declarations: every constant, local, retained and temporary variable of a block is
/// used in its body (inputs and outputs are the interface).
#[test]
fn every_internal_declaration_is_used() {
    use camgen::blocks::Section;
    for (name, params) in common::golden_configs() {
        let plan = Plan::new(&params);
        let bodies = camgen::emit::st::bodies(&plan).unwrap();
        for b in plan.blocks().iter().filter(|b| !b.is_struct) {
            let body = &bodies.iter().find(|(n, _)| *n == b.name).unwrap().1;
            // Comments do not count as a use.
            let mut code = String::new();
            let mut rest = body.as_str();
            while let Some(open) = rest.find("(*") {
                code.push_str(&rest[..open]);
                rest = &rest[open + rest[open..].find("*)").unwrap() + 2..];
            }
            code.push_str(rest);
            let words: std::collections::HashSet<&str> = code
                .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .collect();
            for (section, v) in b.vars() {
                if matches!(section, Section::Input | Section::Output) {
                    continue;
                }
                assert!(
                    words.contains(v.name.as_str()),
                    "{name}: {}.{} is never used",
                    b.name,
                    v.name
                );
            }
        }
    }
}

/// Every real literal in a statement is typed (`REAL#4.0`, `LREAL#0.0`), so no compiler can
/// evaluate a REAL expression in double precision (PORTABLE_ST.md); declarations' initial
/// values are typed by their declaration and are not statements.
#[test]
fn no_untyped_real_literal_in_any_body() {
    for real in [RealKind::Lreal, RealKind::Real] {
        for (n, q, d) in common::GRID {
            let plan = Plan::new(&common::grid_params(n, q, d, real));
            for (block, body) in camgen::emit::st::bodies(&plan).unwrap() {
                let mut typed = 0;
                for (line_no, line) in strip_comments(&body).lines().enumerate() {
                    let b = line.as_bytes();
                    let mut i = 0;
                    while i < b.len() {
                        if b[i].is_ascii_digit()
                            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'))
                        {
                            let start = i;
                            while i < b.len()
                                && (b[i].is_ascii_alphanumeric() || b[i] == b'.' || b[i] == b'#')
                            {
                                i += 1;
                            }
                            let word = &line[start..i];
                            if word.contains('.') {
                                let prefix = &line[..start];
                                assert!(
                                    prefix.ends_with("REAL#"),
                                    "{block} line {}: untyped real literal {word}: {line}",
                                    line_no + 1
                                );
                                typed += 1;
                            }
                        } else {
                            i += 1;
                        }
                    }
                }
                if block == plan.names.oriv || block == plan.names.monitor {
                    assert!(typed > 0, "{block}: the check found no literal at all");
                }
            }
        }
    }
}

fn strip_comments(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(i) = rest.find("(*") {
        out.push_str(&rest[..i]);
        let end = rest[i..]
            .find("*)")
            .map(|e| i + e + 2)
            .unwrap_or(rest.len());
        // Keep the line structure.
        out.extend(rest[i..end].chars().filter(|&c| c == '\n'));
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}
