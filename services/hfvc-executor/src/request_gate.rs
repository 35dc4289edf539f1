//! Which operator requests (`sg/executor/request`) the executor obeys (`sg_msgs::ExecutorRequest`
//! docs): a request stamped before the executor started is ignored, so one kept in the topic's
//! history never re-arms a restarted executor; an `Arm` clears a latched fault only when it is
//! stamped after the fault. Times are the service's monotonic clock (the clock the operator's
//! CLI stamps with), also when the servo runs on the driver's clock.

use sg_msgs::{ExecutorRequest, RequestKind};

/// Filters operator requests; see the module docs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RequestGate {
    started_ns: u64,
    fault_since_ns: Option<u64>,
    last_seen: Option<(u64, u64)>,
}

impl RequestGate {
    /// A gate for an executor started at `started_ns`.
    #[must_use]
    pub fn new(started_ns: u64) -> Self {
        Self {
            started_ns,
            fault_since_ns: None,
            last_seen: None,
        }
    }

    /// Records that a fault latched at `now_ns`.
    pub fn note_fault(&mut self, now_ns: u64) {
        self.fault_since_ns = Some(now_ns);
    }

    /// The request to carry out, or `None` to ignore it: a repeat of the last sample, an
    /// invalid kind, stamped at or before the start, or an `Arm` stamped at or before the
    /// latched fault. An accepted request clears the recorded fault.
    pub fn decide(&mut self, request: &ExecutorRequest) -> Option<RequestKind> {
        let id = (request.seq, request.stamp_ns);
        if self.last_seen == Some(id) {
            return None;
        }
        self.last_seen = Some(id);
        let kind = request.kind().ok()?;
        if request.stamp_ns <= self.started_ns {
            return None;
        }
        if kind == RequestKind::Arm && self.fault_since_ns.is_some_and(|f| request.stamp_ns <= f) {
            return None;
        }
        self.fault_since_ns = None;
        Some(kind)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(seq: u64, stamp_ns: u64, kind: RequestKind) -> ExecutorRequest {
        ExecutorRequest {
            seq,
            stamp_ns,
            kind: kind.as_u8(),
        }
    }

    #[test]
    fn old_requests_and_arms_before_the_fault_are_ignored() {
        let mut gate = RequestGate::new(1_000);
        assert_eq!(gate.decide(&request(1, 999, RequestKind::Arm)), None);
        assert_eq!(
            gate.decide(&request(2, 1_001, RequestKind::Arm)),
            Some(RequestKind::Arm)
        );
        // The same sample again (history) does nothing.
        assert_eq!(gate.decide(&request(2, 1_001, RequestKind::Arm)), None);
        gate.note_fault(5_000);
        assert_eq!(gate.decide(&request(3, 4_000, RequestKind::Arm)), None);
        assert_eq!(
            gate.decide(&request(4, 5_001, RequestKind::Arm)),
            Some(RequestKind::Arm)
        );
        assert_eq!(
            gate.decide(&request(5, 6_000, RequestKind::Disarm)),
            Some(RequestKind::Disarm)
        );
        let bad = ExecutorRequest {
            seq: 6,
            stamp_ns: 7_000,
            kind: 0,
        };
        assert_eq!(gate.decide(&bad), None);
    }
}
