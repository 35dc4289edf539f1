//! Record acceptance (RUNTIME.md §B.6 "Handling", §E "Stale sensor data"): only records whose
//! `rdt_sequence` is newer than the last accepted one pass, with `u32` wrap-around; gaps count
//! as lost; a nonzero status word latches a device error; no new record for longer than a
//! configured time makes the stream stale. Judged from the sequence number and the receive
//! time, not from frozen values.

/// What [`SequenceTracker::accept`] decided about one record.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Acceptance {
    /// Newer than the last accepted record; `lost` records were skipped in between.
    New {
        /// Sequence numbers missing between the previous accepted record and this one.
        lost: u32,
    },
    /// The same sequence number again (a frozen stream repeating itself): dropped.
    Repeated,
    /// Older than the last accepted record (reordered): dropped.
    OutOfOrder,
}

/// Counters of a record stream since the last [`SequenceTracker::reset`] (they are never reset
/// by it: they count the whole session).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SequenceCounters {
    /// Records accepted as new.
    pub accepted: u64,
    /// Records dropped as older than the last accepted one.
    pub out_of_order: u64,
    /// Records dropped as repeating the last accepted sequence number.
    pub repeated: u64,
    /// Records inferred lost from sequence gaps.
    pub lost: u64,
}

/// Newer-only acceptance of `rdt_sequence` numbers.
///
/// "Newer" is serial-number arithmetic: `b` is newer than `a` when `b − a (mod 2³²)` lies in
/// `1..2³¹`, so the stream survives the `u32` wrap from `0xFFFF_FFFF` to `0`. A jump of 2³¹ or
/// more backwards or forwards reads as out-of-order; call [`reset`](Self::reset) when streaming
/// is (re)started, since the box restarts its sequence.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct SequenceTracker {
    last: Option<u32>,
    counters: SequenceCounters,
}

impl SequenceTracker {
    /// A tracker that accepts any first record.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Forgets the last sequence number (the next record is accepted as new, with no gap);
    /// keeps the counters.
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// The last accepted sequence number.
    #[must_use]
    pub fn last(&self) -> Option<u32> {
        self.last
    }

    /// The counters.
    #[must_use]
    pub fn counters(&self) -> SequenceCounters {
        self.counters
    }

    /// Judges one record's `rdt_sequence` and updates the counters.
    pub fn accept(&mut self, sequence: u32) -> Acceptance {
        let verdict = match self.last {
            None => Acceptance::New { lost: 0 },
            Some(last) => match sequence.wrapping_sub(last) {
                0 => Acceptance::Repeated,
                d if d < 0x8000_0000 => Acceptance::New { lost: d - 1 },
                _ => Acceptance::OutOfOrder,
            },
        };
        match verdict {
            Acceptance::New { lost } => {
                self.last = Some(sequence);
                self.counters.accepted += 1;
                self.counters.lost += u64::from(lost);
            }
            Acceptance::Repeated => self.counters.repeated += 1,
            Acceptance::OutOfOrder => self.counters.out_of_order += 1,
        }
        verdict
    }
}

/// Latches the first nonzero RDT status word until cleared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DeviceErrorLatch {
    latched: Option<u32>,
}

impl DeviceErrorLatch {
    /// Feeds one record's status word; returns whether an error is latched afterwards.
    pub fn observe(&mut self, status: u32) -> bool {
        if status != 0 && self.latched.is_none() {
            self.latched = Some(status);
        }
        self.latched.is_some()
    }

    /// The first nonzero status word seen since the last clear.
    #[must_use]
    pub fn latched(&self) -> Option<u32> {
        self.latched
    }

    /// Clears the latch (an operator's re-arm).
    pub fn clear(&mut self) {
        self.latched = None;
    }
}

/// Staleness from the receive time of the last *new* record: stale when none arrived for
/// longer than `stale_after_ns`, or none ever arrived.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Freshness {
    stale_after_ns: u64,
    last_new_ns: Option<u64>,
}

impl Freshness {
    /// A monitor with the given limit, stale until the first record.
    #[must_use]
    pub fn new(stale_after_ns: u64) -> Self {
        Self {
            stale_after_ns,
            last_new_ns: None,
        }
    }

    /// Records a new record received at `now_ns`.
    pub fn mark_new(&mut self, now_ns: u64) {
        self.last_new_ns = Some(now_ns);
    }

    /// Whether the stream is stale at `now_ns` (a clock going backwards counts as fresh age 0).
    #[must_use]
    pub fn is_stale(&self, now_ns: u64) -> bool {
        match self.last_new_ns {
            None => true,
            Some(t) => now_ns.saturating_sub(t) > self.stale_after_ns,
        }
    }

    /// Receive time of the last new record.
    #[must_use]
    pub fn last_new_ns(&self) -> Option<u64> {
        self.last_new_ns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn newer_only_with_gaps_and_reorder() {
        let mut t = SequenceTracker::new();
        assert_eq!(t.accept(10), Acceptance::New { lost: 0 });
        assert_eq!(t.accept(11), Acceptance::New { lost: 0 });
        assert_eq!(t.accept(14), Acceptance::New { lost: 2 });
        assert_eq!(t.accept(13), Acceptance::OutOfOrder);
        assert_eq!(t.accept(14), Acceptance::Repeated);
        assert_eq!(t.accept(15), Acceptance::New { lost: 0 });
        assert_eq!(
            t.counters(),
            SequenceCounters {
                accepted: 4,
                out_of_order: 1,
                repeated: 1,
                lost: 2
            }
        );
        assert_eq!(t.last(), Some(15));
    }

    #[test]
    fn survives_u32_wrap_around() {
        let mut t = SequenceTracker::new();
        assert_eq!(t.accept(u32::MAX - 1), Acceptance::New { lost: 0 });
        assert_eq!(t.accept(u32::MAX), Acceptance::New { lost: 0 });
        assert_eq!(t.accept(1), Acceptance::New { lost: 1 }); // 0 lost
        assert_eq!(t.accept(u32::MAX), Acceptance::OutOfOrder);
        assert_eq!(t.counters().lost, 1);
    }

    #[test]
    fn reset_accepts_a_restarted_sequence() {
        let mut t = SequenceTracker::new();
        let _ = t.accept(5000);
        assert_eq!(t.accept(1), Acceptance::OutOfOrder);
        t.reset();
        assert_eq!(t.accept(1), Acceptance::New { lost: 0 });
        assert_eq!(t.counters().accepted, 2);
    }

    #[test]
    fn status_word_latches() {
        let mut latch = DeviceErrorLatch::default();
        assert!(!latch.observe(0));
        assert!(latch.observe(0x8000_0001));
        assert!(latch.observe(0)); // stays latched
        assert!(latch.observe(0x4));
        assert_eq!(latch.latched(), Some(0x8000_0001));
        latch.clear();
        assert!(!latch.observe(0));
    }

    #[test]
    fn staleness_after_the_limit() {
        let mut f = Freshness::new(10_000_000);
        assert!(f.is_stale(0));
        f.mark_new(1_000_000_000);
        assert!(!f.is_stale(1_010_000_000));
        assert!(f.is_stale(1_010_000_001));
        assert!(!f.is_stale(0)); // clock backwards: not stale
    }
}
