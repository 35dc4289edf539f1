//! The supervisor loop: start the set in order, each after the previous one's "ready" line;
//! reap exits and clean up dead nodes after each; restart what may be restarted; read the
//! monitored topics; end on Ctrl-C, the task's end or the timeout; stop the set in reverse
//! order with the signal escalation. [`Supervisor`] has one method per phase; [`Supervisor::run`]
//! calls the running phases once per tick until one of them ends the run, then the stop phase
//! (each method's doc says why it sits where it does). The decisions themselves live
//! in [`super::restart`], [`super::escalation`] and [`super::summary`]; the supervisor only
//! wires them to processes.

use std::path::PathBuf;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::time::{Duration, Instant};

use sg_ipc::{CleanupReport, IpcContext, Shutdown};

use super::child::{Child, ReadyEvent, describe_exit, log_line};
use super::escalation::{Escalation, Signal};
use super::mode_match::SceneContacts;
use super::monitor::Monitor;
use super::restart::{Decision, EndCause, RestartTracker};
use super::spec::ProcessSpec;
use super::summary::{Accumulator, EndReason};

/// The supervisor's own log prefix.
const LABEL: &str = "launch";
/// Sleep between two passes of the loop.
const TICK: Duration = Duration::from_millis(1);
/// How long to wait for the children's last output lines after they exited.
const OUTPUT_DRAIN: Duration = Duration::from_millis(300);

/// What the supervisor runs and how.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The process set in start order.
    pub set: Vec<ProcessSpec>,
    /// Each one's binary.
    pub binaries: Vec<PathBuf>,
    /// How long a process may take to print its ready line.
    pub ready_timeout: Duration,
    /// The stop schedule of each process.
    pub escalation: Escalation,
    /// End when the planner reports the task done or failed.
    pub until_done: bool,
    /// End after this long.
    pub timeout: Option<Duration>,
    /// Read `sg/sim/truth` (simulation).
    pub with_truth: bool,
    /// End the run (as a failure) as soon as the executor reports a latched fault
    /// (`process.on_executor_fault = "end_run"`, the default); else wait for a re-arm.
    pub end_on_fault: bool,
}

/// How a supervised run went.
#[derive(Debug)]
pub struct Outcome {
    /// Why it ended.
    pub end: EndReason,
    /// Details of the end.
    pub detail: String,
    /// What the monitored topics said.
    pub acc: Accumulator,
    /// From start to the last process stopped.
    pub duration: Duration,
}

fn log(message: &str) {
    log_line(LABEL, message);
}

fn report_cleanup(report: CleanupReport, when: &str) {
    if report.removed > 0 || report.failed > 0 {
        log(&format!(
            "dead-node cleanup {when}: removed {} dead node(s), {} could not be removed",
            report.removed, report.failed
        ));
    }
}

struct Slot<'a> {
    spec: &'a ProcessSpec,
    path: &'a PathBuf,
    child: Option<Child>,
    ready: bool,
    ever_ready: bool,
    killing: bool,
    started: Instant,
    generation: u32,
    tracker: RestartTracker,
    restart_at: Option<Instant>,
}

impl Slot<'_> {
    fn spawn(&mut self, index: usize, tx: &Sender<ReadyEvent>) -> Result<(), String> {
        self.generation += 1;
        let event = ReadyEvent {
            slot: index,
            generation: self.generation,
        };
        let child = Child::spawn(
            self.path,
            &self.spec.args,
            self.spec.label,
            &self.spec.ready_prefix,
            tx.clone(),
            event,
        )
        .map_err(|e| {
            format!(
                "{}: cannot start {}: {e}",
                self.spec.label,
                self.path.display()
            )
        })?;
        let what = if self.generation == 1 {
            "started"
        } else {
            "restarted"
        };
        log(&format!("{} {what} (pid {})", self.spec.label, child.pid()));
        self.child = Some(child);
        self.ready = false;
        self.killing = false;
        self.started = Instant::now();
        Ok(())
    }
}

fn with_tail(message: String, tail: &[String]) -> String {
    if tail.is_empty() {
        message
    } else {
        format!("{message}; its last output: {}", tail.join(" | "))
    }
}

/// Why a pass of the loop ended the run: the reason and its detail.
type End = (EndReason, String);

/// Runs the set until the end condition, then stops it. Never leaves a child running.
pub fn supervise(
    plan: &Plan,
    ctx: &IpcContext,
    shutdown: &Shutdown,
    scene: Option<&dyn SceneContacts>,
) -> Outcome {
    Supervisor::new(plan, ctx, shutdown, scene).run()
}

/// One supervised run: the set's slots, the ready-line channel, the monitor and what it read.
///
/// [`Supervisor::run`] is the loop: each pass takes the ready lines, reaps exits, checks the
/// ready deadlines, restarts what is due, starts the next process, reads the topics and checks
/// the end condition, then sleeps a tick; the first phase that ends the run leads to the stop
/// phase.
pub struct Supervisor<'a> {
    plan: &'a Plan,
    ctx: &'a IpcContext,
    shutdown: &'a Shutdown,
    scene: Option<&'a dyn SceneContacts>,
    /// When the run began (the restart window, the timeout and the summary count from here).
    start: Instant,
    tx: Sender<ReadyEvent>,
    rx: Receiver<ReadyEvent>,
    slots: Vec<Slot<'a>>,
    /// The next slot of the start order to start.
    next: usize,
    /// Opened once every process is ready.
    monitor: Option<Monitor>,
    acc: Accumulator,
}

impl<'a> Supervisor<'a> {
    /// A run of `plan` that has not started anything yet; removes the dead nodes a previous
    /// run left behind, and its clock starts now.
    #[must_use]
    pub fn new(
        plan: &'a Plan,
        ctx: &'a IpcContext,
        shutdown: &'a Shutdown,
        scene: Option<&'a dyn SceneContacts>,
    ) -> Self {
        let start = Instant::now();
        report_cleanup(ctx.cleanup_dead_nodes(), "at start");
        let (tx, rx): (Sender<ReadyEvent>, Receiver<ReadyEvent>) = channel();
        let slots = plan
            .set
            .iter()
            .zip(&plan.binaries)
            .map(|(spec, path)| Slot {
                spec,
                path,
                child: None,
                ready: false,
                ever_ready: false,
                killing: false,
                started: start,
                generation: 0,
                tracker: RestartTracker::new(spec.restart),
                restart_at: None,
            })
            .collect();
        Self {
            plan,
            ctx,
            shutdown,
            scene,
            start,
            tx,
            rx,
            slots,
            next: 0,
            monitor: None,
            acc: Accumulator::new(),
        }
    }

    /// Runs the set until the end condition, then stops it. Never leaves a child running.
    #[must_use]
    pub fn run(mut self) -> Outcome {
        let (end, detail) = loop {
            if let Err(end) = self.pass() {
                break end;
            }
            std::thread::sleep(TICK);
        };
        self.stop_all(&detail);
        Outcome {
            end,
            detail,
            acc: self.acc,
            duration: self.start.elapsed(),
        }
    }

    /// One pass of the loop, every phase once, in this order; `now` is read once, so a
    /// restart scheduled by [`Self::reap`] and the check of [`Self::restart_due`] use the
    /// same clock reading.
    fn pass(&mut self) -> Result<(), End> {
        let now = Instant::now();
        self.take_ready_lines();
        self.reap(now)?;
        self.check_ready_deadlines()?;
        self.restart_due(now)?;
        self.start_next()?;
        self.poll_topics()?;
        self.check_end()
    }

    /// Start phase, readiness: marks the slots whose ready line arrived (the current start
    /// of the slot only: a line of a start that was since replaced is ignored).
    ///
    /// First in the pass, so that a process that printed its ready line and then exited is
    /// reaped as a ready one (restart policy) rather than as a failed start, and one that
    /// printed it just in time is not taken for a missed deadline.
    fn take_ready_lines(&mut self) {
        while let Ok(event) = self.rx.try_recv() {
            let Some(slot) = self.slots.get_mut(event.slot) else {
                continue;
            };
            if let Some(child) = &slot.child
                && child.generation() == event.generation
                && !slot.ready
            {
                slot.ready = true;
                slot.ever_ready = true;
                slot.tracker.on_ready();
                log(&format!(
                    "{} ready (pid {}, after {:.2} s)",
                    slot.spec.label,
                    child.pid(),
                    slot.started.elapsed().as_secs_f64()
                ));
            }
        }
    }

    /// Reap phase: collects every child that exited, removes the dead nodes it left, and asks
    /// its restart policy what next: a restart at `now` + backoff, leaving it stopped, or the
    /// end of the run (a motion process, a spent restart budget, or an exit before the first
    /// ready line).
    ///
    /// Before the deadlines, so a process that exited is reported with its exit status and
    /// last output instead of as silent, and before the restarts, so a slot is only started
    /// again once its previous process is gone.
    fn reap(&mut self, now: Instant) -> Result<(), End> {
        for slot in &mut self.slots {
            let Some(child) = &mut slot.child else {
                continue;
            };
            let Some(status) = child.try_wait() else {
                continue;
            };
            let tail = child.final_tail(OUTPUT_DRAIN);
            slot.child = None;
            slot.ready = false;
            let label = slot.spec.label;
            let what = describe_exit(status);
            report_cleanup(
                self.ctx.cleanup_dead_nodes(),
                &format!("after {label} exited"),
            );
            if !slot.ever_ready {
                return Err(process_exit(with_tail(
                    format!("{label} {what} before it was ready"),
                    &tail,
                )));
            }
            match slot
                .tracker
                .on_exit(self.start.elapsed(), !status.success())
            {
                Decision::RestartAfter(delay) => {
                    slot.restart_at = Some(now + delay);
                    self.acc
                        .on_restart(label, self.start.elapsed().as_secs_f64(), &what);
                    log(&format!(
                        "{label} {what}; restarting it in {:.1} s (restart {})",
                        delay.as_secs_f64(),
                        slot.tracker.restarts()
                    ));
                }
                Decision::LeaveStopped => {
                    log(&format!("{label} {what}; not restarted"));
                }
                Decision::EndRun(EndCause::NotRestartable) => {
                    return Err(process_exit(with_tail(
                        format!(
                            "{label} {what}: it moves the arm, so it is never restarted and \
                             the run ends (check the robot, then launch again)"
                        ),
                        &tail,
                    )));
                }
                Decision::EndRun(EndCause::TooManyFailures { failures }) => {
                    return Err(process_exit(with_tail(
                        format!(
                            "{label} {what}: {failures} failures within the restart window, giving up"
                        ),
                        &tail,
                    )));
                }
            }
        }
        Ok(())
    }

    /// Start phase, deadline: a process still without its ready line `ready_timeout` after
    /// its start ends the run, named, if it was never ready (a failed start); a restarted one
    /// is killed instead, and the next reap applies its restart policy.
    ///
    /// After the reap, so only processes still running are judged silent.
    fn check_ready_deadlines(&mut self) -> Result<(), End> {
        for slot in &mut self.slots {
            let Some(child) = &mut slot.child else {
                continue;
            };
            if slot.ready || slot.killing || slot.started.elapsed() < self.plan.ready_timeout {
                continue;
            }
            let message = format!(
                "{} did not print {:?} within {:.0} s",
                slot.spec.label,
                slot.spec.ready_prefix,
                self.plan.ready_timeout.as_secs_f64()
            );
            if !slot.ever_ready {
                return Err(process_exit(with_tail(message, &child.tail())));
            }
            log(&format!("{message}; killing it"));
            child.signal(Signal::Kill);
            slot.killing = true;
        }
        Ok(())
    }

    /// Restart phase: starts again every slot whose backoff (set by [`Self::reap`]) is over at
    /// `now`; a restart that cannot be spawned ends the run.
    ///
    /// After the reap that schedules the restarts, before the next start of the order.
    fn restart_due(&mut self, now: Instant) -> Result<(), End> {
        for (index, slot) in self.slots.iter_mut().enumerate() {
            if slot.restart_at.is_some_and(|at| at <= now) {
                slot.restart_at = None;
                slot.spawn(index, &self.tx).map_err(process_exit)?;
            }
        }
        Ok(())
    }

    /// Start phase: starts the next process of the order once every one before it is ready
    /// (so also not while one of them waits for its restart); a spawn error ends the run.
    ///
    /// After the ready lines and the reap of this pass, so it sees the set as it is now.
    fn start_next(&mut self) -> Result<(), End> {
        let next = self.next;
        if next < self.slots.len() && self.slots[..next].iter().all(|s| s.ready) {
            self.slots[next]
                .spawn(next, &self.tx)
                .map_err(process_exit)?;
            self.next += 1;
        }
        Ok(())
    }

    /// Topic phase: once the whole set is ready, logs so and opens the monitor (once; a
    /// monitor that cannot be opened ends the run), then reads the monitored topics into the
    /// accumulator, logging the lines the monitor returns.
    ///
    /// After the starts, so it opens in the pass that saw the last ready line, and before the
    /// end check, which looks at what it has just read.
    fn poll_topics(&mut self) -> Result<(), End> {
        if self.monitor.is_none()
            && self.next == self.slots.len()
            && self.slots.iter().all(|s| s.ready)
        {
            log(&format!(
                "all {} processes ready after {:.2} s",
                self.slots.len(),
                self.start.elapsed().as_secs_f64()
            ));
            match Monitor::open(self.ctx, self.plan.with_truth) {
                Ok(m) => self.monitor = Some(m),
                Err(e) => return Err(process_exit(format!("cannot monitor the run: {e}"))),
            }
        }
        poll_monitor(&mut self.monitor, &mut self.acc, self.scene);
        Ok(())
    }

    /// End phase: Ctrl-C or SIGTERM, a latched executor fault (`end_on_fault`), the task's
    /// end (`until_done`), or the timeout, checked in that order.
    ///
    /// Last in the pass: a process exit found by the reap is the reason rather than a
    /// Ctrl-C that came with it, and the task's end is judged on this pass's topics.
    fn check_end(&self) -> Result<(), End> {
        if self.shutdown.requested() {
            return Err((EndReason::Interrupted, "Ctrl-C or SIGTERM".to_owned()));
        }
        if self.plan.end_on_fault
            && let Some(code) = self.acc.latched_fault()
        {
            return Err((
                EndReason::ExecutorFault,
                format!(
                    "the executor latched {code:?} (it made the arm safe; \
                     process.on_executor_fault = \"end_run\")"
                ),
            ));
        }
        if self.plan.until_done
            && let Some(end) = self.acc.task_end()
        {
            let detail = self.acc.plan().map_or_else(String::new, |p| {
                format!(
                    "planner reported {:?} with {}/{} stages completed",
                    p.status().ok().unwrap_or(sg_msgs::PlanStatus::Failed),
                    p.stages_completed,
                    p.stage_count
                )
            });
            return Err((end, detail));
        }
        if let Some(timeout) = self.plan.timeout
            && self.start.elapsed() >= timeout
        {
            return Err((
                EndReason::Timeout,
                format!("--timeout-s {} passed", timeout.as_secs_f64()),
            ));
        }
        Ok(())
    }

    /// Stop phase: cancels pending restarts and stops every running process in reverse start
    /// order (planner first, driver last), each with the escalation schedule, the topics
    /// still read while it waits; removes the dead nodes after each, closes the monitor, waits
    /// (briefly) for the children's last output lines and removes the dead nodes once more.
    ///
    /// After the loop, whatever ended it; one process at a time, so the executor holds and
    /// sends its Stop while the driver still runs.
    fn stop_all(&mut self, detail: &str) {
        log(&format!("stopping ({detail})"));
        let escalation = self.plan.escalation;
        let mut finished = Vec::new();
        for slot in self.slots.iter_mut().rev() {
            slot.restart_at = None;
            let Some(child) = slot.child.take() else {
                continue;
            };
            let label = slot.spec.label;
            finished.push(stop(child, label, &escalation, &mut || {
                poll_monitor(&mut self.monitor, &mut self.acc, self.scene);
            }));
            report_cleanup(
                self.ctx.cleanup_dead_nodes(),
                &format!("after {label} stopped"),
            );
        }
        self.monitor = None;
        let drain_start = Instant::now();
        while !finished.iter().all(Child::output_done) && drain_start.elapsed() < OUTPUT_DRAIN {
            std::thread::sleep(Duration::from_millis(5));
        }
        report_cleanup(self.ctx.cleanup_dead_nodes(), "at the end");
    }
}

/// A process exit (or failed start) ending the run.
fn process_exit(detail: String) -> End {
    (EndReason::ProcessExit, detail)
}

/// Reads the monitored topics into `acc` (when the monitor is open), logging what it says.
fn poll_monitor(
    monitor: &mut Option<Monitor>,
    acc: &mut Accumulator,
    scene: Option<&dyn SceneContacts>,
) {
    if let Some(m) = monitor {
        for line in m.poll(acc, scene) {
            log(&line);
        }
    }
}

/// Stops one child with the escalation schedule, calling `idle` while it waits; returns the
/// reaped child (for its output threads).
fn stop(mut child: Child, label: &str, escalation: &Escalation, idle: &mut dyn FnMut()) -> Child {
    let begin = Instant::now();
    let mut sent = 0usize;
    let mut last: Option<Signal> = None;
    loop {
        if let Some(status) = child.try_wait() {
            let by = last.map_or(String::new(), |s| format!(" after SIG{}", s.name()));
            log(&format!(
                "{label} {}{by} ({:.2} s)",
                describe_exit(status),
                begin.elapsed().as_secs_f64()
            ));
            return child;
        }
        if let Some(signal) = escalation.due(begin.elapsed(), sent) {
            if sent > 0 {
                log(&format!(
                    "{label} still running after {:.1} s: SIG{}",
                    begin.elapsed().as_secs_f64(),
                    signal.name()
                ));
            }
            child.signal(signal);
            last = Some(signal);
            sent += 1;
        }
        idle();
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[cfg(test)]
mod tests;
