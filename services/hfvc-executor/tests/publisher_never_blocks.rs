//! Over real iceoryx2, with the command topic's own QoS (`sg_msgs::qos::open_arm_command`, as
//! the service opens it): 5,000 `ArmCommand`s at full speed into a subscriber that never reads
//! neither block nor fail the publisher, and the subscriber then receives only the newest
//! (RUNTIME §0.2, §A.4). The send times (no subscriber / one that reads every sample / one that
//! never reads) are printed for docs/BENCHMARKS.md, not asserted (no timing asserts on shared
//! CI).

use std::time::{Duration, Instant};

use iceoryx2::port::publisher::Publisher;
use iceoryx2::service::ipc;
use sg_ipc::testing::IsolatedPrefix;
use sg_msgs::{ArmCommand, CommandKind, qos};

const SENDS: u64 = 5_000;

fn command(seq: u64) -> ArmCommand {
    ArmCommand {
        seq,
        stamp_ns: seq,
        answers_state_seq: seq,
        target_position_m_in_base: [0.5, 0.0, 0.12],
        target_orientation_wxyz_in_base: [1.0, 0.0, 0.0, 0.0],
        kind: CommandKind::Servo.as_u8(),
    }
}

/// Sends seqs `first..first + SENDS`, calling `after_send` after each; returns the send
/// times' (p99, worst).
fn burst(
    publisher: &Publisher<ipc::Service, ArmCommand, ()>,
    first: u64,
    receivers: usize,
    mut after_send: impl FnMut(),
) -> (Duration, Duration) {
    let mut times = Vec::with_capacity(SENDS as usize);
    for seq in first..first + SENDS {
        let start = Instant::now();
        let reached = publisher
            .send_copy(command(seq))
            .expect("a send never fails");
        times.push(start.elapsed());
        assert_eq!(reached, receivers, "send {seq}");
        after_send();
    }
    times.sort_unstable();
    (times[times.len() * 99 / 100], times[times.len() - 1])
}

#[test]
fn a_stuck_subscriber_never_blocks_the_command_publisher() {
    let iso = IsolatedPrefix::new("hfvcpb");
    {
        let executor = iso.context().create_node("executor").expect("node");
        let driver = iso.context().create_node("stuck_driver").expect("node");
        let publisher = qos::open::<sg_msgs::ArmCommand, _>(&executor)
            .expect("open")
            .publisher_builder()
            .create()
            .expect("publisher");

        let alone = burst(&publisher, 1, 0, || {});
        let subscriber = qos::open::<sg_msgs::ArmCommand, _>(&driver)
            .expect("open")
            .subscriber_builder()
            .create()
            .expect("subscriber");
        let mut read = 0u64;
        let reading = burst(&publisher, SENDS + 1, 1, || {
            while let Ok(Some(_)) = subscriber.receive() {
                read += 1;
            }
        });
        assert_eq!(read, SENDS, "a reading subscriber gets every command");
        let stuck = burst(&publisher, 2 * SENDS + 1, 1, || {});
        eprintln!(
            "ArmCommand send time over {SENDS} sends, p99 / worst: {:?} / {:?} with no \
             subscriber, {:?} / {:?} into a subscriber that reads each one, {:?} / {:?} into a \
             subscriber that never reads",
            alone.0, alone.1, reading.0, reading.1, stuck.0, stuck.1
        );

        let mut received = Vec::new();
        while let Some(sample) = subscriber.receive().expect("receive") {
            received.push(sample.payload().seq);
        }
        assert_eq!(received, vec![3 * SENDS], "only the newest command is kept");
    }
}
