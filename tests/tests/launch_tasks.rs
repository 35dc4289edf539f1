//! The whole process set through `sg launch`, lockstep, each test under its own
//! iceoryx2 prefix: the block slide and the four-stage cube flip reach their goals by the
//! simulator's truth with no executor fault and the planned modes observed, and a planner
//! SIGKILLed mid-task makes the executor hold, is restarted by the launcher, and the task still
//! completes, and a lockstep task is reproducible bit for bit. (The block pivot runs in
//! services/sg/tests/cli_launch.rs.)

use std::time::{Duration, Instant};

use serde_json::Value;
use sg_ipc::testing::IsolatedPrefix;
use sg_msgs::{ExecutorState, ExecutorStatus, HoldReason, qos};
use sg_system_tests::{Proc, TempDir, binary};

/// Runs `sg launch SETUP --lockstep --until-done` and returns the process (still running).
fn launch(setup: &str, iso: &IsolatedPrefix, summary: &str) -> Proc {
    Proc::spawn(
        "launch",
        &binary("sg"),
        &[
            "launch",
            setup,
            "--lockstep",
            "--until-done",
            "--summary-json",
            summary,
            "--timeout-s",
            "300",
            "--iceoryx2-prefix",
            iso.prefix(),
        ],
    )
}

/// Reads the summary and checks what every successful task must show.
fn assert_task_done(summary: &str, stages: u64) -> Value {
    let json: Value = serde_json::from_str(&std::fs::read_to_string(summary).expect("summary"))
        .expect("summary JSON");
    assert_eq!(json["success"], true, "{json:#}");
    assert_eq!(json["stages"]["total"], stages, "{json:#}");
    assert_eq!(json["stages"]["completed"], stages, "{json:#}");
    let position = json["final_position_error_m"]
        .as_f64()
        .expect("position error");
    let angle = json["final_angle_error_rad"].as_f64().expect("angle error");
    eprintln!(
        "final error by truth: {:.2} mm, {:.2}°; modes {}",
        position * 1e3,
        angle.to_degrees(),
        json["modes"]
    );
    assert!(position <= 0.005, "{json:#}");
    assert!(angle <= 3f64.to_radians(), "{json:#}");
    assert_eq!(json["faults"].as_array().map(Vec::len), Some(0), "{json:#}");
    for stage in json["stages"]["per_stage"].as_array().expect("per stage") {
        let fraction = stage["mode_match_fraction"].as_f64().expect("fraction");
        assert!(fraction >= 0.95, "stage {stage}: {json:#}");
    }
    json
}

#[test]
fn the_block_slides_to_its_goal() {
    let dir = TempDir::new("slide");
    let iso = IsolatedPrefix::new("slide");
    let summary = dir.file("summary.json");
    let summary = summary.to_str().expect("utf-8");
    let mut run = launch("config/sim-finger-block-slide.toml", &iso, summary);
    let status = run.wait_exit(Duration::from_secs(400));
    assert!(status.success(), "{status}\n{}", run.stderr());
    let json = assert_task_done(summary, 1);
    assert_eq!(json["modes"][0]["mode"], "llf", "{json:#}");
}

#[test]
fn the_cube_flip_completes_all_four_stages() {
    let dir = TempDir::new("flip");
    let iso = IsolatedPrefix::new("flip");
    let summary = dir.file("summary.json");
    let summary = summary.to_str().expect("utf-8");
    let mut run = launch("config/sim-cube-flip.toml", &iso, summary);
    let status = run.wait_exit(Duration::from_secs(400));
    assert!(status.success(), "{status}\n{}", run.stderr());
    assert_task_done(summary, 4);
}

/// The pid the launcher logged for `label` ("[launch] planner started (pid N)").
fn logged_pid(stderr: &str, label: &str) -> Option<u32> {
    stderr
        .lines()
        .filter(|l| l.contains(&format!("{label} started (pid ")))
        .filter_map(|l| l.split("(pid ").nth(1))
        .filter_map(|rest| rest.split(')').next())
        .filter_map(|pid| pid.trim().parse().ok())
        .next_back()
}

#[test]
fn a_planner_killed_mid_task_is_restarted_and_the_task_completes() {
    let dir = TempDir::new("kill_planner");
    let iso = IsolatedPrefix::new("kplan");
    let summary = dir.file("summary.json");
    let summary = summary.to_str().expect("utf-8");
    let mut run = launch("config/sim-cube-flip.toml", &iso, summary);
    run.wait_for_line("planner ready", Duration::from_secs(120));

    let node = iso.context().create_node("test_observer").expect("node");
    let status_topic =
        qos::open::<sg_msgs::ExecutorStatus, _>(&node).expect("open executor status");
    let subscriber = status_topic
        .subscriber_builder()
        .create()
        .expect("subscriber");
    let newest = || -> Option<ExecutorStatus> {
        let mut newest = None;
        while let Ok(Some(s)) = subscriber.receive() {
            newest = Some(*s.payload());
        }
        newest
    };
    // Let the task run a while: the executor is running an action.
    let start = Instant::now();
    loop {
        if newest().is_some_and(|s| s.state == ExecutorState::Running.as_u8()) {
            break;
        }
        assert!(start.elapsed() < Duration::from_secs(60), "never running");
        std::thread::sleep(Duration::from_millis(2));
    }
    std::thread::sleep(Duration::from_secs(2));
    let pid = logged_pid(&run.stderr(), "planner").expect("the launcher logs the planner's pid");
    let killed = std::process::Command::new("kill")
        .args(["-KILL", &pid.to_string()])
        .status()
        .expect("run kill");
    assert!(killed.success());

    // The executor holds: in lockstep the world waits for the planner (PlannerBehind) while it
    // restarts; past the grace of that wait the action's horizon passes (ActionExpired).
    let start = Instant::now();
    let held = loop {
        if let Some(s) = newest()
            && s.state == ExecutorState::Holding.as_u8()
            && (s.hold_reason == HoldReason::PlannerBehind.as_u8()
                || s.hold_reason == HoldReason::ActionExpired.as_u8())
        {
            break true;
        }
        if start.elapsed() > Duration::from_secs(30) {
            break false;
        }
        std::thread::sleep(Duration::from_micros(500));
    };
    assert!(
        held,
        "the executor did not hold after the planner died\n{}",
        run.stderr()
    );

    let status = run.wait_exit(Duration::from_secs(400));
    assert!(status.success(), "{status}\n{}", run.stderr());
    let json = assert_task_done(summary, 4);
    let restarts = json["restarts"].as_array().expect("restarts");
    assert!(
        restarts.iter().any(|r| r["process"] == "planner"),
        "the launcher restarted the planner: {json:#}"
    );
}

#[test]
fn a_lockstep_task_is_reproducible_bit_for_bit() {
    // The whole pipeline in step (the executor answers a state only once the planner has
    // consumed its estimate; the world stands still once the task is done): two runs of the
    // Fig. 7 pivot through `sg launch` write byte-identical truth traces, whatever the load.
    let dir = TempDir::new("repro");
    let mut traces = Vec::new();
    for run in 0..2 {
        let iso = IsolatedPrefix::new(&format!("repro{run}"));
        let trace = dir.file(&format!("truth{run}.jsonl"));
        let summary = dir.file(&format!("summary{run}.json"));
        let mut launch = Proc::spawn(
            "launch",
            &binary("sg"),
            &[
                "launch",
                sg_test_kit::FIG7_SETUP,
                "--lockstep",
                "--until-done",
                "--sim-trace",
                trace.to_str().expect("utf-8"),
                "--summary-json",
                summary.to_str().expect("utf-8"),
                "--timeout-s",
                "300",
                "--iceoryx2-prefix",
                iso.prefix(),
            ],
        );
        let status = launch.wait_exit(Duration::from_secs(400));
        assert!(status.success(), "{status}\n{}", launch.stderr());
        assert_task_done(summary.to_str().expect("utf-8"), 1);
        traces.push(std::fs::read(&trace).expect("trace"));
    }
    assert!(traces[0].len() > 1000, "{} bytes", traces[0].len());
    assert!(
        traces[0] == traces[1],
        "the two runs' truth traces differ ({} and {} bytes)",
        traces[0].len(),
        traces[1].len()
    );
}
