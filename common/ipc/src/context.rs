//! The iceoryx2 configuration of one process: built in code, with the run's prefix.

use iceoryx2::config::Config;
use iceoryx2::node::{Node, NodeState};
use iceoryx2::prelude::{
    CallbackProgression, FileName, NodeBuilder, NodeName, SemanticString, SignalHandlingMode,
};
use iceoryx2::service::ipc;

/// Environment variable that sets the iceoryx2 `global.prefix` of every process of a run
/// (tests and the launcher set it for the processes they spawn).
pub const PREFIX_ENV: &str = "SG_IOX2_PREFIX";

/// Longest prefix accepted: iceoryx2 file names are bounded, the prefix leaves room for the rest.
const MAX_PREFIX_LEN: usize = 32;

/// Why an iceoryx2 resource could not be set up.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum IpcError {
    /// The prefix is empty, too long or has a character outside `[A-Za-z0-9_.-]`.
    #[error(
        "invalid iceoryx2 prefix {prefix:?}: use 1 to {MAX_PREFIX_LEN} characters from [A-Za-z0-9_.-]"
    )]
    InvalidPrefix {
        /// The rejected prefix.
        prefix: String,
    },
    /// The node name is not a valid iceoryx2 node name.
    #[error("invalid node name {name:?}")]
    InvalidNodeName {
        /// The rejected name.
        name: String,
    },
    /// iceoryx2 could not create the node.
    #[error("cannot create iceoryx2 node {name:?}: {reason}")]
    NodeCreation {
        /// The node's name.
        name: String,
        /// iceoryx2's reason.
        reason: String,
    },
    /// The signal handler could not be installed (a second handler in the same process).
    #[error("cannot install the Ctrl-C handler: {reason}")]
    SignalHandler {
        /// The `ctrlc` crate's reason.
        reason: String,
    },
}

/// What a dead-node sweep found and removed.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CleanupReport {
    /// Nodes whose process is alive.
    pub alive: usize,
    /// Dead nodes whose stale resources were removed.
    pub removed: usize,
    /// Dead nodes whose resources could not be removed (another process is at it, or an error).
    pub failed: usize,
}

/// The iceoryx2 config of one process: defaults built in code plus the run's `global.prefix`.
#[derive(Debug, Clone)]
pub struct IpcContext {
    config: Config,
    prefix: Option<String>,
}

impl IpcContext {
    /// A context with iceoryx2's built-in defaults and `prefix` (`None`: iceoryx2's default
    /// prefix). No config file is read, whatever lies in `$PWD/config/`.
    ///
    /// # Errors
    ///
    /// [`IpcError::InvalidPrefix`].
    pub fn new(prefix: Option<&str>) -> Result<Self, IpcError> {
        let mut config = Config::default();
        if let Some(p) = prefix {
            check_prefix(p)?;
            config.global.prefix =
                FileName::new(p.as_bytes()).map_err(|_| IpcError::InvalidPrefix {
                    prefix: p.to_owned(),
                })?;
        }
        Ok(Self {
            config,
            prefix: prefix.map(str::to_owned),
        })
    }

    /// The context of a service process: the prefix from `flag` if given, else from the
    /// [`PREFIX_ENV`] environment variable if set and non-empty, else `setup` (the setup file's
    /// `process.iceoryx2_prefix`), else iceoryx2's default.
    ///
    /// # Errors
    ///
    /// [`IpcError::InvalidPrefix`] for the prefix chosen.
    pub fn resolve(flag: Option<&str>, setup: Option<&str>) -> Result<Self, IpcError> {
        let env = std::env::var(PREFIX_ENV).ok().filter(|v| !v.is_empty());
        let chosen = flag.map(str::to_owned).or(env).or(setup.map(str::to_owned));
        Self::new(chosen.as_deref())
    }

    /// The iceoryx2 config to pass to every builder.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The prefix in use (`None`: iceoryx2's default).
    pub fn prefix(&self) -> Option<&str> {
        self.prefix.as_deref()
    }

    /// A node named `name` with this config and `SignalHandlingMode::Disabled`, so Ctrl-C stays
    /// with [`crate::Shutdown`] (iceoryx2's own handler would replace it, RUNTIME.md §0.4).
    ///
    /// # Errors
    ///
    /// [`IpcError::InvalidNodeName`], [`IpcError::NodeCreation`].
    pub fn create_node(&self, name: &str) -> Result<Node<ipc::Service>, IpcError> {
        let node_name = NodeName::new(name).map_err(|_| IpcError::InvalidNodeName {
            name: name.to_owned(),
        })?;
        NodeBuilder::new()
            .name(&node_name)
            .config(&self.config)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| IpcError::NodeCreation {
                name: name.to_owned(),
                reason: format!("{e:?}"),
            })
    }

    /// Removes the stale resources of every dead node under this prefix (a SIGKILLed process
    /// leaves its ports and shared memory behind; a restarted process would then find its
    /// single-writer slot taken). Safe to call while other processes run: live nodes are not
    /// touched. Call at start, before creating services.
    pub fn cleanup_dead_nodes(&self) -> CleanupReport {
        let mut report = CleanupReport::default();
        let listed = Node::<ipc::Service>::list(&self.config, |state| {
            match state {
                NodeState::Alive(_) => report.alive += 1,
                NodeState::Dead(view) => match view.try_remove_stale_resources() {
                    Ok(()) => report.removed += 1,
                    Err(_) => report.failed += 1,
                },
                NodeState::Inaccessible(_) | NodeState::Undefined(_) => report.failed += 1,
            }
            CallbackProgression::Continue
        });
        if listed.is_err() {
            report.failed += 1;
        }
        report
    }
}

/// Checks a prefix: 1 to 32 characters from `[A-Za-z0-9_.-]`.
///
/// # Errors
///
/// [`IpcError::InvalidPrefix`].
pub fn check_prefix(prefix: &str) -> Result<(), IpcError> {
    let ok = !prefix.is_empty()
        && prefix.len() <= MAX_PREFIX_LEN
        && prefix
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'.' | b'-'));
    if ok {
        Ok(())
    } else {
        Err(IpcError::InvalidPrefix {
            prefix: prefix.to_owned(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefixes_are_checked() {
        assert!(IpcContext::new(Some("sg_test_1.a-b")).is_ok());
        for bad in ["", "a/b", "with space", &"x".repeat(33)] {
            assert!(
                matches!(
                    IpcContext::new(Some(bad)),
                    Err(IpcError::InvalidPrefix { .. })
                ),
                "{bad:?}"
            );
        }
    }

    #[test]
    fn the_prefix_lands_in_the_config() {
        let ctx = IpcContext::new(Some("sg_ctx_probe_")).expect("valid");
        assert_eq!(ctx.config().global.prefix.as_bytes(), b"sg_ctx_probe_");
        assert_eq!(ctx.prefix(), Some("sg_ctx_probe_"));
        let default = IpcContext::new(None).expect("default");
        assert_eq!(default.prefix(), None);
        assert_eq!(
            default.config().global.prefix,
            Config::default().global.prefix
        );
    }

    #[test]
    fn a_flag_wins_over_the_setup() {
        let ctx = IpcContext::resolve(Some("from_flag_"), Some("from_setup_")).expect("valid");
        assert_eq!(ctx.prefix(), Some("from_flag_"));
    }
}
