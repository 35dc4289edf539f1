//! The supervisor loop: start the set in order, each after the previous one's "ready" line;
//! reap exits and clean up dead nodes after each; restart what may be restarted; read the
//! monitored topics; end on Ctrl-C, the task's end or the timeout; stop the set in reverse
//! order with the signal escalation. The decisions themselves live in [`super::restart`],
//! [`super::escalation`] and [`super::summary`]; this loop only wires them to processes.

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

/// Runs the set until the end condition, then stops it. Never leaves a child running.
pub fn supervise(
    plan: &Plan,
    ctx: &IpcContext,
    shutdown: &Shutdown,
    scene: Option<&dyn SceneContacts>,
) -> Outcome {
    let start = Instant::now();
    report_cleanup(ctx.cleanup_dead_nodes(), "at start");
    let (tx, rx): (Sender<ReadyEvent>, Receiver<ReadyEvent>) = channel();
    let mut slots: Vec<Slot<'_>> = plan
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
    let mut next = 0usize;
    let mut monitor: Option<Monitor> = None;
    let mut acc = Accumulator::new();

    let (end, detail) = loop {
        let now = Instant::now();
        while let Ok(event) = rx.try_recv() {
            let Some(slot) = slots.get_mut(event.slot) else {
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

        let mut fatal: Option<String> = None;
        for slot in &mut slots {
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
            report_cleanup(ctx.cleanup_dead_nodes(), &format!("after {label} exited"));
            if !slot.ever_ready {
                fatal = Some(with_tail(
                    format!("{label} {what} before it was ready"),
                    &tail,
                ));
                break;
            }
            match slot.tracker.on_exit(start.elapsed(), !status.success()) {
                Decision::RestartAfter(delay) => {
                    slot.restart_at = Some(now + delay);
                    acc.on_restart(label, start.elapsed().as_secs_f64(), &what);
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
                    fatal = Some(with_tail(
                        format!(
                            "{label} {what}: it moves the arm, so it is never restarted and \
                             the run ends (check the robot, then launch again)"
                        ),
                        &tail,
                    ));
                    break;
                }
                Decision::EndRun(EndCause::TooManyFailures { failures }) => {
                    fatal = Some(with_tail(
                        format!(
                            "{label} {what}: {failures} failures within the restart window, giving up"
                        ),
                        &tail,
                    ));
                    break;
                }
            }
        }
        if let Some(detail) = fatal {
            break (EndReason::ProcessExit, detail);
        }

        for slot in &mut slots {
            let Some(child) = &mut slot.child else {
                continue;
            };
            if slot.ready || slot.killing || slot.started.elapsed() < plan.ready_timeout {
                continue;
            }
            let message = format!(
                "{} did not print {:?} within {:.0} s",
                slot.spec.label,
                slot.spec.ready_prefix,
                plan.ready_timeout.as_secs_f64()
            );
            if !slot.ever_ready {
                fatal = Some(with_tail(message, &child.tail()));
                break;
            }
            log(&format!("{message}; killing it"));
            child.signal(Signal::Kill);
            slot.killing = true;
        }
        if let Some(detail) = fatal {
            break (EndReason::ProcessExit, detail);
        }

        for (index, slot) in slots.iter_mut().enumerate() {
            if slot.restart_at.is_some_and(|at| at <= now) {
                slot.restart_at = None;
                if let Err(e) = slot.spawn(index, &tx) {
                    fatal = Some(e);
                    break;
                }
            }
        }
        if let Some(detail) = fatal {
            break (EndReason::ProcessExit, detail);
        }

        if next < slots.len() && slots[..next].iter().all(|s| s.ready) {
            if let Err(e) = slots[next].spawn(next, &tx) {
                break (EndReason::ProcessExit, e);
            }
            next += 1;
        }

        if monitor.is_none() && next == slots.len() && slots.iter().all(|s| s.ready) {
            log(&format!(
                "all {} processes ready after {:.2} s",
                slots.len(),
                start.elapsed().as_secs_f64()
            ));
            match Monitor::open(ctx, plan.with_truth) {
                Ok(m) => monitor = Some(m),
                Err(e) => {
                    break (
                        EndReason::ProcessExit,
                        format!("cannot monitor the run: {e}"),
                    );
                }
            }
        }
        if let Some(m) = &mut monitor {
            for line in m.poll(&mut acc, scene) {
                log(&line);
            }
        }

        if shutdown.requested() {
            break (EndReason::Interrupted, "Ctrl-C or SIGTERM".to_owned());
        }
        if plan.end_on_fault
            && let Some(code) = acc.latched_fault()
        {
            break (
                EndReason::ExecutorFault,
                format!(
                    "the executor latched {code:?} (it made the arm safe; \
                     process.on_executor_fault = \"end_run\")"
                ),
            );
        }
        if plan.until_done
            && let Some(end) = acc.task_end()
        {
            let detail = acc.plan().map_or_else(String::new, |p| {
                format!(
                    "planner reported {:?} with {}/{} stages completed",
                    p.status().ok().unwrap_or(sg_msgs::PlanStatus::Failed),
                    p.stages_completed,
                    p.stage_count
                )
            });
            break (end, detail);
        }
        if let Some(timeout) = plan.timeout
            && start.elapsed() >= timeout
        {
            break (
                EndReason::Timeout,
                format!("--timeout-s {} passed", timeout.as_secs_f64()),
            );
        }
        std::thread::sleep(TICK);
    };

    log(&format!("stopping ({detail})"));
    let mut finished = Vec::new();
    for slot in slots.iter_mut().rev() {
        slot.restart_at = None;
        let Some(child) = slot.child.take() else {
            continue;
        };
        let label = slot.spec.label;
        finished.push(stop(child, label, &plan.escalation, &mut || {
            if let Some(m) = &mut monitor {
                for line in m.poll(&mut acc, scene) {
                    log(&line);
                }
            }
        }));
        report_cleanup(ctx.cleanup_dead_nodes(), &format!("after {label} stopped"));
    }
    drop(monitor);
    let drain_start = Instant::now();
    while !finished.iter().all(Child::output_done) && drain_start.elapsed() < OUTPUT_DRAIN {
        std::thread::sleep(Duration::from_millis(5));
    }
    report_cleanup(ctx.cleanup_dead_nodes(), "at the end");
    Outcome {
        end,
        detail,
        acc,
        duration: start.elapsed(),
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
