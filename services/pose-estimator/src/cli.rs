//! The command line of the `sg-pose-estimator` binary (parsed here so tests can check it).

use clap::{Parser, ValueEnum};
use sg_ipc::{PollFlags, ServiceFlags, TaskFlag};

use crate::fusion::DEFAULT_BLEND_GAIN;
use crate::kinematics::Priority;
use crate::service::ServiceOptions;

/// The pose estimator: one `sg/object/estimate` per new `sg/arm/state`, the object moved by the
/// active mode's contact kinematics.
#[derive(Debug, Clone, PartialEq, Parser)]
#[command(name = "sg-pose-estimator", version, about)]
pub struct Cli {
    /// `--setup` (the task plane, the default task and prefix) and the iceoryx2 flags.
    #[command(flatten)]
    pub service: ServiceFlags,
    /// `--task`.
    #[command(flatten)]
    pub task: TaskFlag,
    /// Fuse external object pose measurements (`ObjectEstimate` payloads) from this topic,
    /// e.g. `sg/object/measurement` (default: off).
    #[arg(long, value_name = "NAME")]
    pub measurement_topic: Option<String>,
    /// Complementary blend gain per measurement, in (0, 1].
    #[arg(long, value_name = "K", default_value_t = DEFAULT_BLEND_GAIN)]
    pub measurement_gain: f64,
    /// Which constraints give way when the hand motion is not one the mode allows: the hand's
    /// (the environment is rigid) or all alike (the paper's plain least squares).
    #[arg(long, value_enum, default_value_t = PriorityArg::EnvironmentFirst)]
    pub priority: PriorityArg,
    /// `--poll-interval-us` (default 150).
    #[command(flatten)]
    pub poll: PollFlags<150>,
}

/// `--priority` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PriorityArg {
    /// Environment rows hold exactly, hand rows fitted in what is left, no penetration.
    EnvironmentFirst,
    /// One least-squares problem over all of `N_m`.
    Equal,
}

impl From<PriorityArg> for Priority {
    fn from(p: PriorityArg) -> Self {
        match p {
            PriorityArg::EnvironmentFirst => Priority::EnvironmentFirst,
            PriorityArg::Equal => Priority::Equal,
        }
    }
}

impl Cli {
    /// The service options these flags ask for.
    #[must_use]
    pub fn service_options(&self) -> ServiceOptions {
        ServiceOptions {
            poll_interval: self.poll.interval(),
            measurement_topic: self.measurement_topic.clone(),
            log_modes: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    #[test]
    fn defaults_and_flags_parse() {
        let cli = Cli::try_parse_from(["sg-pose-estimator", "--setup", "s.toml"]).expect("parses");
        assert_eq!(cli.service_options(), ServiceOptions::default());
        assert!(cli.task.task.is_none() && cli.measurement_topic.is_none());
        assert_eq!(cli.priority, PriorityArg::EnvironmentFirst);
        let cli = Cli::try_parse_from([
            "sg-pose-estimator",
            "--setup",
            "s.toml",
            "--task",
            "t.toml",
            "--iceoryx2-prefix",
            "p_",
            "--measurement-topic",
            "sg/object/measurement",
            "--measurement-gain",
            "0.3",
            "--poll-interval-us",
            "0",
            "--priority",
            "equal",
        ])
        .expect("parses");
        let o = cli.service_options();
        assert_eq!(cli.task.task, Some(PathBuf::from("t.toml")));
        assert_eq!(cli.service.ipc.iceoryx2_prefix.as_deref(), Some("p_"));
        assert_eq!(
            o.measurement_topic.as_deref(),
            Some("sg/object/measurement")
        );
        assert!((cli.measurement_gain - 0.3).abs() < 1e-15);
        assert!(o.poll_interval.is_zero());
        assert_eq!(Priority::from(cli.priority), Priority::Equal);
        assert!(Cli::try_parse_from(["sg-pose-estimator"]).is_err());
    }
}
