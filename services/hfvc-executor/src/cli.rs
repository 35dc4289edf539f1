//! The command line of the `sg-hfvc-executor` binary (parsed here so tests can check it).

use std::time::Duration;

use clap::{Parser, ValueEnum};
use sg_ipc::{PollFlags, ServiceFlags};

use crate::service::{ClockSource, ServiceOptions};

/// The 500 Hz HFVC executor: answers every `ArmState` with one `ArmCommand`.
#[derive(Debug, Clone, PartialEq, Parser)]
#[command(name = "sg-hfvc-executor", version, about)]
pub struct Cli {
    /// `--setup` and the iceoryx2 flags.
    #[command(flatten)]
    pub service: ServiceFlags,
    /// Tick clock: CLOCK_MONOTONIC, or the newest ArmState's stamp (lockstep simulator).
    #[arg(long, value_enum, default_value_t = ClockArg::Monotonic)]
    pub clock: ClockArg,
    /// Armed at start (otherwise wait for an Arm request on sg/executor/request).
    #[arg(long)]
    pub arm: bool,
    /// Lockstep with the planner (simulation): answer no state until the first valid action
    /// has arrived, nor, while the planner is planning, after the newest action expired (up to
    /// --planner-wait-s of wall time per expired action).
    #[arg(long)]
    pub wait_for_action: bool,
    /// With --wait-for-action: the longest wait for a fresh action once the newest expired (s).
    #[arg(long, value_name = "S", default_value_t = 10.0, value_parser = positive_seconds)]
    pub planner_wait_s: f64,
    /// `--poll-interval-us` (default 100).
    #[command(flatten)]
    pub poll: PollFlags<100>,
    /// Shut down (hold, then Stop) after answering N states.
    #[arg(long, value_name = "N")]
    pub max_ticks: Option<u64>,
}

/// `--clock` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ClockArg {
    /// CLOCK_MONOTONIC.
    Monotonic,
    /// The newest ArmState's stamp_ns.
    Driver,
}

impl Cli {
    /// The service options these flags ask for.
    #[must_use]
    pub fn service_options(&self) -> ServiceOptions {
        ServiceOptions {
            clock: match self.clock {
                ClockArg::Monotonic => ClockSource::Monotonic,
                ClockArg::Driver => ClockSource::Driver,
            },
            arm_at_start: self.arm,
            wait_for_action: self.wait_for_action,
            planner_wait: Duration::from_secs_f64(self.planner_wait_s),
            poll_interval: self.poll.interval(),
            max_ticks: self.max_ticks,
        }
    }
}

/// A finite, positive number of seconds below a day.
fn positive_seconds(text: &str) -> Result<f64, String> {
    let value: f64 = text
        .parse()
        .map_err(|e| format!("not a number of seconds: {e}"))?;
    if value.is_finite() && value > 0.0 && value <= 86_400.0 {
        Ok(value)
    } else {
        Err(format!(
            "must be a positive number of seconds up to a day, got {value}"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_flags_parse() {
        let cli = Cli::try_parse_from(["sg-hfvc-executor", "--setup", "s.toml"]).expect("parses");
        assert_eq!(cli.service_options(), ServiceOptions::default());
        let cli = Cli::try_parse_from([
            "sg-hfvc-executor",
            "--setup",
            "s.toml",
            "--iceoryx2-prefix",
            "p_",
            "--clock",
            "driver",
            "--arm",
            "--wait-for-action",
            "--poll-interval-us",
            "0",
            "--max-ticks",
            "7",
            "--planner-wait-s",
            "2.5",
        ])
        .expect("parses");
        let o = cli.service_options();
        assert_eq!(cli.service.ipc.iceoryx2_prefix.as_deref(), Some("p_"));
        assert_eq!(o.clock, ClockSource::Driver);
        assert!(o.arm_at_start && o.wait_for_action);
        assert!(o.poll_interval.is_zero());
        assert_eq!(o.max_ticks, Some(7));
        assert_eq!(o.planner_wait, Duration::from_millis(2500));
        for bad in ["0", "-1", "nan", "x"] {
            assert!(
                Cli::try_parse_from([
                    "sg-hfvc-executor",
                    "--setup",
                    "s.toml",
                    "--planner-wait-s",
                    bad
                ])
                .is_err(),
                "{bad}"
            );
        }
        assert!(Cli::try_parse_from(["sg-hfvc-executor"]).is_err());
    }
}
