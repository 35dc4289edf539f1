//! [`EstimatorService`]: the estimator's iceoryx2 ports around [`Estimator`] (ARCHITECTURE.md
//! §3).
//!
//! Subscribes `sg/arm/state` and `sg/plan/action` (and, when configured, an external pose
//! measurement topic carrying `ObjectEstimate`s); publishes `sg/object/estimate`, all with the
//! shared latest-value QoS (`sg_msgs::qos`), so the estimator never blocks anyone and never
//! waits on the planner. [`EstimatorService::step`] polls once (actions and measurements first,
//! so a mode that arrived with a state applies to its motion) and answers a new arm state with
//! one estimate; [`EstimatorService::run`] repeats it, sleeping [`ServiceOptions::poll_interval`]
//! and refreshing the publisher's connections while idle.

use std::time::{Duration, Instant};

use iceoryx2::node::Node;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::ServiceName;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError;
use iceoryx2::service::ipc;
use sg_ipc::{IpcContext, IpcError, Shutdown};
use sg_msgs::ports::{self, PortError, TopicPublisher, TopicSubscriber, newest};
use sg_msgs::qos::{self, TopicPort};
use sg_msgs::{ArmState, HfvcAction, ObjectEstimate, services};

use crate::estimator::{ActionOutcome, Counters, Estimator, Skip, Update};
use crate::model::SceneModel;

/// Name of the estimator's iceoryx2 node.
pub const NODE_NAME: &str = "sg-pose-estimator";
/// How often the publisher refreshes its connections while idle (a late subscriber then gets
/// the history sample).
const CONNECTION_REFRESH: Duration = Duration::from_millis(10);
/// How long a starting estimator waits for the newest action (the planner's history sample,
/// delivered when its publisher next refreshes its connections, every 10 ms) before it
/// integrates the first arm state: a restarted estimator resumes from that action's estimate.
pub const RESUME_WAIT: Duration = Duration::from_millis(50);

/// How the service runs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceOptions {
    /// Sleep between polls that found no new state (default 150 µs; zero spins).
    pub poll_interval: Duration,
    /// Service name of an external object pose measurement (`ObjectEstimate` payload), fused
    /// when set (default: none).
    pub measurement_topic: Option<String>,
    /// Print a line on stderr when the active mode or stage changes (default: true).
    pub log_modes: bool,
}

impl Default for ServiceOptions {
    fn default() -> Self {
        Self {
            poll_interval: Duration::from_micros(150),
            measurement_topic: None,
            log_modes: true,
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
    /// The measurement topic's name is invalid or is the estimator's own output.
    #[error("invalid measurement topic {0:?}")]
    MeasurementName(String),
    /// The measurement topic could not be opened.
    #[error("cannot open the measurement topic {name:?}: {source}")]
    MeasurementTopic {
        /// The name.
        name: String,
        /// iceoryx2's reason.
        #[source]
        source: PublishSubscribeOpenOrCreateError,
    },
    /// A topic or a port could not be opened (a second estimator holds the single-writer slot?).
    #[error(transparent)]
    Port(#[from] PortError),
}

/// Why a step failed: receiving from or sending on a topic.
pub type StepError = PortError;

/// What one [`EstimatorService::step`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepReport {
    /// The estimate published for a new arm state, with how it was made.
    pub published: Option<Update>,
    /// A new arm state that was skipped, and why.
    pub skipped: Option<Skip>,
    /// Whether a new action became active.
    pub new_action: bool,
}

type Sub<T> = TopicSubscriber<T, ipc::Service>;
type Pub<T> = TopicPublisher<T, ipc::Service>;

/// The estimator process minus `main` (module docs).
#[derive(Debug)]
pub struct EstimatorService<M> {
    arm_sub: Sub<ArmState>,
    action_sub: Sub<HfvcAction>,
    measurement: Option<(String, Sub<ObjectEstimate>)>,
    estimate_pub: Pub<ObjectEstimate>,
    estimator: Estimator<M>,
    options: ServiceOptions,
    last_offered: Option<(u64, u64)>,
    /// The newest arm state received (read before the action topic: see [`Self::step`]).
    newest_arm: Option<ArmState>,
    logged: Option<(String, u32)>,
    skip_logged: bool,
    last_refresh: Option<Instant>,
    /// The newest valid action seen, for a resume at the first arm state.
    newest_action: Option<HfvcAction>,
    created: Instant,
    // Last: the ports above drop before their node.
    _measurement_port: Option<TopicPort<ObjectEstimate, ipc::Service>>,
    _node: Node<ipc::Service>,
}

impl<M: SceneModel> EstimatorService<M> {
    /// The service on `ctx` around `estimator` (build it with fusion on when
    /// `options.measurement_topic` is set).
    ///
    /// # Errors
    /// [`CreateError`] when the node, a topic or a port cannot be created.
    pub fn create(
        ctx: &IpcContext,
        estimator: Estimator<M>,
        options: ServiceOptions,
    ) -> Result<Self, CreateError> {
        let node = ctx.create_node(NODE_NAME)?;
        let arm_sub = ports::open_subscriber(&node)?;
        let action_sub = ports::open_subscriber(&node)?;
        let (measurement, measurement_port) = match &options.measurement_topic {
            Some(name) => {
                let port = open_measurement(&node, name)?;
                let sub = ports::subscriber_named(&port, name)?;
                (Some((name.clone(), sub)), Some(port))
            }
            None => (None, None),
        };
        let estimate_pub = ports::open_publisher(&node)?;
        Ok(Self {
            arm_sub,
            action_sub,
            measurement,
            estimate_pub,
            estimator,
            options,
            last_offered: None,
            newest_arm: None,
            logged: None,
            skip_logged: false,
            last_refresh: None,
            newest_action: None,
            created: Instant::now(),
            _measurement_port: measurement_port,
            _node: node,
        })
    }

    /// The estimator inside.
    pub fn estimator(&self) -> &Estimator<M> {
        &self.estimator
    }

    /// The counters.
    pub fn counters(&self) -> &Counters {
        self.estimator.counters()
    }

    /// Polls every subscriber once; a new arm state gets one estimate. Never blocks.
    ///
    /// # Errors
    /// [`StepError`] when iceoryx2 fails to receive or send (bad payloads are counted, not
    /// errors).
    pub fn step(&mut self) -> Result<StepReport, StepError> {
        let mut report = StepReport::default();
        // The arm state first, the action after: an action the planner published before this
        // state existed is then already visible, so which action a state is estimated with
        // does not depend on when this loop happens to poll (lockstep runs repeat bit for bit).
        if let Some(arm) = newest(&self.arm_sub)? {
            self.newest_arm = Some(arm);
        }
        if let Some(action) = newest(&self.action_sub)? {
            if action.validate().is_ok() {
                self.newest_action = Some(action);
            }
            report.new_action = self.estimator.offer_action(&action) == Ok(ActionOutcome::Accepted);
            if report.new_action {
                self.log_mode();
            }
        }
        if let Some((name, sub)) = &self.measurement
            && let Some(measurement) = ports::newest_named(sub, name)?
        {
            // A refused measurement is counted by the estimator.
            let _ = self.estimator.offer_measurement(&measurement);
        }
        if !self.estimator.has_started()
            && self.newest_action.is_none()
            && self.created.elapsed() < RESUME_WAIT
        {
            // The first arm state waits (in the topic) for the planner's newest action.
            return Ok(report);
        }
        let Some(arm) = self.newest_arm else {
            return Ok(report);
        };
        let id = (arm.seq, arm.stamp_ns);
        if self.last_offered == Some(id) {
            return Ok(report);
        }
        self.last_offered = Some(id);
        if !self.estimator.has_started() {
            self.start_or_resume(&arm);
        }
        match self.estimator.update(&arm) {
            Ok(update) => {
                ports::send(&self.estimate_pub, update.estimate)?;
                report.published = Some(update);
            }
            Err(skip) => {
                if !self.skip_logged {
                    self.skip_logged = true;
                    sg_ipc::say!("sg-pose-estimator: skipped an arm state: {skip} (logged once)");
                }
                report.skipped = Some(skip);
            }
        }
        Ok(report)
    }

    /// Steps until `shutdown` is requested; returns the counters.
    ///
    /// # Errors
    /// The first [`StepError`].
    pub fn run(&mut self, shutdown: &Shutdown) -> Result<Counters, StepError> {
        while !shutdown.requested() {
            let report = self.step()?;
            if report.published.is_none() && report.skipped.is_none() {
                self.idle_wait();
            }
        }
        Ok(*self.estimator.counters())
    }

    /// Refreshes the publisher's connections (a late subscriber gets the history sample).
    pub fn update_connections(&self) {
        // A failed refresh is retried on the next send or refresh.
        let _ = self.estimate_pub.update_connections();
    }

    fn idle_wait(&mut self) {
        if self
            .last_refresh
            .is_none_or(|at| at.elapsed() >= CONNECTION_REFRESH)
        {
            self.update_connections();
            self.last_refresh = Some(Instant::now());
        }
        if self.options.poll_interval.is_zero() {
            std::hint::spin_loop();
        } else {
            std::thread::sleep(self.options.poll_interval);
        }
    }

    /// The first arm state: resume from the newest action's estimate when it is recent and
    /// the hand is where it was, else start from the task's initial pose (and say which).
    fn start_or_resume(&mut self, arm: &ArmState) {
        let Some(action) = self.newest_action else {
            tracing::info!("starting from the task's initial object pose (no action yet)");
            return;
        };
        match self.estimator.resume(&action, arm) {
            Ok(r) => tracing::info!(
                "resumed from the estimate of action {} (estimate {}, {:.3} s old): object at \
                 ({:.2}, {:.2}) mm, {:.2}°; the hand moved {:.2} mm / {:.3} rad since",
                r.action_seq,
                r.estimate_seq,
                r.age_ns as f64 * 1e-9,
                r.world_from_object.translation.x * 1e3,
                r.world_from_object.translation.y * 1e3,
                r.world_from_object.theta.to_degrees(),
                r.hand_offset_m * 1e3,
                r.hand_offset_rad
            ),
            Err(why) => tracing::warn!(
                "not resuming from the newest action's estimate: {why}; starting from the \
                 task's initial object pose"
            ),
        }
        self.log_mode();
    }

    fn log_mode(&mut self) {
        let Some(active) = self.estimator.active() else {
            return;
        };
        let now = (active.mode.to_string(), active.stage);
        if self.options.log_modes && self.logged.as_ref() != Some(&now) {
            sg_ipc::say!(
                "sg-pose-estimator: mode {} stage {} (action {})",
                now.0,
                now.1,
                active.action_seq
            );
        }
        self.logged = Some(now);
    }
}

/// One line for stderr at exit.
#[must_use]
pub fn summary_line(counters: &Counters) -> String {
    use crate::MotionRule;
    format!(
        "sg-pose-estimator: {} estimates published, {} skipped inputs ({} invalid, {} driver \
         fault, {} stale), {} actions, {} measurements fused; sub-steps kinematic {}, no mode {}, \
         held {}, carried {}, untouched {}",
        counters.estimates,
        counters.skipped(),
        counters.skipped_invalid,
        counters.skipped_fault,
        counters.skipped_stale,
        counters.actions,
        counters.measurements,
        counters.substeps(MotionRule::Kinematic),
        counters.substeps(MotionRule::NoMode),
        counters.substeps(MotionRule::HeldByEnvironment),
        counters.substeps(MotionRule::CarriedByHand),
        counters.substeps(MotionRule::Untouched),
    )
}

/// Opens the measurement topic `name` with the latest-value QoS of `ObjectEstimate`.
fn open_measurement(
    node: &Node<ipc::Service>,
    name: &str,
) -> Result<TopicPort<ObjectEstimate, ipc::Service>, CreateError> {
    if name == services::OBJECT_ESTIMATE {
        return Err(CreateError::MeasurementName(name.to_owned()));
    }
    let service_name =
        ServiceName::new(name).map_err(|_| CreateError::MeasurementName(name.to_owned()))?;
    qos::latest_value(
        node.service_builder(&service_name)
            .publish_subscribe::<ObjectEstimate>(),
    )
    .open_or_create()
    .map_err(|source| CreateError::MeasurementTopic {
        name: name.to_owned(),
        source,
    })
}
