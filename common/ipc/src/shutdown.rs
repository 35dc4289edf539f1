//! One shutdown flag per process, set by Ctrl-C (SIGINT) or SIGTERM, or by the death of the
//! supervisor.
//!
//! iceoryx2 nodes are built with `SignalHandlingMode::Disabled` ([`crate::IpcContext`]), so the
//! `ctrlc` handler installed here is the only one (RUNTIME.md §0.4). Loops poll
//! [`Shutdown::requested`] once per tick; it is one relaxed atomic load.
//!
//! A supervised process ([`Shutdown::watch_parent`]) also stops when `sg launch` dies, even by
//! SIGKILL, which no handler sees: its children run in their own process groups (so a
//! terminal's Ctrl-C reaches only the launcher), and an orphaned executor or simulator would
//! otherwise run on with nobody to stop it and hold its iceoryx2 ports against a relaunch.

use std::sync::Arc;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use crate::IpcError;

/// A cloneable shutdown flag.
#[derive(Debug, Clone, Default)]
pub struct Shutdown {
    flag: Arc<AtomicBool>,
}

/// How often [`Shutdown::watch_parent`] looks at the parent: well inside the 50 ms in which a
/// child must notice its supervisor's death.
pub const PARENT_POLL: Duration = Duration::from_millis(10);

/// The process-wide flag the signal handler sets (`ctrlc` allows one handler per process).
static PROCESS_FLAG: OnceLock<Result<Shutdown, IpcError>> = OnceLock::new();

impl Shutdown {
    /// The process's flag, installing the Ctrl-C / SIGTERM handler on first use.
    ///
    /// # Errors
    ///
    /// [`IpcError::SignalHandler`] when another handler was installed behind our back.
    pub fn install() -> Result<Self, IpcError> {
        PROCESS_FLAG
            .get_or_init(|| {
                let shutdown = Shutdown::default();
                let flag = Arc::clone(&shutdown.flag);
                ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
                    .map(|()| shutdown)
                    .map_err(|e| IpcError::SignalHandler {
                        reason: e.to_string(),
                    })
            })
            .clone()
    }

    /// A flag no signal sets: for in-process tests, set it with [`Shutdown::request`].
    pub fn manual() -> Self {
        Self::default()
    }

    /// Whether shutdown was requested.
    pub fn requested(&self) -> bool {
        self.flag.load(Ordering::Relaxed)
    }

    /// Requests shutdown (as a signal would).
    pub fn request(&self) {
        self.flag.store(true, Ordering::Relaxed);
    }

    /// Requests shutdown as soon as this process is no longer a child of `supervisor_pid`
    /// (the supervisor died and the process was re-parented), checked every [`PARENT_POLL`]
    /// by a background thread. If the parent is already another process, at once.
    ///
    /// # Errors
    ///
    /// [`IpcError::SignalHandler`] when the watcher thread cannot be started.
    pub fn watch_parent(&self, supervisor_pid: u32) -> Result<(), IpcError> {
        let flag = Arc::clone(&self.flag);
        std::thread::Builder::new()
            .name("parent-watch".to_owned())
            .spawn(move || {
                loop {
                    let parent = std::os::unix::process::parent_id();
                    if parent != supervisor_pid {
                        // The flag first: the log line may go to a pipe nobody reads anymore.
                        flag.store(true, Ordering::Relaxed);
                        tracing::warn!(
                            "the supervisor (pid {supervisor_pid}) is gone (parent now pid \
                             {parent}): stopping as on Ctrl-C"
                        );
                        return;
                    }
                    std::thread::sleep(PARENT_POLL);
                }
            })
            .map(|_| ())
            .map_err(|e| IpcError::SignalHandler {
                reason: format!("cannot start the parent watch: {e}"),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_parent_that_is_not_ours_requests_shutdown_at_once() {
        let ours = Shutdown::manual();
        ours.watch_parent(std::os::unix::process::parent_id())
            .expect("thread");
        let orphaned = Shutdown::manual();
        // pid 0 is never a parent.
        orphaned.watch_parent(0).expect("thread");
        let start = std::time::Instant::now();
        while !orphaned.requested() && start.elapsed() < Duration::from_secs(5) {
            std::thread::sleep(Duration::from_millis(1));
        }
        assert!(orphaned.requested());
        assert!(!ours.requested(), "our real parent is alive");
    }

    #[test]
    fn a_manual_flag_is_shared_by_its_clones() {
        let a = Shutdown::manual();
        let b = a.clone();
        assert!(!b.requested());
        a.request();
        assert!(b.requested());
    }
}
