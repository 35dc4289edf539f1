//! Loop-timing statistics that cost nothing in the loop: a fixed log-linear histogram (one
//! increment per sample, no allocation after construction), read out at 10-50 Hz.
//!
//! Buckets are exact below 128 ns and then 128 per octave, so a percentile is reported to
//! within 1/128 (0.8 %) of its value: 16 µs at a 2 ms period. The maximum is exact.

/// Sub-buckets per octave, as a power of two.
const SUB_BITS: u32 = 7;
const SUB: usize = 1 << SUB_BITS;
/// Buckets for every `u64`: 128 exact ones, then 128 per octave for octaves 7..=63.
const BUCKETS: usize = SUB * (64 - SUB_BITS as usize + 1);

/// A histogram of nanosecond durations.
#[derive(Debug, Clone)]
pub struct Histogram {
    counts: Box<[u32]>,
    count: u64,
    max_ns: u64,
}

/// Percentiles of a [`Histogram`]: `p50 <= p99 <= max` always holds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Percentiles {
    /// Samples recorded.
    pub count: u64,
    /// Median (bucket upper bound, at most `max_ns`), ns; 0 when empty.
    pub p50_ns: u64,
    /// 99th percentile, ns.
    pub p99_ns: u64,
    /// Largest sample, exact, ns.
    pub max_ns: u64,
}

fn bucket_of(value_ns: u64) -> usize {
    if value_ns < SUB as u64 {
        return value_ns as usize;
    }
    let msb = 63 - value_ns.leading_zeros();
    let sub = ((value_ns >> (msb - SUB_BITS)) as usize) & (SUB - 1);
    (msb - SUB_BITS + 1) as usize * SUB + sub
}

/// The largest value that falls in `bucket`.
fn upper_bound_of(bucket: usize) -> u64 {
    if bucket < SUB {
        return bucket as u64;
    }
    let octave = (bucket / SUB) as u32 - 1 + SUB_BITS;
    let sub = (bucket % SUB) as u64;
    let width_shift = octave - SUB_BITS;
    let lower = (SUB as u64 + sub) << width_shift;
    lower.saturating_add((1u64 << width_shift) - 1)
}

impl Default for Histogram {
    fn default() -> Self {
        Self::new()
    }
}

impl Histogram {
    /// An empty histogram (allocates its buckets once, here).
    pub fn new() -> Self {
        Self {
            counts: vec![0; BUCKETS].into_boxed_slice(),
            count: 0,
            max_ns: 0,
        }
    }

    /// Records one duration. O(1), no allocation.
    pub fn record(&mut self, value_ns: u64) {
        if let Some(c) = self.counts.get_mut(bucket_of(value_ns)) {
            *c = c.saturating_add(1);
        }
        self.count = self.count.saturating_add(1);
        self.max_ns = self.max_ns.max(value_ns);
    }

    /// Samples recorded.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The value at quantile `q` in `[0, 1]` (the upper bound of its bucket, capped at the
    /// maximum); 0 when empty.
    pub fn quantile_ns(&self, q: f64) -> u64 {
        if self.count == 0 {
            return 0;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.count as f64).ceil() as u64).max(1);
        let mut seen = 0u64;
        for (bucket, &c) in self.counts.iter().enumerate() {
            seen += u64::from(c);
            if seen >= rank {
                return upper_bound_of(bucket).min(self.max_ns);
            }
        }
        self.max_ns
    }

    /// p50, p99 and max.
    pub fn percentiles(&self) -> Percentiles {
        Percentiles {
            count: self.count,
            p50_ns: self.quantile_ns(0.50),
            p99_ns: self.quantile_ns(0.99),
            max_ns: self.max_ns,
        }
    }

    /// Empties the histogram (no allocation).
    pub fn clear(&mut self) {
        self.counts.fill(0);
        self.count = 0;
        self.max_ns = 0;
    }
}

/// Timing of one summary window (or the whole run).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct WindowSummary {
    /// Time between successive tick starts.
    pub period: Percentiles,
    /// Time from the input's stamp to the output's send.
    pub latency: Percentiles,
    /// Ticks in the window.
    pub ticks: u64,
    /// Ticks in the window whose work overran the period.
    pub overruns: u64,
}

/// Period, latency and overruns of a periodic loop, per window and over the whole run.
#[derive(Debug, Clone, Default)]
pub struct LoopStats {
    window_period: Histogram,
    window_latency: Histogram,
    run_period: Histogram,
    run_latency: Histogram,
    last_start_ns: Option<u64>,
    window_ticks: u64,
    window_overruns: u64,
    total_ticks: u64,
    total_overruns: u64,
}

impl LoopStats {
    /// Empty statistics.
    pub fn new() -> Self {
        Self::default()
    }

    /// Marks the start of a tick at `now_ns`; records the period since the previous start.
    pub fn tick_started(&mut self, now_ns: u64) {
        if let Some(last) = self.last_start_ns {
            let period = now_ns.saturating_sub(last);
            self.window_period.record(period);
            self.run_period.record(period);
        }
        self.last_start_ns = Some(now_ns);
        self.window_ticks += 1;
        self.total_ticks += 1;
    }

    /// Records one input-to-output latency.
    pub fn record_latency(&mut self, latency_ns: u64) {
        self.window_latency.record(latency_ns);
        self.run_latency.record(latency_ns);
    }

    /// Counts a tick whose work overran its period.
    pub fn record_overrun(&mut self) {
        self.window_overruns += 1;
        self.total_overruns += 1;
    }

    /// Ticks since start.
    pub fn total_ticks(&self) -> u64 {
        self.total_ticks
    }

    /// Overruns since start.
    pub fn total_overruns(&self) -> u64 {
        self.total_overruns
    }

    /// The window so far, then starts a new one.
    pub fn take_window(&mut self) -> WindowSummary {
        let summary = WindowSummary {
            period: self.window_period.percentiles(),
            latency: self.window_latency.percentiles(),
            ticks: self.window_ticks,
            overruns: self.window_overruns,
        };
        self.window_period.clear();
        self.window_latency.clear();
        self.window_ticks = 0;
        self.window_overruns = 0;
        summary
    }

    /// The whole run since start.
    pub fn run_summary(&self) -> WindowSummary {
        WindowSummary {
            period: self.run_period.percentiles(),
            latency: self.run_latency.percentiles(),
            ticks: self.total_ticks,
            overruns: self.total_overruns,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_value_falls_in_a_bucket_whose_bound_is_within_one_128th() {
        for v in [
            0u64,
            1,
            127,
            128,
            129,
            255,
            256,
            1_999_999,
            2_000_000,
            2_000_001,
            u64::MAX,
        ] {
            let b = bucket_of(v);
            assert!(b < BUCKETS, "{v}");
            let upper = upper_bound_of(b);
            assert!(upper >= v, "{v}: upper {upper}");
            assert!(
                (upper - v) as f64 <= v as f64 / 128.0 + 1.0,
                "{v}: upper {upper}"
            );
            if b > 0 {
                assert!(
                    upper_bound_of(b - 1) < v,
                    "{v} belongs to an earlier bucket"
                );
            }
        }
    }

    #[test]
    fn percentiles_match_a_sorted_reference() {
        // A deterministic spread of periods around 2 ms with a few outliers.
        let mut values: Vec<u64> = (0..10_000u64)
            .map(|i| 2_000_000 + (i * 7_919) % 40_000 - 20_000)
            .collect();
        values.extend([5_000_000, 9_000_000, 3_100_000]);
        let mut h = Histogram::new();
        for &v in &values {
            h.record(v);
        }
        values.sort_unstable();
        let exact = |q: f64| values[((q * values.len() as f64).ceil() as usize).max(1) - 1];
        let p = h.percentiles();
        for (got, q) in [(p.p50_ns, 0.5), (p.p99_ns, 0.99)] {
            let want = exact(q);
            assert!(
                got >= want && got - want <= want / 128 + 1,
                "q {q}: {got} vs {want}"
            );
        }
        assert_eq!(p.max_ns, 9_000_000);
        assert_eq!(p.count, 10_003);
        assert!(p.p50_ns <= p.p99_ns && p.p99_ns <= p.max_ns);
    }

    #[test]
    fn loop_stats_window_resets_but_the_run_accumulates() {
        let mut s = LoopStats::new();
        for k in 0..10u64 {
            s.tick_started(k * 2_000_000);
            s.record_latency(50_000 + k);
        }
        s.record_overrun();
        let w = s.take_window();
        assert_eq!((w.ticks, w.overruns, w.period.count), (10, 1, 9));
        assert_eq!(w.period.max_ns, 2_000_000);
        assert_eq!(w.latency.max_ns, 50_009);
        s.tick_started(21_000_000);
        let w2 = s.take_window();
        assert_eq!(
            (w2.ticks, w2.period.count, w2.period.max_ns),
            (1, 1, 3_000_000)
        );
        let run = s.run_summary();
        assert_eq!((run.ticks, run.overruns, run.period.count), (11, 1, 10));
        assert_eq!(run.period.max_ns, 3_000_000);
    }

    #[test]
    fn an_empty_histogram_reports_zero() {
        let p = Histogram::new().percentiles();
        assert_eq!(p, Percentiles::default());
    }
}
