//! Over real iceoryx2: round trip of an action with the shared QoS on both ends, latest-value
//! behaviour with a subscriber that never reads, the type names and QoS a service is created
//! with, and the single-writer rule.

mod common;

use std::time::{Duration, Instant};

use common::{Isolated, hfvc_action};
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use sg_msgs::qos::{self, Topic};
use sg_msgs::{
    ArmCommand, ArmState, ExecutorRequest, ExecutorStatus, FtSample, HfvcAction, ObjectEstimate,
    PlannerStatus, SimTruth, services,
};

#[test]
fn action_round_trip_over_ipc() {
    let iso = Isolated::new("msgs");
    {
        let planner = common::node::<ipc::Service>(&iso);
        let executor = common::node::<ipc::Service>(&iso);
        let pub_side = qos::open::<sg_msgs::HfvcAction, _>(&planner).expect("planner opens");
        let sub_side = qos::open::<sg_msgs::HfvcAction, _>(&executor).expect("executor opens");
        let publisher = pub_side.publisher_builder().create().expect("publisher");
        let subscriber = sub_side.subscriber_builder().create().expect("subscriber");

        let sent = hfvc_action();
        sent.validate().expect("fixture is valid");
        publisher.send_copy(sent).expect("send");
        let sample = subscriber.receive().expect("receive").expect("a sample");
        let got = *sample.payload();
        drop(sample);
        assert_eq!(got, sent);
        got.validate().expect("received action is valid");
        assert!(subscriber.receive().expect("receive").is_none());
    }
}

#[test]
fn slow_subscriber_sees_only_the_newest_sample() {
    let iso = Isolated::new("msgs");
    let node = common::node::<ipc::Service>(&iso);
    let service = qos::open::<sg_msgs::HfvcAction, _>(&node).expect("open");
    let publisher = service.publisher_builder().create().expect("publisher");
    let subscriber = service.subscriber_builder().create().expect("subscriber");

    // A send that blocked would hang this loop (and the test), so completing it is the check;
    // the worst send time is printed, not asserted (no timing asserts on shared CI machines).
    let mut action = hfvc_action();
    let mut worst = Duration::ZERO;
    for seq in 0..1_000u64 {
        action.seq = seq;
        let start = Instant::now();
        let receivers = publisher.send_copy(action).expect("send never fails");
        worst = worst.max(start.elapsed());
        assert_eq!(receivers, 1, "send {seq} reached the subscriber");
    }
    eprintln!("worst of 1,000 sends into a subscriber that never reads: {worst:?}");

    let mut received = Vec::new();
    while let Some(sample) = subscriber.receive().expect("receive") {
        received.push(sample.payload().seq);
    }
    assert_eq!(received, vec![999]);
}

#[test]
fn late_subscriber_gets_the_newest_sample_from_history() {
    let iso = Isolated::new("msgs");
    let node = common::node::<ipc::Service>(&iso);
    let service = qos::open::<sg_msgs::HfvcAction, _>(&node).expect("open");
    let publisher = service.publisher_builder().create().expect("publisher");
    let mut action = hfvc_action();
    for seq in 0..10u64 {
        action.seq = seq;
        publisher.send_copy(action).expect("send");
    }
    let subscriber = service.subscriber_builder().create().expect("subscriber");
    publisher
        .update_connections()
        .expect("connect the late subscriber");
    let mut received = Vec::new();
    while let Some(sample) = subscriber.receive().expect("receive") {
        received.push(sample.payload().seq);
    }
    assert_eq!(received, vec![9]);
}

fn assert_service<T: Topic>(node: &Node<local::Service>, type_name: &str) {
    let service = qos::open::<T, _>(node).expect("open");
    assert_eq!(service.name().as_str(), T::SERVICE);
    let config = service.static_config();
    assert_eq!(
        config.message_type_details().payload.type_name(),
        &type_name
    );
    assert_eq!(config.message_type_details().payload.size(), size_of::<T>());
    assert!(config.has_safe_overflow(), "{type_name}: safe overflow");
    assert_eq!(config.history_size(), 1, "{type_name}: history");
    assert_eq!(
        config.subscriber_max_buffer_size(),
        1,
        "{type_name}: buffer"
    );
    assert_eq!(config.subscriber_max_borrowed_samples(), 2, "{type_name}");
    assert_eq!(
        config.max_publishers(),
        T::MAX_PUBLISHERS,
        "{type_name}: writers"
    );
    assert_eq!(config.max_subscribers(), T::MAX_SUBSCRIBERS, "{type_name}");
}

#[test]
fn every_topic_has_its_type_name_and_latest_value_qos() {
    let iso = Isolated::new("msgs");
    let node = common::node::<local::Service>(&iso);
    assert_service::<ArmState>(&node, "sg.ArmState.v2");
    assert_service::<FtSample>(&node, "sg.FtSample.v1");
    assert_service::<ArmCommand>(&node, "sg.ArmCommand.v1");
    assert_service::<ObjectEstimate>(&node, "sg.ObjectEstimate.v1");
    assert_service::<HfvcAction>(&node, "sg.HfvcAction.v3");
    assert_service::<ExecutorStatus>(&node, "sg.ExecutorStatus.v3");
    assert_service::<ExecutorRequest>(&node, "sg.ExecutorRequest.v1");
    assert_service::<SimTruth>(&node, "sg.SimTruth.v1");
    assert_service::<PlannerStatus>(&node, "sg.PlannerStatus.v2");
    assert_eq!(
        <ArmState as Topic>::MAX_PUBLISHERS,
        1,
        "one writer per control topic"
    );
    assert_eq!(<ExecutorRequest as Topic>::MAX_PUBLISHERS, 2);
    assert_eq!(
        services::ALL,
        [
            "sg/arm/state",
            "sg/arm/ft",
            "sg/arm/command",
            "sg/object/estimate",
            "sg/plan/action",
            "sg/plan/status",
            "sg/executor/status",
            "sg/executor/request",
            "sg/sim/truth"
        ]
    );
}

#[test]
fn a_second_writer_is_refused() {
    let iso = Isolated::new("msgs");
    let driver = common::node::<ipc::Service>(&iso);
    let sim = common::node::<ipc::Service>(&iso);
    let first = qos::open::<sg_msgs::ArmState, _>(&driver).expect("open");
    let _publisher = first.publisher_builder().create().expect("first publisher");
    let second = qos::open::<sg_msgs::ArmState, _>(&sim).expect("open from a second node");
    assert!(second.publisher_builder().create().is_err());
}

/// The payload layouts are part of the `.v1` names: changing one must change the version.
#[test]
fn payload_sizes_are_pinned() {
    assert_eq!(size_of::<ArmState>(), 128);
    assert_eq!(size_of::<FtSample>(), 80);
    assert_eq!(size_of::<ArmCommand>(), 88);
    assert_eq!(size_of::<ObjectEstimate>(), 88);
    assert_eq!(size_of::<HfvcAction>(), 240);
    assert_eq!(size_of::<ExecutorStatus>(), 168);
    assert_eq!(size_of::<ExecutorRequest>(), 24);
    assert_eq!(size_of::<SimTruth>(), 1272);
}

#[test]
fn isolated_prefix_leaves_nothing_behind() {
    let iso = Isolated::new("msgs");
    {
        let node = common::node::<ipc::Service>(&iso);
        let service = qos::open::<sg_msgs::ExecutorStatus, _>(&node).expect("open");
        let publisher = service.publisher_builder().create().expect("publisher");
        publisher
            .send_copy(common::executor_status())
            .expect("send");
    }
    let before = iso.leftovers();
    iso.cleanup();
    assert!(
        iso.leftovers().is_empty(),
        "left after cleanup: {:?}",
        iso.leftovers()
    );
    eprintln!("removed after the node was dropped: {before:?}");
}
