//! [`ExecutorService`]: the executor's iceoryx2 ports around [`HfvcExecutor`] (ARCHITECTURE §3).
//!
//! Subscribes `sg/arm/state`, `sg/arm/ft`, `sg/plan/action`, `sg/executor/request`; publishes
//! `sg/arm/command` and `sg/executor/status`, all with the shared latest-value QoS
//! (`sg_msgs::qos`), so no publisher ever blocks on a slow reader.
//!
//! Pacing: the driver owns the clock. [`ExecutorService::step`] polls every subscriber once
//! (receive until empty, keep the newest; it never waits on the planner) and answers each new
//! `ArmState` with exactly one `ArmCommand` naming it (`answers_state_seq`), which is what the
//! lockstep simulator waits for. [`ExecutorService::run`] repeats `step` with a short sleep and
//! on shutdown holds first, then sends one Stop.
//!
//! **Lockstep with the planner** ([`ServiceOptions::wait_for_action`], simulation only): the
//! simulated clock stands still while the executor has not answered, so the executor keeps the
//! whole pipeline in step: it answers no state until the first action, and then none until the
//! planner has consumed the estimate of that state (`PlannerStatus::consumed_estimate_stamp_ns`
//! reaches the state's stamp; the planner publishes its status for every estimate), unless the
//! planner says the task is done or failed. Every state is then seen by the estimator, the
//! planner and the executor in the same order whatever the machine's load, and a lockstep run
//! is reproducible bit for bit. A planner that makes no progress for
//! [`ServiceOptions::planner_wait`] of wall time (dead, stalled) is not waited for any more
//! until it makes progress again: then the hold and its grace play out on the simulated clock.
//! In real time the executor never waits on the planner.

use std::time::{Duration, Instant};

use iceoryx2::node::Node;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::service::ipc;
use sg_config::RobotSetup;
use sg_ipc::{Clock, IpcContext, IpcError, LoopStats, MonotonicClock, Shutdown, WindowSummary};
use sg_msgs::ports::{self, PortError, TopicPublisher, TopicSubscriber, newest};
use sg_msgs::{
    ArmCommand, ArmState, ExecutorRequest, ExecutorStatus, FaultCode, FtSample, HfvcAction,
    PlanStatus, PlannerStatus, RequestKind,
};

use crate::action::Offered;
use crate::executor::{ExecutorError, HfvcExecutor, TickInputs};
use crate::request_gate::RequestGate;
use sg_config::seconds_to_ns;

/// Name of the executor's iceoryx2 node.
pub const NODE_NAME: &str = "sg-hfvc-executor";
/// States answered with Hold after a shutdown request, before the Stop.
pub const SHUTDOWN_HOLD_TICKS: u32 = 20;
/// Longest hold phase after a shutdown request (when states stop coming).
pub const SHUTDOWN_HOLD_TIME: Duration = Duration::from_millis(50);
/// On the driver's clock (lockstep simulation) the states come as fast as the executor answers
/// them, so the hold phase and the Stop's wait are decided by count, and a bound on their total
/// wall time would make a run's last ticks depend on the machine's load: the phase ends early
/// only when no state came for this long (a simulator that died).
pub const LOCKSTEP_SHUTDOWN_STALL: Duration = Duration::from_millis(250);
/// How often the publishers refresh their connections while no state comes, so a late
/// subscriber (recorder, launcher) gets the history sample.
const CONNECTION_REFRESH: Duration = Duration::from_millis(10);
/// Rejected actions logged one by one before the log thins out to every 100th.
const LOGGED_REJECTIONS: u64 = 10;
/// A lockstep wait for the planner longer than this (wall time) is reported as
/// `HoldReason::PlannerBehind`; shorter ones are the pipeline's ordinary step.
const PLANNER_BEHIND_AFTER: Duration = Duration::from_millis(20);

/// Which clock `now` of a tick comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ClockSource {
    /// `CLOCK_MONOTONIC` (the service clock): a driver streaming in real time.
    #[default]
    Monotonic,
    /// The newest `ArmState`'s `stamp_ns`: the lockstep simulator's simulated clock. Loop
    /// latency is then measured from the state's arrival (its stamp is on another clock).
    Driver,
}

/// How the service runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ServiceOptions {
    /// The tick clock (default: monotonic).
    pub clock: ClockSource,
    /// Armed at start, without an `Arm` request (default: false).
    pub arm_at_start: bool,
    /// Lockstep with the planner (default: false; see the module docs): answer no state until
    /// the first valid action arrived, nor while the newest action has expired and the planner
    /// says it is planning (up to `planner_wait`).
    pub wait_for_action: bool,
    /// With `wait_for_action`: the longest wall-clock wait for a fresh action once the newest
    /// one expired (default: 10 s: a planner restart with back-off, or a stall of a few
    /// seconds).
    pub planner_wait: Duration,
    /// Sleep between polls while no state comes (default: 100 µs; zero spins).
    pub poll_interval: Duration,
    /// Shut down (hold, Stop) after answering this many states (default: none).
    pub max_ticks: Option<u64>,
}

impl Default for ServiceOptions {
    fn default() -> Self {
        Self {
            clock: ClockSource::Monotonic,
            arm_at_start: false,
            wait_for_action: false,
            planner_wait: Duration::from_secs(10),
            poll_interval: Duration::from_micros(100),
            max_ticks: None,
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
    /// The setup is unusable for the executor.
    #[error(transparent)]
    Executor(#[from] ExecutorError),
    /// A topic or a port could not be opened (a second executor already holds a single-writer
    /// slot?).
    #[error(transparent)]
    Port(#[from] PortError),
}

/// Why a step failed: receiving from or sending on a topic.
pub type StepError = PortError;

/// What one [`ExecutorService::step`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StepReport {
    /// `seq` of the state answered (with one `ArmCommand`), if any.
    pub answered_state_seq: Option<u64>,
    /// Whether an `ExecutorStatus` was published.
    pub status_published: bool,
}

type Sub<T> = TopicSubscriber<T, ipc::Service>;
type Pub<T> = TopicPublisher<T, ipc::Service>;

/// The executor process minus `main`: ports, pacing, statistics. See the module docs.
#[derive(Debug)]
pub struct ExecutorService<C: Clock = MonotonicClock> {
    arm_sub: Sub<ArmState>,
    ft_sub: Sub<FtSample>,
    action_sub: Sub<HfvcAction>,
    planner_sub: Sub<PlannerStatus>,
    request_sub: Sub<ExecutorRequest>,
    command_pub: Pub<ArmCommand>,
    status_pub: Pub<ExecutorStatus>,
    executor: HfvcExecutor,
    gate: RequestGate,
    options: ServiceOptions,
    clock: C,
    stats: LoopStats,
    period_ns: u64,
    status_period_ns: u64,
    next_status_ns: u64,
    status_seq: u64,
    startup_grace_ns: u64,
    first_state_seen_ns: Option<u64>,
    newest_arm: Option<ArmState>,
    newest_arm_received_ns: u64,
    newest_ft: Option<FtSample>,
    newest_action: Option<HfvcAction>,
    /// The newest planner status: whether it is planning (lockstep wait).
    newest_planner: Option<PlannerStatus>,
    /// The lockstep wait: the planner's consumed-estimate stamp when its progress was last
    /// seen, and when.
    planner_wait_since: Option<(u64, Instant)>,
    /// Whether the state now pending has waited for the planner longer than
    /// [`PLANNER_BEHIND_AFTER`] (the status then says `PlannerBehind`).
    planner_behind: bool,
    /// The shutdown sequence is under way (no lockstep wait: its holds and Stop are answered).
    shutting_down: bool,
    /// Actions rejected and logged (the first [`LOGGED_REJECTIONS`] each, then every 100th).
    rejections_logged: u64,
    last_answered_seq: Option<u64>,
    answered: u64,
    /// The last fault latched (for the exit summary; the counts are the executor's).
    last_fault: Option<FaultCode>,
    last_connection_refresh: Option<Instant>,
    // Last: the ports above drop before their node.
    _node: Node<ipc::Service>,
}

impl ExecutorService<MonotonicClock> {
    /// The service on `ctx` for `setup`, on `CLOCK_MONOTONIC`.
    ///
    /// # Errors
    ///
    /// [`CreateError`] when the node, a topic or a port cannot be created, or the setup's
    /// plane is malformed.
    pub fn create(
        ctx: &IpcContext,
        setup: &RobotSetup,
        options: ServiceOptions,
    ) -> Result<Self, CreateError> {
        Self::create_with_clock(ctx, setup, options, MonotonicClock)
    }
}

impl<C: Clock> ExecutorService<C> {
    /// [`ExecutorService::create`] with a given service clock (a `ManualClock` in tests).
    ///
    /// # Errors
    ///
    /// As [`ExecutorService::create`].
    pub fn create_with_clock(
        ctx: &IpcContext,
        setup: &RobotSetup,
        options: ServiceOptions,
        clock: C,
    ) -> Result<Self, CreateError> {
        let mut executor = HfvcExecutor::new(setup)?;
        if options.arm_at_start {
            executor.arm();
        }
        let node = ctx.create_node(NODE_NAME)?;
        let arm_sub = ports::open_subscriber(&node)?;
        let ft_sub = ports::open_subscriber(&node)?;
        let action_sub = ports::open_subscriber(&node)?;
        let planner_sub = ports::open_subscriber(&node)?;
        let request_sub = ports::open_subscriber(&node)?;
        let command_pub = ports::open_publisher(&node)?;
        let status_pub = ports::open_publisher(&node)?;
        let now = clock.now_ns();
        Ok(Self {
            arm_sub,
            ft_sub,
            action_sub,
            planner_sub,
            request_sub,
            command_pub,
            status_pub,
            executor,
            gate: RequestGate::new(now),
            options,
            clock,
            stats: LoopStats::new(),
            period_ns: seconds_to_ns(setup.rates.servo_period_s()),
            status_period_ns: seconds_to_ns(1.0 / setup.rates.status_hz).max(1),
            next_status_ns: now,
            status_seq: 0,
            startup_grace_ns: seconds_to_ns(setup.max_state_age_s()),
            first_state_seen_ns: None,
            newest_arm: None,
            newest_arm_received_ns: now,
            newest_ft: None,
            newest_action: None,
            newest_planner: None,
            planner_wait_since: None,
            planner_behind: false,
            shutting_down: false,
            rejections_logged: 0,
            last_answered_seq: None,
            answered: 0,
            last_fault: None,
            last_connection_refresh: None,
            _node: node,
        })
    }

    /// The executor inside (state, fault, counters).
    pub fn executor(&self) -> &HfvcExecutor {
        &self.executor
    }

    /// Loop statistics since start.
    pub fn run_summary(&self) -> WindowSummary {
        self.stats.run_summary()
    }

    /// Polls every subscriber once, answers a new `ArmState` (one `ArmCommand`), and publishes
    /// `ExecutorStatus` when it is due (`rates.status_hz` by the service clock, ticks or not).
    ///
    /// A state is answered once an `FtSample` has arrived, or once the state-age limit has
    /// passed since the first state without one (then the missing FT faults): the driver
    /// publishes state and FT back to back and the first poll may fall between them. With
    /// `wait_for_action` no state is answered before the first action (see the module docs).
    ///
    /// # Errors
    ///
    /// [`StepError`] when iceoryx2 fails to receive or send.
    pub fn step(&mut self) -> Result<StepReport, StepError> {
        self.receive_all()?;
        let mut report = StepReport::default();
        if let Some(arm) = self.pending_state() {
            self.answer(&arm)?;
            report.answered_state_seq = Some(arm.seq);
        }
        if self.clock.now_ns() >= self.next_status_ns {
            self.publish_status()?;
            report.status_published = true;
        }
        Ok(report)
    }

    /// Faults latched since start, and the last one's code.
    pub fn faults(&self) -> (u64, Option<FaultCode>) {
        let counts = self.executor.status().fault_counts;
        (counts.iter().map(|&c| u64::from(c)).sum(), self.last_fault)
    }

    /// Steps until `shutdown` is requested (or `max_ticks` states were answered), sleeping
    /// `poll_interval` between polls that answered nothing; then [`Self::shut_down`]. Returns
    /// the run's statistics.
    ///
    /// # Errors
    ///
    /// The first [`StepError`].
    pub fn run(&mut self, shutdown: &Shutdown) -> Result<WindowSummary, StepError> {
        while !shutdown.requested() && !self.max_ticks_reached() {
            if self.step()?.answered_state_seq.is_none() {
                self.idle_wait();
            }
        }
        self.shut_down()?;
        Ok(self.stats.run_summary())
    }

    /// The shutdown sequence: answer the next states with Hold at the measured pose
    /// (`HoldReason::ShuttingDown`) for [`SHUTDOWN_HOLD_TICKS`] states or
    /// [`SHUTDOWN_HOLD_TIME`], whichever comes first, then send one Stop (answering the next
    /// state if one comes within two servo periods, else the last one answered). On the
    /// driver's clock both end only after [`LOCKSTEP_SHUTDOWN_STALL`] without a state instead,
    /// so a lockstep run ends on the same tick whatever the load.
    ///
    /// # Errors
    ///
    /// The first [`StepError`].
    pub fn shut_down(&mut self) -> Result<(), StepError> {
        self.executor.begin_shutdown();
        self.shutting_down = true;
        let simulated_clock = self.options.clock == ClockSource::Driver;
        let start = Instant::now();
        let mut last_state = start;
        let mut holds = 0;
        while holds < SHUTDOWN_HOLD_TICKS
            && if simulated_clock {
                last_state.elapsed() < LOCKSTEP_SHUTDOWN_STALL
            } else {
                start.elapsed() < SHUTDOWN_HOLD_TIME
            }
        {
            if self.step()?.answered_state_seq.is_some() {
                holds += 1;
                last_state = Instant::now();
            } else {
                self.idle_wait();
            }
        }
        let wait_for_state = if simulated_clock {
            LOCKSTEP_SHUTDOWN_STALL
        } else {
            Duration::from_nanos(self.period_ns.saturating_mul(2))
        };
        let start = Instant::now();
        let answers = loop {
            self.receive_all()?;
            if let Some(arm) = self.pending_state() {
                break Some(arm);
            }
            if start.elapsed() >= wait_for_state {
                break None;
            }
            self.idle_wait();
        };
        let (seq, now) = match answers {
            Some(arm) => (arm.seq, self.tick_now(&arm)),
            None => (
                self.last_answered_seq.unwrap_or(0),
                match (self.options.clock, self.newest_arm) {
                    (ClockSource::Driver, Some(arm)) => arm.stamp_ns,
                    _ => self.clock.now_ns(),
                },
            ),
        };
        if let Some(stop) = self.executor.stop_command(seq, now) {
            self.send_command(stop)?;
            self.last_answered_seq = Some(seq);
        }
        self.publish_status()
    }

    /// Refreshes both publishers' connections (a late subscriber gets the history sample).
    pub fn update_connections(&self) {
        // A failed refresh is retried on the next send or refresh; nothing to do here.
        let _ = self.command_pub.update_connections();
        let _ = self.status_pub.update_connections();
    }

    fn max_ticks_reached(&self) -> bool {
        self.options
            .max_ticks
            .is_some_and(|max| self.answered >= max)
    }

    fn idle_wait(&mut self) {
        let refresh_due = self
            .last_connection_refresh
            .is_none_or(|at| at.elapsed() >= CONNECTION_REFRESH);
        if refresh_due {
            self.update_connections();
            self.last_connection_refresh = Some(Instant::now());
        }
        if self.options.poll_interval.is_zero() {
            std::hint::spin_loop();
        } else {
            std::thread::sleep(self.options.poll_interval);
        }
    }

    fn receive_all(&mut self) -> Result<(), StepError> {
        if let Some(arm) = newest(&self.arm_sub)? {
            self.newest_arm = Some(arm);
            self.newest_arm_received_ns = self.clock.now_ns();
        }
        if let Some(ft) = newest(&self.ft_sub)? {
            self.newest_ft = Some(ft);
        }
        // The planner's status before its actions: an action it published before a status
        // that says it consumed an estimate is then already in the action topic.
        if let Some(status) = newest(&self.planner_sub)? {
            self.newest_planner = Some(status);
        }
        if let Some(action) = newest(&self.action_sub)? {
            // In driver-clock mode "now" is the newest state's stamp: before the first state the
            // tick offers the action instead.
            let now = match (self.options.clock, self.newest_arm) {
                (ClockSource::Monotonic, _) => Some(self.clock.now_ns()),
                (ClockSource::Driver, arm) => arm.map(|a| a.stamp_ns),
            };
            if let Some(now) = now
                && let Offered::Rejected(why) = self.executor.offer_action(&action, now)
            {
                self.log_rejection(&action, &why);
            }
            self.newest_action = Some(action);
        }
        while let Some(request) = ports::receive(&self.request_sub)? {
            match self.gate.decide(&request) {
                Some(RequestKind::Arm) => {
                    self.executor.arm();
                }
                Some(RequestKind::Disarm) => self.executor.disarm(),
                None => {}
            }
        }
        Ok(())
    }

    /// The newest state if it still needs an answer (see [`Self::step`]).
    fn pending_state(&mut self) -> Option<ArmState> {
        let arm = self.newest_arm?;
        if self.last_answered_seq == Some(arm.seq) {
            return None;
        }
        if self.options.wait_for_action && self.waits_for_planner(&arm) {
            return None;
        }
        if self.newest_ft.is_none() {
            // On the driver's clock in driver mode: a lockstep simulator's clock stands still
            // while it waits for us, so a loaded machine cannot run the grace out before the
            // FT sample (published just before the state) is read.
            let now = self.tick_now(&arm);
            let first = *self.first_state_seen_ns.get_or_insert(now);
            if now.saturating_sub(first) < self.startup_grace_ns {
                return None;
            }
        }
        Some(arm)
    }

    /// Lockstep with the planner (module docs): whether to leave `arm` unanswered for now.
    fn waits_for_planner(&mut self, arm: &ArmState) -> bool {
        // Until the first action sample (a rejected one ends the wait too: the executor then
        // holds and says why, it never hangs the world).
        if self.newest_action.is_none() {
            return true;
        }
        let Some(planner) = self.newest_planner else {
            // No planner (a fixed action from `sg action publish`): nothing to wait for.
            return self.not_waiting();
        };
        if self.shutting_down {
            // The shutdown's holds and Stop answer whatever comes.
            return self.not_waiting();
        }
        if matches!(planner.status(), Ok(PlanStatus::Done | PlanStatus::Failed)) {
            // The task is over: the simulated world stands still until the launcher stops
            // the set, so a run ends on the same tick every time.
            return true;
        }
        let consumed = planner.consumed_estimate_stamp_ns;
        if consumed >= arm.stamp_ns {
            return self.not_waiting();
        }
        match self.planner_wait_since {
            // No progress since the wait began: wait up to the bound, then no more until the
            // planner makes progress again.
            Some((seen, since)) if seen == consumed => {
                let waited = since.elapsed();
                self.planner_behind = waited >= PLANNER_BEHIND_AFTER;
                waited < self.options.planner_wait
            }
            _ => {
                self.planner_wait_since = Some((consumed, Instant::now()));
                true
            }
        }
    }

    /// The planner has caught up (or is not there): the next wait starts afresh.
    fn not_waiting(&mut self) -> bool {
        self.planner_behind = false;
        false
    }

    /// Logs a rejected action with its reason: the first [`LOGGED_REJECTIONS`], then every
    /// 100th (a misbehaving planner must not flood the log; every one is counted).
    fn log_rejection(&mut self, action: &HfvcAction, why: &crate::action::Rejection) {
        self.rejections_logged += 1;
        let n = self.rejections_logged;
        if n <= LOGGED_REJECTIONS || n.is_multiple_of(100) {
            tracing::warn!(
                "rejected action seq {} (stage {}, mode {:?}): {why} ({n} rejected so far)",
                action.seq,
                action.stage,
                action.mode_str()
            );
        }
    }

    fn tick_now(&self, arm: &ArmState) -> u64 {
        match self.options.clock {
            ClockSource::Monotonic => self.clock.now_ns(),
            ClockSource::Driver => arm.stamp_ns,
        }
    }

    fn answer(&mut self, arm: &ArmState) -> Result<(), StepError> {
        let start_ns = self.clock.now_ns();
        self.stats.tick_started(start_ns);
        let now = match self.options.clock {
            ClockSource::Monotonic => start_ns,
            ClockSource::Driver => arm.stamp_ns,
        };
        if let Some(action) = self.newest_action
            && let Offered::Rejected(why) = self.executor.offer_action(&action, now)
        {
            self.log_rejection(&action, &why);
        }
        let inputs = TickInputs {
            arm: *arm,
            ft: self.newest_ft,
            action: self.newest_action,
        };
        let before = self.executor.status();
        let out = self.executor.tick(&inputs, now);
        if let Some(code) = out.new_fault {
            self.gate.note_fault(start_ns);
            self.last_fault = Some(code);
            tracing::error!(
                "fault {code:?} latched at state {} ({:?}); re-arm with `sg executor arm`",
                arm.seq,
                out.status.fault_reaction
            );
        } else if before.state != out.status.state
            || before.hold_reason != out.status.hold_reason
            || before.fault_reaction != out.status.fault_reaction
        {
            tracing::info!(
                "{:?}{}{} at state {}",
                out.status.state,
                out.status
                    .hold_reason
                    .map_or(String::new(), |r| format!(" ({r:?})")),
                out.status
                    .fault_reaction
                    .map_or(String::new(), |r| format!(" ({r:?})")),
                arm.seq
            );
        }
        if let Some(command) = out.command {
            self.send_command(command)?;
        }
        let sent_ns = self.clock.now_ns();
        // The driver's stamps are on its own (simulated) clock in driver mode: measure from
        // when the state was received instead.
        let origin_ns = match self.options.clock {
            ClockSource::Monotonic => arm.stamp_ns,
            ClockSource::Driver => self.newest_arm_received_ns,
        };
        self.stats.record_latency(sent_ns.saturating_sub(origin_ns));
        if sent_ns.saturating_sub(start_ns) > self.period_ns {
            self.stats.record_overrun();
        }
        self.last_answered_seq = Some(arm.seq);
        self.answered = self.answered.saturating_add(1);
        Ok(())
    }

    fn send_command(&self, command: ArmCommand) -> Result<(), StepError> {
        ports::send(&self.command_pub, command)
    }

    fn publish_status(&mut self) -> Result<(), StepError> {
        let now = self.clock.now_ns();
        let window = self.stats.take_window();
        let mut report = self.executor.status();
        if self.planner_behind && report.fault.is_none() {
            // Waiting in lockstep for a planner that is behind: the world stands still; say so
            // rather than the last tick's state.
            report.state = sg_msgs::ExecutorState::Holding;
            report.hold_reason = Some(sg_msgs::HoldReason::PlannerBehind);
            report.action_seq = 0;
        }
        self.status_seq = self.status_seq.wrapping_add(1);
        let status = ExecutorStatus {
            seq: self.status_seq,
            stamp_ns: now,
            tick_count: self.stats.total_ticks(),
            overrun_count: self.stats.total_overruns(),
            period_p50_ns: window.period.p50_ns,
            period_p99_ns: window.period.p99_ns,
            period_max_ns: window.period.max_ns,
            latency_p50_ns: window.latency.p50_ns,
            latency_p99_ns: window.latency.p99_ns,
            latency_max_ns: window.latency.max_ns,
            rejected_action_count: report.rejected_action_count,
            action_seq: report.action_seq,
            fault_counts: report.fault_counts,
            state: report.state.as_u8(),
            fault_code: report.fault.map_or(0, |f| f.as_u8()),
            hold_reason: report.hold_reason.map_or(0, |h| h.as_u8()),
            fault_reaction: report.fault_reaction.map_or(0, |r| r.as_u8()),
        };
        ports::send(&self.status_pub, status)?;
        self.next_status_ns = self.next_status_ns.saturating_add(self.status_period_ns);
        if self.next_status_ns <= now {
            self.next_status_ns = now.saturating_add(self.status_period_ns);
        }
        Ok(())
    }
}

/// One line for stderr at exit: ticks, overruns, period and latency p50/p99/max (µs).
#[must_use]
pub fn summary_line(summary: &WindowSummary, faults: (u64, Option<FaultCode>)) -> String {
    let us = |ns: u64| ns as f64 / 1_000.0;
    let last = faults
        .1
        .map_or(String::new(), |code| format!(" (last {code:?})"));
    format!(
        "sg-hfvc-executor: {} ticks, {} overruns, {} faults{last}, period p50/p99/max \
         {:.1}/{:.1}/{:.1} us, latency p50/p99/max {:.1}/{:.1}/{:.1} us",
        summary.ticks,
        summary.overruns,
        faults.0,
        us(summary.period.p50_ns),
        us(summary.period.p99_ns),
        us(summary.period.max_ns),
        us(summary.latency.p50_ns),
        us(summary.latency.p99_ns),
        us(summary.latency.max_ns),
    )
}
