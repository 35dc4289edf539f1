//! The process set of a robot setup: which binaries, with which flags, in which order, and how
//! each one says it is ready (ARCHITECTURE.md §6). Pure: nothing here starts a process.

use std::ffi::OsString;
use std::path::{Path, PathBuf};

use sg_config::{Driver, RobotSetup};

use super::restart::RestartPolicy;

/// What a process is for; fixes its place in the start order and its restart policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Role {
    /// The arm driver or the simulator in its place: owns the clock and moves the arm.
    Driver,
    /// The pose estimator.
    Estimator,
    /// The 500 Hz HFVC executor: commands the arm.
    Executor,
    /// The mode planner.
    Planner,
}

impl Role {
    /// Whether the process moves the arm: its crash ends the run and is never restarted (the
    /// robot is stopped by the controller's command timeout; re-arming is manual, RUNTIME.md
    /// §C.5, §E "Process crash").
    #[must_use]
    pub fn is_motion(self) -> bool {
        matches!(self, Role::Driver | Role::Executor)
    }
}

/// One process of the set.
#[derive(Debug, Clone, PartialEq)]
pub struct ProcessSpec {
    /// Its role.
    pub role: Role,
    /// The log prefix without brackets (`sim`, `driver`, `estimator`, `executor`, `planner`).
    pub label: &'static str,
    /// The binary's file name, looked up in the binary directory (`sg-sim`, ...).
    pub binary: &'static str,
    /// Its arguments.
    pub args: Vec<OsString>,
    /// A stderr line starting with this says the process is ready (`"sg-sim: ready"`).
    pub ready_prefix: String,
    /// What happens when it exits on its own.
    pub restart: RestartPolicy,
    /// Said next to "not found" when the binary is missing.
    pub missing_hint: &'static str,
}

/// What the flags of `sg launch` change in the process set.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SetOptions {
    /// Lockstep simulator, executor on the driver's clock and waiting for the first action;
    /// otherwise the simulator gets `--realtime`, so the world file's `mode` and the
    /// executor's clock can never disagree.
    pub lockstep: bool,
    /// The planner's debug delay per plan (ms).
    pub plan_delay_ms: Option<u64>,
    /// The iceoryx2 prefix every process gets (`None`: iceoryx2's default, no flag passed).
    pub prefix: Option<String>,
    /// The launcher's pid, passed as `--supervisor-pid`: every child stops (as on Ctrl-C) when
    /// the launcher is gone, even killed by SIGKILL (`None`: not passed).
    pub supervisor_pid: Option<u32>,
    /// The simulator's truth trace file (`--trace`; simulation only).
    pub sim_trace: Option<PathBuf>,
}

/// The process set of `setup` (loaded from `setup_path`), in start order: driver (or
/// simulator), pose estimator, executor, planner. Shutdown goes in the reverse order.
#[must_use]
pub fn process_set(
    setup: &RobotSetup,
    setup_path: &Path,
    options: &SetOptions,
) -> Vec<ProcessSpec> {
    let base = |extra: &[&str]| -> Vec<OsString> {
        let mut args: Vec<OsString> = vec!["--setup".into(), setup_path.as_os_str().to_owned()];
        args.extend(extra.iter().map(OsString::from));
        if let Some(prefix) = &options.prefix {
            args.push("--iceoryx2-prefix".into());
            args.push(prefix.into());
        }
        if let Some(pid) = options.supervisor_pid {
            args.push("--supervisor-pid".into());
            args.push(pid.to_string().into());
        }
        args
    };
    let driver = match setup.process.driver {
        Driver::Sim => ProcessSpec {
            role: Role::Driver,
            label: "sim",
            binary: "sg-sim",
            args: {
                let mut args = base(if options.lockstep {
                    &["--lockstep"]
                } else {
                    &["--realtime"]
                });
                if let Some(trace) = &options.sim_trace {
                    args.push("--trace".into());
                    args.push(trace.as_os_str().to_owned());
                }
                args
            },
            ready_prefix: "sg-sim: ready".into(),
            restart: RestartPolicy::Never,
            missing_hint: "build it with `cargo build -p sg-sim`",
        },
        Driver::Ur5e => ProcessSpec {
            role: Role::Driver,
            label: "driver",
            binary: "sg-arm-driver",
            args: base(&[]),
            ready_prefix: "sg-arm-driver: ready".into(),
            restart: RestartPolicy::Never,
            missing_hint: "build it with `cargo build -p sg-arm-driver`",
        },
    };
    let estimator = ProcessSpec {
        role: Role::Estimator,
        label: "estimator",
        binary: "sg-pose-estimator",
        args: base(&[]),
        ready_prefix: "sg-pose-estimator: ready".into(),
        restart: RestartPolicy::restartable(),
        missing_hint: "build it with `cargo build -p sg-pose-estimator`",
    };
    let executor = ProcessSpec {
        role: Role::Executor,
        label: "executor",
        binary: "sg-hfvc-executor",
        args: base(if options.lockstep {
            &["--arm", "--clock", "driver", "--wait-for-action"]
        } else {
            &["--arm"]
        }),
        ready_prefix: "sg-hfvc-executor: ready".into(),
        restart: RestartPolicy::Never,
        missing_hint: "build it with `cargo build -p sg-hfvc-executor`",
    };
    let delay = options.plan_delay_ms.map(|ms| ms.to_string());
    let planner_extra: Vec<&str> = match &delay {
        Some(ms) => vec!["--plan-delay-ms", ms],
        None => Vec::new(),
    };
    let planner = ProcessSpec {
        role: Role::Planner,
        label: "planner",
        binary: "sg-mode-planner",
        args: base(&planner_extra),
        ready_prefix: "sg-mode-planner: ready".into(),
        restart: RestartPolicy::restartable(),
        missing_hint: "build it with `cargo build -p sg-mode-planner`",
    };
    vec![driver, estimator, executor, planner]
}

/// A binary of the set that is not where it should be.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{label}: {} not found ({hint})", path.display())]
pub struct MissingBinary {
    /// The process's label.
    pub label: &'static str,
    /// Where it was looked for.
    pub path: PathBuf,
    /// What to do about it.
    pub hint: &'static str,
}

/// The path of every binary of `set` in `bin_dir`, checked before anything starts, so a
/// missing one fails the launch before a process runs.
///
/// # Errors
///
/// [`MissingBinary`] for the first binary that is not a file there.
pub fn resolve_binaries(
    set: &[ProcessSpec],
    bin_dir: &Path,
) -> Result<Vec<PathBuf>, MissingBinary> {
    set.iter()
        .map(|spec| {
            let path = bin_dir.join(spec.binary);
            if path.is_file() {
                Ok(path)
            } else {
                Err(MissingBinary {
                    label: spec.label,
                    path,
                    hint: spec.missing_hint,
                })
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup(driver: &str) -> RobotSetup {
        let world = if driver == "sim" {
            "world_file = \"w.toml\"\n"
        } else {
            "[ur_rtde]\naddress = \"10.0.0.2\"\n[ft_sensor]\n"
        };
        let text = format!(
            "[task_plane]\norigin_in_base_m = [0.5, 0.0, 0.0]\nx_axis_in_base = [1.0, 0.0, 0.0]\n\
             y_axis_in_base = [0.0, 0.0, 1.0]\n[limits]\nworkspace_min_in_base_m = [0.0, -1.0, 0.0]\n\
             workspace_max_in_base_m = [1.0, 1.0, 1.0]\n[process]\ndriver = \"{driver}\"\n\
             task_file = \"t.toml\"\n{world}"
        );
        RobotSetup::from_toml_str(&text).expect("test setup")
    }

    fn args(spec: &ProcessSpec) -> Vec<String> {
        spec.args
            .iter()
            .map(|a| a.to_string_lossy().into_owned())
            .collect()
    }

    #[test]
    fn sim_set_in_start_order_with_lockstep_flags() {
        let options = SetOptions {
            lockstep: true,
            plan_delay_ms: Some(200),
            prefix: Some("p_".into()),
            supervisor_pid: Some(4242),
            sim_trace: None,
        };
        let set = process_set(&setup("sim"), Path::new("config/s.toml"), &options);
        let roles: Vec<Role> = set.iter().map(|s| s.role).collect();
        assert_eq!(
            roles,
            [Role::Driver, Role::Estimator, Role::Executor, Role::Planner]
        );
        let binaries: Vec<&str> = set.iter().map(|s| s.binary).collect();
        assert_eq!(
            binaries,
            [
                "sg-sim",
                "sg-pose-estimator",
                "sg-hfvc-executor",
                "sg-mode-planner"
            ]
        );
        let p = ["--iceoryx2-prefix", "p_", "--supervisor-pid", "4242"];
        let setup_arg = ["--setup", "config/s.toml"];
        let join = |parts: &[&[&str]]| -> Vec<String> {
            parts
                .iter()
                .flat_map(|p| p.iter().map(|s| (*s).to_owned()))
                .collect()
        };
        assert_eq!(args(&set[0]), join(&[&setup_arg, &["--lockstep"], &p]));
        assert_eq!(args(&set[1]), join(&[&setup_arg, &p]));
        assert_eq!(
            args(&set[2]),
            join(&[
                &setup_arg,
                &["--arm", "--clock", "driver", "--wait-for-action"],
                &p
            ])
        );
        assert_eq!(
            args(&set[3]),
            join(&[&setup_arg, &["--plan-delay-ms", "200"], &p])
        );
        assert_eq!(set[0].ready_prefix, "sg-sim: ready");
        assert_eq!(set[3].ready_prefix, "sg-mode-planner: ready");
    }

    #[test]
    fn realtime_set_without_prefix_passes_no_prefix_flag() {
        let set = process_set(&setup("sim"), Path::new("s.toml"), &SetOptions::default());
        assert_eq!(args(&set[0]), ["--setup", "s.toml", "--realtime"]);
        assert_eq!(args(&set[2]), ["--setup", "s.toml", "--arm"]);
        assert_eq!(args(&set[3]), ["--setup", "s.toml"]);
    }

    #[test]
    fn only_planner_and_estimator_restart() {
        let set = process_set(&setup("sim"), Path::new("s.toml"), &SetOptions::default());
        for spec in &set {
            assert_eq!(
                spec.restart == RestartPolicy::Never,
                spec.role.is_motion(),
                "{}",
                spec.label
            );
        }
    }

    #[test]
    fn ur5e_names_the_arm_driver_and_says_how_to_build_it() {
        let set = process_set(&setup("ur5e"), Path::new("s.toml"), &SetOptions::default());
        assert_eq!(set[0].binary, "sg-arm-driver");
        assert_eq!(set[0].label, "driver");
        let dir = std::env::temp_dir().join(format!("sg_spec_none_{}", std::process::id()));
        let err = resolve_binaries(&set, &dir).expect_err("nothing there");
        assert_eq!(err.label, "driver");
        assert!(
            err.to_string().contains("cargo build -p sg-arm-driver"),
            "{err}"
        );
    }
}
