//! Rendered diagnostics for malformed programs (inline snapshots).

use camgen::st::{Machine, compile, diag::render_all};

fn diags(src: &str) -> String {
    match compile(src) {
        Ok(_) => panic!("expected diagnostics"),
        Err(ds) => render_all(&ds),
    }
}

fn runtime(src: &str) -> String {
    let p = compile(src).unwrap_or_else(|ds| panic!("{}", render_all(&ds)));
    let mut m = Machine::new(&p);
    let id = m.alloc("P").unwrap();
    m.call(id, &[]).unwrap_err().to_string()
}

#[test]
fn syntax_error_missing_semicolon() {
    insta::assert_snapshot!(diags("PROGRAM P\nVAR x : LREAL; END_VAR\nx := 1.0\nEND_PROGRAM\n"), @r#"
error[E002]: expected `;`, found keyword `END_PROGRAM`
 --> line 4, column 1
  |
4 | END_PROGRAM
  | ^^^^^^^^^^^
"#);
}

#[test]
fn syntax_error_bad_character() {
    insta::assert_snapshot!(diags("PROGRAM P\nVAR x : DINT; END_VAR\nx := 1 $ 2;\nEND_PROGRAM\n"), @r#"
error[E001]: unexpected character `$`
 --> line 3, column 8
  |
3 | x := 1 $ 2;
  |        ^
"#);
}

#[test]
fn syntax_error_unclosed_if() {
    insta::assert_snapshot!(diags("PROGRAM P\nVAR x : DINT; END_VAR\nIF x > 0 THEN\n    x := 0;\nEND_PROGRAM\n"), @r#"
error[E002]: expected `END_IF`, found keyword `END_PROGRAM`
 --> line 5, column 1
  |
5 | END_PROGRAM
  | ^^^^^^^^^^^
"#);
}

#[test]
fn type_error_real_lreal_mix() {
    insta::assert_snapshot!(diags("PROGRAM P\nVAR a : REAL; b : LREAL; END_VAR\nb := b * a;\nEND_PROGRAM\n"), @r#"
error[E012]: type mismatch: `*` between LREAL and REAL; convert explicitly, e.g. REAL_TO_LREAL
 --> line 3, column 6
  |
3 | b := b * a;
  |      ^^^^^
"#);
}

#[test]
fn type_error_int_real_mix() {
    insta::assert_snapshot!(diags("PROGRAM P\nVAR i : DINT; y : LREAL; END_VAR\ny := y + i;\ny := 2 * y;\nEND_PROGRAM\n"), @r#"
error[E012]: type mismatch: `+` between LREAL and DINT; convert explicitly, e.g. DINT_TO_LREAL
 --> line 3, column 6
  |
3 | y := y + i;
  |      ^^^^^

error[E013]: integer literal 2 in a LREAL context: real literals need a decimal point (write 2.0)
 --> line 4, column 6
  |
4 | y := 2 * y;
  |      ^
"#);
}

#[test]
fn unknown_name() {
    insta::assert_snapshot!(diags("PROGRAM P\nVAR y : LREAL; END_VAR\ny := Gain * y;\nEND_PROGRAM\n"), @r#"
error[E010]: unknown name `Gain`
 --> line 3, column 6
  |
3 | y := Gain * y;
  |      ^^^^
"#);
}

#[test]
fn foreign_local_access() {
    let src = "FUNCTION_BLOCK D\nVAR_OUTPUT Y : LREAL; END_VAR\nVAR Run : DINT; END_VAR\nY := 1.0;\nEND_FUNCTION_BLOCK\n\
               PROGRAM P\nVAR d : D; a : LREAL; END_VAR\nd();\na := DINT_TO_LREAL(d.Run);\nEND_PROGRAM\n";
    insta::assert_snapshot!(diags(src), @r#"
error[E016]: `Run` is a local variable of function block `D`; only VAR_INPUT and VAR_OUTPUT of an instance can be accessed from outside
 --> line 9, column 22
  |
9 | a := DINT_TO_LREAL(d.Run);
  |                      ^^^
"#);
}

#[test]
fn runtime_out_of_bounds() {
    let src = "PROGRAM P\nVAR\n    a : ARRAY[0..4] OF LREAL;\n    i : DINT;\nEND_VAR\nFOR i := 0 TO 5 DO\n    a[i] := 1.0;\nEND_FOR;\nEND_PROGRAM\n";
    insta::assert_snapshot!(runtime(src), @r#"
error[E102]: array index 5 is out of bounds 0..4
 --> line 7, column 7
  |
7 |     a[i] := 1.0;
  |       ^
"#);
}

#[test]
fn runtime_overflow() {
    let src = "PROGRAM P\nVAR n : INT := 32767; END_VAR\nn := n + 1;\nEND_PROGRAM\n";
    insta::assert_snapshot!(runtime(src), @r#"
error[E100]: integer overflow: 32767 + 1 does not fit INT
 --> line 3, column 6
  |
3 | n := n + 1;
  |      ^^^^^
"#);
}

#[test]
fn runtime_division_by_zero() {
    let src = "PROGRAM P\nVAR n, d : DINT; END_VAR\nn := 10 / d;\nEND_PROGRAM\n";
    insta::assert_snapshot!(runtime(src), @r#"
error[E101]: integer division by zero
 --> line 3, column 6
  |
3 | n := 10 / d;
  |      ^^^^^^
"#);
}
