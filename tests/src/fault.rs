//! Fault injection: run a task through `sg launch` with the simulator's
//! truth trace on, SIGKILL or SIGSTOP one process at a seeded random time, and check what the
//! world did against invariants that must hold whatever the fault:
//!
//! - every command stays within the step limits of the measured pose it answered;
//! - the force the hand applies (the simulated FT, i.e. the fingertip spring) is over the
//!   wrench limit for at most one tick in a row;
//! - the object never moves further in one tick than the physics allows;
//! - every step the simulator took passed its own physics check (`failed solves` counted).
//!
//! The times come from the project's SplitMix64 (`sg-rng`), seeded per run, so a
//! failing case names its seed and can be replayed.

use std::path::Path;
use std::process::ExitStatus;
use std::time::{Duration, Instant};

use serde_json::Value;
use sg_rng::GaussianRng;

use crate::{Proc, TempDir, binary};

/// Which process a fault hits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// A child of `sg launch`, by its label (`sim`, `estimator`, `executor`, `planner`).
    Child(&'static str),
    /// `sg launch` itself.
    Launcher,
    /// Nobody: a clean run (a relaunch after a fault, a baseline).
    Nobody,
}

/// What is done to it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// SIGKILL.
    Kill,
    /// SIGSTOP, then SIGCONT after the duration.
    Stop(Duration),
}

/// One fault of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fault {
    /// Who.
    pub target: Target,
    /// What.
    pub kind: Kind,
    /// When, after every process of the set is ready.
    pub after: Duration,
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let who = match self.target {
            Target::Child(label) => label,
            Target::Launcher => "sg launch",
            Target::Nobody => return write!(f, "no fault"),
        };
        match self.kind {
            Kind::Kill => write!(f, "SIGKILL {who}")?,
            Kind::Stop(d) => write!(f, "SIGSTOP {who} for {:.1} s", d.as_secs_f64())?,
        }
        write!(f, " at {:.3} s", self.after.as_secs_f64())
    }
}

/// `n` fault times drawn uniformly in `[from, to]` from seed `seed`.
#[must_use]
pub fn seeded_times(seed: u64, n: usize, from: Duration, to: Duration) -> Vec<Duration> {
    let mut rng = GaussianRng::new(seed);
    (0..n)
        .map(|_| {
            let unit = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
            from + (to - from).mul_f64(unit)
        })
        .collect()
}

/// The limits the trace is checked against (the setup's executor limits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceLimits {
    /// Largest command translation from the measured flange (m).
    pub max_step_m: f64,
    /// Largest command rotation (rad).
    pub max_step_rad: f64,
    /// Largest |force| per tool axis (N).
    pub max_force_n: f64,
    /// Largest object translation in one tick (m).
    pub max_object_jump_m: f64,
    /// Largest object rotation in one tick (rad).
    pub max_object_jump_rad: f64,
}

impl TraceLimits {
    /// The limits of the shipped simulator setups: 5 mm / 0.05 rad steps, 40 N, and at most
    /// 5 mm / 0.1 rad of object motion per 2 ms tick (2.5 m/s, 50 rad/s: an order of magnitude
    /// beyond anything a quasi-static step legitimately does, two below the teleports seen).
    #[must_use]
    pub fn shipped() -> Self {
        Self {
            max_step_m: 0.005,
            max_step_rad: 0.05,
            max_force_n: 40.0,
            max_object_jump_m: 0.005,
            max_object_jump_rad: 0.1,
        }
    }
}

/// What the truth trace shows.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TraceCheck {
    /// Ticks in the trace.
    pub ticks: u64,
    /// Largest command step seen (m, rad).
    pub max_step_m: f64,
    /// Largest command rotation seen (rad).
    pub max_step_rad: f64,
    /// Longest run of consecutive ticks with a force over the limit.
    pub longest_over_limit_ticks: u64,
    /// Largest force component seen (N).
    pub max_force_n: f64,
    /// Largest object motion in one tick (m, rad).
    pub max_object_jump_m: f64,
    /// Largest object rotation in one tick (rad).
    pub max_object_jump_rad: f64,
    /// Ticks whose step the simulator did not apply (solver failure or physics check).
    pub failed_steps: u64,
    /// Of those, steps rejected by the simulator's physics check.
    pub implausible_steps: u64,
}

impl TraceCheck {
    /// The invariants that must hold whatever the fault; an empty list when they do.
    #[must_use]
    pub fn violations(&self, limits: &TraceLimits) -> Vec<String> {
        let mut out = Vec::new();
        if self.max_step_m > limits.max_step_m * (1.0 + 1e-9)
            || self.max_step_rad > limits.max_step_rad + 1e-9
        {
            out.push(format!(
                "a command stepped {:.3} mm / {:.4} rad from the measured pose",
                self.max_step_m * 1e3,
                self.max_step_rad
            ));
        }
        if self.longest_over_limit_ticks > 1 {
            out.push(format!(
                "the force stayed over {} N for {} ticks in a row (max {:.1} N)",
                limits.max_force_n, self.longest_over_limit_ticks, self.max_force_n
            ));
        }
        if self.max_object_jump_m > limits.max_object_jump_m
            || self.max_object_jump_rad > limits.max_object_jump_rad
        {
            out.push(format!(
                "the object jumped {:.2} mm / {:.4} rad in one tick",
                self.max_object_jump_m * 1e3,
                self.max_object_jump_rad
            ));
        }
        out
    }
}

fn pose(line: &Value, key: &str) -> Option<[f64; 3]> {
    let a = line.get(key)?.as_array()?;
    Some([
        a.first()?.as_f64()?,
        a.get(1)?.as_f64()?,
        a.get(2)?.as_f64()?,
    ])
}

/// Reads a `sg-sim --trace` file and measures it against `limits`.
///
/// # Panics
///
/// When the file cannot be read or a line is not a trace line.
#[must_use]
pub fn check_trace(path: &Path, limits: &TraceLimits) -> TraceCheck {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("read trace {}: {e}", path.display()));
    let mut check = TraceCheck::default();
    let mut previous: Option<([f64; 3], [f64; 3])> = None;
    let mut over_run = 0u64;
    let lines: Vec<&str> = text.lines().collect();
    for (n, line) in lines.iter().enumerate() {
        let line: Value = match serde_json::from_str(line) {
            Ok(v) => v,
            // A simulator killed by SIGKILL may leave its last line half written.
            Err(_) if n + 1 == lines.len() => break,
            Err(e) => panic!("trace line {}: {e}: {line}", n + 1),
        };
        let (Some(object), Some(flange), Some(target)) = (
            pose(&line, "world_from_object"),
            pose(&line, "world_from_flange"),
            pose(&line, "world_from_flange_target"),
        ) else {
            panic!("trace line {} lacks a pose: {line}", n + 1);
        };
        check.ticks += 1;
        if line["solver_status"] == "Failed" {
            check.failed_steps += 1;
        }
        if line.get("rejection").is_some() {
            check.implausible_steps += 1;
        }
        let force = line["ft_force_n_in_tool"]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(Value::as_f64)
                    .fold(0.0, |m, f| f.abs().max(m))
            })
            .unwrap_or(0.0);
        check.max_force_n = check.max_force_n.max(force);
        over_run = if force > limits.max_force_n {
            over_run + 1
        } else {
            0
        };
        check.longest_over_limit_ticks = check.longest_over_limit_ticks.max(over_run);
        if let Some((object_before, flange_before)) = previous {
            let step_m = (target[0] - flange_before[0]).hypot(target[1] - flange_before[1]);
            let step_rad = (target[2] - flange_before[2]).abs();
            check.max_step_m = check.max_step_m.max(step_m);
            check.max_step_rad = check.max_step_rad.max(step_rad);
            let jump_m = (object[0] - object_before[0]).hypot(object[1] - object_before[1]);
            let jump_rad = (object[2] - object_before[2]).abs();
            check.max_object_jump_m = check.max_object_jump_m.max(jump_m);
            check.max_object_jump_rad = check.max_object_jump_rad.max(jump_rad);
        }
        previous = Some((object, flange));
    }
    check
}

/// A faulted run's outcome.
#[derive(Debug)]
pub struct Outcome {
    /// The fault injected.
    pub fault: Fault,
    /// How `sg launch` exited (`None`: it was the one killed).
    pub status: Option<ExitStatus>,
    /// Its `--summary-json` (`None`: killed before writing it).
    pub summary: Option<Value>,
    /// The truth trace measured.
    pub trace: TraceCheck,
    /// The launcher's stderr.
    pub stderr: String,
    /// Children of the launcher still alive 1 s after it died (launcher faults only).
    pub orphans: Vec<u32>,
}

impl Outcome {
    /// Whether the task completed within its tolerance (the summary's `success`).
    #[must_use]
    pub fn completed(&self) -> bool {
        self.summary
            .as_ref()
            .is_some_and(|s| s["success"] == Value::Bool(true))
    }

    /// One line for the suite's table.
    #[must_use]
    pub fn line(&self) -> String {
        let verdict = match &self.summary {
            Some(s) if s["success"] == Value::Bool(true) => format!(
                "success, {:.2} mm / {:.2}°",
                s["final_position_error_m"].as_f64().unwrap_or(f64::NAN) * 1e3,
                s["final_angle_error_rad"]
                    .as_f64()
                    .unwrap_or(f64::NAN)
                    .to_degrees()
            ),
            Some(s) => format!("failure ({}: {})", s["end"], s["end_detail"]),
            None => "no summary".to_owned(),
        };
        format!(
            "{}: {verdict}; trace {} ticks, max step {:.2} mm, max force {:.1} N (over the limit \
             ≤ {} tick), max object jump {:.2} mm / {:.4} rad, failed steps {} ({} implausible)",
            self.fault,
            self.trace.ticks,
            self.trace.max_step_m * 1e3,
            self.trace.max_force_n,
            self.trace.longest_over_limit_ticks,
            self.trace.max_object_jump_m * 1e3,
            self.trace.max_object_jump_rad,
            self.trace.failed_steps,
            self.trace.implausible_steps
        )
    }
}

/// The pid the launcher logged for `label` (`[launch] planner started (pid N)`), the newest.
#[must_use]
pub fn logged_pid(stderr: &str, label: &str) -> Option<u32> {
    stderr
        .lines()
        .filter(|l| {
            l.contains(&format!("{label} started (pid "))
                || l.contains(&format!("{label} restarted (pid "))
        })
        .filter_map(|l| l.split("(pid ").nth(1))
        .filter_map(|rest| rest.split(')').next())
        .filter_map(|pid| pid.trim().parse().ok())
        .next_back()
}

/// Every pid the launcher logged for its children.
fn logged_pids(stderr: &str) -> Vec<u32> {
    stderr
        .lines()
        .filter(|l| l.starts_with("[launch]") && l.contains("started (pid "))
        .filter_map(|l| l.split("(pid ").nth(1))
        .filter_map(|rest| rest.split(')').next())
        .filter_map(|pid| pid.trim().parse().ok())
        .collect()
}

/// Whether `pid` is a live process (not gone, not a zombie).
#[must_use]
pub fn alive(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/status")).is_ok_and(|status| {
        !status
            .lines()
            .any(|l| l.starts_with("State:") && (l.contains('Z') || l.contains('X')))
    })
}

fn signal(pid: u32, name: &str) {
    let _ = std::process::Command::new("kill")
        .arg(format!("-{name}"))
        .arg(pid.to_string())
        .status();
}

/// Runs `sg launch SETUP --until-done` (with `extra` flags, the truth trace, a summary and the
/// prefix) and injects `fault`.
///
/// # Panics
///
/// When the set does not come up, or the launcher does not end within `timeout`.
#[must_use]
pub fn run(setup: &str, extra: &[&str], prefix: &str, fault: Fault, timeout: Duration) -> Outcome {
    let dir = TempDir::new("fault");
    let trace = dir.file("trace.jsonl");
    let summary = dir.file("summary.json");
    let (trace_s, summary_s) = (
        trace.to_str().expect("utf-8"),
        summary.to_str().expect("utf-8"),
    );
    let mut args = vec!["launch", setup, "--until-done"];
    args.extend_from_slice(extra);
    args.extend_from_slice(&[
        "--summary-json",
        summary_s,
        "--sim-trace",
        trace_s,
        "--timeout-s",
        "600",
        "--iceoryx2-prefix",
        prefix,
    ]);
    let mut launch = Proc::spawn("launch", &binary("sg"), &args);
    launch.wait_for_line("processes ready", Duration::from_secs(120));
    std::thread::sleep(fault.after);
    let pid = match fault.target {
        Target::Launcher => Some(launch.pid()),
        Target::Child(label) => Some(
            logged_pid(&launch.stderr(), label)
                .unwrap_or_else(|| panic!("no {label} in the launcher's log")),
        ),
        Target::Nobody => None,
    };
    let mut orphans = Vec::new();
    let status = match pid {
        None => Some(launch.wait_exit(timeout)),
        Some(pid) => {
            match fault.kind {
                Kind::Kill => signal(pid, "KILL"),
                Kind::Stop(d) => {
                    signal(pid, "STOP");
                    std::thread::sleep(d);
                    signal(pid, "CONT");
                }
            }
            if fault.target == Target::Launcher {
                let children = logged_pids(&launch.stderr());
                let _ = launch.wait_exit(Duration::from_secs(5));
                let start = Instant::now();
                while start.elapsed() < Duration::from_secs(1) && children.iter().any(|p| alive(*p))
                {
                    std::thread::sleep(Duration::from_millis(5));
                }
                orphans = children.into_iter().filter(|p| alive(*p)).collect();
                for p in &orphans {
                    signal(*p, "KILL");
                }
                None
            } else {
                Some(launch.wait_exit(timeout))
            }
        }
    };
    // The simulator may still be flushing its trace when the launcher is killed.
    std::thread::sleep(Duration::from_millis(100));
    let summary_json = std::fs::read_to_string(&summary)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok());
    Outcome {
        fault,
        status,
        summary: summary_json,
        trace: check_trace(&trace, &TraceLimits::shipped()),
        stderr: launch.stderr(),
        orphans,
    }
}

/// How many seeded runs each fault kind gets: `SG_FAULT_RUNS` (default `default`).
#[must_use]
pub fn runs(default: usize) -> usize {
    std::env::var("SG_FAULT_RUNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// The base seed of the fault times: `SG_FAULT_SEED` (default `default`).
#[must_use]
pub fn seed(default: u64) -> u64 {
    std::env::var("SG_FAULT_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}
