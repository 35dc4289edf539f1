//! Cross-crate and system tests of shared-grasp. The tests live in `tests/tests/`: the shipped
//! config files, and the real process set (simulator, executor, action publisher) started as
//! separate processes over iceoryx2, each test under its own `global.prefix`.
//!
//! This library is the harness: finding the workspace's binaries, spawning them with a prefix,
//! waiting for their "ready" line, signalling and reaping them; [`fault`] injects faults into
//! whole `sg launch` runs and checks the simulator's truth trace.

pub mod fault;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The workspace root (config paths in the tests are relative to it).
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A binary of the workspace, next to the test executable's `deps/` folder. `cargo test
/// --workspace` builds every service binary (each service crate has integration tests).
///
/// # Panics
///
/// When the binary is missing, with a hint to build it.
pub fn binary(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("target/<profile>/deps/<test>");
    let path = dir.join(name);
    assert!(
        path.is_file(),
        "{} is missing: run `cargo build --workspace --bins` (or `cargo test --workspace`) first",
        path.display()
    );
    path
}

/// A spawned process whose stderr lines are collected (and echoed with a prefix when
/// `SG_TEST_ECHO` is set). Killed on drop if still running.
pub struct Proc {
    name: String,
    child: Child,
    lines: Arc<Mutex<Vec<String>>>,
    line_rx: Receiver<String>,
}

impl Proc {
    /// Spawns `program ARGS` in the workspace root with stdin closed, stdout discarded and
    /// stderr captured.
    ///
    /// # Panics
    ///
    /// When the process cannot be spawned.
    pub fn spawn(name: &str, program: &Path, args: &[&str]) -> Self {
        let mut child = Command::new(program)
            .args(args)
            .current_dir(workspace())
            .env_remove("SG_IOX2_PREFIX")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("spawn {name} ({}): {e}", program.display()));
        let stderr = child.stderr.take().expect("piped stderr");
        let lines = Arc::new(Mutex::new(Vec::new()));
        let (tx, line_rx) = channel();
        let sink = Arc::clone(&lines);
        let tag = name.to_owned();
        let echo = std::env::var_os("SG_TEST_ECHO").is_some();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                if echo {
                    eprintln!("[{tag}] {line}");
                }
                if let Ok(mut all) = sink.lock() {
                    all.push(line.clone());
                }
                let _ = tx.send(line);
            }
        });
        Self {
            name: name.to_owned(),
            child,
            lines,
            line_rx,
        }
    }

    /// Waits until a stderr line contains `needle`.
    ///
    /// # Panics
    ///
    /// After `timeout`, or when the process exits first, with its stderr.
    pub fn wait_for_line(&mut self, needle: &str, timeout: Duration) {
        let start = Instant::now();
        while start.elapsed() < timeout {
            match self.line_rx.recv_timeout(Duration::from_millis(20)) {
                Ok(line) if line.contains(needle) => return,
                Ok(_) => {}
                Err(_) => {
                    if let Ok(Some(status)) = self.child.try_wait() {
                        panic!(
                            "{} exited ({status}) before printing {needle:?}:\n{}",
                            self.name,
                            self.stderr()
                        );
                    }
                }
            }
        }
        panic!(
            "{} did not print {needle:?} within {timeout:?}:\n{}",
            self.name,
            self.stderr()
        );
    }

    /// Everything the process wrote to stderr so far.
    pub fn stderr(&self) -> String {
        self.lines.lock().map(|l| l.join("\n")).unwrap_or_default()
    }

    /// The process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Sends `signal` (e.g. `"INT"`, `"TERM"`, `"KILL"`) with `kill(1)`.
    ///
    /// # Panics
    ///
    /// When `kill` cannot be run.
    pub fn signal(&self, signal: &str) {
        let status = Command::new("kill")
            .arg(format!("-{signal}"))
            .arg(self.pid().to_string())
            .status()
            .expect("run kill");
        assert!(status.success(), "kill -{signal} {}", self.name);
    }

    /// Waits for the process to exit.
    ///
    /// # Panics
    ///
    /// After `timeout` (the process is killed first), with its stderr.
    pub fn wait_exit(&mut self, timeout: Duration) -> ExitStatus {
        let start = Instant::now();
        loop {
            if let Ok(Some(status)) = self.child.try_wait() {
                // Let the reader thread drain the last lines.
                std::thread::sleep(Duration::from_millis(20));
                return status;
            }
            if start.elapsed() > timeout {
                let _ = self.child.kill();
                let _ = self.child.wait();
                panic!(
                    "{} did not exit within {timeout:?}:\n{}",
                    self.name,
                    self.stderr()
                );
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// Whether the process is still running.
    pub fn is_running(&mut self) -> bool {
        matches!(self.child.try_wait(), Ok(None))
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if self.is_running() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// A temporary directory removed on drop.
pub struct TempDir {
    path: PathBuf,
}

impl TempDir {
    /// A fresh directory under the system temp dir.
    ///
    /// # Panics
    ///
    /// When it cannot be created.
    pub fn new(tag: &str) -> Self {
        use std::sync::atomic::{AtomicU32, Ordering};
        static COUNTER: AtomicU32 = AtomicU32::new(0);
        let path = std::env::temp_dir().join(format!(
            "sg_system_{tag}_{}_{}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&path).expect("create temp dir");
        Self { path }
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A file path inside it.
    pub fn file(&self, name: &str) -> PathBuf {
        self.path.join(name)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

/// `sg plan SCENE` (the library call behind the command) for a scene path relative to the
/// workspace, written to `plan.json` in `dir`.
///
/// # Panics
///
/// When planning or writing fails.
pub fn plan_file(scene: &str, dir: &TempDir) -> PathBuf {
    let request = sg_analysis::plan::PlanRequest {
        mode: None,
        settings: sg_mechanics::PlannerSettings::default(),
        repeat: None,
        format: sg_analysis::plan::OutputFormat::Json,
    };
    let json = sg_analysis::plan::run(&workspace().join(scene), &request).expect("sg plan");
    let path = dir.file("plan.json");
    std::fs::write(&path, json).expect("write plan");
    path
}

/// `sg-sim --setup SETUP --lockstep EXTRA… --iceoryx2-prefix P`, after its ready line.
pub fn lockstep_sim(setup: &str, extra: &[&str], prefix: &str) -> Proc {
    let mut args = vec!["--setup", setup, "--lockstep"];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--iceoryx2-prefix", prefix]);
    let mut sim = Proc::spawn("sim", &binary("sg-sim"), &args);
    sim.wait_for_line("ready", Duration::from_secs(60));
    sim
}

/// `sg action publish PLAN --valid-for-s 3600 --iceoryx2-prefix P` (one fixed action kept for
/// the whole run), after its first line.
pub fn fixed_action(plan: &Path, prefix: &str) -> Proc {
    let plan = plan.to_str().expect("utf-8 path");
    let args = [
        "action",
        "publish",
        plan,
        "--valid-for-s",
        "3600",
        "--iceoryx2-prefix",
        prefix,
    ];
    let mut action = Proc::spawn("action", &binary("sg"), &args);
    action.wait_for_line("sg action publish", Duration::from_secs(60));
    action
}

/// `sg-hfvc-executor --setup SETUP --clock driver --arm --wait-for-action --iceoryx2-prefix P`:
/// the executor as a lockstep simulator needs it (not waited for).
pub fn lockstep_executor(setup: &str, prefix: &str) -> Proc {
    let args = [
        "--setup",
        setup,
        "--clock",
        "driver",
        "--arm",
        "--wait-for-action",
        "--iceoryx2-prefix",
        prefix,
    ];
    Proc::spawn("executor", &binary("sg-hfvc-executor"), &args)
}
