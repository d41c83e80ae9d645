//! A progress bar on stderr for long traces, drawn only when stderr is a terminal.

use std::io::{IsTerminal, Write};
use std::time::Instant;

/// Traces shorter than this are quick enough to need no bar.
pub const MIN_SAMPLES: usize = 500_000;

/// Draws `analyze: [#####.....]  45%  900000/2000000 samples` on stderr, at most 100 times.
#[derive(Debug)]
pub struct Progress {
    enabled: bool,
    total: usize,
    step: usize,
    next: usize,
    drawn: bool,
    started: Option<Instant>,
}

impl Progress {
    /// A bar that draws when stderr is a terminal (and the trace is long).
    pub fn auto() -> Progress {
        Progress::new(std::io::stderr().is_terminal())
    }

    /// Never draws.
    pub fn hidden() -> Progress {
        Progress::new(false)
    }

    fn new(enabled: bool) -> Progress {
        Progress {
            enabled,
            total: 0,
            step: usize::MAX,
            next: usize::MAX,
            drawn: false,
            started: None,
        }
    }

    /// A run of `total` samples begins.
    pub fn start(&mut self, total: usize) {
        self.total = total;
        if self.enabled && total >= MIN_SAMPLES {
            self.step = total.div_ceil(100);
            self.next = self.step;
            self.started = Some(Instant::now());
        } else {
            self.step = usize::MAX;
            self.next = usize::MAX;
        }
    }

    /// `done` samples fed so far.
    #[inline]
    pub fn tick(&mut self, done: usize) {
        if done >= self.next {
            self.next = self.next.saturating_add(self.step);
            self.draw(done);
        }
    }

    fn draw(&mut self, done: usize) {
        const WIDTH: usize = 30;
        let frac = done as f64 / self.total.max(1) as f64;
        let filled = ((frac * WIDTH as f64) as usize).min(WIDTH);
        let rate = self
            .started
            .map(|s| done as f64 / s.elapsed().as_secs_f64().max(1e-9))
            .unwrap_or(0.0);
        let mut err = std::io::stderr().lock();
        let _ = write!(
            err,
            "\ranalyze: [{}{}] {:>3}%  {done}/{} samples  {:.1} M/s",
            "#".repeat(filled),
            ".".repeat(WIDTH - filled),
            (frac * 100.0) as u32,
            self.total,
            rate / 1e6
        );
        let _ = err.flush();
        self.drawn = true;
    }

    /// The run is over: the bar's line is cleared.
    pub fn finish(&mut self) {
        if self.drawn {
            let mut err = std::io::stderr().lock();
            let _ = write!(err, "\r{}\r", " ".repeat(79));
            let _ = err.flush();
            self.drawn = false;
        }
        self.next = usize::MAX;
    }
}
