//! `camgen verify`: generate, run the same scenarios natively and through every executable
//! target, and compare every output of every monitor call and the whole state at the end of
//! every buffer with `to_bits()`.
//!
//! The executors run side by side, one monitor call at a time (the C as a child process fed by a
//! writer thread), and each call is compared as soon as every executor has made it: memory does
//! not grow with the length of a scenario, only the scenario's own inputs do.

use std::fmt::Write;

use crate::blocks::{Init, Section};
use crate::cbuild::{CBuild, CError, CFLAGS, Compiler};
use crate::emit::st::emit_st;
use crate::params::Buffering;
use crate::plan::Plan;
use crate::scenario::{
    Call, Calls, Layout, MONITOR_EVERY, Scenario, Wiring, native_run, standard_count, standard_one,
};
use crate::st::Program;
use crate::st_exec::{StRun, check_state, compile_st};

/// One comparison: a scenario on one executor against native.
#[derive(Clone, Debug)]
pub struct Check {
    /// Scenario name.
    pub scenario: String,
    /// "ST" or "C".
    pub executor: &'static str,
    /// Records compared (one per monitor call, one per state after a released bank).
    pub records: usize,
    /// Values compared.
    pub values: usize,
    /// The first mismatch, or the executor's failure; None when bit-identical.
    pub failure: Option<String>,
    /// What the reader should know beside the result (the C ran without traps).
    pub note: Option<String>,
}

/// An executor of generated code.
pub enum Executor {
    /// The interpreter over the emitted ST.
    St(Program),
    /// The emitted C, compiled with a driver.
    C(CBuild),
}

impl Executor {
    /// "ST" or "C".
    pub fn label(&self) -> &'static str {
        match self {
            Executor::St(_) => "ST",
            Executor::C(_) => "C",
        }
    }

    /// The ST executor over freshly generated text, its state checked against native's.
    pub fn st(plan: &Plan) -> Result<Executor, String> {
        let text = emit_st(plan).map_err(|e| e.to_string())?;
        let program = compile_st(&text).map_err(|e| e.0)?;
        check_state(plan, &program, &Layout::new(plan)).map_err(|e| e.0)?;
        Ok(Executor::St(program))
    }

    /// The compiled-C executor: the emitted C built once with the system compiler.
    pub fn c(plan: &Plan) -> Result<Executor, CError> {
        Ok(Executor::C(CBuild::new(plan, false)?))
    }
}

/// Where the values the coverage needs are among the outputs.
#[derive(Clone, Copy, Debug)]
pub struct Probe {
    error_id: usize,
    state: usize,
    model_count: usize,
    updates: usize,
    reference_valid: usize,
    age: usize,
}

impl Probe {
    /// Finds them in `layout`.
    pub fn new(layout: &Layout) -> Result<Probe, String> {
        let at = |name: &str| {
            layout
                .outputs
                .iter()
                .position(|p| p == name)
                .ok_or_else(|| {
                    format!("the monitor has no output {name}, which the coverage reads")
                })
        };
        Ok(Probe {
            error_id: at("ErrorID")?,
            state: at("State")?,
            model_count: at("ModelCount")?,
            updates: at("Updates")?,
            reference_valid: at("ReferenceValid")?,
            age: at("Age")?,
        })
    }
}

/// The first difference between native's and an executor's report of one call, or None.
fn difference(layout: &Layout, native: &Call, got: &Call, label: &str) -> Option<String> {
    if native.index != got.index {
        return Some(format!(
            "{label} reported monitor call {} where native has call {}",
            got.index, native.index
        ));
    }
    let first = |names: &[String], e: &[u64], a: &[u64]| {
        names
            .iter()
            .zip(e.iter().zip(a))
            .find(|(_, (e, a))| e != a)
            .map(|(p, (e, a))| {
                format!(
                    "{p} after monitor call {}: native {e:#x}, {label} {a:#x}",
                    native.index
                )
            })
    };
    if let Some(d) = first(&layout.outputs, &native.outputs, &got.outputs) {
        return Some(d);
    }
    match (&native.state, &got.state) {
        (Some(e), Some(a)) => first(&layout.state, e, a),
        (None, None) => None,
        (Some(_), None) => Some(format!(
            "native reported its whole state after monitor call {} (a buffer or window ended), {label} did not",
            native.index
        )),
        (None, Some(_)) => Some(format!(
            "{label} reported its whole state after monitor call {} (a buffer or window ended), native did not",
            native.index
        )),
    }
}

/// An executor's run of one scenario, as it goes.
struct Live<'a> {
    label: &'static str,
    run: Option<Box<dyn Calls + 'a>>,
    check: Check,
}

/// Runs one scenario through native and every executor side by side, comparing call by call.
pub fn compare_scenario(
    plan: &Plan,
    sc: &Scenario,
    executors: &[Executor],
) -> Result<(Vec<Check>, Coverage), String> {
    let layout = Layout::new(plan);
    let probe = Probe::new(&layout)?;
    let mut cov = Coverage::default();
    let checks = std::thread::scope(|s| {
        let mut live: Vec<Live> = executors
            .iter()
            .map(|e| {
                let mut note = None;
                let started: Result<Box<dyn Calls>, String> = match e {
                    Executor::St(program) => StRun::new(plan, program, sc, &layout)
                        .map(|r| Box::new(r) as Box<dyn Calls>)
                        .map_err(|e| e.0),
                    Executor::C(build) => build
                        .start(s, sc, &layout)
                        .map(|r| {
                            if r.traps() != "on" {
                                note = Some(format!("floating-point traps {}", r.traps()));
                            }
                            Box::new(r) as Box<dyn Calls>
                        })
                        .map_err(|e| e.to_string()),
                };
                let (run, failure) = match started {
                    Ok(r) => (Some(r), None),
                    Err(f) => (None, Some(f)),
                };
                Live {
                    label: e.label(),
                    run,
                    check: Check {
                        scenario: sc.name.clone(),
                        executor: e.label(),
                        records: 0,
                        values: 0,
                        failure,
                        note,
                    },
                }
            })
            .collect();
        let mut native = native_run(plan, sc, &layout);
        let (mut expected, mut got) = (Call::default(), Call::default());
        loop {
            let more = native.next_call(&mut expected)?;
            if more {
                cov.observe_call(&probe, &expected);
            }
            for l in live.iter_mut() {
                let Some(run) = l.run.as_mut() else { continue };
                let failure = match run.next_call(&mut got) {
                    Err(e) => Some(e),
                    Ok(true) if !more => Some(format!(
                        "{} reports more monitor calls than native's {}",
                        l.label, expected.index
                    )),
                    Ok(false) if more => Some(format!(
                        "{} stopped before monitor call {}",
                        l.label, expected.index
                    )),
                    Ok(false) => None,
                    Ok(true) => difference(&layout, &expected, &got, l.label),
                };
                if failure.is_some() {
                    l.check.failure = failure;
                    l.run = None; // stops a C driver now
                } else if more {
                    l.check.records += 1 + expected.state.is_some() as usize;
                    l.check.values +=
                        expected.outputs.len() + expected.state.as_ref().map_or(0, Vec::len);
                }
            }
            if !more {
                break;
            }
        }
        Ok::<_, String>(
            live.into_iter()
                .map(|mut l| {
                    if l.check.failure.is_some() {
                        l.check.values = 0;
                    }
                    l.check
                })
                .collect(),
        )
    })?;
    Ok((checks, cov))
}

/// Compares each executor with native on each scenario, the scenarios in parallel on the
/// machine's cores (each scenario is one sequential run per executor); also returns what each
/// scenario covered (from native's outputs). Results are in scenario order.
pub fn compare(
    plan: &Plan,
    scenarios: &[Scenario],
    executors: &[Executor],
) -> Result<(Vec<Check>, Vec<(String, Coverage)>), String> {
    let (checks, covered, _) = compare_each(
        plan,
        scenarios.len(),
        |k| Ok(std::borrow::Cow::Borrowed(&scenarios[k])),
        executors,
    )?;
    Ok((checks, covered))
}

/// A scenario's name and size, for the report.
#[derive(Clone, Debug)]
pub struct Size {
    /// Name.
    pub name: String,
    /// Ticks.
    pub samples: usize,
    /// Monitor calls.
    pub calls: usize,
}

/// [`compare`] over `count` scenarios that `get` builds when a worker takes them (and drops
/// after): at most one scenario per worker is alive, so memory does not grow with the number
/// of scenarios. Also returns each scenario's [`Size`].
pub fn compare_each<'s>(
    plan: &Plan,
    count: usize,
    get: impl Fn(usize) -> Result<std::borrow::Cow<'s, Scenario>, String> + Sync,
    executors: &[Executor],
) -> Result<(Vec<Check>, Vec<(String, Coverage)>, Vec<Size>), String> {
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicUsize, Ordering};
    type Outcome = Result<(Vec<Check>, Coverage, Size), String>;
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(count);
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Outcome>>> = Mutex::new(vec![None; count]);
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= count {
                        break;
                    }
                    let r = get(k).and_then(|sc| {
                        let size = Size {
                            name: sc.name.clone(),
                            samples: sc.len(),
                            calls: sc.monitor_calls(),
                        };
                        compare_scenario(plan, &sc, executors).map(|(c, cov)| (c, cov, size))
                    });
                    results.lock().expect("no worker panics holding the lock")[k] = Some(r);
                }
            });
        }
    });
    let mut checks = Vec::new();
    let mut covered = Vec::new();
    let mut sizes = Vec::new();
    for r in results.into_inner().expect("no worker panicked") {
        let (c, cov, size) = r.expect("every scenario was run")?;
        checks.extend(c);
        covered.push((size.name.clone(), cov));
        sizes.push(size);
    }
    Ok((checks, covered, sizes))
}

/// The named integer constants of the monitor and its assess block whose names start with
/// `prefix` (`ERR_`, `STATE_`), in declaration order, each once: taken from the declarations, so
/// new codes are covered as soon as they are declared.
pub fn monitor_constants(plan: &Plan, prefix: &str) -> Vec<(String, i64)> {
    let mut seen = std::collections::HashSet::new();
    plan.blocks()
        .iter()
        .filter(|b| b.name == plan.monitor_name() || b.name == plan.names.assess)
        .flat_map(|b| b.vars())
        .filter(|(s, v)| *s == Section::Constant && v.name.starts_with(prefix))
        .filter_map(|(_, v)| match v.init {
            Some(Init::Int(x) | Init::Hex(x)) => Some((v.name.clone(), x)),
            _ => None,
        })
        .filter(|(name, _)| seen.insert(name.clone()))
        .collect()
}

/// What a scenario exercised, from the monitor's outputs after every call.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Coverage {
    /// ErrorID values seen (as the 64-bit sign-extended patterns of the records).
    pub error_ids: std::collections::BTreeSet<i64>,
    /// State values seen.
    pub states: std::collections::BTreeSet<i64>,
    /// Models identified: the calls after which Age is 0 or smaller than after the previous
    /// call (the monitor resets it with every model and it grows otherwise, saturating; inline
    /// it counts ticks, and a model may be made on a tick between two reported calls; ModelCount
    /// may be preset and saturate).
    pub models: u64,
    /// ORIV updates in those models: `Updates` summed over the calls that made a model.
    pub updates: u64,
    /// Models compared with the reference: made in a call with ReferenceValid TRUE before and
    /// after it (a model in the call that loads a reference is not counted: a lower bound).
    pub comparisons: u64,
    prev_ref_valid: bool,
    prev_age: u64,
}

impl Coverage {
    /// Takes the outputs after one monitor call.
    pub fn observe(
        &mut self,
        error_id: u64,
        state: u64,
        model_count: u64,
        updates: u64,
        ref_valid: bool,
        age: u64,
    ) {
        self.error_ids.insert(error_id as i64);
        self.states.insert(state as i64);
        let reset = age == 0 || age < self.prev_age;
        self.prev_age = age;
        if reset && model_count > 0 {
            self.models += 1;
            self.updates += updates;
            if self.prev_ref_valid && ref_valid {
                self.comparisons += 1;
            }
        }
        self.prev_ref_valid = ref_valid;
    }

    /// Takes the outputs after one monitor call.
    pub fn observe_call(&mut self, probe: &Probe, call: &Call) {
        let o = &call.outputs;
        self.observe(
            o[probe.error_id],
            o[probe.state],
            o[probe.model_count],
            o[probe.updates],
            o[probe.reference_valid] != 0,
            o[probe.age],
        );
    }

    /// Merges another scenario's coverage (counters are summed).
    pub fn merge(&mut self, other: &Coverage) {
        self.error_ids.extend(&other.error_ids);
        self.states.extend(&other.states);
        self.models += other.models;
        self.updates += other.updates;
        self.comparisons += other.comparisons;
    }

    /// One line: the codes and states seen (by their declared names), those not seen, and the
    /// counts.
    pub fn line(&self, plan: &Plan) -> String {
        let names = |seen: &std::collections::BTreeSet<i64>, prefix: &str| {
            let declared = monitor_constants(plan, prefix);
            let mut hit: Vec<String> = declared
                .iter()
                .filter(|(_, v)| seen.contains(v))
                .map(|(n, _)| n.clone())
                .collect();
            hit.extend(
                seen.iter()
                    .filter(|v| !declared.iter().any(|(_, d)| d == *v))
                    .map(|v| format!("{v:#x} (not declared)")),
            );
            let missed: Vec<&str> = declared
                .iter()
                .filter(|(_, v)| !seen.contains(v))
                .map(|(n, _)| n.as_str())
                .collect();
            let mut s = hit.join(" ");
            if !missed.is_empty() {
                s.push_str(&format!(" (not reached: {})", missed.join(" ")));
            }
            s
        };
        format!(
            "ErrorID {}; State {}; {} models, {} updates, {} compared",
            names(&self.error_ids, "ERR_"),
            names(&self.states, "STATE_"),
            self.models,
            self.updates,
            self.comparisons
        )
    }
}

/// How the C runs, for the report.
pub const TRAPS_NOTE: &str = "C run with feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW) where the C library is glibc (a trap fails the scenario, naming the block and call); elsewhere the driver runs untrapped and says so";

/// How the executors call the mode's blocks, for the report.
pub fn wiring_line(plan: &Plan) -> String {
    let w = Wiring::of(plan);
    match plan.params.buffering() {
        Buffering::Banks | Buffering::Fifo => format!(
            "--buffering {}: {} every tick, {} at every monitor call (every {MONITOR_EVERY} ticks unless starved), sharing {}",
            plan.params.buffering().flag(),
            w.sampler.unwrap_or_default(),
            w.monitor,
            w.buffer.map(|b| b.0).unwrap_or_default()
        ),
        Buffering::Inline => format!(
            "--buffering inline: {} every tick with the inputs of the latest monitor call, reported at the ticks that carry a monitor call",
            w.monitor
        ),
    }
}

/// The report and whether everything matched.
pub fn report(
    plan: &Plan,
    buffers: usize,
    seed: u64,
    sizes: &[Size],
    checks: &[Check],
    covered: &[(String, Coverage)],
    notes: &[String],
) -> (String, bool) {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "camgen verify: {}",
        crate::emit::st::command_line(plan)
    );
    let _ = writeln!(
        out,
        "scenarios: healthy and fault ({} reference + {buffers} buffers of {}), events (NaN and infinite samples, overrun, disable, acknowledge, external and invalid reference, relearn, bad threshold), faults (every ErrorID and State: refused learned reference, standstill, no updates, a numerical fault at each of ORIV's checks, out-of-range sample, disabling with an error set, staleness, saturated counters, Age, indices, NRMSE and energy), hostile (NaN, infinite, huge and subnormal samples, thresholds and references){}; seed {seed}",
        plan.params.ref_models(),
        plan.params.buffer(),
        if plan.params.buffering() == Buffering::Fifo {
            ", starved (the slow task starved for K, K + S + 3 and 3 N ticks mid-model: drops, restarts)"
        } else {
            ""
        }
    );
    let _ = writeln!(out, "wiring: {}", wiring_line(plan));
    let sizes: Vec<String> = sizes
        .iter()
        .map(|sc| {
            format!(
                "{} {} samples, {} monitor calls",
                sc.name, sc.samples, sc.calls
            )
        })
        .collect();
    let _ = writeln!(out, "run: {}", sizes.join("; "));
    let _ = writeln!(
        out,
        "compared with to_bits(): every monitor output after every call, and the whole state {}",
        match plan.params.buffering() {
            Buffering::Banks =>
                "of monitor, sampler and buffer flags after every call that finished a buffer",
            Buffering::Fifo =>
                "of monitor, sampler and ring indices and counters after every call that ended or restarted a window",
            Buffering::Inline =>
                "of the inline block after every call following one in which a window ended or restarted",
        }
    );
    for n in notes {
        let _ = writeln!(out, "note: {n}");
    }
    let mut passed = 0;
    let mut failed = 0;
    for c in checks {
        match &c.failure {
            None => {
                passed += 1;
                let _ = writeln!(
                    out,
                    "ok    {:<8} native vs {:<2}: {} records, {} values bit-identical",
                    c.scenario, c.executor, c.records, c.values
                );
                if let Some(n) = &c.note {
                    let _ = writeln!(out, "      {n}");
                }
            }
            Some(f) => {
                failed += 1;
                let _ = writeln!(
                    out,
                    "FAIL  {:<8} native vs {:<2}: {f}",
                    c.scenario, c.executor
                );
            }
        }
    }
    let mut all = Coverage::default();
    for (name, cov) in covered {
        all.merge(cov);
        let _ = writeln!(out, "coverage {name:<8}: {}", cov.line(plan));
        if cov.comparisons == 0 {
            failed += 1;
            let _ = writeln!(
                out,
                "FAIL  {name:<8} coverage: no model was compared with the reference, so no comparison checked the fault path"
            );
        }
    }
    let _ = writeln!(out, "coverage all     : {}", all.line(plan));
    let _ = writeln!(out, "{passed} passed, {failed} failed");
    (out, failed == 0)
}

/// Runs the whole verification for the CLI: native against interpreted ST, and against compiled
/// C unless `check_c` is false. A missing or failing C compiler is a failure, not a skip.
pub fn run(
    plan: &Plan,
    buffers: usize,
    seed: u64,
    check_c: bool,
) -> Result<(String, bool), String> {
    let mut executors = vec![Executor::st(plan)?];
    let mut notes = Vec::new();
    let mut c_failure = None;
    if check_c {
        match Compiler::from_env().and_then(|cc| Executor::c(plan).map(|e| (cc, e))) {
            Ok((cc, exe)) => {
                executors.push(exe);
                notes.push(format!(
                    "C compiled with {} {}",
                    cc.line(),
                    CFLAGS.join(" ")
                ));
                notes.push(TRAPS_NOTE.into());
            }
            Err(e) => c_failure = Some(e.to_string()),
        }
    } else {
        notes.push("--no-c: the C target was NOT checked".into());
    }
    // Each scenario is built when a worker takes it, after the executors (whose one-off checks
    // allocate): at most one scenario per worker is alive, so peak memory stays low.
    let (mut checks, covered, sizes) = compare_each(
        plan,
        standard_count(plan),
        |k| {
            standard_one(plan, buffers, seed, k)
                .map(std::borrow::Cow::Owned)
                .map_err(|e| e.to_string())
        },
        &executors,
    )?;
    if let Some(f) = c_failure {
        checks.push(Check {
            scenario: "all".into(),
            executor: "C",
            records: 0,
            values: 0,
            failure: Some(format!("{f}\n(--no-c skips the C check)")),
            note: None,
        });
    }
    Ok(report(
        plan, buffers, seed, &sizes, &checks, &covered, &notes,
    ))
}
