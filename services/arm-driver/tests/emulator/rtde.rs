//! A loopback UR controller emulator written from the public RTDE description (UR's RTDE guide,
//! protocol version 2) and the servo program's documented semantics (`sg_arm_driver::ur::script`
//! module docs). Test code only.
//!
//! Two listeners on 127.0.0.1: the RTDE port (one client at a time; a reconnect is accepted
//! once the previous client is gone) and a script port that records every program text sent to
//! it (a connection's text is complete when the sender half-closes or closes).
//!
//! One thread is the controller. It runs 500 Hz cycles on an absolute schedule (cycle `k` is
//! due at `start + k·2 ms`, no drift); after a stall of this machine it catches up every missed
//! cycle, but at most one per [`CATCH_UP_SPACING`], so that a burst never outruns a client
//! answering each state. `timestamp` is `k · 0.002` s. Sockets are non-blocking; the thread
//! sleeps at most [`POLL`] between looks (socket read timeouts count in coarse kernel ticks). Each cycle: start a program uploaded since
//! the last cycle; the controller's RTDE watchdog; one step of the servo program; the TCP speed
//! from the pose change; then, once the client started synchronization, an output package on
//! every `round(500 / frequency)`-th cycle (after the faults below). Control packages are
//! answered when read (within [`POLL`]); an input data package is applied when read and
//! recorded with the cycle that first sees it.
//!
//! The servo program (a text beginning with `def sg_servo():`): its parameters are read from
//! the text's constants (`REGISTER_OFFSET`, `WATCHDOG_CYCLES`, `STOP_DECELERATION`) and its
//! `rtde_set_watchdog("input_int_register_N", HZ, "stop")` line; then each cycle does exactly
//! what the module docs of `ur::script` say, with the TCP pose jumping to the target when
//! servoing and every stop instantaneous. Stop events: `"stopl"` (Idle/Stop while moving),
//! `"watchdog"` (the program's own stale-counter trip), `"exit"` (mode Exit), `"disconnect"`
//! (the controller's RTDE watchdog stopped the program: no input package with the watched
//! register for more than `1/HZ` s, as when the client has gone). A program stopped from
//! outside writes nothing more: its output registers keep their last values and
//! `runtime_state` returns to 1 (STOPPED). Another program text stops a running servo program
//! the same way. Robot and safety modes are only reported, they do not stop the program.
//!
//! Faults, settable from the test at any time: drop the next n output packages, delay the
//! next one (it and everything after it are held, then sent as a burst), swap the next two,
//! freeze (send nothing, keep the connection), disconnect (close the socket now), set the
//! robot/safety modes and the runtime state, inject a text message.

use std::collections::HashMap;
use std::io::{ErrorKind, Read, Write};
use std::net::{Shutdown, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use sg_arm_driver::ur::{ScriptMode, ScriptState};

/// The controller cycle (e-Series, 500 Hz).
pub const CYCLE_S: f64 = 0.002;
/// The shortest time between two cycles while catching up.
pub const CATCH_UP_SPACING: Duration = Duration::from_micros(250);
/// The longest sleep between two looks at the sockets.
pub const POLL: Duration = Duration::from_micros(500);
/// Registers of each kind.
const REGISTERS: usize = 48;

/// What the emulated controller is.
#[derive(Debug, Clone)]
pub struct RtdeEmulatorOptions {
    /// Protocol versions `REQUEST_PROTOCOL_VERSION` accepts (default 1 and 2).
    pub protocol_versions: Vec<u16>,
    /// Variable names the setup replies report `NOT_FOUND`.
    pub not_found: Vec<String>,
    /// Input names the setup-inputs reply reports `IN_USE`.
    pub in_use: Vec<String>,
    /// `GET_URCONTROL_VERSION` reply: major, minor, bugfix, build.
    pub controller_version: [u32; 4],
    /// The TCP pose before anything moves it.
    pub initial_tcp_pose: [f64; 6],
    /// The register offset [`ReceivedCommand`] reads (default 24).
    pub register_offset: u8,
    /// Refuse `CONTROL_PACKAGE_START`.
    pub refuse_start: bool,
}

impl Default for RtdeEmulatorOptions {
    fn default() -> Self {
        Self {
            protocol_versions: vec![1, 2],
            not_found: Vec::new(),
            in_use: Vec::new(),
            controller_version: [5, 15, 2, 123_456],
            initial_tcp_pose: [0.4, -0.1, 0.3, 0.0, 3.1, 0.05],
            register_offset: 24,
            refuse_start: false,
        }
    }
}

/// One input data package as the controller applied it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReceivedCommand {
    /// When it was read from the socket.
    pub at: Instant,
    /// The first controller cycle that sees it.
    pub cycle: u64,
    /// `input_int_register_{o}` after it.
    pub mode: i32,
    /// `input_int_register_{o+1}` after it.
    pub counter: i32,
    /// `input_double_register_{o}`..`{o+5}` after it.
    pub target_pose: [f64; 6],
}

/// The running servo program.
#[derive(Debug, Clone)]
struct Program {
    offset: usize,
    watchdog_cycles: u64,
    watched_register: usize,
    rtde_watchdog_cycles: u64,
    started_cycle: u64,
    last_counter: i32,
    stale: u64,
    tripped: bool,
    moving: bool,
}

/// Everything the controller thread and the test share.
struct Inner {
    options: RtdeEmulatorOptions,
    // Faults.
    drop_outputs: u64,
    delay_next: Option<Duration>,
    swap_next: bool,
    frozen: bool,
    pending_text: Vec<Vec<u8>>,
    client: Option<TcpStream>,
    // The robot.
    robot_mode: i32,
    safety_mode: i32,
    runtime_state: u32,
    tcp_pose: [f64; 6],
    previous_pose: [f64; 6],
    tcp_speed: [f64; 6],
    input_int: [i32; REGISTERS],
    input_double: [f64; REGISTERS],
    output_int: [i32; REGISTERS],
    output_double: [f64; REGISTERS],
    /// Cycle of the last input package per input variable name (for the RTDE watchdog).
    input_updated: HashMap<String, u64>,
    program: Option<Program>,
    pending_program: Option<Program>,
    reported_state: Option<ScriptState>,
    // Records.
    cycle: u64,
    commands: Vec<ReceivedCommand>,
    script_states: Vec<(Instant, u64, ScriptState)>,
    stop_events: Vec<(Instant, u64, &'static str)>,
    uploaded: Vec<String>,
    script_errors: Vec<String>,
    outputs_sent: u64,
    connections: u64,
    protocol_requests: Vec<u16>,
    output_setups: Vec<(f64, Vec<String>)>,
    input_setups: Vec<Vec<String>>,
    bad_packages: u64,
}

/// A running emulator; dropping it stops its thread.
pub struct RtdeEmulator {
    rtde_port: u16,
    script_port: u16,
    inner: Arc<Mutex<Inner>>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl RtdeEmulator {
    /// Binds both ports on 127.0.0.1 and starts the controller thread.
    pub fn start(options: RtdeEmulatorOptions) -> Self {
        let rtde = TcpListener::bind("127.0.0.1:0").expect("bind RTDE port");
        let script = TcpListener::bind("127.0.0.1:0").expect("bind script port");
        rtde.set_nonblocking(true).expect("non-blocking");
        script.set_nonblocking(true).expect("non-blocking");
        let rtde_port = rtde.local_addr().expect("addr").port();
        let script_port = script.local_addr().expect("addr").port();
        let pose = options.initial_tcp_pose;
        let inner = Arc::new(Mutex::new(Inner {
            options,
            drop_outputs: 0,
            delay_next: None,
            swap_next: false,
            frozen: false,
            pending_text: Vec::new(),
            client: None,
            robot_mode: 7,
            safety_mode: 1,
            runtime_state: 1,
            tcp_pose: pose,
            previous_pose: pose,
            tcp_speed: [0.0; 6],
            input_int: [0; REGISTERS],
            input_double: [0.0; REGISTERS],
            output_int: [0; REGISTERS],
            output_double: [0.0; REGISTERS],
            input_updated: HashMap::new(),
            program: None,
            pending_program: None,
            reported_state: None,
            cycle: 0,
            commands: Vec::new(),
            script_states: Vec::new(),
            stop_events: Vec::new(),
            uploaded: Vec::new(),
            script_errors: Vec::new(),
            outputs_sent: 0,
            connections: 0,
            protocol_requests: Vec::new(),
            output_setups: Vec::new(),
            input_setups: Vec::new(),
            bad_packages: 0,
        }));
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let (inner, stop) = (Arc::clone(&inner), Arc::clone(&stop));
            std::thread::Builder::new()
                .name("rtde-emulator".to_owned())
                .spawn(move || Controller::new(rtde, script, inner, stop).run())
                .expect("spawn the emulator")
        };
        Self {
            rtde_port,
            script_port,
            inner,
            stop,
            thread: Some(thread),
        }
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        self.inner.lock().expect("emulator state")
    }

    /// The RTDE port on 127.0.0.1.
    pub fn rtde_port(&self) -> u16 {
        self.rtde_port
    }

    /// The script port on 127.0.0.1.
    pub fn script_port(&self) -> u16 {
        self.script_port
    }

    /// Skips the next `n` output packages (cycles pass, nothing is sent).
    pub fn drop_outputs(&self, n: u64) {
        self.lock().drop_outputs += n;
    }

    /// Holds the next output package for `delay`; packages after it wait behind it (TCP keeps
    /// order) and all go out at once when it is released.
    pub fn delay_next_output(&self, delay: Duration) {
        self.lock().delay_next = Some(delay);
    }

    /// Sends the next output package after the one following it.
    pub fn swap_next_outputs(&self) {
        self.lock().swap_next = true;
    }

    /// Stops (`true`) or resumes sending output packages; the connection stays open.
    pub fn freeze(&self, frozen: bool) {
        self.lock().frozen = frozen;
    }

    /// Closes the client's socket now.
    pub fn disconnect(&self) {
        if let Some(s) = self.lock().client.take() {
            let _ = s.shutdown(Shutdown::Both);
        }
    }

    /// Sets `safety_mode`.
    pub fn set_safety_mode(&self, mode: i32) {
        self.lock().safety_mode = mode;
    }

    /// A protective stop as the controller makes one (a collision, a limit): the arm stops,
    /// the safety mode becomes 3 and the running program is stopped from outside (its output
    /// registers keep their last values, `runtime_state` returns to 1).
    pub fn protective_stop(&self) {
        let now = Instant::now();
        let mut inner = self.lock();
        inner.safety_mode = 3;
        let k = inner.cycle;
        if inner.program.take().is_some() {
            inner.runtime_state = 1;
            inner.stop_events.push((now, k, "protective stop"));
        }
    }

    /// Sets `robot_mode`.
    pub fn set_robot_mode(&self, mode: i32) {
        self.lock().robot_mode = mode;
    }

    /// Sets `runtime_state` (a program start or stop sets it again).
    pub fn set_runtime_state(&self, state: u32) {
        self.lock().runtime_state = state;
    }

    /// Queues a protocol-2 text message, sent before the next output package.
    pub fn send_text_message(&self, message: &str, source: &str, level: u8) {
        let mut payload = vec![u8::try_from(message.len()).expect("short message")];
        payload.extend_from_slice(message.as_bytes());
        payload.push(u8::try_from(source.len()).expect("short source"));
        payload.extend_from_slice(source.as_bytes());
        payload.push(level);
        self.lock().pending_text.push(package(b'M', &payload));
    }

    /// Every input data package applied, in order.
    pub fn commands(&self) -> Vec<ReceivedCommand> {
        self.lock().commands.clone()
    }

    /// Every change of the servo program's reported state.
    pub fn script_states(&self) -> Vec<(Instant, u64, ScriptState)> {
        self.lock().script_states.clone()
    }

    /// Every stop: `"stopl"`, `"watchdog"`, `"exit"` or `"disconnect"` (see the module docs).
    pub fn stop_events(&self) -> Vec<(Instant, u64, &'static str)> {
        self.lock().stop_events.clone()
    }

    /// Every program text received on the script port.
    pub fn uploaded_scripts(&self) -> Vec<String> {
        self.lock().uploaded.clone()
    }

    /// Why a `def sg_servo():` text could not be run.
    pub fn script_errors(&self) -> Vec<String> {
        self.lock().script_errors.clone()
    }

    /// Output packages put on the wire.
    pub fn outputs_sent(&self) -> u64 {
        self.lock().outputs_sent
    }

    /// RTDE connections accepted.
    pub fn connections(&self) -> u64 {
        self.lock().connections
    }

    /// Versions asked for by `REQUEST_PROTOCOL_VERSION`, in order.
    pub fn protocol_requests(&self) -> Vec<u16> {
        self.lock().protocol_requests.clone()
    }

    /// Every output setup: frequency and names.
    pub fn output_setups(&self) -> Vec<(f64, Vec<String>)> {
        self.lock().output_setups.clone()
    }

    /// Every input setup's names.
    pub fn input_setups(&self) -> Vec<Vec<String>> {
        self.lock().input_setups.clone()
    }

    /// Packages the emulator could not use (unknown type or recipe, bad payload).
    pub fn bad_packages(&self) -> u64 {
        self.lock().bad_packages
    }

    /// The TCP pose now.
    pub fn tcp_pose(&self) -> [f64; 6] {
        self.lock().tcp_pose
    }

    /// Whether the servo program is servoing (moving).
    pub fn is_moving(&self) -> bool {
        self.lock().program.as_ref().is_some_and(|p| p.moving)
    }

    /// Whether a servo program runs.
    pub fn program_running(&self) -> bool {
        self.lock().program.is_some()
    }

    /// The last controller cycle run.
    pub fn cycle(&self) -> u64 {
        self.lock().cycle
    }
}

impl Drop for RtdeEmulator {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        self.disconnect();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// A whole package: `u16 size` (header included), `u8 type`, payload.
fn package(type_code: u8, payload: &[u8]) -> Vec<u8> {
    let size = u16::try_from(payload.len() + 3).expect("package fits u16");
    let mut out = size.to_be_bytes().to_vec();
    out.push(type_code);
    out.extend_from_slice(payload);
    out
}

/// The type an output variable has (RTDE guide), `None` if this controller does not know it.
fn output_type(name: &str) -> Option<&'static str> {
    match name {
        "timestamp" | "speed_scaling" | "target_speed_fraction" => Some("DOUBLE"),
        "actual_TCP_pose" | "actual_TCP_speed" | "target_TCP_pose" | "target_TCP_speed"
        | "actual_q" => Some("VECTOR6D"),
        "robot_mode" | "safety_mode" => Some("INT32"),
        "runtime_state" | "robot_status_bits" | "safety_status_bits" => Some("UINT32"),
        "actual_digital_input_bits" => Some("UINT64"),
        _ => register_index(name, "output_int_register_")
            .map(|_| "INT32")
            .or_else(|| register_index(name, "output_double_register_").map(|_| "DOUBLE")),
    }
}

/// The type an input variable has, `None` if unknown.
fn input_type(name: &str) -> Option<&'static str> {
    match name {
        "speed_slider_mask" | "input_bit_registers0_to_31" => Some("UINT32"),
        "speed_slider_fraction" => Some("DOUBLE"),
        "standard_digital_output_mask" | "standard_digital_output" => Some("UINT8"),
        _ => register_index(name, "input_int_register_")
            .map(|_| "INT32")
            .or_else(|| register_index(name, "input_double_register_").map(|_| "DOUBLE")),
    }
}

fn register_index(name: &str, prefix: &str) -> Option<usize> {
    let digits = name.strip_prefix(prefix)?;
    let n: usize = digits.parse().ok()?;
    (n < REGISTERS && n.to_string() == digits).then_some(n)
}

fn type_size(t: &str) -> usize {
    match t {
        "BOOL" | "UINT8" => 1,
        "UINT32" | "INT32" => 4,
        "UINT64" | "DOUBLE" => 8,
        "VECTOR6D" => 48,
        _ => 24,
    }
}

/// The output recipe of a connection.
struct OutputRecipe {
    id: u8,
    names: Vec<String>,
    decimation: u64,
}

/// One RTDE client connection.
struct Conn {
    stream: TcpStream,
    inbuf: Vec<u8>,
    outbuf: Vec<u8>,
    next_recipe_id: u8,
    output: Option<OutputRecipe>,
    inputs: HashMap<u8, Vec<(String, &'static str)>>,
    started: bool,
    start_cycle: u64,
    held: Vec<Vec<u8>>,
    hold_until: Option<Instant>,
    swapped: Option<Vec<u8>>,
}

/// An upload in progress on the script port.
struct Upload {
    stream: TcpStream,
    text: Vec<u8>,
}

struct Controller {
    rtde: TcpListener,
    script: TcpListener,
    inner: Arc<Mutex<Inner>>,
    stop: Arc<AtomicBool>,
    conn: Option<Conn>,
    uploads: Vec<Upload>,
}

impl Controller {
    fn new(
        rtde: TcpListener,
        script: TcpListener,
        inner: Arc<Mutex<Inner>>,
        stop: Arc<AtomicBool>,
    ) -> Self {
        Self {
            rtde,
            script,
            inner,
            stop,
            conn: None,
            uploads: Vec::new(),
        }
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        self.inner.lock().expect("emulator state")
    }

    fn run(mut self) {
        let period = Duration::from_secs_f64(CYCLE_S);
        let start = Instant::now();
        let mut next_cycle: u64 = 0;
        let mut last_run = start;
        while !self.stop.load(Ordering::Relaxed) {
            self.accept();
            self.poll_uploads();
            self.read();
            let due = start + period * u32::try_from(next_cycle).unwrap_or(u32::MAX);
            let ready = due.max(last_run + CATCH_UP_SPACING);
            let now = Instant::now();
            if now >= ready {
                self.cycle(next_cycle);
                next_cycle += 1;
                last_run = now;
            } else {
                std::thread::sleep((ready - now).min(POLL));
            }
        }
    }

    fn accept(&mut self) {
        if self.conn.is_none()
            && let Ok((stream, _)) = self.rtde.accept()
        {
            let _ = stream.set_nonblocking(true);
            let _ = stream.set_nodelay(true);
            let mut inner = self.lock();
            inner.connections += 1;
            inner.client = stream.try_clone().ok();
            drop(inner);
            self.conn = Some(Conn {
                stream,
                inbuf: Vec::new(),
                outbuf: Vec::new(),
                next_recipe_id: 1,
                output: None,
                inputs: HashMap::new(),
                started: false,
                start_cycle: 0,
                held: Vec::new(),
                hold_until: None,
                swapped: None,
            });
        }
        while let Ok((stream, _)) = self.script.accept() {
            let _ = stream.set_nonblocking(true);
            self.uploads.push(Upload {
                stream,
                text: Vec::new(),
            });
        }
    }

    fn poll_uploads(&mut self) {
        let mut done = Vec::new();
        for (k, up) in self.uploads.iter_mut().enumerate() {
            let mut buf = [0u8; 4096];
            loop {
                match up.stream.read(&mut buf) {
                    Ok(0) => {
                        done.push(k);
                        break;
                    }
                    Ok(n) => up.text.extend_from_slice(&buf[..n]),
                    Err(e) if e.kind() == ErrorKind::Interrupted => {}
                    Err(e) if e.kind() == ErrorKind::WouldBlock => break,
                    Err(_) => {
                        done.push(k);
                        break;
                    }
                }
            }
        }
        for k in done.into_iter().rev() {
            let up = self.uploads.swap_remove(k);
            let text = String::from_utf8_lossy(&up.text).into_owned();
            drop(up); // closes: the uploader's drain sees the end
            self.program_received(text);
        }
    }

    fn program_received(&self, text: String) {
        let mut inner = self.lock();
        inner.uploaded.push(text.clone());
        // Any new program replaces a running one (stopped from outside: no register writes).
        if inner.program.take().is_some() {
            inner.runtime_state = 1;
        }
        inner.pending_program = None;
        if text.starts_with("def sg_servo():") {
            match parse_program(&text) {
                Ok(p) => inner.pending_program = Some(p),
                Err(e) => inner.script_errors.push(e),
            }
        }
    }

    /// Reads (without blocking) and handles what the client sent.
    fn read(&mut self) {
        let Some(conn) = self.conn.as_mut() else {
            return;
        };
        let mut alive = true;
        let mut buf = [0u8; 16 * 1024];
        let mut got = false;
        loop {
            match conn.stream.read(&mut buf) {
                Ok(0) => {
                    alive = false;
                    break;
                }
                Ok(n) => {
                    conn.inbuf.extend_from_slice(&buf[..n]);
                    got = true;
                }
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) if e.kind() == ErrorKind::WouldBlock => break,
                Err(_) => {
                    alive = false;
                    break;
                }
            }
        }
        if !got && alive {
            return;
        }
        let at = Instant::now();
        let mut inner = self.inner.lock().expect("emulator state");
        if alive {
            alive = process_packages(conn, &mut inner, at);
        }
        if alive {
            alive = flush(conn);
        }
        if !alive {
            self.conn = None;
            inner.client = None;
        }
    }

    /// One controller cycle.
    fn cycle(&mut self, k: u64) {
        let now = Instant::now();
        let mut inner = self.inner.lock().expect("emulator state");
        inner.cycle = k;
        if let Some(mut p) = inner.pending_program.take() {
            // rtde_set_watchdog, state Idle, last_counter = counter, stale = 0.
            p.started_cycle = k;
            p.last_counter = inner.input_int[p.offset + 1];
            inner.output_int[p.offset] = ScriptState::Idle.code();
            inner.runtime_state = 2;
            report_state(&mut inner, now, k, ScriptState::Idle);
            inner.program = Some(p);
        }
        rtde_watchdog(&mut inner, now, k);
        step_program(&mut inner, now, k);
        let (pose, previous) = (inner.tcp_pose, inner.previous_pose);
        for i in 0..6 {
            inner.tcp_speed[i] = (pose[i] - previous[i]) / CYCLE_S;
        }
        inner.previous_pose = pose;

        let Some(conn) = self.conn.as_mut() else {
            return;
        };
        for text in std::mem::take(&mut inner.pending_text) {
            conn.outbuf.extend_from_slice(&text);
        }
        send_output(conn, &mut inner, now, k);
        if !flush(conn) {
            self.conn = None;
            inner.client = None;
        }
    }
}

fn report_state(inner: &mut Inner, now: Instant, cycle: u64, state: ScriptState) {
    if let Some(p) = &inner.program {
        inner.output_int[p.offset] = state.code();
    }
    if inner.reported_state != Some(state) {
        inner.reported_state = Some(state);
        inner.script_states.push((now, cycle, state));
    }
}

/// The controller's `rtde_set_watchdog(..., "stop")`: no input update of the watched register
/// for more than `rtde_watchdog_cycles` cycles stops the program.
fn rtde_watchdog(inner: &mut Inner, now: Instant, k: u64) {
    let Some(p) = &inner.program else {
        return;
    };
    let name = format!("input_int_register_{}", p.watched_register);
    let last = inner
        .input_updated
        .get(&name)
        .copied()
        .unwrap_or(0)
        .max(p.started_cycle);
    if k.saturating_sub(last) > p.rtde_watchdog_cycles {
        inner.program = None;
        inner.runtime_state = 1;
        inner.stop_events.push((now, k, "disconnect"));
    }
}

/// One cycle of the servo program, as `ur::script`'s module docs describe it.
fn step_program(inner: &mut Inner, now: Instant, k: u64) {
    let Some(mut p) = inner.program.take() else {
        return;
    };
    let o = p.offset;
    let mode = inner.input_int[o];
    let counter = inner.input_int[o + 1];
    if counter == p.last_counter {
        p.stale += 1;
    } else {
        p.stale = 0;
        p.last_counter = counter;
    }
    inner.output_int[o + 1] = p.last_counter;
    let mut running = true;
    let state = if mode == ScriptMode::Servo.code() {
        if p.tripped {
            ScriptState::Tripped
        } else if p.stale >= p.watchdog_cycles {
            inner.stop_events.push((now, k, "watchdog"));
            p.moving = false;
            p.tripped = true;
            ScriptState::Tripped
        } else {
            let mut target = [0.0; 6];
            target.copy_from_slice(&inner.input_double[o..o + 6]);
            inner.tcp_pose = target;
            p.moving = true;
            ScriptState::Servoing
        }
    } else if mode == ScriptMode::Exit.code() {
        inner.stop_events.push((now, k, "exit"));
        p.moving = false;
        running = false;
        ScriptState::NotRunning
    } else {
        p.tripped = false;
        if p.moving {
            inner.stop_events.push((now, k, "stopl"));
            p.moving = false;
        }
        if mode == ScriptMode::Idle.code() {
            ScriptState::Idle
        } else {
            ScriptState::Stopped
        }
    };
    inner.program = Some(p);
    report_state(inner, now, k, state);
    if !running {
        inner.program = None;
        inner.runtime_state = 1;
    }
}

fn parse_program(text: &str) -> Result<Program, String> {
    fn constant<T: std::str::FromStr>(text: &str, name: &str) -> Result<T, String> {
        let prefix = format!("{name} = ");
        text.lines()
            .find_map(|l| l.trim().strip_prefix(prefix.as_str()))
            .ok_or_else(|| format!("no `{name} = ` line"))?
            .trim()
            .parse()
            .map_err(|_| format!("`{name}` is not a number"))
    }
    let offset: usize = constant(text, "REGISTER_OFFSET")?;
    let watchdog_cycles: u64 = constant(text, "WATCHDOG_CYCLES")?;
    let _: f64 = constant(text, "STOP_DECELERATION")?;
    if offset + 6 > REGISTERS {
        return Err(format!("REGISTER_OFFSET {offset} out of range"));
    }
    let call = text
        .split("rtde_set_watchdog(\"input_int_register_")
        .nth(1)
        .ok_or("no rtde_set_watchdog on an input_int_register")?;
    let (register, rest) = call.split_once("\", ").ok_or("bad rtde_set_watchdog")?;
    let (hz, action) = rest.split_once(", ").ok_or("bad rtde_set_watchdog")?;
    if !action.starts_with("\"stop\")") {
        return Err(format!(
            "rtde_set_watchdog action is {action:?}, not \"stop\""
        ));
    }
    let watched_register: usize = register.parse().map_err(|_| "bad watchdog register")?;
    let hz: f64 = hz.parse().map_err(|_| "bad watchdog frequency")?;
    if hz.is_nan() || hz <= 0.0 {
        return Err("watchdog frequency not > 0".to_owned());
    }
    Ok(Program {
        offset,
        watchdog_cycles,
        watched_register,
        // 1/hz s in 500 Hz cycles; a small positive count.
        rtde_watchdog_cycles: (500.0 / hz).ceil() as u64,
        started_cycle: 0,
        last_counter: 0,
        stale: 0,
        tripped: false,
        moving: false,
    })
}

/// Writes what is pending; `false` if the connection is dead or the client stopped reading
/// (more than 4 MiB pending).
fn flush(conn: &mut Conn) -> bool {
    while !conn.outbuf.is_empty() {
        match conn.stream.write(&conn.outbuf) {
            Ok(0) => return false,
            Ok(n) => {
                conn.outbuf.drain(..n);
            }
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) if e.kind() == ErrorKind::WouldBlock => {
                return conn.outbuf.len() <= 4 << 20;
            }
            Err(_) => return false,
        }
    }
    true
}

/// Handles every complete package in `conn.inbuf`; `false` to drop the connection.
fn process_packages(conn: &mut Conn, inner: &mut Inner, at: Instant) -> bool {
    let mut start = 0;
    let ok = loop {
        let rest = &conn.inbuf[start..];
        if rest.len() < 3 {
            break true;
        }
        let size = usize::from(u16::from_be_bytes([rest[0], rest[1]]));
        if size < 3 {
            inner.bad_packages += 1;
            break false;
        }
        if rest.len() < size {
            break true;
        }
        let type_code = rest[2];
        let payload = rest[3..size].to_vec();
        start += size;
        handle(conn, inner, type_code, &payload, at);
    };
    conn.inbuf.drain(..start);
    ok
}

fn handle(conn: &mut Conn, inner: &mut Inner, type_code: u8, payload: &[u8], at: Instant) {
    match type_code {
        b'V' => {
            let Ok(bytes) = <[u8; 2]>::try_from(payload) else {
                inner.bad_packages += 1;
                return;
            };
            let version = u16::from_be_bytes(bytes);
            inner.protocol_requests.push(version);
            let accepted = inner.options.protocol_versions.contains(&version);
            conn.outbuf
                .extend_from_slice(&package(b'V', &[u8::from(accepted)]));
        }
        b'v' => {
            let mut reply = Vec::new();
            for x in inner.options.controller_version {
                reply.extend_from_slice(&x.to_be_bytes());
            }
            conn.outbuf.extend_from_slice(&package(b'v', &reply));
        }
        b'O' => {
            let Some((freq, names)) = payload.split_first_chunk::<8>() else {
                inner.bad_packages += 1;
                return;
            };
            let frequency = f64::from_be_bytes(*freq);
            let names: Vec<String> = String::from_utf8_lossy(names)
                .split(',')
                .map(str::to_owned)
                .collect();
            inner.output_setups.push((frequency, names.clone()));
            let types: Vec<&str> = names
                .iter()
                .map(|n| {
                    if inner.options.not_found.contains(n) {
                        None
                    } else {
                        output_type(n)
                    }
                    .unwrap_or("NOT_FOUND")
                })
                .collect();
            let valid =
                types.iter().all(|t| *t != "NOT_FOUND") && frequency > 0.0 && frequency <= 500.0;
            let id = if valid { conn.next_recipe_id } else { 0 };
            if valid {
                conn.next_recipe_id += 1;
                conn.output = Some(OutputRecipe {
                    id,
                    names,
                    // 500 Hz / frequency, rounded: a small positive count.
                    decimation: ((500.0 / frequency).round() as u64).max(1),
                });
            }
            let mut reply = vec![id];
            reply.extend_from_slice(types.join(",").as_bytes());
            conn.outbuf.extend_from_slice(&package(b'O', &reply));
        }
        b'I' => {
            let names: Vec<String> = String::from_utf8_lossy(payload)
                .split(',')
                .map(str::to_owned)
                .collect();
            inner.input_setups.push(names.clone());
            let types: Vec<&'static str> = names
                .iter()
                .map(|n| {
                    if inner.options.not_found.contains(n) {
                        "NOT_FOUND"
                    } else if inner.options.in_use.contains(n) {
                        "IN_USE"
                    } else {
                        input_type(n).unwrap_or("NOT_FOUND")
                    }
                })
                .collect();
            let valid = types.iter().all(|t| *t != "NOT_FOUND" && *t != "IN_USE");
            let id = if valid { conn.next_recipe_id } else { 0 };
            if valid {
                conn.next_recipe_id += 1;
                conn.inputs
                    .insert(id, names.into_iter().zip(types.iter().copied()).collect());
            }
            let mut reply = vec![id];
            reply.extend_from_slice(types.join(",").as_bytes());
            conn.outbuf.extend_from_slice(&package(b'I', &reply));
        }
        b'S' => {
            let accepted = !inner.options.refuse_start && conn.output.is_some();
            if accepted {
                conn.started = true;
                conn.start_cycle = inner.cycle + 1;
            }
            conn.outbuf
                .extend_from_slice(&package(b'S', &[u8::from(accepted)]));
        }
        b'P' => {
            conn.started = false;
            conn.outbuf.extend_from_slice(&package(b'P', &[1]));
        }
        b'U' => apply_inputs(conn, inner, payload, at),
        _ => inner.bad_packages += 1,
    }
}

/// Decodes an input data package with the types announced for its recipe and applies it.
fn apply_inputs(conn: &Conn, inner: &mut Inner, payload: &[u8], at: Instant) {
    let Some((&id, mut fields)) = payload.split_first() else {
        inner.bad_packages += 1;
        return;
    };
    let Some(recipe) = conn.inputs.get(&id) else {
        inner.bad_packages += 1;
        return;
    };
    let expected: usize = recipe.iter().map(|(_, t)| type_size(t)).sum();
    if !conn.started || fields.len() != expected {
        inner.bad_packages += 1;
        return;
    }
    let cycle = inner.cycle + 1;
    for (name, t) in recipe {
        let (value, rest) = fields.split_at(type_size(t));
        fields = rest;
        if let Some(n) = register_index(name, "input_int_register_") {
            inner.input_int[n] = i32::from_be_bytes(value.try_into().expect("4 bytes"));
        } else if let Some(n) = register_index(name, "input_double_register_") {
            inner.input_double[n] = f64::from_be_bytes(value.try_into().expect("8 bytes"));
        }
        inner.input_updated.insert(name.clone(), cycle);
    }
    let o = usize::from(inner.options.register_offset);
    let mut target_pose = [0.0; 6];
    target_pose.copy_from_slice(&inner.input_double[o..o + 6]);
    let command = ReceivedCommand {
        at,
        cycle,
        mode: inner.input_int[o],
        counter: inner.input_int[o + 1],
        target_pose,
    };
    inner.commands.push(command);
}

/// The output package of cycle `k`, through the faults.
fn send_output(conn: &mut Conn, inner: &mut Inner, now: Instant, k: u64) {
    if let Some(until) = conn.hold_until
        && now >= until
    {
        conn.hold_until = None;
        for p in conn.held.drain(..) {
            conn.outbuf.extend_from_slice(&p);
            inner.outputs_sent += 1;
        }
    }
    let Some(recipe) = &conn.output else {
        return;
    };
    if !conn.started
        || k < conn.start_cycle
        || !(k - conn.start_cycle).is_multiple_of(recipe.decimation)
    {
        return;
    }
    if inner.frozen {
        return;
    }
    if inner.drop_outputs > 0 {
        inner.drop_outputs -= 1;
        return;
    }
    let mut payload = vec![recipe.id];
    for name in &recipe.names {
        encode_value(inner, name, k, &mut payload);
    }
    let this = package(b'U', &payload);
    if inner.swap_next {
        inner.swap_next = false;
        conn.swapped = Some(this);
        return;
    }
    let mut batch = vec![this];
    batch.extend(conn.swapped.take());
    if let Some(d) = inner.delay_next.take() {
        conn.hold_until = Some(now + d);
    }
    if conn.hold_until.is_some() {
        conn.held.extend(batch);
    } else {
        for p in batch {
            conn.outbuf.extend_from_slice(&p);
            inner.outputs_sent += 1;
        }
    }
}

fn encode_value(inner: &Inner, name: &str, k: u64, out: &mut Vec<u8>) {
    let v6 = |out: &mut Vec<u8>, v: &[f64; 6]| {
        for x in v {
            out.extend_from_slice(&x.to_be_bytes());
        }
    };
    match name {
        // Cycle counts stay far below 2^53: exact.
        "timestamp" => out.extend_from_slice(&(k as f64 * CYCLE_S).to_be_bytes()),
        "actual_TCP_pose" | "target_TCP_pose" => v6(out, &inner.tcp_pose),
        "actual_TCP_speed" | "target_TCP_speed" => v6(out, &inner.tcp_speed),
        "actual_q" => v6(out, &[0.0; 6]),
        "robot_mode" => out.extend_from_slice(&inner.robot_mode.to_be_bytes()),
        "safety_mode" => out.extend_from_slice(&inner.safety_mode.to_be_bytes()),
        "runtime_state" => out.extend_from_slice(&inner.runtime_state.to_be_bytes()),
        "speed_scaling" | "target_speed_fraction" => out.extend_from_slice(&1.0f64.to_be_bytes()),
        "robot_status_bits" | "safety_status_bits" => out.extend_from_slice(&0u32.to_be_bytes()),
        "actual_digital_input_bits" => out.extend_from_slice(&0u64.to_be_bytes()),
        _ => {
            if let Some(n) = register_index(name, "output_int_register_") {
                out.extend_from_slice(&inner.output_int[n].to_be_bytes());
            } else if let Some(n) = register_index(name, "output_double_register_") {
                out.extend_from_slice(&inner.output_double[n].to_be_bytes());
            }
        }
    }
}
