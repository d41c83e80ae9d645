//! The compiled-C harness: emits the C for a plan, compiles it with a generated driver, and runs a
//! [`Scenario`] through it as a child process, one monitor call at a time ([`CRun`]), reporting
//! the same values as [`crate::scenario::NativeRun`], so the two can be compared bit for bit.
//!
//! The driver reads the scenario on stdin (values as hexadecimal bit patterns of the plan's
//! float type), fed by a writer thread while the caller reads its stdout, and prints every
//! monitor output after every call, and the whole state after every call that changed the
//! monitor's bank; see `templates/c/driver.c`. It runs with the floating-point traps FE_INVALID,
//! FE_DIVBYZERO and FE_OVERFLOW enabled (glibc), so an exception the blocks raise is a failure
//! naming the block, tick and call.

use std::fmt::{self, Write as _};
use std::fs;
use std::io::{BufRead, BufReader, BufWriter, Write as _};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdout, Command, Stdio};
use std::thread::Scope;

use crate::emit::c::{DumpItem, driver, emit_c};
use crate::params::{Buffering, RealKind};
use crate::plan::Plan;
use crate::scenario::{
    Builder, Call, Calls, Layout, MonitorCall, Preset, PresetValue, Record, Scenario, TickRef,
    collect, preset_path,
};

/// Flags of every build: strict C99 with the warnings a careful reviewer asks for (gcc and clang
/// both take them); no contraction into fused multiply-adds, which would change the rounding
/// (and so the bits) of the results; and IEEE exception semantics (`-ftrapping-math`, gcc's
/// default): without it clang compiles `a > b` to the quiet `ucomisd`, so an ordered comparison
/// with a NaN, which traps on a PLC, would pass the trapped C run unnoticed.
pub const CFLAGS: &[&str] = &[
    "-std=c99",
    "-O2",
    "-Wall",
    "-Wextra",
    "-Wpedantic",
    "-Werror",
    "-Wconversion",
    "-Wshadow",
    "-Wdouble-promotion",
    "-ffp-contract=off",
    "-ftrapping-math",
];

/// The driver's exit status after a floating-point trap (`templates/c/driver.c`).
pub const TRAP_EXIT: i32 = 4;

/// Extra flags of the sanitizer build.
pub const SANITIZE_FLAGS: &[&str] = &[
    "-g",
    "-fsanitize=address,undefined",
    "-fno-sanitize-recover=all",
];

/// A C compiler command: the program and the arguments that come with it (`CC="gcc -m32"`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Compiler {
    /// The program to run.
    pub program: String,
    /// Arguments placed before camgen's own.
    pub args: Vec<String>,
}

impl Compiler {
    /// `$CC` split like a shell word list (no shell is run), or `cc` when `$CC` is unset or
    /// blank.
    pub fn from_env() -> Result<Compiler, CError> {
        let cc = std::env::var("CC").unwrap_or_default();
        let words = if cc.trim().is_empty() {
            vec!["cc".to_string()]
        } else {
            split_words(&cc).map_err(|e| CError::BadCc(format!("CC={cc:?}: {e}")))?
        };
        let (program, args) = words.split_first().expect("at least one word");
        Ok(Compiler {
            program: program.clone(),
            args: args.to_vec(),
        })
    }

    /// A command running the compiler with its own arguments.
    pub fn command(&self) -> Command {
        let mut c = Command::new(&self.program);
        c.args(&self.args);
        c
    }

    /// True when `<compiler> --version` runs and succeeds.
    pub fn runs(&self) -> bool {
        self.command()
            .arg("--version")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    }

    /// The command as typed, for reports.
    pub fn line(&self) -> String {
        shell_line(&self.program, &self.args)
    }
}

/// Splits `s` into words as a POSIX shell would without expansions: blanks separate words,
/// `'...'` is literal, `"..."` keeps blanks and takes `\`, `\"`, `\$` and `` \` `` escapes, and
/// a backslash outside quotes escapes the next character.
pub fn split_words(s: &str) -> Result<Vec<String>, String> {
    let mut words = Vec::new();
    let mut word: Option<String> = None;
    let mut chars = s.chars();
    while let Some(c) = chars.next() {
        match c {
            ' ' | '\t' | '\n' => {
                if let Some(w) = word.take() {
                    words.push(w);
                }
            }
            '\'' => {
                let w = word.get_or_insert_with(String::new);
                loop {
                    match chars.next() {
                        Some('\'') => break,
                        Some(c) => w.push(c),
                        None => return Err("unterminated single quote".into()),
                    }
                }
            }
            '"' => {
                let w = word.get_or_insert_with(String::new);
                loop {
                    match chars.next() {
                        Some('"') => break,
                        Some('\\') => match chars.next() {
                            Some(c @ ('\\' | '"' | '$' | '`')) => w.push(c),
                            Some('\n') => {}
                            Some(c) => {
                                w.push('\\');
                                w.push(c);
                            }
                            None => return Err("unterminated double quote".into()),
                        },
                        Some(c) => w.push(c),
                        None => return Err("unterminated double quote".into()),
                    }
                }
            }
            '\\' => match chars.next() {
                Some('\n') => {}
                Some(c) => word.get_or_insert_with(String::new).push(c),
                None => return Err("a backslash at the end".into()),
            },
            c => word.get_or_insert_with(String::new).push(c),
        }
    }
    words.extend(word);
    if words.is_empty() {
        return Err("no words".into());
    }
    Ok(words)
}

/// The C compiler's command line (`$CC` or `cc`) if it runs.
pub fn compiler() -> Option<String> {
    Compiler::from_env()
        .ok()
        .filter(Compiler::runs)
        .map(|c| c.line())
}

/// What went wrong, with enough to reproduce it by hand.
#[derive(Debug)]
pub enum CError {
    /// Neither `$CC` nor `cc` runs.
    NoCompiler(String),
    /// `$CC` is not a word list.
    BadCc(String),
    /// A template failed to render.
    Emit(askama::Error),
    /// A file could not be written or a program not started.
    Io {
        /// What was being done.
        context: String,
        /// The error.
        source: std::io::Error,
    },
    /// A command failed (compiler, or the driver); the directory is kept for a rerun.
    Command {
        /// The directory it ran in.
        dir: PathBuf,
        /// The command line, ready to paste.
        command: String,
        /// Exit status.
        status: String,
        /// Its standard output (the compiler's; empty for the driver, whose output is data).
        stdout: String,
        /// Its standard error.
        stderr: String,
    },
    /// The driver stopped on a floating-point trap.
    Trap {
        /// Its report: the exception, block, tick and monitor call.
        message: String,
        /// The build directory, kept, with the scenario's input for a rerun.
        dir: PathBuf,
    },
    /// A run failed for another reason (the comparison's own message).
    Run {
        /// What went wrong.
        message: String,
    },
    /// The driver's output did not parse.
    Parse {
        /// 1-based line of its stdout.
        line: usize,
        /// What was wrong.
        message: String,
    },
}

impl fmt::Display for CError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CError::NoCompiler(cc) => write!(
                f,
                "no C compiler: `{cc} --version` does not run; set CC (e.g. CC=gcc or CC=\"clang\") or install gcc or clang"
            ),
            CError::BadCc(e) => write!(
                f,
                "{e}; accepted: a command and its arguments, e.g. CC=\"gcc -m32\""
            ),
            CError::Emit(e) => write!(f, "emitting C failed: {e}"),
            CError::Io { context, source } => write!(f, "{context}: {source}"),
            CError::Command {
                dir,
                command,
                status,
                stdout,
                stderr,
            } => {
                writeln!(f, "command failed ({status}); to rerun:")?;
                writeln!(f, "  cd {} && {command}", dir.display())?;
                if !stdout.trim().is_empty() {
                    writeln!(f, "--- stdout\n{}", stdout.trim_end())?;
                }
                if !stderr.trim().is_empty() {
                    writeln!(f, "--- stderr\n{}", stderr.trim_end())?;
                }
                Ok(())
            }
            CError::Trap { message, dir } => write!(
                f,
                "the C trapped: {message} (feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW); to rerun: cd {} && ./driver < scenario.txt)",
                dir.display()
            ),
            CError::Run { message } => write!(f, "{message}"),
            CError::Parse { line, message } => {
                write!(f, "driver output line {line}: {message}")
            }
        }
    }
}

impl std::error::Error for CError {}

impl From<askama::Error> for CError {
    fn from(e: askama::Error) -> Self {
        CError::Emit(e)
    }
}

fn io(context: impl Into<String>) -> impl FnOnce(std::io::Error) -> CError {
    let context = context.into();
    move |source| CError::Io { context, source }
}

fn shell_line(program: &str, args: &[String]) -> String {
    std::iter::once(program)
        .chain(args.iter().map(String::as_str))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The emitted C plus a driver, compiled in a temporary directory.
pub struct CBuild {
    plan: Plan,
    dir: tempfile::TempDir,
    exe: PathBuf,
    /// Set when a run failed: the directory is kept for a rerun by hand.
    keep: std::sync::atomic::AtomicBool,
}

impl Drop for CBuild {
    fn drop(&mut self) {
        if self.keep.load(std::sync::atomic::Ordering::Relaxed) {
            self.dir.disable_cleanup(true);
        }
    }
}

/// Writes the emitted files and `main_name` into `dir` and compiles them into `exe_name` with
/// [`CFLAGS`] (plus `extra`). Returns the executable's path.
pub fn compile(
    plan: &Plan,
    dir: &Path,
    main_name: &str,
    main_source: &str,
    exe_name: &str,
    extra: &[&str],
) -> Result<PathBuf, CError> {
    let cc = Compiler::from_env()?;
    compile_with(&cc, plan, dir, main_name, main_source, exe_name, extra)
}

/// [`compile`] with the given compiler.
pub fn compile_with(
    cc: &Compiler,
    plan: &Plan,
    dir: &Path,
    main_name: &str,
    main_source: &str,
    exe_name: &str,
    extra: &[&str],
) -> Result<PathBuf, CError> {
    if !cc.runs() {
        return Err(CError::NoCompiler(cc.line()));
    }
    let files = emit_c(plan)?;
    for (name, text) in &files {
        fs::write(dir.join(name), text).map_err(io(format!("writing {name}")))?;
    }
    // The harness's own source ends with a newline as C99 requires (askama drops the template's
    // last one); the emitted files are written as emitted, so their ending is checked too.
    let main = match main_source.ends_with('\n') {
        true => main_source.to_string(),
        false => format!("{main_source}\n"),
    };
    fs::write(dir.join(main_name), main).map_err(io(format!("writing {main_name}")))?;
    let mut args: Vec<String> = CFLAGS.iter().chain(extra).map(|s| s.to_string()).collect();
    args.extend([
        "-o".to_string(),
        exe_name.to_string(),
        main_name.to_string(),
    ]);
    args.push(files[1].0.clone());
    args.push("-lm".into());
    let out = cc
        .command()
        .args(&args)
        .current_dir(dir)
        .output()
        .map_err(io(format!("starting {}", cc.line())))?;
    if !out.status.success() {
        return Err(CError::Command {
            dir: dir.to_path_buf(),
            command: shell_line(&cc.line(), &args),
            status: out.status.to_string(),
            stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
            stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        });
    }
    Ok(dir.join(exe_name))
}

impl CBuild {
    /// Emits and compiles with `$CC` (or `cc`); `sanitize` adds AddressSanitizer and UBSan (any
    /// report aborts).
    pub fn new(plan: &Plan, sanitize: bool) -> Result<CBuild, CError> {
        CBuild::with_compiler(&Compiler::from_env()?, plan, sanitize)
    }

    /// [`CBuild::new`] with the given compiler.
    pub fn with_compiler(cc: &Compiler, plan: &Plan, sanitize: bool) -> Result<CBuild, CError> {
        let dir = tempfile::Builder::new()
            .prefix("camgen-c-")
            .tempdir()
            .map_err(io("creating a temporary directory"))?;
        let extra = if sanitize { SANITIZE_FLAGS } else { &[] };
        let exe = match compile_with(
            cc,
            plan,
            dir.path(),
            "driver.c",
            &driver(plan)?,
            "driver",
            extra,
        ) {
            Ok(exe) => exe,
            Err(e) => {
                // Kept, so the command in the error can be rerun.
                let _kept = dir.keep();
                return Err(e);
            }
        };
        Ok(CBuild {
            plan: plan.clone(),
            dir,
            exe,
            keep: false.into(),
        })
    }

    /// The build directory (emitted files, `driver.c`, `driver`).
    pub fn dir(&self) -> &Path {
        self.dir.path()
    }

    /// Runs a scenario and returns every record (the stream grows with the scenario: for tests;
    /// `camgen verify` uses [`CBuild::start`]).
    pub fn run(&self, sc: &Scenario) -> Result<Vec<Record>, CError> {
        let layout = Layout::new(&self.plan);
        std::thread::scope(|s| {
            let mut run = self.start(s, sc, &layout)?;
            collect(&mut run, &layout).map_err(|message| CError::Run { message })
        })
    }

    /// Starts the driver on `sc`: a thread of `scope` writes the scenario to its stdin while the
    /// returned [`CRun`] reads its stdout call by call.
    pub fn start<'scope, 'env>(
        &'env self,
        scope: &'scope Scope<'scope, 'env>,
        sc: &'env Scenario,
        layout: &Layout,
    ) -> Result<CRun<'env>, CError> {
        let stderr_path = self.dir.path().join("driver.stderr");
        let stderr = fs::File::create(&stderr_path).map_err(io("creating driver.stderr"))?;
        let mut child = Command::new(&self.exe)
            .current_dir(self.dir.path())
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(stderr)
            .spawn()
            .map_err(io(format!("starting {}", self.exe.display())))?;
        let stdin = child.stdin.take().expect("piped stdin");
        let stdout = child.stdout.take().expect("piped stdout");
        let plan = &self.plan;
        let start = input_start(plan);
        let items = crate::emit::c::state_items(plan);
        scope.spawn(move || {
            // A write error means the driver stopped; the reader reports why.
            let mut w = BufWriter::with_capacity(1 << 16, stdin);
            if w.write_all(start.as_bytes()).is_err() {
                return;
            }
            let mut line = String::new();
            for t in sc.ticks() {
                line.clear();
                tick_lines(plan, &items, &t, &mut line);
                if w.write_all(line.as_bytes()).is_err() {
                    return;
                }
            }
            let _ = w.flush();
        });
        let mut run = CRun {
            child,
            out: BufReader::with_capacity(1 << 16, stdout),
            line: String::new(),
            line_no: 0,
            traps: String::new(),
            outputs: Vec::new(),
            state: Vec::new(),
            dir: self.dir.path().to_path_buf(),
            stderr_path,
            sc,
            plan: &self.plan,
            keep: &self.keep,
        };
        run.read_header(layout)?;
        Ok(run)
    }
}

/// The driver running a scenario.
pub struct CRun<'a> {
    child: Child,
    out: BufReader<ChildStdout>,
    line: String,
    line_no: usize,
    traps: String,
    /// Per value the driver prints, its index in the [`Layout`]'s outputs, then state.
    outputs: Vec<usize>,
    state: Vec<usize>,
    dir: PathBuf,
    stderr_path: PathBuf,
    /// The scenario, written to the build directory for a rerun by hand when the run fails.
    sc: &'a Scenario,
    plan: &'a Plan,
    keep: &'a std::sync::atomic::AtomicBool,
}

impl CRun<'_> {
    /// "on", or "off: <why>": what the driver said about floating-point traps.
    pub fn traps(&self) -> &str {
        &self.traps
    }

    fn next_line(&mut self) -> Result<Option<&str>, CError> {
        self.line.clear();
        let n = self
            .out
            .read_line(&mut self.line)
            .map_err(io("reading the driver's output"))?;
        self.line_no += 1;
        Ok((n > 0).then(|| self.line.trim_end()))
    }

    fn expect_line(&mut self) -> Result<String, CError> {
        match self.next_line()? {
            Some(l) => Ok(l.to_string()),
            None => Err(self.stopped()),
        }
    }

    fn parse_err(&self, message: String) -> CError {
        CError::Parse {
            line: self.line_no,
            message,
        }
    }

    /// The driver's output ended: why (its exit status and stderr), with a way to rerun it.
    fn stopped(&mut self) -> CError {
        let status = match self.child.wait() {
            Ok(s) => s,
            Err(e) => {
                return CError::Io {
                    context: "waiting for the driver".into(),
                    source: e,
                };
            }
        };
        let stderr = fs::read_to_string(&self.stderr_path).unwrap_or_default();
        let input = write_input(self.plan, self.sc, &self.dir.join("scenario.txt"));
        self.keep.store(true, std::sync::atomic::Ordering::Relaxed);
        if status.code() == Some(TRAP_EXIT) {
            return CError::Trap {
                message: stderr.trim().to_string(),
                dir: self.dir.clone(),
            };
        }
        CError::Command {
            dir: self.dir.clone(),
            command: if input.is_ok() {
                "./driver < scenario.txt".into()
            } else {
                "./driver".into()
            },
            status: if status.success() {
                "exit status 0 before the end of the scenario".into()
            } else {
                status.to_string()
            },
            stdout: String::new(),
            stderr,
        }
    }

    /// Reads "@traps", "@outputs" and "@state" and maps the driver's paths onto `layout`.
    fn read_header(&mut self, layout: &Layout) -> Result<(), CError> {
        let first = self.expect_line()?;
        self.traps = first
            .strip_prefix("@traps ")
            .ok_or_else(|| self.parse_err(format!("expected @traps, got {first:?}")))?
            .to_string();
        self.outputs = self.read_paths("@outputs", &layout.outputs)?;
        self.state = self.read_paths("@state", &layout.state)?;
        Ok(())
    }

    fn read_paths(&mut self, tag: &str, expected: &[String]) -> Result<Vec<usize>, CError> {
        let head = self.expect_line()?;
        let count: usize = head
            .strip_prefix(tag)
            .and_then(|c| c.trim().parse().ok())
            .ok_or_else(|| self.parse_err(format!("expected {tag} <count>, got {head:?}")))?;
        let mut got = Vec::with_capacity(count);
        for _ in 0..count {
            got.push(self.expect_line()?);
        }
        let index: Vec<Option<usize>> = got
            .iter()
            .map(|p| expected.iter().position(|e| e == p))
            .collect();
        let extra: Vec<&String> = got
            .iter()
            .zip(&index)
            .filter(|(_, i)| i.is_none())
            .map(|(p, _)| p)
            .take(5)
            .collect();
        let missing: Vec<&String> = expected
            .iter()
            .filter(|e| !got.contains(e))
            .take(5)
            .collect();
        if !extra.is_empty() || !missing.is_empty() || got.len() != expected.len() {
            return Err(self.parse_err(format!(
                "{tag}: the C prints {extra:?} that native lacks, lacks {missing:?}"
            )));
        }
        Ok(index.into_iter().flatten().collect())
    }

    fn read_values(&mut self, map: &[usize], into: &mut [u64]) -> Result<(), CError> {
        for &k in map {
            let l = self.expect_line()?;
            into[k] = u64::from_str_radix(&l, 16)
                .map_err(|e| self.parse_err(format!("bad bits {l:?}: {e}")))?;
        }
        Ok(())
    }

    fn next(&mut self, call: &mut Call) -> Result<bool, CError> {
        let Some(head) = self.next_line()?.map(str::to_string) else {
            let status = self.child.wait().map_err(io("waiting for the driver"))?;
            if status.success() {
                return Ok(false);
            }
            return Err(self.stopped());
        };
        let bad = || format!("expected \"@call <k> <0|1>\", got {head:?}");
        let mut words = head
            .strip_prefix("@call ")
            .ok_or_else(|| self.parse_err(bad()))?
            .split(' ');
        let index = words.next().and_then(|w| w.parse().ok());
        let flag = words.next();
        let (Some(index), Some(flag @ ("0" | "1")), None) = (index, flag, words.next()) else {
            return Err(self.parse_err(bad()));
        };
        call.index = index;
        call.outputs.clear();
        call.outputs.resize(self.outputs.len(), 0);
        let map = std::mem::take(&mut self.outputs);
        let read = self.read_values(&map, &mut call.outputs);
        self.outputs = map;
        read?;
        call.state = None;
        if flag == "1" {
            let mut state = vec![0; self.state.len()];
            let map = std::mem::take(&mut self.state);
            let read = self.read_values(&map, &mut state);
            self.state = map;
            read?;
            call.state = Some(state);
        }
        Ok(true)
    }
}

impl Calls for CRun<'_> {
    fn next_call(&mut self, call: &mut Call) -> Result<bool, String> {
        self.next(call).map_err(|e| e.to_string())
    }
}

impl Drop for CRun<'_> {
    /// Stops a driver that is still running (a comparison that failed early), so the writer
    /// thread sees a closed pipe and ends.
    fn drop(&mut self) {
        if matches!(self.child.try_wait(), Ok(None)) {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
    }
}

fn real_bits(kind: RealKind, x: f64) -> u64 {
    match kind {
        RealKind::Lreal => x.to_bits(),
        RealKind::Real => (x as f32).to_bits() as u64,
    }
}

/// One tick's input lines (format in `templates/c/driver.c`): the T line, then its monitor
/// call's M line; inline, where the call's inputs are those of the tick's own call, the M line
/// first.
pub fn input_line(kind: RealKind, mode: Buffering, t: &TickRef, s: &mut String) {
    let b = |v: bool| v as u8;
    let tick = |s: &mut String| {
        let _ = writeln!(
            s,
            "T {} {:x} {}",
            b(t.enable),
            real_bits(kind, t.torque),
            b(t.boundary)
        );
    };
    if mode != Buffering::Inline {
        tick(s);
    }
    if let Some(m) = t.monitor {
        inputs_line(kind, 'M', m, s);
    }
    if mode == Buffering::Inline {
        tick(s);
    }
}

/// A monitor call's inputs as an M (or I) line.
fn inputs_line(kind: RealKind, tag: char, m: &MonitorCall, s: &mut String) {
    let b = |v: bool| v as u8;
    let _ = write!(
        s,
        "{tag} {} {:x} {} {} {}",
        b(m.enable),
        real_bits(kind, m.threshold),
        b(m.acknowledge),
        b(m.relearn),
        b(m.load_reference)
    );
    for &x in &m.ext_reference {
        let _ = write!(s, " {:x}", real_bits(kind, x));
    }
    let _ = write!(s, " {:x}", real_bits(kind, m.ext_energy));
    s.push('\n');
}

/// The line that starts a scenario's input: inline, the I line of the inputs before the first
/// monitor call (enabled, the plan's threshold, as native); empty otherwise.
pub fn input_start(plan: &Plan) -> String {
    let mut s = String::new();
    if plan.params.buffering() == Buffering::Inline {
        inputs_line(
            plan.params.real(),
            'I',
            &Builder::new(plan).idle_call(),
            &mut s,
        );
    }
    s
}

/// Appends the preset lines `P <index> <bits>` to set before a tick, the index into the
/// driver's state list `items` ([`crate::emit::c::state_items`]).
fn preset_lines(plan: &Plan, items: &[DumpItem], presets: &[Preset], s: &mut String) {
    for p in presets {
        let Some(path) = preset_path(plan, &p.path) else {
            continue;
        };
        let index = items
            .iter()
            .position(|d| d.path == path)
            .unwrap_or_else(|| panic!("no C state word {path}"));
        let bits = match p.value {
            PresetValue::Udint(x) => x as u64,
            PresetValue::Dint(x) => x as u32 as u64,
            PresetValue::Real(x) => real_bits(plan.params.real(), x),
        };
        let _ = writeln!(s, "P {index:x} {bits:x}");
    }
}

/// Appends one tick's lines: its presets, then its T (and M) line.
fn tick_lines(plan: &Plan, items: &[DumpItem], t: &TickRef, s: &mut String) {
    preset_lines(plan, items, t.presets, s);
    input_line(plan.params.real(), plan.params.buffering(), t, s);
}

/// Writes the driver's whole stdin for a scenario to `path`.
pub fn write_input(plan: &Plan, sc: &Scenario, path: &Path) -> std::io::Result<()> {
    let items = crate::emit::c::state_items(plan);
    let mut w = BufWriter::new(fs::File::create(path)?);
    w.write_all(input_start(plan).as_bytes())?;
    let mut line = String::new();
    for t in sc.ticks() {
        line.clear();
        tick_lines(plan, &items, &t, &mut line);
        w.write_all(line.as_bytes())?;
    }
    w.flush()
}
