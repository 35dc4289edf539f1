//! What every service binary does around its service: the flags they share ([`ServiceFlags`]:
//! `--setup` and the iceoryx2 flags [`IpcFlags`]; [`TaskFlag`] for the two that read a task),
//! the start sequence ([`IpcFlags::start`]: context, dead-node cleanup, the
//! shutdown flag) and the exit ([`exit_code`]: the error and its sources on one stderr line).

use std::error::Error;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::{CleanupReport, IpcContext, IpcError, Shutdown};

/// The flags every service binary shares (`#[command(flatten)]` it into the `Cli`): which
/// robot setup it runs, and where its process set is.
#[derive(Debug, Clone, PartialEq, Eq, clap::Args)]
pub struct ServiceFlags {
    /// Robot setup file (`config/<setup>.toml`): rates, limits, the task and world files, the
    /// iceoryx2 prefix.
    #[arg(long, value_name = "SETUP.toml")]
    pub setup: PathBuf,
    /// `--iceoryx2-prefix`, `--supervisor-pid`.
    #[command(flatten)]
    pub ipc: IpcFlags,
}

/// The task flag of the services that read a task (the pose estimator, the mode planner).
#[derive(Debug, Clone, Default, PartialEq, Eq, clap::Args)]
pub struct TaskFlag {
    /// Task file (`config/tasks/*.toml`; default: the setup's `process.task_file`).
    #[arg(long, value_name = "TASK.toml")]
    pub task: Option<PathBuf>,
}

impl TaskFlag {
    /// The task file: the flag's, else `setup_task` (the setup's `process.task_file`).
    pub fn or<'a>(&'a self, setup_task: &'a Path) -> &'a Path {
        self.task.as_deref().unwrap_or(setup_task)
    }
}

/// The polling flag of a service loop, with the service's own default (`DEFAULT_US`): how
/// long the loop sleeps between polls that found nothing new. The defaults differ on purpose
/// (the executor and the planner poll at 100 µs, the estimator at 150 µs), so the default is a
/// parameter of the one flag block.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::Args)]
pub struct PollFlags<const DEFAULT_US: u64> {
    /// Sleep between polls while no new input comes, microseconds (0 spins).
    #[arg(long, value_name = "N", default_value_t = DEFAULT_US)]
    pub poll_interval_us: u64,
}

impl<const DEFAULT_US: u64> PollFlags<DEFAULT_US> {
    /// The sleep between polls.
    pub fn interval(&self) -> std::time::Duration {
        std::time::Duration::from_micros(self.poll_interval_us)
    }
}

/// The iceoryx2 flags of a service binary (part of [`ServiceFlags`]).
#[derive(Debug, Clone, Default, PartialEq, Eq, clap::Args)]
pub struct IpcFlags {
    /// iceoryx2 `global.prefix` (default: $SG_IOX2_PREFIX, then the setup's
    /// `process.iceoryx2_prefix`, then iceoryx2's default).
    #[arg(long, value_name = "P")]
    pub iceoryx2_prefix: Option<String>,
    /// Stop (as on Ctrl-C) as soon as this process is no longer a child of PID: `sg launch`
    /// passes its own pid, so its children stop when it dies, even by SIGKILL.
    #[arg(long, value_name = "PID")]
    pub supervisor_pid: Option<u32>,
}

/// A started process: its iceoryx2 context, what the dead-node sweep did, the shutdown flag.
#[derive(Debug)]
pub struct Started {
    /// The context of every node the process creates.
    pub context: IpcContext,
    /// The dead-node sweep done before any node was created.
    pub cleanup: CleanupReport,
    /// Set by Ctrl-C or SIGTERM.
    pub shutdown: Shutdown,
}

impl IpcFlags {
    /// The context these flags select, with `setup_prefix` (the setup's
    /// `process.iceoryx2_prefix`) as the fallback ([`IpcContext::resolve`]).
    ///
    /// # Errors
    ///
    /// [`IpcError::InvalidPrefix`].
    pub fn context(&self, setup_prefix: Option<&str>) -> Result<IpcContext, IpcError> {
        IpcContext::resolve(self.iceoryx2_prefix.as_deref(), setup_prefix)
    }

    /// The start of a service process: [`Self::context`], then
    /// [`IpcContext::cleanup_dead_nodes`] (a restarted process finds its ports free), then
    /// [`Shutdown::install`], watching the supervisor when `--supervisor-pid` is given.
    ///
    /// # Errors
    ///
    /// [`IpcError::InvalidPrefix`], [`IpcError::SignalHandler`].
    pub fn start(&self, setup_prefix: Option<&str>) -> Result<Started, IpcError> {
        let context = self.context(setup_prefix)?;
        let cleanup = context.cleanup_dead_nodes();
        let shutdown = Shutdown::install()?;
        if let Some(pid) = self.supervisor_pid {
            shutdown.watch_parent(pid)?;
        }
        Ok(Started {
            context,
            cleanup,
            shutdown,
        })
    }
}

/// The exit of a service binary's `main`: success, or `NAME: error: E: SOURCE: SOURCE…` on one
/// stderr line (every source of the chain) and failure.
pub fn exit_code(name: &str, result: Result<(), Box<dyn Error>>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            crate::say!("{}", error_line(name, e.as_ref()));
            ExitCode::FAILURE
        }
    }
}

/// The line [`exit_code`] prints for `e`.
#[must_use]
pub fn error_line(name: &str, e: &dyn Error) -> String {
    let mut message = format!("{name}: error: {e}");
    let mut source = e.source();
    while let Some(s) = source {
        message.push_str(&format!(": {s}"));
        source = s.source();
    }
    message
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, clap::Parser)]
    struct Cli {
        #[command(flatten)]
        ipc: IpcFlags,
    }

    #[derive(Debug, thiserror::Error)]
    #[error("outer")]
    struct Outer(#[source] IpcError);

    #[test]
    fn the_error_line_names_every_source() {
        let e = Outer(IpcError::InvalidPrefix {
            prefix: "a/b".to_owned(),
        });
        assert_eq!(
            error_line("sg-x", &e),
            format!("sg-x: error: outer: {}", e.0)
        );
    }

    #[test]
    fn the_prefix_flag_parses() {
        use clap::Parser as _;
        let cli = Cli::try_parse_from(["x", "--iceoryx2-prefix", "p_", "--supervisor-pid", "42"])
            .expect("parses");
        assert_eq!(cli.ipc.iceoryx2_prefix.as_deref(), Some("p_"));
        assert_eq!(cli.ipc.supervisor_pid, Some(42));
        let cli = Cli::try_parse_from(["x"]).expect("parses");
        assert_eq!(cli.ipc, IpcFlags::default());
        let ctx = IpcFlags::default()
            .context(Some("sg_flag_test_"))
            .expect("valid prefix");
        if std::env::var(crate::PREFIX_ENV)
            .ok()
            .is_none_or(|v| v.is_empty())
        {
            assert_eq!(ctx.prefix(), Some("sg_flag_test_"));
        }
    }
}
