//! Runs a scenario through the emitted Structured Text in the reference interpreter, one monitor
//! call at a time ([`StRun`]), reporting the same values as [`crate::scenario::NativeRun`], for
//! bit-exact comparison.

use std::collections::BTreeSet;

use crate::blocks::{Block, Section};
use crate::params::{Buffering, RealKind};
use crate::plan::Plan;
use crate::scenario::{
    Call, Calls, Layout, MonitorCall, PresetValue, Record, Scenario, Ticks, Wiring, collect,
    fifo_window_moved, preset_path, ring_moved,
};
use crate::st::{Machine, Program, Slot, Value, VarId, compile};

fn real(x: f64, kind: RealKind) -> Value {
    match kind {
        RealKind::Lreal => Value::LReal(x),
        RealKind::Real => Value::Real(x as f32),
    }
}

/// Adds to `out` the paths under `prefix` of block `name`'s variables that are not instance
/// state native keeps: its inputs and constants, and those of the blocks it contains.
fn skipped(all: &[Block], name: &str, prefix: &str, out: &mut Vec<String>) {
    let Some(b) = all.iter().find(|b| b.name == name) else {
        return;
    };
    for (s, v) in b.vars() {
        if matches!(s, Section::Input | Section::Constant) {
            out.push(format!("{prefix}{}", v.name));
        } else if let crate::blocks::Ty::Named(inner, _) = &v.ty {
            skipped(all, inner, &format!("{prefix}{}.", v.name), out);
        }
    }
}

/// Names in an interpreter dump that are not instance state the native code keeps: the inputs
/// (set by the caller every call) and constants of each block, and the buffer's or ring's
/// sample and flag arrays (inputs copied verbatim, compared through their effect).
pub fn not_state(plan: &Plan) -> Vec<String> {
    let all = plan.blocks();
    let w = Wiring::of(plan);
    let mut out = Vec::new();
    skipped(all, &w.monitor, "", &mut out);
    if let Some(s) = &w.sampler {
        skipped(all, s, "Sampler.", &mut out);
    }
    if let Some((_, prefix, _)) = &w.buffer {
        for a in ["Sample", "Boundary", "Restart"] {
            out.push(format!("{prefix}{a}"));
        }
    }
    out
}

fn base(path: &str) -> &str {
    path.split('[').next().unwrap_or(path)
}

/// A failure to set up or run the interpreted ST.
#[derive(Debug)]
pub struct StError(pub String);

/// Compiles emitted ST text (the output of [`crate::emit::st::emit_st`]).
pub fn compile_st(source: &str) -> Result<Program, StError> {
    compile(source).map_err(|ds| {
        StError(
            ds.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join("\n"),
        )
    })
}

/// Runs `sc` through the ST text `source` and returns every record (the stream grows with the
/// scenario: for tests; `camgen verify` uses [`StRun`]).
pub fn run_st(plan: &Plan, source: &str, sc: &Scenario) -> Result<Vec<Record>, StError> {
    let program = compile_st(source)?;
    let layout = Layout::new(plan);
    check_state(plan, &program, &layout)?;
    let mut run = StRun::new(plan, &program, sc, &layout)?;
    collect(&mut run, &layout).map_err(StError)
}

/// Fails when the ST's instance state is not native's variable for variable (an ST variable
/// native lacks is a mismatch too). Dumps every variable, banks included: once per program.
pub fn check_state(plan: &Plan, program: &Program, layout: &Layout) -> Result<(), StError> {
    let mut m = Machine::new(program);
    let inst = Instances::alloc(plan, &mut m)?;
    // The paths to compare are the native ones; an ST variable native lacks is a mismatch too.
    let skip = not_state(plan);
    let mut st_names: BTreeSet<String> = BTreeSet::new();
    for (v, prefix) in inst.each() {
        for (p, _) in m.dump(v) {
            let full = format!("{prefix}{p}");
            if !skip.iter().any(|s| s == base(&full)) {
                st_names.insert(full);
            }
        }
    }
    let native_names: BTreeSet<String> = layout.state.iter().cloned().collect();
    if st_names != native_names {
        let extra: Vec<_> = st_names.difference(&native_names).take(5).collect();
        let missing: Vec<_> = native_names.difference(&st_names).take(5).collect();
        return Err(StError(format!(
            "state variables differ: ST has {extra:?} that native lacks, lacks {missing:?}"
        )));
    }
    Ok(())
}

/// The allocated instances of a [`Wiring`].
struct Instances {
    buffer: Option<(VarId, &'static str, &'static str)>,
    sampler: Option<VarId>,
    monitor: VarId,
}

impl Instances {
    fn alloc(plan: &Plan, m: &mut Machine) -> Result<Instances, StError> {
        let e = |d: crate::st::Diagnostic| StError(d.to_string());
        let w = Wiring::of(plan);
        let buffer = match &w.buffer {
            Some((ty, prefix, name)) => Some((m.alloc(ty).map_err(e)?, *prefix, *name)),
            None => None,
        };
        let sampler = match &w.sampler {
            Some(ty) => Some(m.alloc(ty).map_err(e)?),
            None => None,
        };
        let monitor = m.alloc(&w.monitor).map_err(e)?;
        Ok(Instances {
            buffer,
            sampler,
            monitor,
        })
    }

    /// Each instance with its record prefix, monitor first.
    fn each(&self) -> Vec<(VarId, &'static str)> {
        let mut v = vec![(self.monitor, "")];
        v.extend(self.sampler.map(|s| (s, "Sampler.")));
        v.extend(self.buffer.map(|(b, prefix, _)| (b, prefix)));
        v
    }

    /// The slot of a record path.
    fn resolve(&self, m: &Machine, name: &str) -> Result<Slot, StError> {
        let e = |d: crate::st::Diagnostic| StError(d.to_string());
        if let (Some(s), Some(rest)) = (self.sampler, name.strip_prefix("Sampler.")) {
            return m.path(s, rest).map_err(e);
        }
        if let Some((b, prefix, _)) = self.buffer
            && let Some(rest) = name.strip_prefix(prefix)
        {
            return m.path(b, rest).map_err(e);
        }
        m.path(self.monitor, name).map_err(e)
    }

    /// The VAR_IN_OUT binding of the sampler and the monitor.
    fn in_out(&self) -> Vec<(&'static str, VarId)> {
        self.buffer
            .map(|(b, _, name)| vec![(name, b)])
            .unwrap_or_default()
    }
}

/// How a mode's executor decides that a call reports the whole state (see
/// [`crate::scenario::ModeRun`]): banks when the monitor's `Bank` changed; fifo when a window
/// ended or restarted ([`fifo_window_moved`]); inline when the window position went back on
/// some tick since the previous report.
enum Release {
    Bank(Slot),
    Fifo { pos: Slot, tail: Slot, slots: usize },
    Inline { pos: Slot, wrapped: bool },
}

fn int(v: Value) -> i64 {
    v.bits() as i32 as i64
}

/// The interpreter running a scenario through one set of block instances.
pub struct StRun<'p, 'a> {
    m: Machine<'p>,
    ticks: Ticks<'a>,
    /// The scenario's presets resolved, in order, and the next one to set.
    presets: Vec<Option<(Slot, Value)>>,
    next_preset: usize,
    kind: RealKind,
    index: usize,
    inline: bool,
    sampler: VarId,
    monitor: VarId,
    in_out: Vec<(&'static str, VarId)>,
    /// In [`Layout`] order.
    outputs: Vec<Slot>,
    state: Vec<Slot>,
    release: Release,
    s_enable: Slot,
    s_torque: Slot,
    s_boundary: Slot,
    i_enable: Slot,
    i_threshold: Slot,
    i_ack: Slot,
    i_relearn: Slot,
    i_load: Slot,
    i_ext: Vec<Slot>,
    i_ext_energy: Slot,
}

impl<'p, 'a> StRun<'p, 'a> {
    /// Fresh instances of the mode's blocks (check the program once with [`check_state`]).
    pub fn new(
        plan: &Plan,
        program: &'p Program,
        sc: &'a Scenario,
        layout: &Layout,
    ) -> Result<Self, StError> {
        let mut m = Machine::new(program);
        // Any IEEE exception (invalid, division by zero, overflow) is a failure of the run, and
        // a temporary read before this call wrote it computes garbage.
        m.set_strict(true);
        m.set_undefined_temps(true);
        let e = |d: crate::st::Diagnostic| StError(d.to_string());
        let inst = Instances::alloc(plan, &mut m)?;
        let mon = inst.monitor;
        let slot = |m: &Machine, v, p: &str| m.path(v, p).map_err(e);
        let slots = |m: &Machine, names: &[String]| -> Result<Vec<Slot>, StError> {
            names.iter().map(|n| inst.resolve(m, n)).collect()
        };
        let outputs = slots(&m, &layout.outputs)?;
        let state = slots(&m, &layout.state)?;
        // Every preset resolved once, in scenario order (None: the mode has no such word).
        let presets = sc
            .presets
            .iter()
            .map(|p| {
                let Some(path) = preset_path(plan, &p.path) else {
                    return Ok(None);
                };
                let v = match p.value {
                    PresetValue::Udint(x) => Value::UDInt(x),
                    PresetValue::Dint(x) => Value::DInt(x),
                    PresetValue::Real(x) => real(x, plan.params.real()),
                };
                Ok(Some((inst.resolve(&m, &path)?, v)))
            })
            .collect::<Result<Vec<_>, StError>>()?;
        let pos = |m: &Machine| inst.resolve(m, &window_pos_path(layout));
        let release = match plan.params.buffering() {
            Buffering::Banks => Release::Bank(slot(&m, mon, "Bank")?),
            Buffering::Fifo => Release::Fifo {
                pos: pos(&m)?,
                tail: inst.resolve(&m, "Ring.Tail")?,
                slots: plan.params.fifo(),
            },
            Buffering::Inline => Release::Inline {
                pos: pos(&m)?,
                wrapped: false,
            },
        };
        let inline = plan.params.buffering() == Buffering::Inline;
        // The sample inputs: the sampler's, or the inline block's (`Sampling` is its Enable).
        let (sam, enable) = match inst.sampler {
            Some(s) => (s, "Enable"),
            None => (mon, "Sampling"),
        };
        let mut run = StRun {
            ticks: sc.ticks(),
            presets,
            next_preset: 0,
            kind: plan.params.real(),
            index: 0,
            inline,
            sampler: sam,
            monitor: mon,
            in_out: inst.in_out(),
            outputs,
            state,
            release,
            s_enable: slot(&m, sam, enable)?,
            s_torque: slot(&m, sam, "Torque")?,
            s_boundary: slot(&m, sam, "Boundary")?,
            i_enable: slot(&m, mon, "Enable")?,
            i_threshold: slot(&m, mon, "Threshold")?,
            i_ack: slot(&m, mon, "Acknowledge")?,
            i_relearn: slot(&m, mon, "Relearn")?,
            i_load: slot(&m, mon, "LoadReference")?,
            i_ext: (0..plan.n)
                .map(|i| slot(&m, mon, &format!("ExtReference[{i}]")))
                .collect::<Result<_, _>>()?,
            i_ext_energy: slot(&m, mon, "ExtEnergy")?,
            m,
        };
        if inline {
            // Before the first monitor call the inline block runs enabled at the plan's
            // threshold, as native does.
            let idle = crate::scenario::Builder::new(plan).idle_call();
            run.set_inputs(&idle).map_err(StError)?;
        }
        Ok(run)
    }

    fn write(&mut self, s: Slot, v: Value) -> Result<(), String> {
        self.m.write(s, v).map_err(|d| d.to_string())
    }

    fn set_inputs(&mut self, mc: &MonitorCall) -> Result<(), String> {
        let kind = self.kind;
        self.write(self.i_enable, Value::Bool(mc.enable))?;
        self.write(self.i_threshold, real(mc.threshold, kind))?;
        self.write(self.i_ack, Value::Bool(mc.acknowledge))?;
        self.write(self.i_relearn, Value::Bool(mc.relearn))?;
        self.write(self.i_load, Value::Bool(mc.load_reference))?;
        for k in 0..self.i_ext.len() {
            self.write(self.i_ext[k], real(mc.ext_reference[k], kind))?;
        }
        self.write(self.i_ext_energy, real(mc.ext_energy, kind))
    }
}

/// The record path of the window position of the fifo and inline blocks.
fn window_pos_path(layout: &Layout) -> String {
    ["Pos", "Track.Pos"]
        .into_iter()
        .find(|p| layout.state.iter().any(|q| q == p))
        .unwrap_or("Pos")
        .to_string()
}

impl Calls for StRun<'_, '_> {
    fn next_call(&mut self, call: &mut Call) -> Result<bool, String> {
        let kind = self.kind;
        let run_err = |what: &str, index: usize, err: crate::st::RuntimeError| {
            format!("run-time error in {what} (monitor call {index}): {err}")
        };
        while let Some(tick) = self.ticks.next() {
            for _ in tick.presets {
                if let Some((s, v)) = self.presets[self.next_preset] {
                    self.write(s, v)?;
                }
                self.next_preset += 1;
            }
            if self.inline
                && let Some(mc) = tick.monitor
            {
                self.set_inputs(mc)?;
            }
            self.write(self.s_enable, Value::Bool(tick.enable))?;
            self.write(self.s_torque, real(tick.torque, kind))?;
            self.write(self.s_boundary, Value::Bool(tick.boundary))?;
            let full = if let Release::Inline { pos, wrapped } = &mut self.release {
                let before = int(self.m.read(*pos));
                self.m
                    .call(self.monitor, &[])
                    .map_err(|er| run_err("the inline block", self.index, er))?;
                *wrapped |= int(self.m.read(*pos)) < before;
                if tick.monitor.is_none() {
                    continue;
                }
                std::mem::take(wrapped)
            } else {
                self.m
                    .call(self.sampler, &self.in_out)
                    .map_err(|er| run_err("the sampler", self.index, er))?;
                let Some(mc) = tick.monitor else { continue };
                self.set_inputs(mc)?;
                let read = |m: &Machine, s: Slot| int(m.read(s));
                let before = match &self.release {
                    Release::Bank(b) => (read(&self.m, *b), 0),
                    Release::Fifo { pos, tail, .. } => (read(&self.m, *pos), read(&self.m, *tail)),
                    Release::Inline { .. } => unreachable!("handled above"),
                };
                self.m
                    .call(self.monitor, &self.in_out)
                    .map_err(|er| run_err("the monitor", self.index, er))?;
                match &self.release {
                    Release::Bank(b) => read(&self.m, *b) != before.0,
                    Release::Fifo { pos, tail, slots } => fifo_window_moved(
                        before.0,
                        read(&self.m, *pos),
                        ring_moved(before.1, read(&self.m, *tail), *slots),
                    ),
                    Release::Inline { .. } => unreachable!("handled above"),
                }
            };
            let m = &self.m;
            call.index = self.index;
            call.outputs.clear();
            call.outputs
                .extend(self.outputs.iter().map(|s| m.read(*s).bits()));
            call.state = full.then(|| self.state.iter().map(|s| m.read(*s).bits()).collect());
            self.index += 1;
            return Ok(true);
        }
        Ok(false)
    }
}
