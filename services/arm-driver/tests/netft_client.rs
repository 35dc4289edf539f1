//! `NetFtClient` against the loopback emulator (`tests/emulator`): SI values, transform, bias and
//! gravity compensation, lost/reordered/repeated counters, device errors, staleness, retries.

mod emulator;

use std::net::UdpSocket;
use std::sync::Arc;
use std::time::{Duration, Instant};

use emulator::netft::{Freeze, NetFtEmulator, Script};
use nalgebra::{UnitQuaternion, Vector3};
use sg_arm_driver::netft::rdt::{RdtCommand, RdtRecord, RdtRequest};
use sg_arm_driver::{FramePose, NetFtClient, NetFtConfig, NetFtError};
use sg_msgs::{FtSample, FtStatus};

const RATE_HZ: f64 = 500.0;

fn constant(counts: [i32; 6]) -> Script {
    Arc::new(move |_| counts)
}

fn config_for(emu: &NetFtEmulator) -> NetFtConfig {
    NetFtConfig {
        address: emu.addr().ip().to_string(),
        port: emu.addr().port(),
        sample_rate_hz: RATE_HZ,
        stale_after_s: 0.02,
        ..NetFtConfig::default()
    }
}

/// Polls (1 ms apart) until `done` holds for a yielded sample or `timeout` passes.
fn poll_until(
    client: &mut NetFtClient,
    timeout: Duration,
    mut done: impl FnMut(&FtSample) -> bool,
) -> Option<FtSample> {
    let end = Instant::now() + timeout;
    while Instant::now() < end {
        if let Some(s) = client.poll().expect("poll")
            && done(&s)
        {
            return Some(s);
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    None
}

fn assert_close(got: [f64; 3], want: [f64; 3], what: &str) {
    for k in 0..3 {
        assert!(
            (got[k] - want[k]).abs() < 1e-9,
            "{what}: got {got:?}, want {want:?}"
        );
    }
}

fn status(s: &FtSample) -> FtStatus {
    s.status().expect("valid status code")
}

#[test]
fn samples_decode_to_si_values_in_the_tool_frame() {
    let emu = NetFtEmulator::start(
        RATE_HZ,
        constant([1_500_000, -2_000_000, 500_000, 10_000, -20_000, 30_000]),
    );
    let config = NetFtConfig {
        counts_per_force: 1e6,
        counts_per_torque: 2e5,
        // Sensor axes = tool axes; the sensor origin 0.1 m below the tool origin.
        tool_from_sensor: FramePose {
            position_m: [0.0, 0.0, -0.1],
            ..FramePose::default()
        },
        ..config_for(&emu)
    };
    let mut client = NetFtClient::connect(config).expect("connect");
    let first = client.start_streaming().expect("stream starts");
    assert_eq!(status(&first), FtStatus::Ok);
    let later = poll_until(&mut client, Duration::from_secs(2), |s| s.device_seq >= 5)
        .expect("records keep coming");
    later.validate().expect("valid sample");
    assert!(later.seq > first.seq && later.device_seq > first.device_seq);
    assert_eq!(status(&later), FtStatus::Ok);
    // F = counts / 1e6; τ_S = counts / 2e5 = (0.05, −0.1, 0.15); about the tool origin add
    // r × F with r = (0, 0, −0.1): (0·0.5 − (−0.1)(−2), (−0.1)(1.5) − 0·0.5, 0) = (−0.2, −0.15, 0).
    // The sample is the wrench the robot applies on the environment: the negated reading.
    assert_close(later.force_n_in_tool, [-1.5, 2.0, -0.5], "force");
    assert_close(later.torque_n_m_in_tool, [0.15, 0.25, -0.15], "torque");
    assert!(later.stamp_ns > 0);
    client.stop_streaming().expect("stop");
    std::thread::sleep(Duration::from_millis(20));
    let starts = emu
        .control()
        .requests
        .iter()
        .filter(|r| r.command == RdtCommand::StartHighSpeed)
        .count();
    assert_eq!(starts, 1);
    assert_eq!(
        emu.control().requests.last().map(|r| r.command),
        Some(RdtCommand::Stop)
    );
}

#[test]
fn gravity_offset_and_software_bias_compensation() {
    // Tool frame = sensor frame, tool x pointing up (base z): the tool's 2 N weight reads as
    // F = (−2, 0, 0) and, with its centre of mass 5 cm along tool z, τ = P × F = (0, −0.1, 0).
    // On top: a drift of (0.3, −0.2, 0.1) N and (0.01, 0, 0) N·m that only the bias removes.
    let weight_plus_drift = [-1_700_000, -200_000, 100_000, 10_000, -100_000, 0];
    let emu = NetFtEmulator::start(RATE_HZ, constant(weight_plus_drift));
    let config = NetFtConfig {
        tool_gravity_in_base_n: [0.0, 0.0, -2.0],
        tool_com_in_tool_m: [0.0, 0.0, 0.05],
        force_offset_in_tool_n: [0.0, 0.0, 0.0],
        ..config_for(&emu)
    };
    let mut client = NetFtClient::connect(config).expect("connect");
    client.set_base_from_tool(UnitQuaternion::from_axis_angle(
        &Vector3::y_axis(),
        -std::f64::consts::FRAC_PI_2,
    ));
    let first = client.start_streaming().expect("stream");
    // Gravity removed, drift left (negated in the sample: the robot's wrench on the environment).
    assert_close(
        first.force_n_in_tool,
        [-0.3, 0.2, -0.1],
        "gravity-compensated force",
    );
    assert_close(
        first.torque_n_m_in_tool,
        [-0.01, 0.0, 0.0],
        "gravity-compensated torque",
    );
    client.start_software_bias(20);
    let end = Instant::now() + Duration::from_secs(2);
    while client.is_biasing() && Instant::now() < end {
        let _ = client.poll().expect("poll");
        std::thread::sleep(Duration::from_millis(1));
    }
    assert!(!client.is_biasing(), "bias average completes");
    assert_close(
        client.software_bias().force_n.into(),
        [0.3, -0.2, 0.1],
        "bias force",
    );
    // A 3 N load along sensor +z appears alone (as −3 N in the sample).
    let mut pushed = weight_plus_drift;
    pushed[2] += 3_000_000;
    emu.control().script = constant(pushed);
    let s = poll_until(&mut client, Duration::from_secs(2), |s| {
        s.force_n_in_tool[2] < -1.0
    })
    .expect("push seen");
    assert_close(s.force_n_in_tool, [0.0, 0.0, -3.0], "net force");
    assert_close(s.torque_n_m_in_tool, [0.0, 0.0, 0.0], "net torque");
}

#[test]
fn device_bias_command_zeroes_the_box() {
    let emu = NetFtEmulator::start(RATE_HZ, constant([4_000_000, 0, 0, 0, 0, 0]));
    let mut client = NetFtClient::connect(config_for(&emu)).expect("connect");
    let first = client.start_streaming().expect("stream");
    assert_close(first.force_n_in_tool, [-4.0, 0.0, 0.0], "before bias");
    client.set_device_bias().expect("send bias");
    poll_until(&mut client, Duration::from_secs(2), |s| {
        s.force_n_in_tool[0].abs() < 1e-12
    })
    .expect("box zeroes its reading");
    assert!(
        emu.control()
            .requests
            .iter()
            .any(|r| r.command == RdtCommand::SetSoftwareBias)
    );
}

#[test]
fn lost_reordered_and_repeated_records_are_counted() {
    let emu = NetFtEmulator::start(RATE_HZ, constant([0; 6]));
    {
        let mut c = emu.control();
        c.drop = [5, 6, 7].into();
        c.reorder = [20].into(); // 21 goes out before 20
        c.duplicate = [30].into();
    }
    let mut client = NetFtClient::connect(config_for(&emu)).expect("connect");
    client.start_streaming().expect("stream");
    poll_until(&mut client, Duration::from_secs(3), |s| s.device_seq >= 40).expect("40 records");
    let n = client.counters();
    assert_eq!(n.sequence.lost, 4, "5, 6, 7 and the late 20: {n:?}");
    assert_eq!(n.sequence.out_of_order, 1, "{n:?}");
    assert_eq!(n.sequence.repeated, 1, "{n:?}");
    assert_eq!(n.malformed, 0);
    // 1–4, 8–19, 21–40 at least.
    assert!(n.sequence.accepted >= 36, "{n:?}");
}

#[test]
fn delayed_burst_turns_stale_then_recovers_without_loss() {
    let emu = NetFtEmulator::start(RATE_HZ, constant([0; 6]));
    let mut client = NetFtClient::connect(config_for(&emu)).expect("connect");
    client.start_streaming().expect("stream");
    poll_until(&mut client, Duration::from_secs(2), |s| s.device_seq >= 5).expect("running");
    emu.control().hold_until = Some(Instant::now() + Duration::from_millis(100));
    let stale = poll_until(&mut client, Duration::from_secs(1), |s| {
        status(s) == FtStatus::Stale
    });
    assert!(
        stale.is_some(),
        "a 100 ms hold exceeds stale_after_s = 20 ms"
    );
    let fresh = poll_until(&mut client, Duration::from_secs(2), |s| {
        status(s) == FtStatus::Ok
    })
    .expect("burst released");
    assert!(fresh.device_seq > stale.map_or(0, |s| s.device_seq));
    assert_eq!(
        client.counters().sequence.lost,
        0,
        "{:?}",
        client.counters()
    );
}

/// Time from the fault to the first `Stale` sample, using `receive` (blocking) when `blocking`.
fn time_to_stale(client: &mut NetFtClient, blocking: bool) -> Duration {
    let t0 = Instant::now();
    loop {
        let s = if blocking {
            client.receive()
        } else {
            client.poll()
        }
        .expect("no socket error");
        if let Some(s) = s
            && status(&s) == FtStatus::Stale
        {
            s.validate().expect("a stale sample is still valid");
            return t0.elapsed();
        }
        assert!(t0.elapsed() < Duration::from_secs(2), "never became stale");
        if !blocking {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}

#[test]
fn frozen_stream_repeating_its_sequence_becomes_stale_in_time() {
    let emu = NetFtEmulator::start(RATE_HZ, constant([1_000_000, 0, 0, 0, 0, 0]));
    let mut client = NetFtClient::connect(config_for(&emu)).expect("connect");
    client.start_streaming().expect("stream");
    poll_until(&mut client, Duration::from_secs(2), |s| s.device_seq >= 5).expect("running");
    emu.control().freeze = Freeze::RepeatLast;
    let dt = time_to_stale(&mut client, false);
    // stale_after_s = 20 ms after the last new record (≤ one 2 ms period before the freeze).
    assert!(dt >= Duration::from_millis(15), "too early: {dt:?}");
    assert!(dt <= Duration::from_millis(150), "too late: {dt:?}");
    assert!(client.counters().sequence.repeated > 0);
    // The stale sample keeps the last wrench.
    let s = client.poll().expect("poll").expect("still stale");
    assert_eq!(status(&s), FtStatus::Stale);
    assert_close(s.force_n_in_tool, [-1.0, 0.0, 0.0], "last wrench");
}

#[test]
fn silent_stream_and_disconnect_become_stale_in_time() {
    let mut emu = NetFtEmulator::start(RATE_HZ, constant([0; 6]));
    let config = NetFtConfig {
        start_attempts: 3,
        start_wait_s: 0.02,
        ..config_for(&emu)
    };
    let mut client = NetFtClient::connect(config).expect("connect");
    client.start_streaming().expect("stream");
    emu.control().freeze = Freeze::Silent;
    let dt = time_to_stale(&mut client, true);
    assert!(dt <= Duration::from_millis(150), "silent: too late {dt:?}");
    emu.control().freeze = Freeze::No;
    poll_until(&mut client, Duration::from_secs(2), |s| {
        status(s) == FtStatus::Ok
    })
    .expect("back");
    emu.disconnect();
    let dt = time_to_stale(&mut client, true);
    assert!(
        dt <= Duration::from_millis(150),
        "disconnected: too late {dt:?}"
    );
    match client.start_streaming() {
        Err(NetFtError::NoStream { attempts: 3 }) => {}
        other => panic!("expected NoStream after 3 attempts, got {other:?}"),
    }
    assert_eq!(client.counters().start_requests, 4);
}

#[test]
fn start_is_retried_when_requests_are_dropped() {
    let emu = NetFtEmulator::start(RATE_HZ, constant([0; 6]));
    emu.control().ignore_starts = 2;
    let mut client = NetFtClient::connect(config_for(&emu)).expect("connect");
    client
        .start_streaming()
        .expect("third request starts the stream");
    assert_eq!(client.counters().start_requests, 3);
    assert_eq!(emu.control().requests.len(), 3);
}

#[test]
fn status_word_latches_a_device_error_and_saturation_is_flagged() {
    let emu = NetFtEmulator::start(RATE_HZ, constant([0; 6]));
    let config = NetFtConfig {
        saturation_force_n: Some(10.0),
        ..config_for(&emu)
    };
    let mut client = NetFtClient::connect(config).expect("connect");
    assert_eq!(
        status(&client.start_streaming().expect("stream")),
        FtStatus::Ok
    );
    emu.control().script = constant([12_000_000, 0, 0, 0, 0, 0]);
    poll_until(&mut client, Duration::from_secs(2), |s| {
        status(s) == FtStatus::Saturated
    })
    .expect("12 N ≥ 10 N range");
    emu.control().status = 0x2000_0000;
    poll_until(&mut client, Duration::from_secs(2), |s| {
        status(s) == FtStatus::DeviceError
    })
    .expect("status word seen");
    emu.control().status = 0;
    emu.control().script = constant([0; 6]);
    std::thread::sleep(Duration::from_millis(20));
    let s = poll_until(&mut client, Duration::from_secs(1), |_| true).expect("sample");
    assert_eq!(status(&s), FtStatus::DeviceError, "latched");
    assert_eq!(client.device_error(), Some(0x2000_0000));
    client.clear_device_error();
    poll_until(&mut client, Duration::from_secs(2), |s| {
        status(s) == FtStatus::Ok
    })
    .expect("ok after clear");
    assert!(client.counters().device_error_records > 0);
}

#[test]
fn emulator_honours_a_finite_sample_count() {
    // 65 538 = 0x0001_0002: the authors' pack() would ask for 0x0002_0002. Ask for 3 instead of
    // waiting for 65 538, but over the same encoder; the emulator must decode all four bytes.
    assert_eq!(
        RdtRequest {
            command: RdtCommand::StartHighSpeed,
            sample_count: 65_538
        }
        .encode()[4..],
        [0, 1, 0, 2]
    );
    let emu = NetFtEmulator::start(RATE_HZ, constant([0; 6]));
    let socket = UdpSocket::bind("127.0.0.1:0").expect("bind");
    socket.connect(emu.addr()).expect("connect");
    socket
        .set_read_timeout(Some(Duration::from_millis(100)))
        .expect("timeout");
    let req = RdtRequest {
        command: RdtCommand::StartHighSpeed,
        sample_count: 3,
    };
    socket.send(&req.encode()).expect("send");
    let mut buf = [0u8; 64];
    let mut seqs = Vec::new();
    while let Ok(n) = socket.recv(&mut buf) {
        seqs.push(RdtRecord::decode(&buf[..n]).expect("record").rdt_sequence);
    }
    assert_eq!(seqs, [1, 2, 3]);
    assert_eq!(emu.control().requests, [req]);
}

#[test]
fn a_caller_back_after_longer_than_the_stale_time_gets_the_queued_records_not_stale() {
    let emu = NetFtEmulator::start(RATE_HZ, constant([0, 0, 2_000_000, 0, 0, 0]));
    let mut client = NetFtClient::connect(config_for(&emu)).expect("connect");
    let first = client.start_streaming().expect("stream");
    // Away for twice stale_after_s (0.02 s) while records keep arriving in the socket.
    std::thread::sleep(Duration::from_millis(40));
    let sample = client.receive().expect("receive").expect("a sample");
    assert_eq!(status(&sample), FtStatus::Ok, "{sample:?}");
    assert!(
        sample.device_seq >= first.device_seq + 10,
        "the newest queued record ({} after {})",
        sample.device_seq,
        first.device_seq
    );
}
