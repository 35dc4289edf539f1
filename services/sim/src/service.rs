//! [`SimService`]: the simulator behind the arm driver's topics (ARCHITECTURE.md §3).
//!
//! Per tick `k` (0 = the initial state) it publishes, in this order, `FtSample`, `ArmState` and
//! `SimTruth`, each with `seq = k + 1` (`SimTruth::tick = k`), and reads `ArmCommand`s:
//! `Servo` and `Hold` move the flange toward the target projected into the task plane, `Stop`
//! freezes it, a command that fails `validate()` is rejected (counted, logged once) and the
//! flange holds.
//!
//! Pacing:
//! - **real time**: [`SimService::run`] ticks on an absolute 2 ms grid; each tick uses the
//!   newest command; when the newest valid command is older than
//!   `timeouts.driver_command_timeout_s` (judged by its `stamp_ns`; the start counts as one),
//!   the flange holds and `ArmState` says `Idle`. Stamps are `CLOCK_MONOTONIC` at publish.
//! - **lockstep**: after publishing state `k` the service advances only on a command with
//!   `answers_state_seq == k + 1` (older answers are dropped). Stamps are a simulated clock
//!   `t0 + k·h`, so runs do not depend on machine load. While waiting it refreshes its
//!   publishers' connections, so a late subscriber gets the newest state from the history.
//!
//! [`SimService::step`] does one non-blocking step of either pacing (testable in-process);
//! [`SimService::run`] loops until shutdown or a tick limit.

use std::path::PathBuf;
use std::time::Duration;

use iceoryx2::node::Node;
use iceoryx2::service::ipc;
use sg_config::{RobotSetup, SimMode, SimWorld, seconds_to_ns};
use sg_geometry::TaskPlane;
use sg_ipc::{IpcContext, IpcError, LoopStats, Shutdown, WindowSummary, monotonic_now_ns};
use sg_msgs::ports::{self, PortError, TopicPublisher, TopicSubscriber};
use sg_msgs::{ArmCommand, ArmState, DriverStatus, FtSample, SimTruth, SolverStatus};

use crate::command::{self, CommandError, FlangeCommand};
use crate::trace::TraceWriter;
use crate::{SimError, Simulator, truth};

/// Name of the service's iceoryx2 node.
pub const NODE_NAME: &str = "sg-sim";

/// How long a lockstep wait sleeps between polls: short against a 2 ms tick, long enough not to
/// spin a core.
pub const LOCKSTEP_POLL: Duration = Duration::from_micros(75);

/// The real-time loop sleeps to within this of its deadline, then yields (ns).
const REALTIME_SPIN_NS: u64 = 100_000;

/// How the simulator is paced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pacing {
    /// One tick per time step of wall-clock time.
    Realtime,
    /// One tick per command answering the latest state.
    Lockstep,
}

impl From<SimMode> for Pacing {
    fn from(mode: SimMode) -> Self {
        match mode {
            SimMode::Realtime => Pacing::Realtime,
            SimMode::Lockstep => Pacing::Lockstep,
        }
    }
}

/// Everything the service needs.
#[derive(Debug, Clone)]
pub struct SimConfig {
    /// The simulated world.
    pub world: SimWorld,
    /// The task plane (`base_from_plane`): where the planar world sits in the robot base.
    pub plane: TaskPlane,
    /// Real time or lockstep.
    pub pacing: Pacing,
    /// Real time: a command older than this holds the flange (s).
    pub command_timeout_s: f64,
    /// Where to write the JSON-lines trace, if anywhere.
    pub trace_path: Option<PathBuf>,
}

impl SimConfig {
    /// The config of a setup and its world: plane and command timeout from the setup, pacing
    /// from the world (`mode`), no trace.
    ///
    /// # Errors
    ///
    /// [`ServiceError::Plane`] when the setup's plane axes are not orthonormal.
    pub fn from_setup(setup: &RobotSetup, world: SimWorld) -> Result<Self, ServiceError> {
        let p = &setup.task_plane;
        let plane = TaskPlane::from_axes(p.origin_in_base_m, p.x_axis_in_base, p.y_axis_in_base)
            .map_err(|e| ServiceError::Plane(e.to_string()))?;
        Ok(Self {
            pacing: world.mode.into(),
            world,
            plane,
            command_timeout_s: setup.timeouts.driver_command_timeout_s,
            trace_path: None,
        })
    }
}

/// Why the service could not start or go on.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ServiceError {
    /// The world cannot be simulated.
    #[error(transparent)]
    World(#[from] SimError),
    /// The task plane is not a rigid transform.
    #[error("invalid task plane: {0}")]
    Plane(String),
    /// The node could not be created.
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// A topic or a port could not be opened (another driver already publishes?), or a sample
    /// could not be sent or received.
    #[error(transparent)]
    Port(#[from] PortError),
    /// The trace file could not be written.
    #[error("trace file: {0}")]
    Trace(#[from] std::io::Error),
}

/// What one [`SimService::step`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepOutcome {
    /// The world advanced to this tick and its state was published.
    Advanced {
        /// The new tick.
        tick: u64,
    },
    /// Lockstep: no command answers the latest state yet; nothing changed.
    Waiting,
}

/// Counters since start.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ServiceCounters {
    /// Commands that failed `validate()` (the flange held).
    pub rejected_commands: u64,
    /// Lockstep: commands that answered a state other than the latest (dropped).
    pub stale_answers: u64,
    /// Ticks whose QP failed or whose solution failed the physics check (the world did not
    /// advance).
    pub failed_solves: u64,
    /// Of those, ticks whose solution failed the physics check (`sg_sim::step_check`).
    pub implausible_steps: u64,
    /// Real time: ticks that found no fresh command (the flange held).
    pub idle_ticks: u64,
}

/// What a run did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSummary {
    /// The last tick published.
    pub last_tick: u64,
    /// Counters.
    pub counters: ServiceCounters,
    /// Real time: loop period and overruns over the run.
    pub loop_stats: Option<WindowSummary>,
    /// Object pose `world_from_object` `[x_m, y_m, theta_rad]` at tick 0.
    pub object_start: [f64; 3],
    /// Object pose at the last tick.
    pub object_end: [f64; 3],
}

/// The simulator process: a [`Simulator`] behind the driver's iceoryx2 ports.
#[derive(Debug)]
pub struct SimService {
    ft_publisher: TopicPublisher<FtSample, ipc::Service>,
    state_publisher: TopicPublisher<ArmState, ipc::Service>,
    truth_publisher: TopicPublisher<SimTruth, ipc::Service>,
    command_subscriber: TopicSubscriber<ArmCommand, ipc::Service>,
    sim: Simulator,
    plane: TaskPlane,
    pacing: Pacing,
    time_step_ns: u64,
    start_ns: u64,
    command_timeout_ns: u64,
    /// Real time: `stamp_ns` of the newest valid command (the start until one arrives).
    last_command_stamp_ns: u64,
    status: DriverStatus,
    counters: ServiceCounters,
    reject_logged: bool,
    trace: Option<TraceWriter>,
    stats: LoopStats,
    object_start: [f64; 3],
    // Dropped last: the ports above belong to it.
    _node: Node<ipc::Service>,
}

impl SimService {
    /// Builds the world, opens the topics on a node of `context`, and publishes tick 0.
    ///
    /// # Errors
    ///
    /// [`ServiceError`] for an invalid world or plane, a node, topic or port that cannot be
    /// created (a second driver publishing `sg/arm/state` is refused), an unwritable trace.
    pub fn create(context: &IpcContext, config: SimConfig) -> Result<Self, ServiceError> {
        let sim = Simulator::new(&config.world)?;
        let trace = match &config.trace_path {
            Some(path) => Some(TraceWriter::create(path)?),
            None => None,
        };
        let node = context.create_node(NODE_NAME)?;
        let ft_publisher = ports::open_publisher(&node)?;
        let state_publisher = ports::open_publisher(&node)?;
        let truth_publisher = ports::open_publisher(&node)?;
        let command_subscriber = ports::open_subscriber(&node)?;
        let start_ns = monotonic_now_ns();
        let object_start = crate::truth::plane_pose(&sim.report().world_from_object);
        let mut service = Self {
            ft_publisher,
            state_publisher,
            truth_publisher,
            command_subscriber,
            time_step_ns: seconds_to_ns(sim.time_step_s()),
            sim,
            plane: config.plane,
            pacing: config.pacing,
            start_ns,
            command_timeout_ns: seconds_to_ns(config.command_timeout_s),
            last_command_stamp_ns: start_ns,
            status: DriverStatus::Running,
            counters: ServiceCounters::default(),
            reject_logged: false,
            trace,
            stats: LoopStats::new(),
            object_start,
            _node: node,
        };
        service.publish()?;
        Ok(service)
    }

    /// The simulator (its latest report is the state last published).
    pub fn simulator(&self) -> &Simulator {
        &self.sim
    }

    /// The pacing in use.
    pub fn pacing(&self) -> Pacing {
        self.pacing
    }

    /// Counters since start.
    pub fn counters(&self) -> ServiceCounters {
        self.counters
    }

    /// `seq` of the state last published (`tick + 1`).
    pub fn published_seq(&self) -> u64 {
        self.sim.tick() + 1
    }

    /// One step: lockstep advances only if the answer to the latest state has arrived
    /// (otherwise [`StepOutcome::Waiting`], nothing changes); real time always advances, with
    /// the newest command or holding. Never blocks.
    ///
    /// # Errors
    ///
    /// [`ServiceError::Port`] when receiving or publishing fails, [`ServiceError::Trace`].
    pub fn step(&mut self) -> Result<StepOutcome, ServiceError> {
        match self.pacing {
            Pacing::Lockstep => {
                let Some(answer) = self.receive_answer()? else {
                    self.refresh_connections()?;
                    return Ok(StepOutcome::Waiting);
                };
                // A refused answer still releases the tick (the flange holds): a misbehaving
                // executor must not freeze the simulated world.
                let _ = self.command(&answer);
            }
            Pacing::Realtime => {
                if let Some(newest) = self.receive_newest()?
                    && self.command(&newest).is_ok()
                {
                    self.last_command_stamp_ns = newest.stamp_ns;
                }
                let age_ns = monotonic_now_ns().saturating_sub(self.last_command_stamp_ns);
                if age_ns > self.command_timeout_ns {
                    self.sim.hold_flange();
                    self.status = DriverStatus::Idle;
                    self.counters.idle_ticks += 1;
                } else {
                    self.status = DriverStatus::Running;
                }
            }
        }
        let report = self.sim.step();
        if report.solver_status == SolverStatus::Failed {
            self.counters.failed_solves += 1;
            let n = self.counters.failed_solves;
            if report.rejection.is_some() {
                self.counters.implausible_steps += 1;
            }
            // Every failure is counted; the first ten and then every 1000th are logged.
            if n <= 10 || n.is_multiple_of(1000) {
                match &report.rejection {
                    Some(why) => tracing::warn!(
                        "tick {}: the step's solution failed the physics check ({why}); not \
                         applied, the world holds ({n} failed so far)",
                        report.tick
                    ),
                    None => tracing::warn!(
                        "tick {}: the QP failed; the world holds ({n} failed so far)",
                        report.tick
                    ),
                }
            }
        }
        self.publish()?;
        Ok(StepOutcome::Advanced {
            tick: self.sim.tick(),
        })
    }

    /// Runs until `shutdown` is requested or `max_ticks` ticks have been published, then
    /// flushes the trace. Real time ticks on an absolute-time grid; lockstep polls every
    /// [`LOCKSTEP_POLL`] while it waits.
    ///
    /// # Errors
    ///
    /// The first [`ServiceError`] of a step (the trace is flushed anyway).
    pub fn run(
        &mut self,
        shutdown: &Shutdown,
        max_ticks: Option<u64>,
    ) -> Result<RunSummary, ServiceError> {
        let result = match self.pacing {
            Pacing::Lockstep => self.run_lockstep(shutdown, max_ticks),
            Pacing::Realtime => self.run_realtime(shutdown, max_ticks),
        };
        let flushed = self.flush_trace();
        result?;
        flushed?;
        Ok(RunSummary {
            last_tick: self.sim.tick(),
            counters: self.counters,
            loop_stats: (self.pacing == Pacing::Realtime).then(|| self.stats.run_summary()),
            object_start: self.object_start,
            object_end: crate::truth::plane_pose(&self.sim.report().world_from_object),
        })
    }

    /// Flushes the trace file (if any).
    ///
    /// # Errors
    ///
    /// The I/O error of flushing.
    pub fn flush_trace(&mut self) -> Result<(), ServiceError> {
        if let Some(trace) = &mut self.trace {
            trace.flush()?;
        }
        Ok(())
    }

    fn done(&self, shutdown: &Shutdown, max_ticks: Option<u64>) -> bool {
        shutdown.requested() || max_ticks.is_some_and(|n| self.sim.tick() >= n)
    }

    fn run_lockstep(
        &mut self,
        shutdown: &Shutdown,
        max_ticks: Option<u64>,
    ) -> Result<(), ServiceError> {
        while !self.done(shutdown, max_ticks) {
            if self.step()? == StepOutcome::Waiting {
                std::thread::sleep(LOCKSTEP_POLL);
            }
        }
        Ok(())
    }

    fn run_realtime(
        &mut self,
        shutdown: &Shutdown,
        max_ticks: Option<u64>,
    ) -> Result<(), ServiceError> {
        let period = self.time_step_ns.max(1);
        let mut deadline = monotonic_now_ns().saturating_add(period);
        while !self.done(shutdown, max_ticks) {
            sg_ipc::clock::sleep_until_ns(deadline, REALTIME_SPIN_NS);
            self.stats.tick_started(monotonic_now_ns());
            self.step()?;
            deadline = deadline.saturating_add(period);
            let now = monotonic_now_ns();
            if now > deadline {
                // Overran a whole period: count it and restart the grid rather than bursting.
                self.stats.record_overrun();
                deadline = now.saturating_add(period);
            }
        }
        Ok(())
    }

    /// Applies one command to the simulator; a refused one holds the flange.
    fn command(&mut self, command: &ArmCommand) -> Result<FlangeCommand, CommandError> {
        let result = command::apply(&mut self.sim, command, &self.plane);
        if let Err(e) = &result {
            self.counters.rejected_commands += 1;
            if !self.reject_logged {
                self.reject_logged = true;
                sg_ipc::say!(
                    "sg-sim: rejected ArmCommand seq {}: {e}; the flange holds (logged once)",
                    command.seq
                );
            }
        }
        result
    }

    /// Everything waiting on the command topic; the newest.
    fn receive_newest(&mut self) -> Result<Option<ArmCommand>, ServiceError> {
        Ok(ports::newest(&self.command_subscriber)?)
    }

    /// Lockstep: the newest received command answering the latest state, if any; the others
    /// are counted and dropped.
    fn receive_answer(&mut self) -> Result<Option<ArmCommand>, ServiceError> {
        let expected = self.published_seq();
        let mut answer = None;
        while let Some(command) = ports::receive(&self.command_subscriber)? {
            if command.answers_state_seq == expected {
                answer = Some(command);
            } else {
                self.counters.stale_answers += 1;
            }
        }
        Ok(answer)
    }

    /// Lets late subscribers connect (and get the newest sample from the history).
    fn refresh_connections(&self) -> Result<(), ServiceError> {
        ports::update_connections(&self.ft_publisher)?;
        ports::update_connections(&self.state_publisher)?;
        Ok(ports::update_connections(&self.truth_publisher)?)
    }

    /// The stamp of the current tick: the simulated clock in lockstep, now in real time.
    fn stamp_ns(&self) -> u64 {
        match self.pacing {
            Pacing::Lockstep => self
                .start_ns
                .saturating_add(self.sim.tick().saturating_mul(self.time_step_ns)),
            Pacing::Realtime => monotonic_now_ns(),
        }
    }

    /// Publishes the current tick: FT, then state, then truth; then the trace line.
    fn publish(&mut self) -> Result<(), ServiceError> {
        let report = self.sim.report();
        let seq = report.tick + 1;
        let stamp = self.stamp_ns();
        ports::send(&self.ft_publisher, truth::ft_sample(report, seq, stamp))?;
        let stamp = self.stamp_ns();
        ports::send(
            &self.state_publisher,
            truth::arm_state(report, &self.plane, seq, stamp, self.status),
        )?;
        ports::send(&self.truth_publisher, truth::sim_truth(report, seq, stamp))?;
        if let Some(trace) = &mut self.trace {
            trace.write(report)?;
        }
        Ok(())
    }
}
