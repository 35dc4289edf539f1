//! `sg launch` supervising real processes. Most tests run stand-ins for the four services:
//! small shell scripts that print the real ready lines, record their start, their arguments and
//! every signal in an event log, and exit (or not) as a test needs. That tests the order,
//! readiness, log prefixes, restarts and the shutdown escalation without the real binaries. The
//! monitored topics are fed by the test itself over iceoryx2 where a test needs them. One test
//! runs the real simulator and executor when they have been built next to `sg`.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use common::workspace;
use sg_ipc::testing::IsolatedPrefix;
use sg_msgs::{ExecutorState, ExecutorStatus, PlanStatus, PlannerStatus, qos};

const SETUP: &str = sg_test_kit::FIG7_SETUP;
const SIM: &str = "sg-sim";
const ESTIMATOR: &str = "sg-pose-estimator";
const EXECUTOR: &str = "sg-hfvc-executor";
const PLANNER: &str = "sg-mode-planner";
const ALL: [&str; 4] = [SIM, ESTIMATOR, EXECUTOR, PLANNER];

/// How a stand-in behaves.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Fake {
    /// Ready at once; exits 0 on SIGINT or SIGTERM.
    Good,
    /// Prints an error and exits 1 before it is ready.
    FailsAtStart,
    /// Ready, but SIGINT and SIGTERM are only logged: only SIGKILL ends it.
    Stubborn,
}

/// A temporary folder of stand-in binaries and their event log.
struct FakeBins {
    dir: PathBuf,
}

impl FakeBins {
    fn new(tag: &str, fakes: &[(&str, Fake)]) -> Self {
        static COUNTER: AtomicU32 = AtomicU32::new(0);
        let dir = std::env::temp_dir().join(format!(
            "sg_cli_launch_{tag}_{}_{}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let bins = Self { dir };
        for &(name, fake) in fakes {
            bins.write_fake(name, fake);
        }
        bins
    }

    fn log_path(&self) -> PathBuf {
        self.dir.join("events.log")
    }

    fn write_fake(&self, name: &str, fake: Fake) {
        let log = self.log_path();
        let log = log.display();
        let dir = self.dir.display();
        let body = match fake {
            Fake::Good => format!(
                "trap 'echo \"{name} INT\" >> {log}; exit 0' INT\n\
                 trap 'echo \"{name} TERM\" >> {log}; exit 0' TERM\n\
                 echo \"$$\" > {dir}/{name}.pid\n\
                 echo \"{name}: ready\" >&2\n\
                 echo \"{name} says hello on stdout\"\n\
                 while true; do sleep 0.05; done\n"
            ),
            Fake::FailsAtStart => {
                format!("echo \"{name}: error: cannot load the task file\" >&2\nexit 1\n")
            }
            Fake::Stubborn => format!(
                "trap 'echo \"{name} INT ignored\" >> {log}' INT\n\
                 trap 'echo \"{name} TERM ignored\" >> {log}' TERM\n\
                 echo \"$$\" > {dir}/{name}.pid\n\
                 echo \"{name}: ready\" >&2\n\
                 while true; do sleep 0.05; done\n"
            ),
        };
        let script = format!("#!/bin/bash\necho \"{name} start $$ $*\" >> {log}\n{body}");
        let path = self.dir.join(name);
        std::fs::write(&path, script).expect("write fake");
        let status = Command::new("chmod")
            .arg("+x")
            .arg(&path)
            .status()
            .expect("chmod");
        assert!(status.success());
    }

    /// Links a real binary from next to `sg` instead of a stand-in; false when it is not built.
    fn link_real(&self, name: &str) -> bool {
        let real = Path::new(env!("CARGO_BIN_EXE_sg"))
            .parent()
            .expect("target dir")
            .join(name);
        real.is_file() && std::os::unix::fs::symlink(&real, self.dir.join(name)).is_ok()
    }

    fn events(&self) -> Vec<String> {
        std::fs::read_to_string(self.log_path())
            .unwrap_or_default()
            .lines()
            .map(str::to_owned)
            .collect()
    }

    /// The event lines of the given kind ("start", "INT", ...), as (binary, rest).
    fn events_of(&self, kind: &str) -> Vec<(String, String)> {
        self.events()
            .iter()
            .filter_map(|l| {
                let mut parts = l.splitn(3, ' ');
                let (name, k, rest) = (parts.next()?, parts.next()?, parts.next().unwrap_or(""));
                (k == kind).then(|| (name.to_owned(), rest.to_owned()))
            })
            .collect()
    }

    fn pid(&self, name: &str) -> Option<u32> {
        std::fs::read_to_string(self.dir.join(format!("{name}.pid")))
            .ok()?
            .trim()
            .parse()
            .ok()
    }

    /// Every pid a stand-in recorded, with its binary.
    fn pids(&self) -> Vec<(String, u32)> {
        ALL.iter()
            .filter_map(|n| self.pid(n).map(|p| ((*n).to_owned(), p)))
            .collect()
    }
}

impl Drop for FakeBins {
    fn drop(&mut self) {
        // Last resort after a failed test: no stand-in outlives it.
        for (_, pid) in self.pids() {
            if alive(pid) {
                let _ = Command::new("kill")
                    .arg("-KILL")
                    .arg(pid.to_string())
                    .status();
            }
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn alive(pid: u32) -> bool {
    Path::new(&format!("/proc/{pid}")).exists()
        && std::fs::read_to_string(format!("/proc/{pid}/stat"))
            .map(|s| !s.contains(") Z "))
            .unwrap_or(false)
}

fn kill(signal: &str, pid: u32) {
    let status = Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(pid.to_string())
        .status()
        .expect("kill runs");
    assert!(status.success(), "kill -{signal} {pid}");
}

/// A running `sg launch` with its stderr collected.
struct Launch {
    child: Child,
    stderr: Arc<Mutex<String>>,
    stdout: Arc<Mutex<String>>,
}

impl Launch {
    fn start(args: &[&str]) -> Self {
        let mut child = Command::new(env!("CARGO_BIN_EXE_sg"))
            .arg("launch")
            .args(args)
            .current_dir(workspace())
            .env_remove("SG_IOX2_PREFIX")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn sg launch");
        let collect = |stream: Box<dyn std::io::Read + Send>| {
            let text = Arc::new(Mutex::new(String::new()));
            let sink = Arc::clone(&text);
            std::thread::spawn(move || {
                use std::io::BufRead;
                for line in std::io::BufReader::new(stream)
                    .lines()
                    .map_while(Result::ok)
                {
                    if std::env::var_os("SG_TEST_ECHO").is_some() {
                        eprintln!("{line}");
                    }
                    if let Ok(mut t) = sink.lock() {
                        t.push_str(&line);
                        t.push('\n');
                    }
                }
            });
            text
        };
        let stderr = collect(Box::new(child.stderr.take().expect("stderr")));
        let stdout = collect(Box::new(child.stdout.take().expect("stdout")));
        Self {
            child,
            stderr,
            stdout,
        }
    }

    fn stderr(&self) -> String {
        self.stderr.lock().map(|s| s.clone()).unwrap_or_default()
    }

    fn stdout(&self) -> String {
        self.stdout.lock().map(|s| s.clone()).unwrap_or_default()
    }

    /// Waits until stderr contains `needle`.
    fn wait_for(&mut self, needle: &str, timeout: Duration) {
        self.wait_for_count(needle, 1, timeout);
    }

    /// Waits until stderr contains `needle` at least `count` times.
    fn wait_for_count(&mut self, needle: &str, count: usize, timeout: Duration) {
        let start = Instant::now();
        while start.elapsed() < timeout {
            if self.stderr().matches(needle).count() >= count {
                return;
            }
            if let Ok(Some(status)) = self.child.try_wait() {
                std::thread::sleep(Duration::from_millis(50));
                if self.stderr().matches(needle).count() >= count {
                    return;
                }
                panic!(
                    "sg launch exited ({status}) before {needle:?}:\n{}",
                    self.stderr()
                );
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        panic!("no {needle:?} within {timeout:?}:\n{}", self.stderr());
    }

    fn wait_exit(&mut self, timeout: Duration) -> ExitStatus {
        let start = Instant::now();
        loop {
            if let Ok(Some(status)) = self.child.try_wait() {
                std::thread::sleep(Duration::from_millis(50));
                return status;
            }
            if start.elapsed() > timeout {
                let _ = self.child.kill();
                let _ = self.child.wait();
                panic!(
                    "sg launch did not exit within {timeout:?}:\n{}",
                    self.stderr()
                );
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

impl Drop for Launch {
    /// A failed test still stops the set: SIGINT first (a SIGKILLed launcher would leave its
    /// children running in their own process groups), SIGKILL only if that does not work.
    fn drop(&mut self) {
        if matches!(self.child.try_wait(), Ok(None)) {
            let _ = Command::new("kill")
                .arg("-INT")
                .arg(self.child.id().to_string())
                .status();
            let start = Instant::now();
            while matches!(self.child.try_wait(), Ok(None))
                && start.elapsed() < Duration::from_secs(30)
            {
                std::thread::sleep(Duration::from_millis(10));
            }
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

fn launch_args<'a>(bins: &'a FakeBins, iso: &'a IsolatedPrefix, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        SETUP,
        "--bin-dir",
        bins.dir.to_str().expect("utf-8 temp dir"),
        "--iceoryx2-prefix",
        iso.prefix(),
    ];
    args.extend_from_slice(extra);
    args
}

/// Every pid the launcher says it started: `[launch] planner started (pid 123)`.
fn started_pids(stderr: &str) -> Vec<u32> {
    stderr
        .lines()
        .filter(|l| l.starts_with("[launch] ") && l.contains("started (pid "))
        .filter_map(|l| {
            let rest = &l[l.find("(pid ")? + 5..];
            rest[..rest.find(')')?].parse().ok()
        })
        .collect()
}

fn assert_none_alive(bins: &FakeBins, launch: &Launch) {
    for (name, pid) in bins.pids() {
        assert!(!alive(pid), "{name} (pid {pid}) is still running");
    }
    for pid in started_pids(&launch.stderr()) {
        assert!(!alive(pid), "pid {pid} is still running");
    }
}

fn names(events: &[(String, String)]) -> Vec<&str> {
    events.iter().map(|(n, _)| n.as_str()).collect()
}

#[test]
fn a_missing_binary_fails_before_anything_starts() {
    let iso = IsolatedPrefix::new("lmiss");
    let bins = FakeBins::new(
        "missing",
        &[
            (SIM, Fake::Good),
            (ESTIMATOR, Fake::Good),
            (EXECUTOR, Fake::Good),
        ],
    );
    let mut launch = Launch::start(&launch_args(&bins, &iso, &[]));
    let status = launch.wait_exit(Duration::from_secs(30));
    assert_eq!(status.code(), Some(1), "{}", launch.stderr());
    let stderr = launch.stderr();
    assert!(
        stderr.contains("planner:") && stderr.contains("sg-mode-planner not found"),
        "{stderr}"
    );
    assert!(
        stderr.contains("cargo build -p sg-mode-planner"),
        "{stderr}"
    );
    assert!(bins.events().is_empty(), "{:?}", bins.events());
}

#[test]
fn a_process_failing_at_start_stops_the_started_ones_in_reverse_order() {
    let iso = IsolatedPrefix::new("lfail");
    let bins = FakeBins::new(
        "failstart",
        &[
            (SIM, Fake::Good),
            (ESTIMATOR, Fake::Good),
            (EXECUTOR, Fake::Good),
            (PLANNER, Fake::FailsAtStart),
        ],
    );
    let mut launch = Launch::start(&launch_args(&bins, &iso, &["--lockstep"]));
    let status = launch.wait_exit(Duration::from_secs(60));
    let stderr = launch.stderr();
    assert_eq!(status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("planner exit status 1 before it was ready"),
        "{stderr}"
    );
    assert!(stderr.contains("cannot load the task file"), "{stderr}");
    assert_eq!(names(&bins.events_of("start")), ALL);
    assert_eq!(names(&bins.events_of("INT")), [EXECUTOR, ESTIMATOR, SIM]);
    assert_none_alive(&bins, &launch);
}

#[test]
fn ctrl_c_stops_the_set_in_reverse_order_and_exits_0() {
    let iso = IsolatedPrefix::new("lctrlc");
    let bins = FakeBins::new("ctrlc", &ALL.map(|n| (n, Fake::Good)));
    let mut launch = Launch::start(&launch_args(
        &bins,
        &iso,
        &["--lockstep", "--plan-delay-ms", "200"],
    ));
    launch.wait_for("[launch] all 4 processes ready", Duration::from_secs(60));

    // Started in order, each with its flags and the run's prefix.
    let starts = bins.events_of("start");
    assert_eq!(names(&starts), ALL);
    // The run's prefix, and the launcher's pid: each child stops when the launcher dies.
    let prefix = format!(
        "--iceoryx2-prefix {} --supervisor-pid {}",
        iso.prefix(),
        launch.child.id()
    );
    let expected_flags = [
        format!("--setup {SETUP} --lockstep {prefix}"),
        format!("--setup {SETUP} {prefix}"),
        format!("--setup {SETUP} --arm --clock driver --wait-for-action {prefix}"),
        format!("--setup {SETUP} --plan-delay-ms 200 {prefix}"),
    ];
    for ((name, rest), flags) in starts.iter().zip(&expected_flags) {
        assert!(
            rest.ends_with(flags.as_str()),
            "{name}: {rest:?} vs {flags:?}"
        );
    }
    // Every child line comes back under its label, stdout and stderr alike (each stream has
    // its reader thread, so a stdout line may come after the set's "ready": wait for it).
    for (label, name) in [
        ("sim", SIM),
        ("estimator", ESTIMATOR),
        ("executor", EXECUTOR),
        ("planner", PLANNER),
    ] {
        launch.wait_for(&format!("[{label}] {name}: ready"), Duration::from_secs(10));
        launch.wait_for(
            &format!("[{label}] {name} says hello on stdout"),
            Duration::from_secs(10),
        );
    }
    let stderr = launch.stderr();
    assert_eq!(bins.pids().len(), 4);
    assert_eq!(started_pids(&stderr).len(), 4, "{stderr}");

    kill("INT", launch.child.id());
    let status = launch.wait_exit(Duration::from_secs(60));
    assert!(status.success(), "{status}: {}", launch.stderr());
    assert_eq!(
        names(&bins.events_of("INT")),
        [PLANNER, EXECUTOR, ESTIMATOR, SIM]
    );
    assert!(bins.events_of("TERM").is_empty());
    assert!(
        launch.stdout().contains("sg launch: stopped"),
        "{}",
        launch.stdout()
    );
    assert_none_alive(&bins, &launch);
}

#[test]
fn a_killed_planner_is_restarted_and_a_killed_executor_ends_the_run() {
    let iso = IsolatedPrefix::new("lrest");
    let bins = FakeBins::new("restart", &ALL.map(|n| (n, Fake::Good)));
    let mut launch = Launch::start(&launch_args(&bins, &iso, &[]));
    launch.wait_for("[launch] all 4 processes ready", Duration::from_secs(60));

    let first = bins.pid(PLANNER).expect("planner pid");
    kill("KILL", first);
    launch.wait_for(
        "planner killed by SIGKILL; restarting it",
        Duration::from_secs(20),
    );
    launch.wait_for("[launch] planner restarted", Duration::from_secs(20));
    launch.wait_for_count("[launch] planner ready", 2, Duration::from_secs(20));
    let starts = bins.events_of("start");
    assert_eq!(
        names(&starts).iter().filter(|n| **n == PLANNER).count(),
        2,
        "{starts:?}"
    );
    let second = bins.pid(PLANNER).expect("planner pid");
    assert_ne!(first, second);

    // The estimator restarts too.
    let estimator = bins.pid(ESTIMATOR).expect("estimator pid");
    kill("KILL", estimator);
    launch.wait_for(
        "estimator killed by SIGKILL; restarting it",
        Duration::from_secs(20),
    );

    // A motion process is never restarted: the run ends and the others are stopped.
    let executor = bins.pid(EXECUTOR).expect("executor pid");
    kill("KILL", executor);
    let status = launch.wait_exit(Duration::from_secs(60));
    let stderr = launch.stderr();
    assert_eq!(status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("executor killed by SIGKILL: it moves the arm, so it is never restarted"),
        "{stderr}"
    );
    let ints = bins.events_of("INT");
    assert_eq!(names(&ints)[..1], [PLANNER], "{ints:?}");
    assert_eq!(names(&ints).last(), Some(&SIM), "{ints:?}");
    assert_eq!(
        names(&bins.events_of("start"))
            .iter()
            .filter(|n| **n == EXECUTOR)
            .count(),
        1
    );
    assert_none_alive(&bins, &launch);
    for pid in [first, estimator, executor] {
        assert!(!alive(pid));
    }
}

#[test]
fn a_process_ignoring_sigint_gets_sigterm_then_sigkill() {
    let iso = IsolatedPrefix::new("lesc");
    let bins = FakeBins::new(
        "escalate",
        &[
            (SIM, Fake::Good),
            (ESTIMATOR, Fake::Stubborn),
            (EXECUTOR, Fake::Good),
            (PLANNER, Fake::Good),
        ],
    );
    let mut launch = Launch::start(&launch_args(&bins, &iso, &["--stop-grace-s", "0.5"]));
    launch.wait_for("[launch] all 4 processes ready", Duration::from_secs(60));
    let estimator = bins.pid(ESTIMATOR).expect("estimator pid");
    let begin = Instant::now();
    kill("INT", launch.child.id());
    let status = launch.wait_exit(Duration::from_secs(60));
    let stderr = launch.stderr();
    assert!(status.success(), "{stderr}");
    assert!(
        begin.elapsed() >= Duration::from_secs(1),
        "two grace periods"
    );
    assert!(
        stderr.contains("estimator still running after 0.5 s: SIGTERM"),
        "{stderr}"
    );
    assert!(
        stderr.contains("estimator still running after 1.0 s: SIGKILL"),
        "{stderr}"
    );
    assert!(
        stderr.contains("estimator killed by SIGKILL after SIGKILL"),
        "{stderr}"
    );
    let events = bins.events();
    let at = |needle: &str| {
        events
            .iter()
            .position(|e| e == needle)
            .unwrap_or_else(|| panic!("{needle} missing: {events:?}"))
    };
    assert!(at("sg-pose-estimator INT ignored") < at("sg-pose-estimator TERM ignored"));
    // The driver is stopped after the estimator.
    assert!(at("sg-pose-estimator TERM ignored") < at("sg-sim INT"));
    assert!(!alive(estimator));
    assert_none_alive(&bins, &launch);
}

fn planner_status(status: PlanStatus, stage: u32, mode: &str, psi: f64, seq: u64) -> PlannerStatus {
    let mut letters = [0u8; 16];
    letters[..mode.len()].copy_from_slice(mode.as_bytes());
    PlannerStatus {
        seq,
        stamp_ns: sg_ipc::monotonic_now_ns(),
        based_on_estimate_seq: seq,
        consumed_estimate_stamp_ns: seq,
        action_seq: if mode.is_empty() { 0 } else { seq },
        plan_time_ns: 30_000,
        psi,
        stage,
        stage_count: 1,
        stages_completed: u32::from(status == PlanStatus::Done),
        mode: letters,
        mode_len: mode.len() as u8,
        status: status.as_u8(),
    }
}

fn executor_status(seq: u64) -> ExecutorStatus {
    ExecutorStatus {
        seq,
        stamp_ns: sg_ipc::monotonic_now_ns(),
        tick_count: 10 * seq,
        overrun_count: 0,
        period_p50_ns: 2_000_000,
        period_p99_ns: 2_100_000 + seq,
        period_max_ns: 2_200_000 + seq,
        latency_p50_ns: 80_000,
        latency_p99_ns: 120_000,
        latency_max_ns: 150_000,
        rejected_action_count: 0,
        action_seq: seq,
        fault_counts: [0; sg_msgs::FAULT_COUNT_SLOTS],
        state: ExecutorState::Running.as_u8(),
        fault_code: 0,
        hold_reason: 0,
        fault_reaction: 0,
    }
}

#[test]
fn until_done_ends_when_the_planner_reports_done_and_writes_the_summary() {
    let iso = IsolatedPrefix::new("ldone");
    let bins = FakeBins::new("done", &ALL.map(|n| (n, Fake::Good)));
    let json_path = bins.dir.join("summary.json");
    let json_arg = json_path.to_str().expect("utf-8").to_owned();
    let mut launch = Launch::start(&launch_args(
        &bins,
        &iso,
        &[
            "--until-done",
            "--summary-json",
            &json_arg,
            "--timeout-s",
            "60",
        ],
    ));
    launch.wait_for("[launch] all 4 processes ready", Duration::from_secs(60));

    // The test plays the planner's and the executor's status topics.
    let node = iso.context().create_node("test_planner").expect("node");
    let plan_pub = qos::open::<sg_msgs::PlannerStatus, _>(&node)
        .expect("plan status")
        .publisher_builder()
        .create()
        .expect("publisher");
    let exec_pub = qos::open::<sg_msgs::ExecutorStatus, _>(&node)
        .expect("executor status")
        .publisher_builder()
        .create()
        .expect("publisher");
    let mut seq = 0;
    let start = Instant::now();
    while matches!(launch.child.try_wait(), Ok(None)) && start.elapsed() < Duration::from_secs(30) {
        seq += 1;
        let status = match seq {
            ..=20 => planner_status(
                PlanStatus::Planned,
                0,
                "sff",
                0.25 + 0.001 * seq as f64,
                seq,
            ),
            _ => planner_status(PlanStatus::Done, 1, "", 0.0, seq),
        };
        plan_pub.send_copy(status).expect("send plan status");
        exec_pub
            .send_copy(executor_status(seq))
            .expect("send executor status");
        std::thread::sleep(Duration::from_millis(20));
    }
    let status = launch.wait_exit(Duration::from_secs(60));
    let stderr = launch.stderr();
    assert!(status.success(), "{status}: {stderr}\n{}", launch.stdout());
    assert!(stderr.contains("planner Done"), "{stderr}");
    let stdout = launch.stdout();
    assert!(stdout.contains("sg launch: SUCCESS (task done"), "{stdout}");
    assert!(stdout.contains("stages    1/1 completed"), "{stdout}");
    assert_eq!(
        names(&bins.events_of("INT")),
        [PLANNER, EXECUTOR, ESTIMATOR, SIM]
    );

    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json_path).expect("summary file"))
            .expect("summary JSON");
    assert_eq!(json["success"], true);
    assert_eq!(json["end"], "done");
    assert_eq!(json["stages"]["completed"], 1);
    assert_eq!(json["stages"]["total"], 1);
    assert_eq!(json["modes"][0]["mode"], "sff");
    let min_psi = json["min_psi"].as_f64().expect("min_psi");
    assert!((0.25..0.3).contains(&min_psi), "{min_psi}");
    assert_eq!(json["faults"].as_array().map(Vec::len), Some(0));
    let servo = &json["servo"];
    assert_eq!(servo["period_p50_us"], 2000.0);
    assert!(servo["period_max_us"].as_f64().expect("max") > 2200.0);
    assert_eq!(servo["overruns"], 0);
    // Without ground truth in this test there is no final pose error.
    assert!(json["final_position_error_m"].is_null());
    assert!(json.get("final_angle_error_rad").is_some());
    assert_none_alive(&bins, &launch);
}

#[test]
fn until_done_times_out_as_a_failure_with_a_summary() {
    let iso = IsolatedPrefix::new("ltime");
    let bins = FakeBins::new("timeout", &ALL.map(|n| (n, Fake::Good)));
    let json_path = bins.dir.join("summary.json");
    let json_arg = json_path.to_str().expect("utf-8").to_owned();
    let mut launch = Launch::start(&launch_args(
        &bins,
        &iso,
        &[
            "--until-done",
            "--timeout-s",
            "2",
            "--summary-json",
            &json_arg,
        ],
    ));
    let status = launch.wait_exit(Duration::from_secs(60));
    assert_eq!(status.code(), Some(1), "{}", launch.stderr());
    assert!(
        launch.stdout().contains("sg launch: FAILURE (timed out"),
        "{}",
        launch.stdout()
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json_path).expect("summary file"))
            .expect("summary JSON");
    assert_eq!(json["success"], false);
    assert_eq!(json["end"], "timeout");
    assert!(json["servo"].is_null());
    assert_none_alive(&bins, &launch);
}

#[test]
fn the_real_simulator_and_executor_stop_cleanly_on_ctrl_c() {
    let iso = IsolatedPrefix::new("lreal");
    let bins = FakeBins::new("real", &[(ESTIMATOR, Fake::Good), (PLANNER, Fake::Good)]);
    // `cargo test --workspace` builds every service binary (each has integration tests).
    assert!(
        bins.link_real(SIM) && bins.link_real(EXECUTOR),
        "build sg-sim and sg-hfvc-executor first (`cargo build --workspace --bins`)"
    );
    let mut launch = Launch::start(&launch_args(&bins, &iso, &["--lockstep"]));
    launch.wait_for("[launch] all 4 processes ready", Duration::from_secs(120));
    kill("INT", launch.child.id());
    let status = launch.wait_exit(Duration::from_secs(60));
    let stderr = launch.stderr();
    assert!(status.success(), "{status}: {stderr}");
    assert!(stderr.contains("[sim] sg-sim: ready (lockstep"), "{stderr}");
    assert!(
        stderr.contains("[executor] sg-hfvc-executor: ready"),
        "{stderr}"
    );
    // The executor's exit line (it held and sent Stop), then the simulator's.
    let executor_exit = stderr
        .find("[executor] sg-hfvc-executor: ")
        .and_then(|_| stderr.find("[launch] executor exited cleanly"))
        .expect("executor stopped cleanly");
    let sim_exit = stderr
        .find("[launch] sim exited cleanly")
        .expect("sim stopped cleanly");
    assert!(executor_exit < sim_exit, "{stderr}");
    assert!(stderr.contains("[sim] sg-sim: stopped at tick"), "{stderr}");
    assert_eq!(started_pids(&stderr).len(), 4, "{stderr}");
    assert!(!stderr.contains("still running"), "{stderr}");
    assert_none_alive(&bins, &launch);
}

/// The whole set, real binaries, lockstep: the Fig. 7 pivot runs to its end condition, and the
/// summary says so. Skipped unless all four services have been built next to `sg`.
#[test]
fn the_real_set_pivots_the_block_until_done() {
    let dir = Path::new(env!("CARGO_BIN_EXE_sg"))
        .parent()
        .expect("target dir")
        .to_path_buf();
    if let Some(missing) = ALL.iter().find(|b| !dir.join(b).is_file()) {
        panic!("{missing} is not built: run `cargo build --workspace --bins` first");
    }
    let iso = IsolatedPrefix::new("le2e");
    let bins = FakeBins::new("e2e", &[]);
    let json_path = bins.dir.join("summary.json");
    let json_arg = json_path.to_str().expect("utf-8").to_owned();
    let mut launch = Launch::start(&[
        SETUP,
        "--lockstep",
        "--until-done",
        "--summary-json",
        &json_arg,
        "--timeout-s",
        "120",
        "--iceoryx2-prefix",
        iso.prefix(),
    ]);
    let status = launch.wait_exit(Duration::from_secs(180));
    let stderr = launch.stderr();
    assert!(status.success(), "{status}\n{stderr}\n{}", launch.stdout());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json_path).expect("summary file"))
            .expect("summary JSON");
    assert_eq!(json["success"], true, "{json:#}");
    assert_eq!(json["stages"]["completed"], json["stages"]["total"]);
    assert_eq!(json["stages"]["mode_match"], "feature_ids");
    let position = json["final_position_error_m"]
        .as_f64()
        .expect("position error");
    let angle = json["final_angle_error_rad"].as_f64().expect("angle error");
    assert!(position < 0.005 && angle < 3f64.to_radians(), "{json:#}");
    assert_eq!(json["faults"].as_array().map(Vec::len), Some(0));
    assert_eq!(json["modes"][0]["mode"], "sff", "{json:#}");
    for stage in json["stages"]["per_stage"].as_array().expect("per stage") {
        let fraction = stage["mode_match_fraction"].as_f64().expect("fraction");
        assert!(fraction >= 0.95, "{json:#}");
    }
    assert!(json["servo"]["ticks"].as_u64().expect("ticks") > 100);
    assert!(
        stderr.contains("[launch] planner exited cleanly after SIGINT"),
        "{stderr}"
    );
    assert!(
        stderr.contains("[launch] sim exited cleanly after SIGINT"),
        "{stderr}"
    );
    assert_eq!(started_pids(&stderr).len(), 4, "{stderr}");
    assert_none_alive(&bins, &launch);
}
