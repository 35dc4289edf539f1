//! Stand-in binaries for the supervisor's tests (the kind `services/sg/tests/cli_launch.rs`
//! uses): small bash scripts in a temporary folder that print `<name>: ready` on stderr, record
//! their start, their ready line, every signal and their exit in a shared event log, and exit
//! when a test tells them to. The event log is one line per event, `<name> <kind> [rest]`:
//! `start`, `ready`, `INT`, `TERM`, `INT ignored`, `TERM ignored`, `exit <code>`.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

use crate::restart::RestartPolicy;
use crate::spec::{ProcessSpec, Role};

/// How a stand-in behaves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum StandIn {
    /// Ready at once; exits 0 on SIGINT or SIGTERM, or with the code [`StandIns::exit`] asks.
    Good,
    /// Like [`StandIn::Good`], but prints its ready line only after this many milliseconds.
    SlowReady(u64),
    /// Like [`StandIn::Good`], but prints its ready line only on its first start.
    ReadyOnce,
    /// Never prints its ready line; exits 0 on SIGINT or SIGTERM.
    Silent,
    /// Ready, but SIGINT and SIGTERM are only logged: only SIGKILL ends it.
    Stubborn,
    /// Prints an error and exits 1 before it is ready.
    FailsAtStart,
}

/// A temporary folder of stand-in binaries and their event log; removed on drop, after any
/// stand-in still running is killed.
#[derive(Debug)]
pub(crate) struct StandIns {
    dir: PathBuf,
}

impl StandIns {
    /// An empty folder, unique per test (`tag`) and per call.
    pub(crate) fn new(tag: &str) -> Self {
        static COUNTER: AtomicU32 = AtomicU32::new(0);
        let dir = std::env::temp_dir().join(format!(
            "sg_launch_standin_{tag}_{}_{}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&dir).expect("temp dir");
        Self { dir }
    }

    fn log_path(&self) -> PathBuf {
        self.dir.join("events.log")
    }

    fn file(&self, name: &str, suffix: &str) -> PathBuf {
        self.dir.join(format!("{name}.{suffix}"))
    }

    /// Writes the stand-in `name` and returns its path.
    pub(crate) fn add(&self, name: &str, kind: StandIn) -> PathBuf {
        let log = self.log_path();
        let log = log.display();
        let pid = self.file(name, "pid");
        let pid = pid.display();
        let exit = self.file(name, "exit");
        let exit = exit.display();
        let once = self.file(name, "once");
        let once = once.display();
        let ready = format!("echo \"{name} ready\" >> {log}\necho \"{name}: ready\" >&2\n");
        let exiting = format!(
            "trap 'echo \"{name} INT\" >> {log}; exit 0' INT\n\
             trap 'echo \"{name} TERM\" >> {log}; exit 0' TERM\n"
        );
        let wait = format!(
            "while true; do\n\
             if [ -f {exit} ]; then code=$(cat {exit}); rm -f {exit}; \
             echo \"{name} exit $code\" >> {log}; exit $code; fi\n\
             sleep 0.02\n\
             done\n"
        );
        let body = match kind {
            StandIn::Good => format!("{exiting}{ready}{wait}"),
            StandIn::SlowReady(ms) => {
                let seconds = Duration::from_millis(ms).as_secs_f64();
                format!("{exiting}sleep {seconds}\n{ready}{wait}")
            }
            StandIn::ReadyOnce => {
                format!("{exiting}if [ ! -f {once} ]; then touch {once}\n{ready}fi\n{wait}")
            }
            StandIn::Silent => format!("{exiting}{wait}"),
            StandIn::Stubborn => format!(
                "trap 'echo \"{name} INT ignored\" >> {log}' INT\n\
                 trap 'echo \"{name} TERM ignored\" >> {log}' TERM\n\
                 {ready}{wait}"
            ),
            StandIn::FailsAtStart => {
                format!("echo \"{name}: error: cannot load the task file\" >&2\nexit 1\n")
            }
        };
        let script =
            format!("#!/bin/bash\necho \"{name} start $$\" >> {log}\necho \"$$\" > {pid}\n{body}");
        let path = self.dir.join(name);
        std::fs::write(&path, script).expect("write stand-in");
        let status = Command::new("chmod")
            .arg("+x")
            .arg(&path)
            .status()
            .expect("chmod");
        assert!(status.success(), "chmod +x {}", path.display());
        path
    }

    /// Tells the running stand-in `name` to exit with `code` (within 20 ms).
    pub(crate) fn exit(&self, name: &str, code: i32) {
        std::fs::write(self.file(name, "exit"), code.to_string()).expect("write exit file");
    }

    /// Every event line so far.
    pub(crate) fn events(&self) -> Vec<String> {
        std::fs::read_to_string(self.log_path())
            .unwrap_or_default()
            .lines()
            .map(str::to_owned)
            .collect()
    }

    /// The names of the stand-ins that logged an event of `kind` (`"start"`, `"INT"`, ...), in
    /// log order.
    pub(crate) fn who(&self, kind: &str) -> Vec<String> {
        self.events()
            .iter()
            .filter_map(|line| {
                let mut parts = line.split(' ');
                let (name, k) = (parts.next()?, parts.next()?);
                (k == kind).then(|| name.to_owned())
            })
            .collect()
    }

    /// The position of the first event line starting with `start` in the log.
    pub(crate) fn position(&self, start: &str) -> usize {
        let events = self.events();
        events
            .iter()
            .position(|e| e.starts_with(start))
            .unwrap_or_else(|| panic!("{start:?} starts no line of the event log: {events:?}"))
    }

    /// The pid of the newest start of `name`.
    pub(crate) fn pid(&self, name: &str) -> Option<u32> {
        std::fs::read_to_string(self.file(name, "pid"))
            .ok()?
            .trim()
            .parse()
            .ok()
    }

    /// Every pid a stand-in recorded (the newest start of each).
    fn pids(&self) -> Vec<u32> {
        let Ok(entries) = std::fs::read_dir(&self.dir) else {
            return Vec::new();
        };
        entries
            .flatten()
            .filter(|e| e.path().extension().is_some_and(|x| x == "pid"))
            .filter_map(|e| std::fs::read_to_string(e.path()).ok()?.trim().parse().ok())
            .collect()
    }
}

impl Drop for StandIns {
    fn drop(&mut self) {
        // Last resort after a failed test: no stand-in outlives it.
        for pid in self.pids() {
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

/// Whether `pid` runs (and is not a zombie).
pub(crate) fn alive(pid: u32) -> bool {
    Path::new(&format!("/proc/{pid}")).exists()
        && std::fs::read_to_string(format!("/proc/{pid}/stat"))
            .map(|s| !s.contains(") Z "))
            .unwrap_or(false)
}

/// The spec of the stand-in `label` (its binary has the same name): no arguments, ready on
/// `<label>: ready`, restarted by `restart`.
pub(crate) fn spec(label: &'static str, restart: RestartPolicy) -> ProcessSpec {
    ProcessSpec {
        role: if restart == RestartPolicy::Never {
            Role::Executor
        } else {
            Role::Planner
        },
        label,
        binary: label,
        args: Vec::new(),
        ready_prefix: format!("{label}: ready"),
        restart,
        missing_hint: "a test stand-in",
    }
}

/// Polls `done` every millisecond until it holds.
///
/// # Panics
///
/// When it does not within `timeout`, with `what`.
pub(crate) fn wait_until(what: &str, timeout: Duration, mut done: impl FnMut() -> bool) {
    let start = Instant::now();
    while !done() {
        assert!(start.elapsed() < timeout, "no {what} within {timeout:?}");
        std::thread::sleep(Duration::from_millis(1));
    }
}
