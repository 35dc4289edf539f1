//! `RtdeClient`, `upload_script` and the servo program's semantics against the loopback UR
//! controller emulator (`tests/emulator/rtde.rs`), plus a hand-written byte-level controller
//! for split packages and garbage. Timing assertions are loose (a shared, loaded 2-core VM);
//! the program's semantics are checked in controller cycles, which are deterministic.

mod emulator;

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::time::{Duration, Instant};

use emulator::rtde::{CYCLE_S, RtdeEmulator, RtdeEmulatorOptions};
use sg_arm_driver::ur::rtde::protocol::ProtocolError;
use sg_arm_driver::ur::rtde::{
    ControllerVersion, RobotState, RtdeClient, RtdeClientConfig, RtdeError, ServoRegisters,
    input_variable_names, output_variable_names,
};
use sg_arm_driver::ur::script::{ScriptParams, servo_script, upload_script};
use sg_arm_driver::ur::{ScriptMode, ScriptState};

fn config(port: u16) -> RtdeClientConfig {
    RtdeClientConfig {
        address: "127.0.0.1".to_owned(),
        port,
        frequency_hz: 500.0,
        register_offset: 24,
        connect_timeout: Duration::from_secs(5),
        receive_timeout: Duration::from_millis(20),
    }
}

fn connect(emu: &RtdeEmulator) -> RtdeClient {
    RtdeClient::connect(&config(emu.rtde_port())).expect("connect to the emulator")
}

/// Polls `done` every millisecond until it holds or `timeout` passes.
fn wait_until(timeout: Duration, mut done: impl FnMut() -> bool) -> bool {
    let end = Instant::now() + timeout;
    while Instant::now() < end {
        if done() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    done()
}

/// The next state, waiting up to 5 s.
fn next_state(client: &mut RtdeClient) -> RobotState {
    let end = Instant::now() + Duration::from_secs(5);
    loop {
        if let Some(s) = client.receive_state().expect("receive") {
            return s;
        }
        assert!(Instant::now() < end, "no state within 5 s");
    }
}

/// States until one satisfies `done` (5 s at most); returns all of them, that one last.
fn states_until(
    client: &mut RtdeClient,
    mut done: impl FnMut(&RobotState) -> bool,
) -> Vec<RobotState> {
    let end = Instant::now() + Duration::from_secs(5);
    let mut all = Vec::new();
    loop {
        assert!(
            Instant::now() < end,
            "condition not met within 5 s: last {:?}",
            all.last()
        );
        if let Some(s) = client.receive_state().expect("receive") {
            all.push(s);
            if done(&s) {
                return all;
            }
        }
    }
}

/// The controller cycle of a timestamp, checking it is exactly `k · 0.002`.
fn cycle_of(timestamp_s: f64) -> u64 {
    let k = (timestamp_s / CYCLE_S).round();
    assert_eq!(
        timestamp_s.to_bits(),
        (k * CYCLE_S).to_bits(),
        "timestamp {timestamp_s} is not a cycle multiple"
    );
    // Non-negative and small.
    k as u64
}

fn gaps(states: &[RobotState]) -> Vec<u64> {
    states
        .windows(2)
        .map(|w| cycle_of(w[1].timestamp_s) - cycle_of(w[0].timestamp_s))
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Handshake

#[test]
fn handshake_negotiates_version_2_and_reads_the_controller_version() {
    let emu = RtdeEmulator::start(RtdeEmulatorOptions {
        controller_version: [5, 21, 3, 1_024_567],
        ..RtdeEmulatorOptions::default()
    });
    let mut client = connect(&emu);
    assert_eq!(
        client.controller_version(),
        ControllerVersion {
            major: 5,
            minor: 21,
            bugfix: 3,
            build: 1_024_567
        }
    );
    assert_eq!(emu.protocol_requests(), [2]);
    assert_eq!(emu.connections(), 1);
    assert_ne!(client.output_recipe_id(), client.input_recipe_id());
    next_state(&mut client);
    assert_eq!(emu.bad_packages(), 0);
}

#[test]
fn a_controller_refusing_version_2_is_protocol_refused() {
    let emu = RtdeEmulator::start(RtdeEmulatorOptions {
        protocol_versions: vec![1],
        ..RtdeEmulatorOptions::default()
    });
    let err = RtdeClient::connect(&config(emu.rtde_port())).expect_err("refused");
    assert!(
        matches!(err, RtdeError::ProtocolRefused { version: 2 }),
        "{err}"
    );
    assert_eq!(emu.protocol_requests(), [2]);
    assert!(emu.output_setups().is_empty(), "no setup after a refusal");
}

#[test]
fn not_found_variables_are_named() {
    let emu = RtdeEmulator::start(RtdeEmulatorOptions {
        not_found: vec!["actual_TCP_speed".to_owned()],
        ..RtdeEmulatorOptions::default()
    });
    match RtdeClient::connect(&config(emu.rtde_port())) {
        Err(RtdeError::UnknownOutput { name }) => assert_eq!(name, "actual_TCP_speed"),
        other => panic!("expected UnknownOutput, got {other:?}"),
    }
    let emu = RtdeEmulator::start(RtdeEmulatorOptions {
        not_found: vec!["input_double_register_27".to_owned()],
        ..RtdeEmulatorOptions::default()
    });
    match RtdeClient::connect(&config(emu.rtde_port())) {
        Err(RtdeError::UnknownInput { name }) => assert_eq!(name, "input_double_register_27"),
        other => panic!("expected UnknownInput, got {other:?}"),
    }
}

#[test]
fn an_input_in_use_is_named_with_the_remedy() {
    let emu = RtdeEmulator::start(RtdeEmulatorOptions {
        in_use: vec!["input_int_register_25".to_owned()],
        ..RtdeEmulatorOptions::default()
    });
    let err = RtdeClient::connect(&config(emu.rtde_port())).expect_err("in use");
    match &err {
        RtdeError::InputInUse { name } => assert_eq!(name, "input_int_register_25"),
        other => panic!("expected InputInUse, got {other:?}"),
    }
    let msg = err.to_string();
    assert!(msg.contains("input_int_register_25 is IN_USE"), "{msg}");
    assert!(msg.contains("another register_offset"), "{msg}");
    // Another offset avoids it.
    let client = RtdeClient::connect(&RtdeClientConfig {
        register_offset: 30,
        ..config(emu.rtde_port())
    });
    assert!(client.is_ok(), "{:?}", client.err());
}

#[test]
fn a_refused_start_is_start_refused() {
    let emu = RtdeEmulator::start(RtdeEmulatorOptions {
        refuse_start: true,
        ..RtdeEmulatorOptions::default()
    });
    let err = RtdeClient::connect(&config(emu.rtde_port())).expect_err("refused");
    assert!(matches!(err, RtdeError::StartRefused), "{err}");
}

#[test]
fn a_silent_controller_times_out_and_a_closed_port_fails() {
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
    let port = listener.local_addr().expect("addr").port();
    let started = Instant::now();
    let err = RtdeClient::connect(&RtdeClientConfig {
        connect_timeout: Duration::from_millis(200),
        ..config(port)
    })
    .expect_err("no answer");
    assert!(
        matches!(
            err,
            RtdeError::Timeout {
                waiting_for: "RTDE_REQUEST_PROTOCOL_VERSION",
                ..
            }
        ),
        "{err}"
    );
    assert!(started.elapsed() >= Duration::from_millis(200));
    drop(listener);
    let err = RtdeClient::connect(&config(port)).expect_err("closed port");
    assert!(
        matches!(
            err,
            RtdeError::Io {
                context: "connect",
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn recipes_carry_the_names_and_the_frequency() {
    for offset in [24, 30, 42] {
        let emu = RtdeEmulator::start(RtdeEmulatorOptions::default());
        let _client = RtdeClient::connect(&RtdeClientConfig {
            register_offset: offset,
            ..config(emu.rtde_port())
        })
        .expect("connect");
        assert_eq!(
            emu.output_setups(),
            [(500.0, output_variable_names(offset))]
        );
        assert_eq!(emu.input_setups(), [input_variable_names(offset)]);
    }
    let emu = RtdeEmulator::start(RtdeEmulatorOptions::default());
    let mut client = RtdeClient::connect(&RtdeClientConfig {
        frequency_hz: 125.0,
        ..config(emu.rtde_port())
    })
    .expect("connect");
    assert_eq!(emu.output_setups()[0].0, 125.0);
    let states: Vec<RobotState> = (0..5).map(|_| next_state(&mut client)).collect();
    assert_eq!(gaps(&states), [4, 4, 4, 4], "125 Hz = every 4th cycle");
}

// ---------------------------------------------------------------------------------------------
// States and commands

#[test]
fn states_decode_to_the_emulator_values_bitwise() {
    let pose = [
        0.1 + 0.2,
        -0.0,
        1e-300,
        std::f64::consts::PI,
        -2.5e10,
        f64::MIN_POSITIVE,
    ];
    let emu = RtdeEmulator::start(RtdeEmulatorOptions {
        initial_tcp_pose: pose,
        ..RtdeEmulatorOptions::default()
    });
    let mut client = connect(&emu);
    let first = next_state(&mut client);
    assert_eq!(
        first.actual_tcp_pose.map(f64::to_bits),
        pose.map(f64::to_bits)
    );
    assert_eq!(first.actual_tcp_speed, [0.0; 6]);
    assert_eq!(
        (first.robot_mode, first.safety_mode, first.runtime_state),
        (7, 1, 1),
        "RUNNING, NORMAL, STOPPED"
    );
    assert_eq!((first.script_state, first.script_counter), (0, 0));
    assert_eq!(first.script_state(), Some(ScriptState::NotRunning));

    emu.set_robot_mode(5);
    emu.set_safety_mode(3);
    emu.set_runtime_state(4);
    let changed = states_until(&mut client, |s| {
        (s.robot_mode, s.safety_mode, s.runtime_state) == (5, 3, 4)
    });
    let last = changed.last().expect("one");
    assert_eq!(
        last.actual_tcp_pose.map(f64::to_bits),
        pose.map(f64::to_bits)
    );
    // 500 Hz: consecutive states are consecutive cycles.
    let states: Vec<RobotState> = (0..10).map(|_| next_state(&mut client)).collect();
    assert_eq!(gaps(&states), [1; 9]);
    assert!(cycle_of(states[0].timestamp_s) > cycle_of(first.timestamp_s));
    let c = client.counters();
    assert_eq!((c.out_of_order, c.skipped, c.text_messages), (0, 0, 0));
    assert!(c.states >= 12);
}

#[test]
fn a_command_reaches_the_controller_bitwise() {
    let emu = RtdeEmulator::start(RtdeEmulatorOptions::default());
    let mut client = connect(&emu);
    let registers = ServoRegisters {
        mode: ScriptMode::Stop.code(),
        counter: i32::MIN + 5,
        target_pose: [
            -0.0,
            0.1 + 0.2,
            f64::from_bits(0x7ff8_0000_0000_1234), // a NaN with a payload
            -1e-310,
            f64::MAX,
            -std::f64::consts::E,
        ],
    };
    client.send(&registers).expect("send");
    assert!(wait_until(Duration::from_secs(5), || !emu
        .commands()
        .is_empty()));
    let got = emu.commands()[0];
    assert_eq!(got.mode, registers.mode);
    assert_eq!(got.counter, registers.counter);
    assert_eq!(
        got.target_pose.map(f64::to_bits),
        registers.target_pose.map(f64::to_bits)
    );
    assert_eq!(client.counters().commands_sent, 1);
    assert_eq!(emu.bad_packages(), 0);
}

/// Answers `state` with Idle registers and the next counter.
fn answer_idle(client: &mut RtdeClient, state: &RobotState, counter: &mut i32) {
    *counter = counter.wrapping_add(1);
    client
        .send(&ServoRegisters {
            mode: ScriptMode::Idle.code(),
            counter: *counter,
            target_pose: state.actual_tcp_pose,
        })
        .expect("send");
}

#[test]
fn a_client_answering_every_state_answers_every_output_in_order() {
    let emu = RtdeEmulator::start(RtdeEmulatorOptions::default());
    let mut client = connect(&emu);
    next_state(&mut client); // synchronized
    let start = Instant::now();
    let mut counter = 0i32;
    let mut answered = 0u64;
    while start.elapsed() < Duration::from_secs(1) {
        if let Some(state) = client.receive_state().expect("receive") {
            answer_idle(&mut client, &state, &mut counter);
            answered += 1;
        }
    }
    // Stop the stream and answer what is still in flight: then every output was answered.
    emu.freeze(true);
    let in_flight_at_end = emu.outputs_sent().saturating_sub(answered + 1);
    while let Some(state) = client.receive_state().expect("receive") {
        answer_idle(&mut client, &state, &mut counter);
        answered += 1;
    }
    assert_eq!(emu.outputs_sent(), answered + 1, "every output received");
    assert!(wait_until(Duration::from_secs(2), || emu.commands().len()
        as u64
        == answered));
    let commands = emu.commands();
    let counters: Vec<i32> = commands.iter().map(|c| c.counter).collect();
    assert_eq!(
        counters,
        (1..=counter).collect::<Vec<_>>(),
        "every command, in order"
    );
    let span = commands[commands.len() - 1]
        .at
        .duration_since(commands[0].at)
        .as_secs_f64();
    let rate = (commands.len() - 1) as f64 / span;
    eprintln!(
        "{answered} commands over {span:.3} s: {rate:.1} Hz ({in_flight_at_end} outputs in \
         flight at the end)"
    );
    // The rate is the emulated controller's pacing and this machine's scheduling (a benchmark,
    // docs/BENCHMARKS.md); what the client owes is above: every output answered, in order.
    assert_eq!(client.counters().commands_sent, answered);
}

#[test]
fn swapped_outputs_count_one_out_of_order_and_time_never_goes_back() {
    let emu = RtdeEmulator::start(RtdeEmulatorOptions::default());
    let mut client = connect(&emu);
    let mut states: Vec<RobotState> = (0..5).map(|_| next_state(&mut client)).collect();
    emu.swap_next_outputs();
    states.extend((0..50).map(|_| next_state(&mut client)));
    assert!(
        states
            .windows(2)
            .all(|w| w[1].timestamp_s > w[0].timestamp_s)
    );
    assert_eq!(client.counters().out_of_order, 1);
    let g = gaps(&states);
    assert_eq!(
        g.iter().filter(|&&d| d == 2).count(),
        1,
        "one state dropped: {g:?}"
    );
    assert!(g.iter().all(|&d| d == 1 || d == 2), "{g:?}");
}

#[test]
fn dropped_outputs_leave_a_gap() {
    let emu = RtdeEmulator::start(RtdeEmulatorOptions::default());
    let mut client = connect(&emu);
    let mut states: Vec<RobotState> = (0..5).map(|_| next_state(&mut client)).collect();
    emu.drop_outputs(3);
    states.extend((0..20).map(|_| next_state(&mut client)));
    let g = gaps(&states);
    assert_eq!(
        g.iter().filter(|&&d| d != 1).copied().collect::<Vec<_>>(),
        [4],
        "{g:?}"
    );
    assert_eq!(client.counters().out_of_order, 0);
}

#[test]
fn a_delayed_output_times_out_then_arrives_in_order() {
    let emu = RtdeEmulator::start(RtdeEmulatorOptions::default());
    let mut client = connect(&emu);
    let mut states: Vec<RobotState> = (0..5).map(|_| next_state(&mut client)).collect();
    emu.delay_next_output(Duration::from_millis(150));
    let mut timeouts = 0;
    let end = Instant::now() + Duration::from_secs(5);
    while states.len() < 150 && Instant::now() < end {
        match client.receive_state().expect("receive") {
            Some(s) => states.push(s),
            None => timeouts += 1,
        }
    }
    assert!(
        timeouts >= 2,
        "150 ms of nothing is several 20 ms timeouts, got {timeouts}"
    );
    assert!(gaps(&states).iter().all(|&d| d == 1), "held, not lost");
    assert_eq!(client.counters().out_of_order, 0);
}

#[test]
fn receive_newest_state_skips_to_the_newest() {
    let emu = RtdeEmulator::start(RtdeEmulatorOptions::default());
    let mut client = connect(&emu);
    next_state(&mut client);
    std::thread::sleep(Duration::from_millis(100));
    let before = client.counters();
    let newest = client
        .receive_newest_state()
        .expect("receive")
        .expect("states are queued");
    let skipped = client.counters().skipped - before.skipped;
    assert!(skipped >= 30, "100 ms of queued states, skipped {skipped}");
    // The next one is the very next cycle: nothing newer was left behind.
    let next = next_state(&mut client);
    assert_eq!(cycle_of(next.timestamp_s), cycle_of(newest.timestamp_s) + 1);
    assert_eq!(client.counters().states, before.states + skipped + 2);
}

#[test]
fn a_disconnect_is_a_disconnected_error_and_reconnecting_works() {
    let emu = RtdeEmulator::start(RtdeEmulatorOptions::default());
    let mut client = connect(&emu);
    next_state(&mut client);
    emu.disconnect();
    let end = Instant::now() + Duration::from_secs(5);
    let err = loop {
        match client.receive_state() {
            Ok(_) => assert!(
                Instant::now() < end,
                "no error within 5 s of the disconnect"
            ),
            Err(e) => break e,
        }
    };
    assert!(matches!(err, RtdeError::Disconnected), "{err}");
    assert!(matches!(
        client.send(&ServoRegisters::default()),
        Err(RtdeError::Disconnected)
    ));
    assert!(matches!(
        client.receive_state(),
        Err(RtdeError::Disconnected)
    ));
    assert!(matches!(
        client.receive_newest_state(),
        Err(RtdeError::Disconnected)
    ));
    let mut again = connect(&emu);
    next_state(&mut again);
    assert_eq!(emu.connections(), 2);
}

#[test]
fn a_frozen_stream_returns_none_after_the_receive_timeout() {
    let emu = RtdeEmulator::start(RtdeEmulatorOptions::default());
    let mut client = RtdeClient::connect(&RtdeClientConfig {
        receive_timeout: Duration::from_millis(50),
        ..config(emu.rtde_port())
    })
    .expect("connect");
    next_state(&mut client);
    emu.freeze(true);
    // Drain what was in flight, then time one empty call.
    let end = Instant::now() + Duration::from_secs(5);
    let waited = loop {
        let t = Instant::now();
        if client.receive_state().expect("receive").is_none() {
            break t.elapsed();
        }
        assert!(Instant::now() < end, "states kept coming while frozen");
    };
    assert!(
        waited >= Duration::from_millis(50),
        "returned after {waited:?}"
    );
    assert!(waited < Duration::from_secs(1), "blocked {waited:?}");
    emu.freeze(false);
    next_state(&mut client);
}

#[test]
fn text_messages_are_kept_and_skipped() {
    let emu = RtdeEmulator::start(RtdeEmulatorOptions::default());
    let mut client = connect(&emu);
    let mut states = vec![next_state(&mut client)];
    emu.send_text_message("hello there", "Controller", 2);
    states.extend((0..25).map(|_| next_state(&mut client)));
    assert_eq!(gaps(&states), [1; 25], "no state lost around the message");
    assert_eq!(
        client.take_text_messages(),
        ["warning from Controller: hello there"]
    );
    assert!(client.take_text_messages().is_empty());
    assert_eq!(client.counters().text_messages, 1);
}

#[test]
fn pause_stops_the_stream_and_start_resumes_it() {
    let emu = RtdeEmulator::start(RtdeEmulatorOptions::default());
    let mut client = connect(&emu);
    let before = next_state(&mut client);
    client.pause().expect("pause");
    assert!(matches!(client.receive_state(), Err(RtdeError::NotStarted)));
    assert!(matches!(
        client.send(&ServoRegisters::default()),
        Err(RtdeError::NotStarted)
    ));
    let sent = emu.outputs_sent();
    std::thread::sleep(Duration::from_millis(50));
    assert_eq!(emu.outputs_sent(), sent, "nothing sent while paused");
    client.start().expect("start");
    let after = next_state(&mut client);
    assert!(
        cycle_of(after.timestamp_s) >= cycle_of(before.timestamp_s) + 25,
        "before {before:?} after {after:?} counters {:?}",
        client.counters()
    );
}

// ---------------------------------------------------------------------------------------------
// A byte-level controller: split packages and garbage.

fn raw_package(type_code: u8, payload: &[u8]) -> Vec<u8> {
    let mut out = u16::try_from(payload.len() + 3)
        .expect("small")
        .to_be_bytes()
        .to_vec();
    out.push(type_code);
    out.extend_from_slice(payload);
    out
}

fn read_raw(s: &mut TcpStream) -> (u8, Vec<u8>) {
    let mut header = [0u8; 3];
    s.read_exact(&mut header).expect("header");
    let size = usize::from(u16::from_be_bytes([header[0], header[1]]));
    let mut payload = vec![0u8; size - 3];
    s.read_exact(&mut payload).expect("payload");
    (header[2], payload)
}

/// Writes `bytes` in pieces of `piece` bytes, 1 ms apart.
fn write_split(s: &mut TcpStream, bytes: &[u8], piece: usize) {
    for chunk in bytes.chunks(piece) {
        s.write_all(chunk).expect("write");
        s.flush().expect("flush");
        std::thread::sleep(Duration::from_millis(1));
    }
}

#[test]
fn split_packages_are_reassembled_and_garbage_is_an_error() {
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
    let port = listener.local_addr().expect("addr").port();
    let mut state_payload = vec![1u8];
    state_payload.extend_from_slice(&0.5f64.to_be_bytes());
    for k in 0..12 {
        state_payload.extend_from_slice(&(f64::from(k) - 3.25).to_be_bytes());
    }
    for v in [7i32, 1, 2, 3, -9] {
        state_payload.extend_from_slice(&v.to_be_bytes());
    }
    let server = std::thread::spawn(move || {
        let (mut s, _) = listener.accept().expect("accept");
        s.set_nodelay(true).expect("nodelay");
        // The exact requests of the handshake.
        assert_eq!(read_raw(&mut s), (b'V', vec![0, 2]));
        write_split(&mut s, &raw_package(b'V', &[1]), 1);
        assert_eq!(read_raw(&mut s), (b'v', vec![]));
        let version: Vec<u8> = [5u32, 9, 1, 77]
            .iter()
            .flat_map(|x| x.to_be_bytes())
            .collect();
        write_split(&mut s, &raw_package(b'v', &version), 3);
        let (t, p) = read_raw(&mut s);
        assert_eq!(t, b'O');
        assert_eq!(p[..8], 500.0f64.to_be_bytes());
        assert_eq!(
            std::str::from_utf8(&p[8..]).expect("utf-8"),
            "timestamp,actual_TCP_pose,actual_TCP_speed,robot_mode,safety_mode,runtime_state,\
             output_int_register_24,output_int_register_25"
        );
        let mut reply = vec![1u8];
        reply.extend_from_slice(b"DOUBLE,VECTOR6D,VECTOR6D,INT32,INT32,UINT32,INT32,INT32");
        write_split(&mut s, &raw_package(b'O', &reply), 7);
        let (t, p) = read_raw(&mut s);
        assert_eq!(t, b'I');
        assert_eq!(
            std::str::from_utf8(&p).expect("utf-8"),
            "input_int_register_24,input_int_register_25,input_double_register_24,\
             input_double_register_25,input_double_register_26,input_double_register_27,\
             input_double_register_28,input_double_register_29"
        );
        let mut reply = vec![2u8];
        reply.extend_from_slice(b"INT32,INT32,DOUBLE,DOUBLE,DOUBLE,DOUBLE,DOUBLE,DOUBLE");
        write_split(&mut s, &raw_package(b'I', &reply), 11);
        assert_eq!(read_raw(&mut s), (b'S', vec![]));
        write_split(&mut s, &raw_package(b'S', &[1]), 1);
        // A text message and a state, cut into odd pieces.
        let mut stream = raw_package(b'M', &[2, b'h', b'i', 1, b'x', 3]);
        stream.extend(raw_package(b'U', &state_payload));
        write_split(&mut s, &stream, 5);
        // One input package back, byte-exact.
        let (t, p) = read_raw(&mut s);
        assert_eq!(t, b'U');
        let mut want = vec![2u8, 0, 0, 0, 1, 0, 0, 0, 9];
        for x in [1.0f64, 2.0, 3.0, 4.0, 5.0, 6.0] {
            want.extend_from_slice(&x.to_be_bytes());
        }
        assert_eq!(p, want);
        // Garbage: a header declaring 1 byte.
        s.write_all(&[0x00, 0x01, b'U']).expect("write");
        std::thread::sleep(Duration::from_millis(500));
    });
    let mut client = RtdeClient::connect(&config(port)).expect("connect");
    assert_eq!(
        client.controller_version(),
        ControllerVersion {
            major: 5,
            minor: 9,
            bugfix: 1,
            build: 77
        }
    );
    let state = next_state(&mut client);
    assert_eq!(
        state,
        RobotState {
            timestamp_s: 0.5,
            actual_tcp_pose: [-3.25, -2.25, -1.25, -0.25, 0.75, 1.75],
            actual_tcp_speed: [2.75, 3.75, 4.75, 5.75, 6.75, 7.75],
            robot_mode: 7,
            safety_mode: 1,
            runtime_state: 2,
            script_state: 3,
            script_counter: -9,
        }
    );
    assert_eq!(client.take_text_messages(), ["info from x: hi"]);
    client
        .send(&ServoRegisters {
            mode: 1,
            counter: 9,
            target_pose: [1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
        })
        .expect("send");
    let end = Instant::now() + Duration::from_secs(5);
    let err = loop {
        match client.receive_state() {
            Ok(_) => assert!(Instant::now() < end, "garbage not reported"),
            Err(e) => break e,
        }
    };
    assert!(
        matches!(
            err,
            RtdeError::Malformed {
                source: ProtocolError::BadSize { size: 1 },
                ..
            }
        ),
        "{err}"
    );
    server.join().expect("server asserts");
}

// ---------------------------------------------------------------------------------------------
// The servo program

/// Program parameters with a lenient controller watchdog (5 s), so that only the program's own
/// stale-counter watchdog acts while a test sends single packages.
fn params(watchdog_cycles: u32) -> ScriptParams {
    ScriptParams {
        watchdog_cycles,
        rtde_watchdog_min_hz: 0.2,
        ..ScriptParams::default()
    }
}

/// Uploads the program and waits until the emulator runs it and reports Idle.
fn run_program(emu: &RtdeEmulator, p: &ScriptParams) {
    upload_script(
        "127.0.0.1",
        emu.script_port(),
        &servo_script(p),
        Duration::from_secs(5),
    )
    .expect("upload");
    assert!(
        wait_until(Duration::from_secs(5), || emu
            .script_states()
            .last()
            .is_some_and(|s| s.2 == ScriptState::Idle)),
        "the program did not start: {:?}",
        emu.script_errors()
    );
}

fn state_cycle(emu: &RtdeEmulator, state: ScriptState) -> Option<u64> {
    emu.script_states()
        .iter()
        .rev()
        .find(|s| s.2 == state)
        .map(|s| s.1)
}

fn servo(counter: i32, target_pose: [f64; 6]) -> ServoRegisters {
    ServoRegisters {
        mode: ScriptMode::Servo.code(),
        counter,
        target_pose,
    }
}

#[test]
fn the_uploaded_script_carries_the_parameters() {
    let emu = RtdeEmulator::start(RtdeEmulatorOptions::default());
    let p = ScriptParams {
        register_offset: 24,
        servo_period_s: 0.002,
        lookahead_time_s: 0.07,
        gain: 1234.0,
        stop_deceleration_m_s2: 3.5,
        watchdog_cycles: 9,
        rtde_watchdog_min_hz: 12.5,
    };
    run_program(&emu, &p);
    let scripts = emu.uploaded_scripts();
    assert_eq!(scripts, [servo_script(&p)]);
    let text = &scripts[0];
    for needle in [
        "def sg_servo():",
        "GAIN = 1234.0",
        "LOOKAHEAD_TIME = 0.07",
        "STOP_DECELERATION = 3.5",
        "WATCHDOG_CYCLES = 9",
        "rtde_set_watchdog(\"input_int_register_25\", 12.5, \"stop\")",
        "read_input_integer_register(24)",
        "read_input_float_register(29)",
        "write_output_integer_register(25, last_counter)",
    ] {
        assert!(text.contains(needle), "missing {needle:?}");
    }
    assert!(emu.program_running());
    assert!(!emu.is_moving());
}

#[test]
fn a_stale_counter_trips_after_exactly_watchdog_cycles() {
    let emu = RtdeEmulator::start(RtdeEmulatorOptions::default());
    let mut client = connect(&emu);
    let pose = next_state(&mut client).actual_tcp_pose;
    run_program(&emu, &params(12));
    // One Servo package with a new counter, then nothing: the counter is stale from there.
    client.send(&servo(1, pose)).expect("send");
    assert!(wait_until(Duration::from_secs(5), || emu
        .stop_events()
        .iter()
        .any(|e| e.2 == "watchdog")));
    let seen = emu.commands().last().expect("the command").cycle;
    assert_eq!(state_cycle(&emu, ScriptState::Servoing), Some(seen));
    assert_eq!(state_cycle(&emu, ScriptState::Tripped), Some(seen + 12));
    let events = emu.stop_events();
    assert_eq!(events.len(), 1, "{events:?}");
    assert_eq!((events[0].1, events[0].2), (seen + 12, "watchdog"));
    assert!(!emu.is_moving());
    // The output registers show the same cycles.
    let states = states_until(&mut client, |s| {
        s.script_state == ScriptState::Tripped.code()
    });
    let servoing = states
        .iter()
        .find(|s| s.script_counter == 1)
        .expect("the counter consumed");
    assert_eq!(cycle_of(servoing.timestamp_s), seen);
    assert_eq!(servoing.script_state(), Some(ScriptState::Servoing));
    assert_eq!(
        cycle_of(states.last().expect("tripped").timestamp_s),
        seen + 12
    );

    // Tripped holds while the mode stays Servo, even with a fresh counter...
    client.send(&servo(2, pose)).expect("send");
    let s = states_until(&mut client, |s| s.script_counter == 2);
    let s = s.last().expect("one");
    assert_eq!(s.script_state(), Some(ScriptState::Tripped));
    // ... and Idle re-arms it.
    client
        .send(&ServoRegisters {
            mode: ScriptMode::Idle.code(),
            counter: 3,
            target_pose: pose,
        })
        .expect("send");
    states_until(&mut client, |s| s.script_state == ScriptState::Idle.code());
    client.send(&servo(4, pose)).expect("send");
    states_until(&mut client, |s| {
        s.script_state == ScriptState::Servoing.code()
    });
    assert!(emu.is_moving());
}

#[test]
fn stop_mode_runs_stopl_and_reports_stopped() {
    let emu = RtdeEmulator::start(RtdeEmulatorOptions::default());
    let mut client = connect(&emu);
    let start = next_state(&mut client).actual_tcp_pose;
    run_program(&emu, &params(250));
    let mut target = start;
    target[0] += 0.01;
    client.send(&servo(1, target)).expect("send");
    let states = states_until(&mut client, |s| {
        s.script_state == ScriptState::Servoing.code()
    });
    let moving = states.last().expect("servoing");
    assert_eq!(
        moving.actual_tcp_pose.map(f64::to_bits),
        target.map(f64::to_bits)
    );
    assert_eq!(moving.actual_tcp_speed[0], (target[0] - start[0]) / CYCLE_S);
    assert_eq!(moving.runtime_state, 2, "PLAYING");
    assert!(emu.is_moving());
    assert_eq!(emu.tcp_pose(), target);

    client
        .send(&ServoRegisters {
            mode: ScriptMode::Stop.code(),
            counter: 1,
            target_pose: target,
        })
        .expect("send");
    let states = states_until(&mut client, |s| {
        s.script_state == ScriptState::Stopped.code()
    });
    let stopped = states.last().expect("stopped");
    assert_eq!(stopped.actual_tcp_speed, [0.0; 6]);
    let stop_cycle = emu.commands().last().expect("stop command").cycle;
    assert_eq!(cycle_of(stopped.timestamp_s), stop_cycle);
    let events = emu.stop_events();
    assert_eq!(events.len(), 1, "{events:?}");
    assert_eq!((events[0].1, events[0].2), (stop_cycle, "stopl"));
    assert!(!emu.is_moving());
    assert!(emu.program_running());
}

#[test]
fn exit_ends_the_program() {
    let emu = RtdeEmulator::start(RtdeEmulatorOptions::default());
    let mut client = connect(&emu);
    let pose = next_state(&mut client).actual_tcp_pose;
    run_program(&emu, &params(250));
    client.send(&servo(1, pose)).expect("send");
    states_until(&mut client, |s| {
        s.script_state == ScriptState::Servoing.code()
    });
    client
        .send(&ServoRegisters {
            mode: ScriptMode::Exit.code(),
            counter: 2,
            target_pose: pose,
        })
        .expect("send");
    let states = states_until(&mut client, |s| {
        s.script_state == ScriptState::NotRunning.code()
    });
    let last = states.last().expect("ended");
    assert_eq!(last.runtime_state, 1, "STOPPED");
    assert_eq!(last.script_counter, 2);
    assert_eq!(last.script_state(), Some(ScriptState::NotRunning));
    let events = emu.stop_events();
    assert_eq!(events.iter().map(|e| e.2).collect::<Vec<_>>(), ["exit"]);
    assert!(!emu.program_running());
    assert!(!emu.is_moving());
}

#[test]
fn the_controller_watchdog_stops_the_program_when_the_client_goes() {
    let emu = RtdeEmulator::start(RtdeEmulatorOptions::default());
    let mut client = connect(&emu);
    next_state(&mut client);
    run_program(
        &emu,
        &ScriptParams {
            rtde_watchdog_min_hz: 5.0, // 200 ms = 100 cycles
            watchdog_cycles: 1000,
            ..ScriptParams::default()
        },
    );
    // Servo for 20 states, answering each with a new counter, then go away.
    let mut counter = 0;
    while counter < 20 {
        let state = next_state(&mut client);
        counter += 1;
        client
            .send(&servo(counter, state.actual_tcp_pose))
            .expect("send");
    }
    states_until(&mut client, |s| s.script_counter == 20);
    assert!(emu.is_moving());
    let last_input = emu.commands().last().expect("command").cycle;
    drop(client);
    assert!(wait_until(Duration::from_secs(5), || !emu.program_running()));
    let events = emu.stop_events();
    assert_eq!(events.len(), 1, "{events:?}");
    assert_eq!(events[0].2, "disconnect");
    assert_eq!(
        events[0].1,
        last_input + 101,
        "more than 100 cycles without an input update"
    );
    assert!(!emu.is_moving());
    // Stopped from outside: runtime STOPPED, but the registers keep the last values written.
    let mut client = connect(&emu);
    let s = next_state(&mut client);
    assert_eq!(s.runtime_state, 1);
    assert_eq!(s.script_state(), Some(ScriptState::Servoing));
    assert_eq!(s.script_counter, 20);
}
