//! The `sg-sim` binary in lockstep, driven by this test as the executor: it exits 0 after
//! `--max-ticks`, and two runs with the same commands write byte-identical traces.

use std::io::Read;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use sg_geometry::{Pose2, Vector2};
use sg_ipc::testing::IsolatedPrefix;
use sg_msgs::qos;
use sg_sim::command::servo_command;

const TICKS: u64 = 60;

fn spawn(prefix: &str, trace: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_sg-sim"))
        .arg("--setup")
        .arg(sg_test_kit::fig7_setup_path())
        .args(["--lockstep", "--iceoryx2-prefix", prefix, "--max-ticks"])
        .arg(TICKS.to_string())
        .arg("--trace")
        .arg(trace)
        .stderr(Stdio::piped())
        .spawn()
        .expect("sg-sim starts")
}

/// Plays the executor until the simulator exits: answers every state with a flange path that
/// presses into the block and then drags it; returns the simulator's stderr.
fn drive(iso: &IsolatedPrefix, mut child: Child) -> String {
    let plane = sg_test_kit::fig7_plane();
    let node = iso.context().create_node("test-executor").expect("node");
    let states = qos::open::<sg_msgs::ArmState, _>(&node)
        .expect("open")
        .subscriber_builder()
        .create()
        .expect("subscriber");
    let commands = qos::open::<sg_msgs::ArmCommand, _>(&node)
        .expect("open")
        .publisher_builder()
        .create()
        .expect("publisher");
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut answered = 0;
    let status = loop {
        assert!(Instant::now() < deadline, "sg-sim did not finish in time");
        if let Some(status) = child.try_wait().expect("wait") {
            break status;
        }
        let mut newest = None;
        while let Some(sample) = states.receive().expect("receive") {
            newest = Some(*sample.payload());
        }
        match newest {
            Some(state) if state.seq > answered => {
                state.validate().expect("a valid state");
                let k = state.seq as f64;
                let target = Pose2::new(0.0, Vector2::new(-0.0001 * k, 0.099));
                let command = servo_command(&plane, &target, state.seq, state.stamp_ns, state.seq);
                commands.send_copy(command).expect("send");
                answered = state.seq;
            }
            _ => std::thread::sleep(Duration::from_micros(100)),
        }
    };
    let mut stderr = String::new();
    if let Some(mut pipe) = child.stderr.take() {
        pipe.read_to_string(&mut stderr).expect("stderr");
    }
    assert!(status.success(), "sg-sim failed: {status}\n{stderr}");
    stderr
}

#[test]
fn two_lockstep_runs_write_identical_traces_and_exit_cleanly() {
    let dir = std::env::temp_dir().join(format!("sg_sim_binary_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let mut traces = Vec::new();
    for run in 0..2 {
        let iso = IsolatedPrefix::new("simbin");
        let trace = dir.join(format!("run{run}.jsonl"));
        let stderr = drive(&iso, spawn(iso.prefix(), &trace));
        assert!(stderr.contains("sg-sim: ready (lockstep"), "{stderr}");
        assert!(
            stderr.contains(&format!("stopped at tick {TICKS}")),
            "{stderr}"
        );
        traces.push(std::fs::read_to_string(&trace).expect("trace written"));
    }
    let _ = std::fs::remove_dir_all(&dir);
    let lines: Vec<&str> = traces[0].lines().collect();
    assert_eq!(
        lines.len() as u64,
        TICKS + 1,
        "one line per tick, tick 0 included"
    );
    let last: serde_json::Value = serde_json::from_str(lines[lines.len() - 1]).expect("JSON");
    assert_eq!(last["tick"], TICKS);
    // The flange went down 1 mm: the finger presses the block (the letters are there).
    assert_eq!(last["mode"].as_str().map(str::len), Some(3), "{last}");
    assert_eq!(traces[0], traces[1], "lockstep runs are byte-identical");
}
