//! One shutdown flag per process, set by Ctrl-C (SIGINT) or SIGTERM.
//!
//! iceoryx2 nodes are built with `SignalHandlingMode::Disabled` ([`crate::IpcContext`]), so the
//! `ctrlc` handler installed here is the only one (RUNTIME.md §0.4). Loops poll
//! [`Shutdown::requested`] once per tick; it is one relaxed atomic load.

use std::sync::Arc;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::IpcError;

/// A cloneable shutdown flag.
#[derive(Debug, Clone, Default)]
pub struct Shutdown {
    flag: Arc<AtomicBool>,
}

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
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_manual_flag_is_shared_by_its_clones() {
        let a = Shutdown::manual();
        let b = a.clone();
        assert!(!b.requested());
        a.request();
        assert!(b.requested());
    }
}
