//! The operator's runtime commands: `sg action publish` (one fixed HFVC action for the servo
//! half, without the planner) and `sg executor arm|disarm` (requests to a running executor).

use std::path::PathBuf;
use std::time::Duration;

use sg_msgs::RequestKind;
use thiserror::Error;

use crate::action_file::{ActionFileError, load_action};
use crate::publish::{PublishError, PublishOptions, publish_action, send_executor_request};

/// Where the runtime subcommands find the process set: the iceoryx2 prefix.
#[derive(Debug, Clone, clap::Args)]
pub struct IpcArgs {
    #[command(flatten)]
    ipc: sg_ipc::IpcFlags,
    /// Robot setup whose `process.iceoryx2_prefix` to use.
    #[arg(long)]
    setup: Option<PathBuf>,
}

/// `sg action …`.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum ActionCommand {
    /// Publish one fixed action (the `selected` block of `sg plan` output, or such a block
    /// with its own `characteristic_length`) until Ctrl-C, so the servo half runs without
    /// the planner.
    Publish {
        /// Action file: `sg plan` JSON output, or its `selected` block.
        action: PathBuf,
        /// Validity horizon stamped on the action (s); past it the executor holds.
        #[arg(long, default_value_t = 10.0)]
        valid_for_s: f64,
        /// Task stage to stamp on the action.
        #[arg(long, default_value_t = 0)]
        stage: u32,
        /// Override the file's characteristic length L (m).
        #[arg(long)]
        characteristic_length: Option<f64>,
        /// Re-send a freshly stamped copy at this rate (Hz); default: send once and keep it
        /// available to late subscribers.
        #[arg(long)]
        repeat_hz: Option<f64>,
        /// Stop after this many seconds (default: until Ctrl-C).
        #[arg(long)]
        duration_s: Option<f64>,
        /// Where the process set is.
        #[command(flatten)]
        ipc: IpcArgs,
    },
}

/// `sg executor …`.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum ExecutorCommand {
    /// Arm the executor, or re-arm it after a latched fault.
    Arm {
        /// Where the process set is.
        #[command(flatten)]
        ipc: IpcArgs,
    },
    /// Disarm the executor: it holds and goes idle.
    Disarm {
        /// Where the process set is.
        #[command(flatten)]
        ipc: IpcArgs,
    },
}

/// Why an operator command did nothing (or stopped).
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum OperatorError {
    /// A flag's value is out of range.
    #[error("{0}")]
    Flag(String),
    /// The robot setup named by `--setup` could not be read.
    #[error(transparent)]
    Setup(#[from] sg_config::ConfigError),
    /// The iceoryx2 prefix or the signal handler.
    #[error(transparent)]
    Ipc(#[from] sg_ipc::IpcError),
    /// The action file.
    #[error(transparent)]
    ActionFile(#[from] ActionFileError),
    /// Publishing or sending failed.
    #[error(transparent)]
    Publish(#[from] PublishError),
}

impl IpcArgs {
    fn context(&self) -> Result<sg_ipc::IpcContext, OperatorError> {
        let setup_prefix = match &self.setup {
            Some(path) => sg_config::load_robot_setup(path)?.process.iceoryx2_prefix,
            None => None,
        };
        Ok(self.ipc.context(setup_prefix.as_deref())?)
    }
}

/// A duration in seconds from the command line: finite and positive.
fn seconds(name: &str, value: f64) -> Result<Duration, OperatorError> {
    if value.is_finite() && value > 0.0 && value < 1e9 {
        Ok(Duration::from_secs_f64(value))
    } else {
        Err(OperatorError::Flag(format!(
            "--{name} must be a positive number of seconds, got {}",
            sg_geometry::compact(value)
        )))
    }
}

/// `sg action publish …`: sends the action until Ctrl-C (or `--duration-s`).
///
/// # Errors
/// [`OperatorError`]: a bad flag or file, or iceoryx2.
pub fn run_action(command: &ActionCommand) -> Result<String, OperatorError> {
    let ActionCommand::Publish {
        action,
        valid_for_s,
        stage,
        characteristic_length,
        repeat_hz,
        duration_s,
        ipc,
    } = command;
    let valid_for = seconds("valid-for-s", *valid_for_s)?;
    let duration = duration_s.map(|d| seconds("duration-s", d)).transpose()?;
    if let Some(hz) = *repeat_hz
        && !(hz.is_finite() && hz > 0.0)
    {
        return Err(OperatorError::Flag(format!(
            "--repeat-hz must be positive, got {}",
            sg_geometry::compact(hz)
        )));
    }
    let spec = load_action(
        action,
        valid_for.as_nanos() as u64,
        *stage,
        *characteristic_length,
    )?;
    let ctx = ipc.context()?;
    let shutdown = sg_ipc::Shutdown::install()?;
    sg_ipc::say!(
        "sg action publish: mode {} (n_af {}, n_av {}), valid {} s, prefix {}",
        spec.action.mode_str(),
        spec.action.n_af,
        spec.action.n_av,
        valid_for.as_secs_f64(),
        ctx.prefix().unwrap_or("(iceoryx2 default)")
    );
    let options = PublishOptions {
        repeat_hz: *repeat_hz,
        duration,
    };
    let summary = publish_action(&ctx, &spec.action, &options, &shutdown)?;
    Ok(format!("sent {} action sample(s)", summary.sent))
}

/// `sg executor arm|disarm`: sends the request once (and lingers so it is received).
///
/// # Errors
/// [`OperatorError`]: a bad setup, or iceoryx2.
pub fn run_executor(command: &ExecutorCommand) -> Result<String, OperatorError> {
    let (kind, ipc) = match command {
        ExecutorCommand::Arm { ipc } => (RequestKind::Arm, ipc),
        ExecutorCommand::Disarm { ipc } => (RequestKind::Disarm, ipc),
    };
    let ctx = ipc.context()?;
    send_executor_request(&ctx, kind, Duration::from_millis(500))?;
    Ok(format!("sent {kind:?} request"))
}
