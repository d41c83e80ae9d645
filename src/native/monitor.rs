//! The slow-task monitor: identifies one model per full bank, learns the reference from the
//! first R models, then compares each model with it (SPEC.md section 4).

use super::assess::Assess;
use super::fifo::{Track, add_elapsed, dump_gated, outputs, threshold_ok};
use super::real::Real;
use super::sampler::Buffer;
use super::state::Dump;
use crate::plan::{ERR_NONE, ERR_THRESHOLD, Plan, STATE_DISABLED};

/// The monitor's inputs for one call (its VAR_INPUT section).
#[derive(Clone, Debug, PartialEq)]
pub struct MonitorInputs<F: Real> {
    /// Enable-type behaviour: runs while TRUE.
    pub enable: bool,
    /// NRMSE threshold.
    pub threshold: F,
    /// Rising edge: clears a latched fault.
    pub acknowledge: bool,
    /// Rising edge: forgets the reference and learns a new one from the next R models.
    pub relearn: bool,
    /// Rising edge: takes `ext_reference` as the reference.
    pub load_reference: bool,
    /// An externally stored reference model.
    pub ext_reference: Vec<F>,
    /// The stored reference's energy (its `ReferenceEnergy` output).
    pub ext_energy: F,
}

impl<F: Real> MonitorInputs<F> {
    /// Enabled, default threshold, no commands.
    pub fn enabled(plan: &Plan) -> Self {
        MonitorInputs {
            enable: true,
            threshold: F::from_f64(plan.params.threshold()),
            acknowledge: false,
            relearn: false,
            load_reference: false,
            ext_reference: vec![F::ZERO; plan.n],
            ext_energy: F::ZERO,
        }
    }
}

/// Mirrors the generated `<Prefix>_Monitor` block.
#[derive(Clone, Debug)]
pub struct Monitor<F: Real> {
    slice: i32,
    threshold_max: F,
    stale_age: u32,
    // Outputs.
    /// Outputs can be used: enabled, no error, at least one model.
    pub valid: bool,
    /// Enabled and working.
    pub busy: bool,
    /// An error is present (see `error_id`).
    pub error: bool,
    /// The error code, 0 when none.
    pub error_id: i32,
    /// 0 disabled, 1 learning, 2 monitoring.
    pub state: i32,
    /// Models identified since the instance started.
    pub model_count: u32,
    /// The last model theta.
    pub model: Vec<F>,
    /// The reference model.
    pub reference: Vec<F>,
    /// The reference is complete.
    pub reference_valid: bool,
    /// Per-coefficient indices |theta_i - ref_i| / |ref_i| of the last model.
    pub indices: Vec<F>,
    /// NRMSE of the last model against the reference.
    pub nrmse: F,
    /// Latched fault.
    pub fault: bool,
    /// Overrun events of the sampler.
    pub overruns: u32,
    /// Samples the sampler dropped.
    pub dropped: u32,
    /// ORIV updates in the last model.
    pub updates: u32,
    /// Mean square difference of the last buffer relative to the reference's (0 while
    /// learning), saturating at INDEX_LIMIT.
    pub energy: F,
    /// The reference's mean square difference.
    pub reference_energy: F,
    /// Sampler calls since the last model, saturating.
    pub age: u32,
    // Working state.
    /// The end-of-model logic, the reference and the latched fault.
    pub assess: Assess<F>,
    /// The per-sample work: the sample check, differencer, ORIV and energy sum.
    pub track: Track<F>,
    /// The bank being processed.
    pub bank: i32,
    /// The next sample of that bank.
    pub pos: i32,
    /// The current error code.
    pub error_code: i32,
    /// `Buf.Ticks` at the previous call.
    pub last_ticks: u32,
}

impl<F: Real> Monitor<F> {
    /// A zero-initialised monitor.
    pub fn new(plan: &Plan) -> Self {
        let n = plan.n;
        let p = &plan.params;
        Monitor {
            slice: p.slice() as i32,
            threshold_max: F::from_f64(plan.limits.threshold_max),
            stale_age: plan.limits.stale_age,
            valid: false,
            busy: false,
            error: false,
            error_id: ERR_NONE,
            state: STATE_DISABLED,
            model_count: 0,
            model: vec![F::ZERO; n],
            reference: vec![F::ZERO; n],
            reference_valid: false,
            indices: vec![F::ZERO; n],
            nrmse: F::ZERO,
            fault: false,
            overruns: 0,
            dropped: 0,
            updates: 0,
            energy: F::ZERO,
            reference_energy: F::ZERO,
            age: 0,
            assess: Assess::new(plan),
            track: Track::new(plan),
            bank: 0,
            pos: 0,
            error_code: ERR_NONE,
            last_ticks: 0,
        }
    }

    /// One slow-task call.
    pub fn step(&mut self, buf: &mut Buffer<F>, inp: &MonitorInputs<F>) {
        // Age: sampler calls since the previous call (Ticks wraps), added with saturation.
        self.age = add_elapsed(self.age, &mut self.last_ticks, buf.ticks);
        self.assess.commands(inp);
        if inp.enable {
            if self.assess.result != ERR_NONE {
                self.error_code = self.assess.result;
            }
            if !threshold_ok(inp.threshold, self.threshold_max) {
                self.error_code = ERR_THRESHOLD.code;
            } else {
                if self.error_code == ERR_THRESHOLD.code {
                    self.error_code = ERR_NONE;
                }
                self.process(buf, inp.threshold);
            }
        } else {
            // Processing restarts at the first sample of the bank when enabled again.
            self.pos = 0;
            self.error_code = ERR_NONE;
        }

        let a = &self.assess;
        let o = outputs(inp.enable, self.error_code, self.age, self.stale_age, a);
        (self.valid, self.busy, self.error, self.error_id, self.state) =
            (o.valid, o.busy, o.error, o.error_id, o.state);
        self.model_count = a.model_count;
        self.model.copy_from_slice(&a.model);
        self.reference.copy_from_slice(&a.reference);
        self.reference_valid = a.reference_valid;
        self.indices.copy_from_slice(&a.indices);
        self.nrmse = a.nrmse;
        self.fault = a.fault;
        self.overruns = buf.overruns;
        self.dropped = buf.dropped;
        self.updates = a.updates;
        self.energy = a.energy;
        self.reference_energy = a.reference_energy;
    }

    /// At most `slice` samples of full banks, in bank order. Every bank starts a window; a
    /// refused sample releases its bank at once (the next starts fresh). The samples between
    /// two events (a finished window, a refused sample) go to the track as one run: the
    /// report of the others does nothing.
    fn process(&mut self, buf: &mut Buffer<F>, threshold: F) {
        let mut processed = 0;
        while processed < self.slice && buf.full[self.bank as usize] {
            let at = self.bank as usize * buf.len + self.pos as usize;
            let count = ((self.slice - processed) as usize).min(buf.len - self.pos as usize);
            let taken = self.track.samples(
                &buf.sample[at..at + count],
                &buf.boundary[at..at + count],
                self.pos == 0,
                self.assess.reference_valid,
            );
            self.pos += taken as i32;
            self.track.report(
                &mut self.assess,
                threshold,
                &mut self.error_code,
                &mut self.age,
            );
            if self.track.refused || self.track.finished {
                buf.full[self.bank as usize] = false;
                self.bank = 1 - self.bank;
                self.pos = 0;
            }
            processed += taken as i32;
        }
    }
}

impl<F: Real> Dump for Monitor<F> {
    fn dump(&self, prefix: &str, out: &mut Vec<(String, u64)>) {
        let b = |v: bool| v as u64;
        let i = |v: i32| v as i64 as u64;
        let arr = |out: &mut Vec<(String, u64)>, name: &str, v: &[F]| {
            for (k, x) in v.iter().enumerate() {
                out.push((format!("{prefix}{name}[{k}]"), x.bits()));
            }
        };
        out.push((format!("{prefix}Valid"), b(self.valid)));
        out.push((format!("{prefix}Busy"), b(self.busy)));
        out.push((format!("{prefix}Error"), b(self.error)));
        out.push((format!("{prefix}ErrorID"), i(self.error_id)));
        out.push((format!("{prefix}State"), i(self.state)));
        out.push((format!("{prefix}ModelCount"), self.model_count as u64));
        arr(out, "Model", &self.model);
        arr(out, "ReferenceModel", &self.reference);
        out.push((format!("{prefix}ReferenceValid"), b(self.reference_valid)));
        arr(out, "Indices", &self.indices);
        out.push((format!("{prefix}Nrmse"), self.nrmse.bits()));
        out.push((format!("{prefix}Fault"), b(self.fault)));
        out.push((format!("{prefix}Overruns"), self.overruns as u64));
        out.push((format!("{prefix}Dropped"), self.dropped as u64));
        out.push((format!("{prefix}Updates"), self.updates as u64));
        out.push((format!("{prefix}Energy"), self.energy.bits()));
        out.push((
            format!("{prefix}ReferenceEnergy"),
            self.reference_energy.bits(),
        ));
        out.push((format!("{prefix}Age"), self.age as u64));
        dump_gated(prefix, &self.track, out);
        self.assess.dump(&format!("{prefix}Assess."), out);
        self.track.dump(&format!("{prefix}Track."), out);
        out.push((format!("{prefix}Bank"), i(self.bank)));
        out.push((format!("{prefix}Pos"), i(self.pos)));
        out.push((format!("{prefix}ErrorCode"), i(self.error_code)));
        out.push((format!("{prefix}LastTicks"), self.last_ticks as u64));
    }
}
