//! The service over iceoryx2, in-process, under its own prefix: arm states and an action in,
//! estimates out; a NaN state skipped and counted; an external measurement fused.

use std::time::{Duration, Instant};

mod common;

use common::plane;
use iceoryx2::prelude::ServiceName;
use sg_ipc::testing::IsolatedPrefix;
use sg_msgs::{ArmState, HfvcAction, ObjectEstimate, qos};
use sg_pose_estimator::task_model::TaskModel;
use sg_pose_estimator::{
    Estimator, EstimatorService, EstimatorSettings, MotionRule, ServiceOptions,
};

fn model() -> TaskModel {
    common::block()
}

fn arm(seq: u64, x: f64) -> ArmState {
    common::arm(seq, &common::at(x, 0.1))
}

fn action(letters: &str) -> HfvcAction {
    common::action(1, letters, 0, 2)
}

/// Steps the service until it published (or skipped) a state, within a second.
fn step_until_state(
    service: &mut EstimatorService<TaskModel>,
) -> sg_pose_estimator::service::StepReport {
    let start = Instant::now();
    loop {
        let report = service.step().expect("step");
        if report.published.is_some() || report.skipped.is_some() {
            return report;
        }
        assert!(start.elapsed() < Duration::from_secs(1), "no state arrived");
        std::thread::sleep(Duration::from_micros(100));
    }
}

#[test]
fn states_and_an_action_in_estimates_out() {
    let iso = IsolatedPrefix::new("peipc");
    let estimator =
        Estimator::new(model(), plane(), EstimatorSettings::default(), false).expect("settings");
    let mut service = EstimatorService::create(
        iso.context(),
        estimator,
        ServiceOptions {
            poll_interval: Duration::ZERO,
            log_modes: false,
            ..ServiceOptions::default()
        },
    )
    .expect("service");
    let node = iso.context().create_node("test").expect("node");
    let arm_pub = qos::open::<sg_msgs::ArmState, _>(&node)
        .expect("topic")
        .publisher_builder()
        .create()
        .expect("publisher");
    let action_pub = qos::open::<sg_msgs::HfvcAction, _>(&node)
        .expect("topic")
        .publisher_builder()
        .create()
        .expect("publisher");
    let estimates = qos::open::<sg_msgs::ObjectEstimate, _>(&node)
        .expect("topic")
        .subscriber_builder()
        .create()
        .expect("subscriber");
    let receive = || {
        let start = Instant::now();
        loop {
            if let Some(sample) = estimates.receive().expect("receive") {
                return *sample.payload();
            }
            assert!(start.elapsed() < Duration::from_secs(1), "no estimate");
            std::thread::sleep(Duration::from_micros(100));
        }
    };

    // Before any action: no mode, the object at the task's initial pose.
    arm_pub.send_copy(arm(1, 0.0)).expect("send");
    step_until_state(&mut service);
    let first: ObjectEstimate = receive();
    assert_eq!(
        (first.seq, first.stamp_ns, first.mode_len),
        (1, common::stamp(1), 0)
    );
    assert_eq!(first.object_pose_in_plane, [0.0, 0.05, 0.0]);

    // "llf", then the hand slides left 1 mm per state: the block follows.
    action_pub.send_copy(action("llf")).expect("send");
    for k in 2..=11u64 {
        arm_pub
            .send_copy(arm(k, -0.001 * (k - 1) as f64))
            .expect("send");
        let report = step_until_state(&mut service);
        assert_eq!(
            report.published.map(|u| u.rule),
            Some(MotionRule::Kinematic)
        );
        let e = receive();
        assert_eq!((e.seq, e.stamp_ns, e.stage), (k, common::stamp(k), 2));
        assert_eq!(e.mode_str(), "llf");
        let x = -0.001 * (k - 1) as f64;
        assert!((e.object_pose_in_plane[0] - x).abs() < 1e-12, "{e:?}");
        assert!((e.hand_pose_in_plane[0] - x).abs() < 1e-12);
    }

    // A NaN state is skipped, counted, and answered with no estimate.
    let mut nan = arm(12, -0.02);
    nan.orientation_wxyz_in_base[0] = f64::NAN;
    arm_pub.send_copy(nan).expect("send");
    assert!(step_until_state(&mut service).skipped.is_some());
    assert!(estimates.receive().expect("receive").is_none());
    let counters = service.counters();
    assert_eq!((counters.estimates, counters.skipped_invalid), (11, 1));
    let line = sg_pose_estimator::service::summary_line(counters);
    assert!(
        line.contains("11 estimates published, 1 skipped inputs"),
        "{line}"
    );
}

#[test]
fn an_external_measurement_is_blended_in() {
    let iso = IsolatedPrefix::new("pemeas");
    let topic = "sg/object/measurement";
    let estimator =
        Estimator::new(model(), plane(), EstimatorSettings::default(), true).expect("settings");
    let mut service = EstimatorService::create(
        iso.context(),
        estimator,
        ServiceOptions {
            poll_interval: Duration::ZERO,
            measurement_topic: Some(topic.into()),
            log_modes: false,
        },
    )
    .expect("service");
    let node = iso.context().create_node("test").expect("node");
    let arm_pub = qos::open::<sg_msgs::ArmState, _>(&node)
        .expect("topic")
        .publisher_builder()
        .create()
        .expect("publisher");
    let name = ServiceName::new(topic).expect("name");
    let measurement_pub = qos::latest_value(
        node.service_builder(&name)
            .publish_subscribe::<ObjectEstimate>(),
    )
    .open_or_create()
    .expect("measurement topic")
    .publisher_builder()
    .create()
    .expect("publisher");
    arm_pub.send_copy(arm(1, 0.0)).expect("send");
    let first = step_until_state(&mut service)
        .published
        .expect("published")
        .estimate;
    let measured = ObjectEstimate {
        seq: 1,
        object_pose_in_plane: [0.01, 0.05, 0.0],
        ..first
    };
    measurement_pub.send_copy(measured).expect("send");
    arm_pub.send_copy(arm(2, 0.0)).expect("send");
    let second = step_until_state(&mut service)
        .published
        .expect("published")
        .estimate;
    // Default gain 0.1: a tenth of the way to the measurement.
    assert!(
        (second.object_pose_in_plane[0] - 0.001).abs() < 1e-12,
        "{second:?}"
    );
    assert_eq!(service.counters().measurements, 1);
}
