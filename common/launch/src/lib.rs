//! The runtime side of the `sg` command: `sg launch SETUP.toml`, the process set of a robot
//! setup, supervised (ARCHITECTURE.md, "The planning half and the launcher"; the design's
//! RUNTIME.md §C.5 and §E), and the operator's commands ([`operator`]: `sg action publish`,
//! `sg executor arm|disarm`).
//!
//! The set, in start order: the driver (`sg-sim --setup SETUP [--lockstep]` when
//! `process.driver = "sim"`, `sg-arm-driver` for `"ur5e"`), `sg-pose-estimator`,
//! `sg-hfvc-executor --arm` (with `--clock driver --wait-for-action` in lockstep) and
//! `sg-mode-planner [--plan-delay-ms N]`, each with `--setup SETUP` and the run's
//! `--iceoryx2-prefix` (flag, else `SG_IOX2_PREFIX`, else the setup's
//! `process.iceoryx2_prefix`). The binaries are the ones next to the running `sg`.
//!
//! - **Order and readiness**: each process starts once the previous one printed
//!   `<binary>: ready` on stderr, within `--ready-timeout-s`.
//! - **Logs**: every line a child prints is re-printed as `[sim] …`, `[executor] …` on the
//!   launcher's stderr; the launcher's own lines are `[launch] …`. Stdout is left for the
//!   summary.
//! - **Reaping and cleanup**: exits are reaped with `try_wait`; the dead nodes' iceoryx2
//!   resources are removed at start and after every exit.
//! - **Restarts** ([`restart`]): the planner and the estimator are restarted after a failure
//!   (backoff 0.2 s doubling to 5 s, at most 5 failures a minute). The driver and the executor
//!   never are: their exit ends the run, and motion is re-armed by hand.
//! - **Stopping** ([`escalation`]): on Ctrl-C / SIGTERM (or the end of the task), SIGINT to the
//!   planner, the executor (it holds, then sends Stop), the estimator and the driver, one after
//!   the other, each escalated to SIGTERM after `--stop-grace-s` and to SIGKILL after as long
//!   again. Children run in their own process groups, so a terminal's Ctrl-C reaches only the
//!   launcher.
//! - **`--until-done`** ([`summary`]): the run ends when `sg/plan/status` says Done or Failed;
//!   then the summary is printed (and with `--summary-json` written as JSON).
//!
//! The pure parts ([`spec`], [`restart`], [`escalation`], [`summary`], [`mode_match`]) are
//! unit-tested without processes; [`supervisor`] is the loop wiring them to processes, its
//! phases unit-tested one by one with stand-in binaries (shell scripts, `testing`).

pub mod action_file;
pub mod child;
pub mod escalation;
pub mod mode_match;
pub mod monitor;
pub mod operator;
pub mod publish;
pub mod restart;
pub mod spec;
pub mod summary;
pub mod supervisor;
pub mod task_link;
#[cfg(test)]
mod testing;

use std::io::Write as _;
use std::path::PathBuf;
use std::time::Duration;

use sg_config::Driver;
use thiserror::Error;

use self::escalation::Escalation;
use self::summary::EndReason;

/// The flags of `sg launch`.
#[derive(Debug, Clone, clap::Args)]
pub struct LaunchArgs {
    /// Robot setup file (`config/<setup>.toml`).
    #[arg(value_name = "SETUP.toml")]
    pub setup: PathBuf,
    /// End when the planner reports the task done or failed, and print a summary (exit status
    /// 0 only for a successful task).
    #[arg(long)]
    pub until_done: bool,
    /// Also write the summary as JSON to this file.
    #[arg(long, value_name = "PATH")]
    pub summary_json: Option<PathBuf>,
    /// Debug: the planner waits this long per plan (a slow planner must not disturb the servo).
    #[arg(long, value_name = "N")]
    pub plan_delay_ms: Option<u64>,
    /// Lockstep simulation: the simulator advances only when the executor has answered, on a
    /// simulated clock (deterministic; what the tests use). Default: the world file's `mode`.
    #[arg(long, conflicts_with = "realtime")]
    pub lockstep: bool,
    /// Real-time simulation (a 2 ms absolute-time loop, like a robot), whatever the world
    /// file's `mode` says.
    #[arg(long)]
    pub realtime: bool,
    /// iceoryx2 `global.prefix` of the run (default: $SG_IOX2_PREFIX, else the setup's
    /// `process.iceoryx2_prefix`, else iceoryx2's default).
    #[arg(long, value_name = "P")]
    pub iceoryx2_prefix: Option<String>,
    /// End the run after this many seconds (with --until-done it then counts as a failure).
    #[arg(long, value_name = "S")]
    pub timeout_s: Option<f64>,
    /// How long each process may take to print its ready line (s).
    #[arg(long, value_name = "S", default_value_t = 60.0)]
    pub ready_timeout_s: f64,
    /// Grace after SIGINT before SIGTERM, and after SIGTERM before SIGKILL (s).
    #[arg(long, value_name = "S", default_value_t = 5.0)]
    pub stop_grace_s: f64,
    /// Where the service binaries are (default: the directory of the running `sg`).
    #[arg(long, value_name = "DIR")]
    pub bin_dir: Option<PathBuf>,
    /// Simulation: the simulator writes its truth trace (one JSON line per tick) to this file.
    #[arg(long, value_name = "PATH")]
    pub sim_trace: Option<PathBuf>,
}

fn seconds(flag: &str, value: f64) -> Result<Duration, String> {
    if value.is_finite() && value > 0.0 && value < 1e9 {
        Ok(Duration::from_secs_f64(value))
    } else {
        Err(format!(
            "--{flag} must be a positive number of seconds, got {value}"
        ))
    }
}

/// Why `sg launch` failed: a bad setup, flag or missing binary (nothing started), a process
/// that exited and was not restarted, or, with `--until-done`, a task that did not succeed;
/// the message says which.
#[derive(Debug, Error)]
#[error("{0}")]
pub struct LaunchError(String);

impl From<String> for LaunchError {
    fn from(message: String) -> Self {
        Self(message)
    }
}

/// Runs `sg launch`: returns the text for stdout (the summary with `--until-done`, else one
/// line), or the reason the run failed (the summary, if any, is printed first).
///
/// # Errors
///
/// A bad setup, flag or missing binary (nothing started), a process that exited and was not
/// restarted, or, with `--until-done`, a task that did not succeed.
pub fn run(args: &LaunchArgs) -> Result<String, LaunchError> {
    let setup = sg_config::load_robot_setup(&args.setup).map_err(|e| e.to_string())?;
    let timeout = args
        .timeout_s
        .map(|s| seconds("timeout-s", s))
        .transpose()?;
    let ready_timeout = seconds("ready-timeout-s", args.ready_timeout_s)?;
    let grace = seconds("stop-grace-s", args.stop_grace_s)?;
    let simulated = setup.process.driver == Driver::Sim;
    if (args.lockstep || args.realtime || args.sim_trace.is_some()) && !simulated {
        return Err(LaunchError(
            "--lockstep, --realtime and --sim-trace need the simulator (process.driver = \"sim\")"
                .to_owned(),
        ));
    }
    let world = setup.load_world().map_err(|e| e.to_string())?;
    // The world file's pacing unless a flag overrides it; the executor must know it (its clock).
    let lockstep = args.lockstep
        || (!args.realtime
            && world
                .as_ref()
                .is_some_and(|w| w.mode == sg_config::SimMode::Lockstep));
    // The planner's task and the simulator's world must describe the same bodies.
    if let (Some(world), Some(world_path)) = (&world, &setup.process.world_file)
        && let Ok(task) = sg_task::load_task(&setup.process.task_file)
    {
        sg_task::check_world_matches_task(&task, &setup.process.task_file, world, world_path)
            .map_err(|e| e.to_string())?;
    }
    let ctx = sg_ipc::IpcContext::resolve(
        args.iceoryx2_prefix.as_deref(),
        setup.process.iceoryx2_prefix.as_deref(),
    )
    .map_err(|e| e.to_string())?;
    let set = spec::process_set(
        &setup,
        &args.setup,
        &spec::SetOptions {
            lockstep,
            plan_delay_ms: args.plan_delay_ms,
            prefix: ctx.prefix().map(str::to_owned),
            supervisor_pid: Some(std::process::id()),
            sim_trace: args.sim_trace.clone(),
        },
    );
    let bin_dir = match &args.bin_dir {
        Some(dir) => dir.clone(),
        None => std::env::current_exe()
            .ok()
            .and_then(|exe| exe.parent().map(PathBuf::from))
            .ok_or_else(|| "cannot find the directory of the running sg".to_owned())?,
    };
    let binaries = spec::resolve_binaries(&set, &bin_dir).map_err(|e| e.to_string())?;
    let task = task_link::load(&setup.process.task_file);
    let shutdown = sg_ipc::Shutdown::install().map_err(|e| e.to_string())?;
    let order: Vec<&str> = set.iter().map(|s| s.label).collect();
    child::log_line(
        "launch",
        &format!(
            "{}: {} -> prefix {}{}",
            args.setup.display(),
            order.join(" -> "),
            ctx.prefix().unwrap_or("(iceoryx2 default)"),
            if args.lockstep { ", lockstep" } else { "" }
        ),
    );
    if (args.until_done || args.summary_json.is_some()) && !task.note.is_empty() {
        child::log_line("launch", &task.note);
    }
    let plan = supervisor::Plan {
        set,
        binaries,
        ready_timeout,
        escalation: Escalation::uniform(grace),
        until_done: args.until_done,
        timeout,
        with_truth: simulated,
        end_on_fault: setup.process.on_executor_fault == sg_config::OnExecutorFault::EndRun,
    };
    let outcome = supervisor::supervise(&plan, &ctx, &shutdown, task.scene.as_deref());
    let summary = outcome.acc.summary(
        outcome.end,
        &outcome.detail,
        outcome.duration.as_secs_f64(),
        task.final_pose_goal,
    );
    if let Some(path) = &args.summary_json {
        let json = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
        std::fs::write(path, json + "\n")
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    let ok = match outcome.end {
        EndReason::Interrupted => true,
        EndReason::Timeout => !args.until_done,
        EndReason::Done => summary.success || !args.until_done,
        EndReason::Failed | EndReason::ProcessExit | EndReason::ExecutorFault => false,
    };
    let text = if args.until_done {
        summary.to_text()
    } else {
        format!(
            "sg launch: stopped after {:.1} s ({}), {} restart(s)",
            summary.duration_s,
            outcome.detail,
            summary.restarts.len()
        )
    };
    if ok {
        Ok(text)
    } else {
        if args.until_done {
            let _ = writeln!(std::io::stdout().lock(), "{text}");
        }
        Err(LaunchError(match outcome.end {
            EndReason::Done if !summary.faults.is_empty() => format!(
                "the task finished, but the executor faulted ({})",
                summary
                    .faults
                    .iter()
                    .map(|f| format!("{} ×{}", f.code, f.count))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            EndReason::Done => "the task finished on the estimate, but the object did not end \
                                within the task's tolerance of its expected pose"
                .to_owned(),
            EndReason::ExecutorFault => {
                format!("the run ended on an executor fault: {}", outcome.detail)
            }
            EndReason::Failed => format!("the task failed: {}", outcome.detail),
            EndReason::Timeout => format!("the task did not finish: {}", outcome.detail),
            EndReason::Interrupted | EndReason::ProcessExit => outcome.detail,
        }))
    }
}
