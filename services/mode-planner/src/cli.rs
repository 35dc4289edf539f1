//! The command line of the `sg-mode-planner` binary (parsed here so tests can check it).

use std::time::Duration;

use clap::Parser;
use sg_ipc::{PollFlags, ServiceFlags, TaskFlag};

use crate::service::ServiceOptions;

/// The mode planner: Algorithm 1 on the newest object estimate, one HFVC action per cycle.
#[derive(Debug, Clone, PartialEq, Eq, Parser)]
#[command(name = "sg-mode-planner", version, about)]
pub struct Cli {
    /// `--setup` (the action horizon, the prefix, the task) and the iceoryx2 flags.
    #[command(flatten)]
    pub service: ServiceFlags,
    /// `--task`.
    #[command(flatten)]
    pub task: TaskFlag,
    /// Debug: sleep N ms in every cycle that plans (a slow planner; the servo must not notice).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub plan_delay_ms: u64,
    /// `--poll-interval-us` (default 100).
    #[command(flatten)]
    pub poll: PollFlags<100>,
    /// Print one line per planning cycle, not only changes.
    #[arg(long)]
    pub verbose: bool,
}

impl Cli {
    /// The service options these flags ask for.
    #[must_use]
    pub fn service_options(&self) -> ServiceOptions {
        ServiceOptions {
            plan_delay: Duration::from_millis(self.plan_delay_ms),
            poll_interval: self.poll.interval(),
            verbose: self.verbose,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_flags_parse() {
        let cli = Cli::try_parse_from(["sg-mode-planner", "--setup", "s.toml"]).expect("parses");
        assert_eq!(cli.service_options(), ServiceOptions::default());
        assert_eq!(cli.task.task, None);
        let cli = Cli::try_parse_from([
            "sg-mode-planner",
            "--setup",
            "s.toml",
            "--task",
            "t.toml",
            "--iceoryx2-prefix",
            "p_",
            "--plan-delay-ms",
            "200",
            "--verbose",
        ])
        .expect("parses");
        assert_eq!(
            cli.task.task.as_deref(),
            Some(std::path::Path::new("t.toml"))
        );
        assert_eq!(cli.service.ipc.iceoryx2_prefix.as_deref(), Some("p_"));
        let o = cli.service_options();
        assert_eq!(o.plan_delay, Duration::from_millis(200));
        assert!(o.verbose);
        assert!(Cli::try_parse_from(["sg-mode-planner"]).is_err());
        assert!(
            Cli::try_parse_from(["sg-mode-planner", "--setup", "s", "--plan-delay-ms", "x"])
                .is_err()
        );
    }
}
