//! The `sg-pose-estimator` binary: ready line, SIGTERM exits 0 with the summary, a missing
//! task file exits 1 naming it.

use std::path::Path;
use std::time::Duration;

use sg_ipc::testing::IsolatedPrefix;
use sg_system_tests::Proc;

const SETUP: &str = sg_test_kit::FIG7_SETUP;

fn estimator_binary() -> &'static Path {
    Path::new(env!("CARGO_BIN_EXE_sg-pose-estimator"))
}

#[test]
fn sigterm_exits_cleanly_with_a_summary() {
    let iso = IsolatedPrefix::new("pebin");
    let mut p = Proc::spawn(
        "estimator",
        estimator_binary(),
        &[
            "--setup",
            SETUP,
            "--task",
            sg_test_kit::FIG7_TASK,
            "--iceoryx2-prefix",
            iso.prefix(),
        ],
    );
    p.wait_for_line("sg-pose-estimator: ready", Duration::from_secs(30));
    p.signal("TERM");
    let status = p.wait_exit(Duration::from_secs(10));
    assert!(status.success(), "{status}:\n{}", p.stderr());
    assert!(
        p.stderr()
            .contains("sg-pose-estimator: 0 estimates published, 0 skipped inputs"),
        "{}",
        p.stderr()
    );
}

#[test]
fn a_missing_task_file_is_an_error() {
    let iso = IsolatedPrefix::new("pebad");
    let mut p = Proc::spawn(
        "estimator",
        estimator_binary(),
        &[
            "--setup",
            SETUP,
            "--task",
            "config/tasks/no-such-task.toml",
            "--iceoryx2-prefix",
            iso.prefix(),
        ],
    );
    let status = p.wait_exit(Duration::from_secs(30));
    assert_eq!(status.code(), Some(1), "{}", p.stderr());
    assert!(
        p.stderr().contains("error") && p.stderr().contains("no-such-task.toml"),
        "{}",
        p.stderr()
    );
}
