//! [`PlannerService`]: the planner's iceoryx2 ports around the [`Planner`] core.
//!
//! Subscribes `sg/object/estimate`; publishes `sg/plan/action` and `sg/plan/status`, all with
//! the shared latest-value QoS (`sg_msgs::qos`), so a slow planner never blocks anyone: the
//! executor keeps the newest valid action and holds when its horizon passes. Each
//! [`PlannerService::step`] takes the newest estimate (receive until empty); a new one goes to
//! the core, and a cycle it returns is published as one action (when planned) and one status.
//! Before the first estimate a `Waiting` status goes out every [`WAITING_STATUS_PERIOD`]; while
//! idle the publishers refresh their connections so late subscribers get the history sample.

use std::time::{Duration, Instant};

use iceoryx2::node::Node;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::service::ipc;
use sg_config::RobotSetup;
use sg_ipc::{IpcContext, IpcError, Shutdown, monotonic_now_ns};
use sg_msgs::ports::{self, PortError, TopicPublisher, TopicSubscriber};
use sg_msgs::{HfvcAction, ObjectEstimate, PlanStatus, PlannerStatus};
use sg_task::{StageEvent, Task};

use crate::planner::{Cycle, Planner, PlannerOptions};

/// Name of the planner's iceoryx2 node.
pub const NODE_NAME: &str = "sg-mode-planner";
/// How often a `Waiting` status goes out before the first estimate.
pub const WAITING_STATUS_PERIOD: Duration = Duration::from_millis(200);
/// How often the publishers refresh their connections while idle.
const CONNECTION_REFRESH: Duration = Duration::from_millis(10);

/// How the service runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ServiceOptions {
    /// Debug: sleep this long in every cycle that plans, before publishing (default: 0), to show
    /// that the servo does not notice a slow planner.
    pub plan_delay: Duration,
    /// Sleep between polls that found no new estimate (default: 100 µs: in lockstep the
    /// simulated world waits for the planner to consume each estimate).
    pub poll_interval: Duration,
    /// Print one line per planned cycle to stderr, not only changes (default: false).
    pub verbose: bool,
}

impl Default for ServiceOptions {
    fn default() -> Self {
        Self {
            plan_delay: Duration::ZERO,
            poll_interval: Duration::from_micros(100),
            verbose: false,
        }
    }
}

/// Why the service could not be created.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CreateError {
    /// The node could not be created.
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// A topic or a port could not be opened (a second planner already holds a single-writer
    /// slot?).
    #[error(transparent)]
    Port(#[from] PortError),
}

/// Why a step failed: receiving from or sending on a topic.
pub type StepError = PortError;

/// What one [`PlannerService::step`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StepReport {
    /// A new estimate arrived (valid or not).
    pub new_estimate: bool,
    /// The status of the cycle that ran, if one did.
    pub cycle: Option<PlanStatus>,
    /// `seq` of the action published, if any.
    pub action_seq: Option<u64>,
}

/// Counters since start, for the exit line.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ServiceCounters {
    /// Estimates received.
    pub estimates: u64,
    /// Estimates that failed validation (ignored).
    pub invalid_estimates: u64,
    /// Cycles run.
    pub cycles: u64,
    /// Actions published.
    pub actions: u64,
    /// Cycles without a feasible mode or scene.
    pub failed_plans: u64,
    /// Longest cycle (ns).
    pub max_plan_time_ns: u64,
}

type Sub<T> = TopicSubscriber<T, ipc::Service>;
type Pub<T> = TopicPublisher<T, ipc::Service>;

/// The planner process minus `main` (see the module docs).
#[derive(Debug)]
pub struct PlannerService {
    estimate_sub: Sub<ObjectEstimate>,
    action_pub: Pub<HfvcAction>,
    status_pub: Pub<PlannerStatus>,
    planner: Planner,
    options: ServiceOptions,
    action_seq: u64,
    status_seq: u64,
    last_estimate_seq: Option<u64>,
    /// The last status published (republished, with the consumed estimate's stamp, for every
    /// estimate that runs no cycle).
    last_status: Option<PlannerStatus>,
    last_waiting_status: Option<Instant>,
    last_connection_refresh: Option<Instant>,
    last_logged: Option<(PlanStatus, String, u32)>,
    counters: ServiceCounters,
    // Last: the ports above drop before their node.
    _node: Node<ipc::Service>,
}

impl PlannerService {
    /// The service on `ctx` running `task` with the horizon of `setup`.
    ///
    /// # Errors
    ///
    /// [`CreateError`] when the node, a topic or a port cannot be created.
    pub fn create(
        ctx: &IpcContext,
        setup: &RobotSetup,
        task: Task,
        options: ServiceOptions,
    ) -> Result<Self, CreateError> {
        let planner = Planner::new(
            task,
            PlannerOptions::with_valid_for_s(setup.timeouts.action_valid_for_s),
        );
        let node = ctx.create_node(NODE_NAME)?;
        let estimate_sub = ports::open_subscriber(&node)?;
        let action_pub = ports::open_publisher(&node)?;
        let status_pub = ports::open_publisher(&node)?;
        Ok(Self {
            estimate_sub,
            action_pub,
            status_pub,
            planner,
            options,
            action_seq: 0,
            status_seq: 0,
            last_estimate_seq: None,
            last_status: None,
            last_waiting_status: None,
            last_connection_refresh: None,
            last_logged: None,
            counters: ServiceCounters::default(),
            _node: node,
        })
    }

    /// The planner core inside.
    pub fn planner(&self) -> &Planner {
        &self.planner
    }

    /// Counters since start.
    pub fn counters(&self) -> ServiceCounters {
        self.counters
    }

    /// Takes the newest estimate; runs and publishes a cycle when one is due (see the module
    /// docs).
    ///
    /// # Errors
    ///
    /// [`StepError`] when iceoryx2 fails to receive or send.
    pub fn step(&mut self) -> Result<StepReport, StepError> {
        let mut report = StepReport::default();
        let Some(estimate) = self.newest_estimate()? else {
            if self.last_estimate_seq.is_none() {
                self.publish_waiting()?;
            }
            return Ok(report);
        };
        if self.last_estimate_seq == Some(estimate.seq) {
            return Ok(report);
        }
        self.last_estimate_seq = Some(estimate.seq);
        report.new_estimate = true;
        self.counters.estimates += 1;
        if estimate.validate().is_err() {
            self.counters.invalid_estimates += 1;
            if self.counters.invalid_estimates == 1 {
                sg_ipc::say!(
                    "sg-mode-planner: ignoring invalid estimates (first: seq {})",
                    estimate.seq
                );
            }
            self.republish_consumed(estimate.stamp_ns)?;
            return Ok(report);
        }
        let start = Instant::now();
        let Some(mut cycle) = self.planner.on_estimate(&estimate) else {
            self.republish_consumed(estimate.stamp_ns)?;
            return Ok(report);
        };
        if cycle.action.is_some() && !self.options.plan_delay.is_zero() {
            std::thread::sleep(self.options.plan_delay);
            if let Some(ended) = self.stage_ended_meanwhile()? {
                cycle = ended;
            }
        }
        let plan_time_ns = u64::try_from(start.elapsed().as_nanos()).unwrap_or(u64::MAX);
        report.cycle = Some(cycle.status);
        self.counters.cycles += 1;
        self.counters.max_plan_time_ns = self.counters.max_plan_time_ns.max(plan_time_ns);
        if let Some(mut action) = cycle.action {
            self.action_seq += 1;
            action.seq = self.action_seq;
            ports::send(&self.action_pub, action)?;
            self.counters.actions += 1;
            report.action_seq = Some(self.action_seq);
        } else if matches!(
            cycle.status,
            PlanStatus::NoFeasibleMode | PlanStatus::BadScene
        ) {
            self.counters.failed_plans += 1;
        }
        if let Some(mut retraction) = cycle.retraction {
            self.action_seq += 1;
            retraction.seq = self.action_seq;
            ports::send(&self.action_pub, retraction)?;
        }
        self.status_seq += 1;
        let status = cycle.status_message(
            self.status_seq,
            monotonic_now_ns(),
            self.action_seq,
            plan_time_ns,
        );
        ports::send(&self.status_pub, status)?;
        self.last_status = Some(status);
        self.log(&cycle, plan_time_ns);
        Ok(report)
    }

    /// The last status again (new `seq`, same cycle), saying the estimate stamped
    /// `stamp_ns` was consumed: a lockstep executor waits for this before it answers the state
    /// that estimate belongs to (`PlannerStatus::consumed_estimate_stamp_ns`).
    fn republish_consumed(&mut self, stamp_ns: u64) -> Result<(), StepError> {
        let Some(mut status) = self.last_status else {
            return Ok(());
        };
        self.status_seq += 1;
        status.seq = self.status_seq;
        status.stamp_ns = monotonic_now_ns();
        status.consumed_estimate_stamp_ns = stamp_ns;
        ports::send(&self.status_pub, status)?;
        self.last_status = Some(status);
        Ok(())
    }

    /// Steps until `shutdown` is requested, sleeping `poll_interval` between polls that found
    /// no new estimate. Returns the counters.
    ///
    /// # Errors
    ///
    /// The first [`StepError`].
    pub fn run(&mut self, shutdown: &Shutdown) -> Result<ServiceCounters, StepError> {
        while !shutdown.requested() {
            if !self.step()?.new_estimate {
                self.idle_wait();
            }
        }
        Ok(self.counters)
    }

    /// Refreshes both publishers' connections (a late subscriber gets the history sample).
    pub fn update_connections(&self) {
        // A failed refresh is retried on the next send or refresh; nothing to do here.
        let _ = self.action_pub.update_connections();
        let _ = self.status_pub.update_connections();
    }

    fn idle_wait(&mut self) {
        let refresh_due = self
            .last_connection_refresh
            .is_none_or(|at| at.elapsed() >= CONNECTION_REFRESH);
        if refresh_due {
            self.update_connections();
            self.last_connection_refresh = Some(Instant::now());
        }
        std::thread::sleep(self.options.poll_interval);
    }

    /// After a slow plan: feeds the newest estimate to the core and returns its cycle if the
    /// stage ended (or the task finished or failed) meanwhile, so an action for a stage that is
    /// over is never published.
    fn stage_ended_meanwhile(&mut self) -> Result<Option<Cycle>, StepError> {
        let Some(newer) = self.newest_estimate()? else {
            return Ok(None);
        };
        if self.last_estimate_seq == Some(newer.seq) || newer.validate().is_err() {
            return Ok(None);
        }
        self.last_estimate_seq = Some(newer.seq);
        self.counters.estimates += 1;
        Ok(self
            .planner
            .on_estimate(&newer)
            .filter(|c| c.event != StageEvent::Continue))
    }

    fn newest_estimate(&self) -> Result<Option<ObjectEstimate>, StepError> {
        ports::newest(&self.estimate_sub)
    }

    fn publish_waiting(&mut self) -> Result<(), StepError> {
        let due = self
            .last_waiting_status
            .is_none_or(|at| at.elapsed() >= WAITING_STATUS_PERIOD);
        if !due {
            return Ok(());
        }
        self.last_waiting_status = Some(Instant::now());
        self.status_seq += 1;
        let count = u32::try_from(self.planner.task().stages.len()).unwrap_or(u32::MAX);
        let status = PlannerStatus {
            seq: self.status_seq,
            stamp_ns: monotonic_now_ns(),
            based_on_estimate_seq: 0,
            consumed_estimate_stamp_ns: 0,
            action_seq: 0,
            plan_time_ns: 0,
            psi: 0.0,
            stage: 0,
            stage_count: count,
            stages_completed: 0,
            mode: [0; sg_msgs::MAX_MODE_LEN],
            mode_len: 0,
            status: PlanStatus::Waiting.as_u8(),
        };
        ports::send(&self.status_pub, status)
    }

    /// One line on stage events and whenever status, mode or stage change (every planned
    /// cycle with `verbose`).
    fn log(&mut self, cycle: &Cycle, plan_time_ns: u64) {
        let stages = &self.planner.task().stages;
        let name = |i: usize| stages.get(i).map_or("-", |s| s.name.as_str());
        match cycle.event {
            StageEvent::Started { stage } => sg_ipc::say!(
                "sg-mode-planner: stage {stage} ({}) started at estimate {}",
                name(stage),
                cycle.based_on_estimate_seq
            ),
            StageEvent::Advanced { completed, stage } => sg_ipc::say!(
                "sg-mode-planner: stage {completed} ({}) done; stage {stage} ({}) started",
                name(completed),
                name(stage)
            ),
            StageEvent::Done => {
                sg_ipc::say!("sg-mode-planner: task done ({} stages)", stages.len())
            }
            StageEvent::TimedOut { stage } => sg_ipc::say!(
                "sg-mode-planner: stage {stage} ({}) timed out: task failed",
                name(stage)
            ),
            StageEvent::Continue => {}
        }
        let key = (cycle.status, cycle.mode(), cycle.stage);
        if self.options.verbose || self.last_logged.as_ref() != Some(&key) {
            let detail = cycle.detail.as_deref().unwrap_or("");
            sg_ipc::say!(
                "sg-mode-planner: stage {} {:?} mode {} psi {:.4} in {:.1} ms {detail}",
                cycle.stage,
                cycle.status,
                if key.1.is_empty() { "-" } else { &key.1 },
                cycle.psi(),
                plan_time_ns as f64 / 1e6,
            );
            self.last_logged = Some(key);
        }
    }
}
