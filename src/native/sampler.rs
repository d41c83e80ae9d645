//! The double buffer and the fast-task sampler that fills it.

use super::real::Real;
use super::state::Dump;
use crate::plan::Plan;

/// Saturation value of the UDINT counters (they never wrap).
pub const COUNT_MAX: u32 = u32::MAX;

/// Mirrors the generated `<Prefix>_Buffer` STRUCT: two banks of N samples and boundary flags.
/// A bank with `full[b]` TRUE belongs to the monitor; otherwise to the sampler.
#[derive(Clone, Debug)]
pub struct Buffer<F: Real> {
    /// Samples per bank.
    pub len: usize,
    /// `Sample[bank, i]`, row-major.
    pub sample: Vec<F>,
    /// `Boundary[bank, i]`.
    pub boundary: Vec<bool>,
    /// `Full[bank]`: handed to the monitor.
    pub full: [bool; 2],
    /// Times the sampler found the next bank still held by the monitor.
    pub overruns: u32,
    /// Samples dropped while waiting for the monitor.
    pub dropped: u32,
    /// Sampler calls, wrapping from COUNT_MAX to 0: the monitor measures the age of its model
    /// with it (written by the sampler only).
    pub ticks: u32,
}

impl<F: Real> Buffer<F> {
    /// A zero-initialised buffer.
    pub fn new(plan: &Plan) -> Self {
        let len = plan.params.buffer();
        Buffer {
            len,
            sample: vec![F::ZERO; 2 * len],
            boundary: vec![false; 2 * len],
            full: [false; 2],
            overruns: 0,
            dropped: 0,
            ticks: 0,
        }
    }
}

impl<F: Real> Dump for Buffer<F> {
    /// The bookkeeping only: the banks are inputs copied verbatim, compared through their effect.
    fn dump(&self, prefix: &str, out: &mut Vec<(String, u64)>) {
        for b in 0..2 {
            out.push((format!("{prefix}Full[{b}]"), self.full[b] as u64));
        }
        out.push((format!("{prefix}Overruns"), self.overruns as u64));
        out.push((format!("{prefix}Dropped"), self.dropped as u64));
        out.push((format!("{prefix}Ticks"), self.ticks as u64));
    }
}

/// Mirrors the generated `<Prefix>_Sampler` block (fast task).
#[derive(Clone, Debug, Default)]
pub struct Sampler {
    /// The bank being written.
    pub bank: i32,
    /// The next index in that bank.
    pub pos: i32,
    /// Output: samples are being dropped because the monitor still holds the next bank.
    pub overrun: bool,
}

impl Sampler {
    /// One fast-task cycle.
    #[inline]
    pub fn step<F: Real>(&mut self, buf: &mut Buffer<F>, enable: bool, torque: F, boundary: bool) {
        // Every call counts, enabled or not: a stopped machine ages the monitor's model.
        buf.ticks = if buf.ticks == COUNT_MAX {
            0
        } else {
            buf.ticks + 1
        };
        if !enable {
            // A buffer never has a gap: writing restarts at the bank's first sample.
            self.pos = 0;
            self.overrun = false;
            return;
        }
        let bank = self.bank as usize;
        if self.pos == 0 && buf.full[bank] {
            if buf.dropped < COUNT_MAX {
                buf.dropped += 1;
            }
            if !self.overrun && buf.overruns < COUNT_MAX {
                buf.overruns += 1;
            }
            self.overrun = true;
        } else {
            self.overrun = false;
            let at = bank * buf.len + self.pos as usize;
            buf.sample[at] = torque;
            buf.boundary[at] = boundary;
            self.pos += 1;
            if self.pos == buf.len as i32 {
                buf.full[bank] = true;
                self.bank = 1 - self.bank;
                self.pos = 0;
            }
        }
    }

    /// `count` enabled fast-task cycles with no monitor call between them, sample i being
    /// `at(i)`: what as many calls of [`Sampler::step`] with `enable` TRUE leave, written a bank
    /// segment at a time.
    pub fn step_many<F: Real>(
        &mut self,
        buf: &mut Buffer<F>,
        count: usize,
        mut at: impl FnMut(usize) -> (F, bool),
    ) {
        // Ticks wraps from COUNT_MAX to 0: counting modulo 2^32.
        buf.ticks = buf.ticks.wrapping_add(count as u32);
        let mut i = 0;
        while i < count {
            let bank = self.bank as usize;
            if self.pos == 0 && buf.full[bank] {
                // The monitor does not run before the last of these cycles: each one drops.
                let rest = u32::try_from(count - i).unwrap_or(COUNT_MAX);
                buf.dropped = buf.dropped.saturating_add(rest);
                if !self.overrun && buf.overruns < COUNT_MAX {
                    buf.overruns += 1;
                }
                self.overrun = true;
                return;
            }
            self.overrun = false;
            let start = bank * buf.len + self.pos as usize;
            let k = (count - i).min(buf.len - self.pos as usize);
            let samples = buf.sample[start..start + k].iter_mut();
            for (j, (x, b)) in samples.zip(&mut buf.boundary[start..start + k]).enumerate() {
                (*x, *b) = at(i + j);
            }
            i += k;
            self.pos += k as i32;
            if self.pos == buf.len as i32 {
                buf.full[bank] = true;
                self.bank = 1 - self.bank;
                self.pos = 0;
            }
        }
    }
}

impl Dump for Sampler {
    fn dump(&self, prefix: &str, out: &mut Vec<(String, u64)>) {
        out.push((format!("{prefix}Overrun"), self.overrun as u64));
        out.push((format!("{prefix}Bank"), self.bank as i64 as u64));
        out.push((format!("{prefix}Pos"), self.pos as i64 as u64));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{BUFFER_RANGE, GenArgs};

    /// Against one `step` per cycle, through full banks (drops, overruns) and Ticks' wrap.
    #[test]
    fn step_many_is_step_repeated() {
        let args = GenArgs {
            buffer: Some(BUFFER_RANGE.0),
            ..Default::default()
        };
        let plan = Plan::new(&args.resolve().unwrap());
        let (mut one, mut many) = (
            (Sampler::default(), Buffer::<f64>::new(&plan)),
            (Sampler::default(), Buffer::<f64>::new(&plan)),
        );
        one.1.ticks = COUNT_MAX - 200;
        many.1.ticks = COUNT_MAX - 200;
        let mut t = 0usize;
        for (round, count) in [0, 1, 30, 70, 99, 2, 140, 300, 50, 1, 101, 60]
            .into_iter()
            .enumerate()
        {
            let at = |i: usize| ((t + i) as f64 * 0.25 - 1.0, (t + i).is_multiple_of(5));
            for i in 0..count {
                let (x, b) = at(i);
                one.0.step(&mut one.1, true, x, b);
            }
            many.0.step_many(&mut many.1, count, at);
            t += count;
            let state = |(s, b): &(Sampler, Buffer<f64>)| {
                (
                    s.bank,
                    s.pos,
                    s.overrun,
                    b.full,
                    b.overruns,
                    b.dropped,
                    b.ticks,
                    b.sample.clone(),
                    b.boundary.clone(),
                )
            };
            assert_eq!(state(&one), state(&many), "round {round}");
            // The monitor releases a bank now and then.
            if round % 3 == 2 {
                let bank = (round / 3) % 2;
                one.1.full[bank] = false;
                many.1.full[bank] = false;
            }
        }
        assert!(one.1.overruns > 0 && one.1.dropped > 0 && one.1.ticks < 1000);
    }
}
