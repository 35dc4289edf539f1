//! Running the real `sg` binary from the integration tests.

#![allow(dead_code)]

use std::process::{Command, Output};

/// The workspace root (sg-test-kit's): scene paths in the tests are relative to it.
pub use sg_test_kit::workspace;

/// Runs `sg ARGS` in the workspace root, without backtraces.
pub fn sg(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sg"))
        .args(args)
        .current_dir(workspace())
        .env_remove("RUST_BACKTRACE")
        .env_remove("RUST_LIB_BACKTRACE")
        .output()
        .expect("the sg binary runs")
}

/// Runs `sg SUBCOMMAND ARGS`, asserts a clean success (exit 0, nothing on stderr) and returns
/// stdout.
pub fn clean_stdout(subcommand: &str, args: &[&str]) -> String {
    let mut all = vec![subcommand];
    all.extend_from_slice(args);
    let out = sg(&all);
    assert!(
        out.status.success(),
        "sg {all:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.stderr.is_empty(),
        "sg {all:?} wrote to stderr: {:?}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("stdout is UTF-8")
}
