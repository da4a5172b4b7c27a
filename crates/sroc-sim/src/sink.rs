//! Where a streamed run's records go ([`crate::simulate_streamed`]): a [`RecordSink`] sees each
//! control tick's [`Record`] once, in order, as it is computed. Sinks provided here: `()`
//! (discard), `Vec<Record>` (keep all: short runs only), [`Decimated`] (a bounded, evenly thinned
//! series for plots), a pair `(A, B)` (both) and `&mut S`. The command-line tool adds its CSV
//! writer.

use crate::run::{Record, Timing};

/// A consumer of a run's records.
pub trait RecordSink {
    /// Called once, after validation and before the first record, with the run's step counts
    /// (`timing.ticks + 1` records at most follow).
    fn begin(&mut self, _timing: &Timing) -> std::io::Result<()> {
        Ok(())
    }
    /// Called once per control tick, in order of time. An error stops the run
    /// ([`crate::SimError::Sink`]).
    fn record(&mut self, r: &Record) -> std::io::Result<()>;
    /// Called once after the last record (also when the run diverged).
    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// Discards the records (only the summary is wanted).
impl RecordSink for () {
    fn record(&mut self, _: &Record) -> std::io::Result<()> {
        Ok(())
    }
}

/// Keeps every record: memory grows by about 450 bytes a tick.
impl RecordSink for Vec<Record> {
    fn record(&mut self, r: &Record) -> std::io::Result<()> {
        self.push(*r);
        Ok(())
    }
}

/// Both sinks, `A` first.
impl<A: RecordSink, B: RecordSink> RecordSink for (A, B) {
    fn begin(&mut self, timing: &Timing) -> std::io::Result<()> {
        self.0.begin(timing)?;
        self.1.begin(timing)
    }
    fn record(&mut self, r: &Record) -> std::io::Result<()> {
        self.0.record(r)?;
        self.1.record(r)
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.0.finish()?;
        self.1.finish()
    }
}

impl<S: RecordSink + ?Sized> RecordSink for &mut S {
    fn begin(&mut self, timing: &Timing) -> std::io::Result<()> {
        (**self).begin(timing)
    }
    fn record(&mut self, r: &Record) -> std::io::Result<()> {
        (**self).record(r)
    }
    fn finish(&mut self) -> std::io::Result<()> {
        (**self).finish()
    }
}

/// An evenly thinned copy of the series, bounded in memory: every record while there are fewer
/// than `capacity`; then every second one, every fourth, … (each time the buffer fills, every
/// other kept record is dropped and the stride doubles), so at most `capacity` records plus the
/// last one are held, spaced `stride` ticks apart. The last record is always kept.
///
/// ```
/// use sroc_sim::{Decimated, Record, RecordSink};
/// # let r0 = sroc_sim::Record { t: 0.0, q: Default::default(), qd: Default::default(), tau: Default::default(),
/// #     position: Default::default(), position_desired: Default::default(), rotation: Default::default(),
/// #     rotation_desired: Default::default(), position_error: 0.0, orientation_error: 0.0, active: [false; 8],
/// #     in_region: false, health: sroc::control::Health::Ok, task_rank: 6, linear_accel: 0.0, angular_accel: 0.0 };
/// let mut d = Decimated::new(4);
/// for k in 0..10 {
///     d.record(&Record { t: k as f64, ..r0 }).unwrap();
/// }
/// assert_eq!(d.stride(), 4);
/// let t: Vec<f64> = d.into_records().iter().map(|r| r.t).collect();
/// assert_eq!(t, [0.0, 4.0, 8.0, 9.0]);
/// ```
#[derive(Debug, Clone)]
pub struct Decimated {
    capacity: usize,
    stride: usize,
    seen: usize,
    kept: Vec<Record>,
    last: Option<Record>,
}

impl Decimated {
    /// A collector holding at most `capacity` (at least 2) records plus the last.
    pub fn new(capacity: usize) -> Decimated {
        let capacity = capacity.max(2);
        Decimated { capacity, stride: 1, seen: 0, kept: Vec::new(), last: None }
    }
    /// Ticks between kept records.
    pub fn stride(&self) -> usize {
        self.stride
    }
    /// Records seen.
    pub fn seen(&self) -> usize {
        self.seen
    }
    /// The kept records in order of time, ending with the last record seen.
    pub fn into_records(mut self) -> Vec<Record> {
        if let Some(last) = self.last {
            if self.kept.last().map(|r| r.t) != Some(last.t) {
                self.kept.push(last);
            }
        }
        self.kept
    }
}

impl RecordSink for Decimated {
    fn record(&mut self, r: &Record) -> std::io::Result<()> {
        if self.seen % self.stride == 0 {
            if self.kept.len() == self.capacity {
                // Keep the records at multiples of the doubled stride (the even positions).
                let mut i = 0;
                self.kept.retain(|_| {
                    i += 1;
                    i % 2 == 1
                });
                self.stride *= 2;
            }
            if self.seen % self.stride == 0 {
                self.kept.push(*r);
            }
        }
        self.seen += 1;
        self.last = Some(*r);
        Ok(())
    }
}
