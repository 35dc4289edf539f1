//! The launcher's own iceoryx2 node: it reads `sg/plan/status`, `sg/executor/status`,
//! `sg/object/estimate` and, in simulation, `sg/sim/truth` into the summary [`Accumulator`].
//! Opened once every process is ready; each poll drains every topic (latest-value: at most the
//! newest sample waits).

use iceoryx2::node::Node;
use iceoryx2::service::ipc;
use sg_ipc::IpcContext;
use sg_msgs::ports::{self, PortError, TopicSubscriber};
use sg_msgs::qos::Topic;
use sg_msgs::{ExecutorStatus, ObjectEstimate, PlannerStatus, SimTruth};

use super::mode_match::SceneContacts;
use super::summary::Accumulator;

type Sub<T> = TopicSubscriber<T, ipc::Service>;

/// Why the monitor could not be opened.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MonitorError {
    /// The node could not be created.
    #[error(transparent)]
    Ipc(#[from] sg_ipc::IpcError),
    /// A topic or its subscriber could not be opened (incompatible QoS, or the topic's
    /// subscriber slots are full?).
    #[error(transparent)]
    Port(#[from] PortError),
}

/// Subscribers of the topics the summary needs.
#[derive(Debug)]
pub struct Monitor {
    plan: Sub<PlannerStatus>,
    executor: Sub<ExecutorStatus>,
    estimate: Sub<ObjectEstimate>,
    truth: Option<Sub<SimTruth>>,
    receive_errors: u64,
    // Dropped last: the ports above belong to it.
    _node: Node<ipc::Service>,
}

/// Drains `sub`, handing every sample to `each`; counts receive errors.
fn drain<T: Topic>(sub: &Sub<T>, errors: &mut u64, mut each: impl FnMut(&T)) {
    loop {
        match ports::receive(sub) {
            Ok(Some(payload)) => each(&payload),
            Ok(None) => break,
            Err(_) => {
                *errors += 1;
                break;
            }
        }
    }
}

impl Monitor {
    /// Opens the node `sg_launch` and its subscribers; `with_truth` in simulation.
    ///
    /// # Errors
    ///
    /// [`MonitorError`].
    pub fn open(ctx: &IpcContext, with_truth: bool) -> Result<Self, MonitorError> {
        let node = ctx.create_node("sg_launch")?;
        let plan = ports::open_subscriber(&node)?;
        let executor = ports::open_subscriber(&node)?;
        let estimate = ports::open_subscriber(&node)?;
        let truth = if with_truth {
            Some(ports::open_subscriber(&node)?)
        } else {
            None
        };
        Ok(Self {
            plan,
            executor,
            estimate,
            truth,
            receive_errors: 0,
            _node: node,
        })
    }

    /// Reads everything new into `acc`; returns lines for the log (new executor faults,
    /// planner status changes).
    pub fn poll(
        &mut self,
        acc: &mut Accumulator,
        scene: Option<&dyn SceneContacts>,
    ) -> Vec<String> {
        let mut log = Vec::new();
        let mut errors = self.receive_errors;
        drain(&self.executor, &mut errors, |s| {
            for code in acc.on_executor_status(s) {
                log.push(format!(
                    "executor fault {code:?} (latched; re-arm with `sg executor arm`)"
                ));
            }
        });
        drain(&self.estimate, &mut errors, |e| acc.on_estimate(e));
        drain(&self.plan, &mut errors, |s| {
            let before = acc.plan().map(|p| (p.status, p.stage, p.mode));
            if acc.on_planner_status(s) && before != Some((s.status, s.stage, s.mode)) {
                let status = s
                    .status()
                    .map_or_else(|_| "?".to_owned(), |st| format!("{st:?}"));
                let mode = if s.mode_len > 0 {
                    format!(", mode {} Ψ {:.4}", s.mode_str(), s.psi)
                } else {
                    String::new()
                };
                log.push(format!(
                    "planner {status}: stage {} ({}/{} completed){mode}",
                    s.stage, s.stages_completed, s.stage_count
                ));
            }
        });
        if let Some(truth) = &self.truth {
            drain(truth, &mut errors, |s| acc.on_truth(s, scene));
        }
        if errors > self.receive_errors && self.receive_errors == 0 {
            log.push("receive error on a monitored topic (counted, ignored)".to_owned());
        }
        self.receive_errors = errors;
        log
    }
}
