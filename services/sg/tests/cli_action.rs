//! `sg action publish` and `sg executor arm` over real iceoryx2: the action `sg plan` selects
//! for the Fig. 7 block arrives on `sg/plan/action` with the scene's characteristic length, and
//! a subscriber that starts late still gets it.

mod common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{clean_stdout, sg, workspace};
use sg_ipc::testing::IsolatedPrefix;
use sg_msgs::{ExecutorRequest, HfvcAction, RequestKind, qos};

/// Polls `receive` until it yields a sample or `timeout` passes.
fn wait_for<T>(timeout: Duration, mut receive: impl FnMut() -> Option<T>) -> Option<T> {
    let start = Instant::now();
    while start.elapsed() < timeout {
        if let Some(v) = receive() {
            return Some(v);
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    None
}

#[test]
fn the_planned_sff_action_arrives_with_its_characteristic_length() {
    let plan = clean_stdout("plan", &["config/scenes/finger_block_sff.json"]);
    let dir = std::env::temp_dir().join(format!("sg_cli_action_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let plan_path = dir.join("plan.json");
    std::fs::write(&plan_path, &plan).expect("write plan");
    let planned: serde_json::Value = serde_json::from_str(&plan).expect("plan JSON");
    let hfvc = &planned["selected"]["hfvc"];

    let iso = IsolatedPrefix::new("action");
    let mut child = Command::new(env!("CARGO_BIN_EXE_sg"))
        .args(["action", "publish"])
        .arg(&plan_path)
        .args(["--valid-for-s", "5", "--stage", "2", "--duration-s", "20"])
        .args(["--iceoryx2-prefix", iso.prefix()])
        .current_dir(workspace())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn sg action publish");

    // Subscribe only after the publisher has sent: the sample must come from history.
    std::thread::sleep(Duration::from_millis(300));
    let received = {
        let node = iso.context().create_node("test_executor").expect("node");
        let service = qos::open::<sg_msgs::HfvcAction, _>(&node).expect("open");
        let subscriber = service.subscriber_builder().create().expect("subscriber");
        wait_for(Duration::from_secs(10), || {
            subscriber.receive().expect("receive").map(|s| *s.payload())
        })
    };
    let _ = child.kill();
    let _ = child.wait();
    let action: HfvcAction = received.expect("the action arrives from history");
    action.validate().expect("valid on the wire");
    assert_eq!(action.mode_str(), "sff");
    assert_eq!(action.characteristic_length_m, 0.15);
    assert_eq!(action.stage, 2);
    assert_eq!(action.valid_for_ns, 5_000_000_000);
    assert_eq!(action.seq, 1);
    assert_eq!(u64::from(action.n_af), hfvc["n_af"].as_u64().expect("n_af"));
    for (i, row) in action.r_a.iter().enumerate() {
        for (j, &v) in row.iter().enumerate() {
            assert_eq!(
                v,
                hfvc["R_a"][i][j].as_f64().expect("R_a entry"),
                "R_a[{i}][{j}]"
            );
        }
    }
    assert_eq!(action.eta_af[0], -15.0);
    assert_eq!(action.w_av[0], hfvc["w_av"][0].as_f64().expect("w_av"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_arm_request_reaches_a_subscriber() {
    let iso = IsolatedPrefix::new("arm");
    let node = iso.context().create_node("test_executor").expect("node");
    let service = qos::open::<sg_msgs::ExecutorRequest, _>(&node).expect("open");
    let subscriber = service.subscriber_builder().create().expect("subscriber");
    let before = sg_ipc::monotonic_now_ns();
    // A sample lives in its publisher's memory: read it while `sg executor arm` lingers.
    let mut child = Command::new(env!("CARGO_BIN_EXE_sg"))
        .args(["executor", "arm", "--iceoryx2-prefix", iso.prefix()])
        .current_dir(workspace())
        .stdout(Stdio::null())
        .spawn()
        .expect("spawn sg executor arm");
    let request = wait_for(Duration::from_secs(5), || {
        subscriber.receive().expect("receive").map(|s| *s.payload())
    });
    let status = child.wait().expect("sg executor arm exits");
    assert!(status.success());
    let request: ExecutorRequest = request.expect("the request arrives");
    assert_eq!(request.kind(), Ok(RequestKind::Arm));
    assert!(request.stamp_ns >= before);
}

#[test]
fn a_plan_without_a_selected_mode_is_refused() {
    let dir = std::env::temp_dir().join(format!("sg_cli_action_none_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("none.json");
    std::fs::write(
        &path,
        r#"{"scene": "x", "characteristic_length": 0.1, "status": "no_feasible_mode", "selected": null}"#,
    )
    .expect("write");
    let out = sg(&["action", "publish", path.to_str().expect("utf-8 path")]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("selected no mode"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}
