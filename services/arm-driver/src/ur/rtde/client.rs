//! [`RtdeClient`]: the RTDE client over a `std::net::TcpStream` (`TCP_NODELAY`).
//!
//! [`connect`](RtdeClient::connect) runs the whole handshake: protocol version 2, controller
//! version, the output recipe at the configured frequency, the input recipe, start. Then the
//! caller's loop calls [`receive_state`](RtdeClient::receive_state) (every package, in order)
//! or [`receive_newest_state`](RtdeClient::receive_newest_state) (the newest one available)
//! and [`send`](RtdeClient::send) once per cycle. Both block at most `receive_timeout`.
//!
//! A reader thread does the blocking socket reads into a shared buffer and wakes the caller,
//! which waits on a condition variable with an exact deadline: socket read timeouts
//! (`SO_RCVTIMEO`) count in kernel ticks on Linux (8 ms at least on the development VM, 24 ms
//! for 20 ms asked), far too coarse for a 2 ms loop.

use std::collections::VecDeque;
use std::io::{ErrorKind, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpStream, ToSocketAddrs};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use thiserror::Error;

use super::protocol::{
    ControllerPackage, ControllerVersion, DataType, Framer, IN_USE, NOT_FOUND, PROTOCOL_VERSION,
    PackageType, ProtocolError, RTDE_PORT, Request, SetupReply, TextMessage,
    decode_controller_package,
};
use super::recipe::{
    INPUT_TYPES, OUTPUT_TYPES, RobotState, ServoRegisters, input_variable_names,
    output_variable_names,
};
use crate::ur::registers::check_register_offset;

/// Text messages kept for [`RtdeClient::take_text_messages`]; older ones are dropped.
pub const MAX_TEXT_MESSAGES: usize = 64;
/// The highest output frequency an e-Series controller serves (its control cycle).
pub const MAX_FREQUENCY_HZ: f64 = 500.0;

/// Where and how to connect.
#[derive(Debug, Clone, PartialEq)]
pub struct RtdeClientConfig {
    /// IPv4 address or host name of the controller.
    pub address: String,
    /// RTDE port (30004 on every UR controller).
    pub port: u16,
    /// Output packages per second (0 < f ≤ 500; 500 = every controller cycle on e-Series).
    pub frequency_hz: f64,
    /// First register of the recipes (24..=42, see [`check_register_offset`]).
    pub register_offset: u8,
    /// Bound on the TCP connect and on each handshake reply (> 0).
    pub connect_timeout: Duration,
    /// Bound on one receive call (exact), and roughly (the kernel counts send timeouts in ticks)
    /// on one send that finds the socket buffer full (> 0).
    pub receive_timeout: Duration,
}

impl Default for RtdeClientConfig {
    /// No address (set it), port 30004, 500 Hz, offset 24, 2 s connect, 10 ms receive.
    fn default() -> Self {
        Self {
            address: String::new(),
            port: RTDE_PORT,
            frequency_hz: MAX_FREQUENCY_HZ,
            register_offset: 24,
            connect_timeout: Duration::from_secs(2),
            receive_timeout: Duration::from_millis(10),
        }
    }
}

impl RtdeClientConfig {
    /// Checks every field against the ranges on its doc.
    pub fn validate(&self) -> Result<(), String> {
        if self.address.trim().is_empty() {
            return Err("address is empty: set the UR controller's IP address".to_owned());
        }
        if !(self.frequency_hz.is_finite()
            && self.frequency_hz > 0.0
            && self.frequency_hz <= MAX_FREQUENCY_HZ)
        {
            return Err(format!(
                "frequency_hz is {}, must be in (0, 500]",
                self.frequency_hz
            ));
        }
        check_register_offset(self.register_offset)?;
        if self.connect_timeout.is_zero() {
            return Err("connect_timeout is 0, must be > 0".to_owned());
        }
        if self.receive_timeout.is_zero() {
            return Err("receive_timeout is 0, must be > 0".to_owned());
        }
        Ok(())
    }
}

/// Why the client failed.
#[derive(Debug, Error)]
pub enum RtdeError {
    /// The config is invalid.
    #[error("invalid RTDE client config: {reason}")]
    Config {
        /// What is wrong.
        reason: String,
    },
    /// `address:port` does not resolve.
    #[error("cannot resolve UR controller address {address}:{port}")]
    Resolve {
        /// The configured address.
        address: String,
        /// The configured port.
        port: u16,
    },
    /// A socket call failed.
    #[error("RTDE connection, {context}: {source}")]
    Io {
        /// What the client was doing.
        context: &'static str,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// A handshake reply did not come in time.
    #[error("the UR controller did not answer {waiting_for} within {timeout:?}")]
    Timeout {
        /// The reply waited for.
        waiting_for: &'static str,
        /// How long the client waited.
        timeout: Duration,
    },
    /// The controller does not speak the protocol version.
    #[error(
        "the UR controller refused RTDE protocol version {version} (its software is too old for \
         it; e-Series controllers speak version 2)"
    )]
    ProtocolRefused {
        /// The version asked for.
        version: u16,
    },
    /// An output variable is unknown to the controller.
    #[error(
        "RTDE output variable {name} is NOT_FOUND on this controller (its software is too old \
         for it, or the name is wrong)"
    )]
    UnknownOutput {
        /// The variable.
        name: String,
    },
    /// An input variable is unknown to the controller.
    #[error(
        "RTDE input variable {name} is NOT_FOUND on this controller (its software is too old \
         for it, or the register_offset is out of range)"
    )]
    UnknownInput {
        /// The variable.
        name: String,
    },
    /// An input variable is written by someone else.
    #[error(
        "RTDE input variable {name} is IN_USE: another RTDE client (e.g. the UR ROS driver or a \
         fieldbus) holds it; choose another register_offset"
    )]
    InputInUse {
        /// The variable.
        name: String,
    },
    /// The controller gives a variable another type than the recipe's.
    #[error(
        "RTDE variable {name} has type {got} on this controller, the driver expects {expected}"
    )]
    TypeMismatch {
        /// The variable.
        name: String,
        /// The recipe's type.
        expected: &'static str,
        /// The controller's type.
        got: String,
    },
    /// A setup reply lists another number of types than names were requested.
    #[error("RTDE {recipe} setup reply lists {got} types for {expected} variables")]
    SetupReplyLength {
        /// `"output"` or `"input"`.
        recipe: &'static str,
        /// Names requested.
        expected: usize,
        /// Types received.
        got: usize,
    },
    /// A package is not valid protocol 2.
    #[error("malformed RTDE package ({context}): {source}")]
    Malformed {
        /// What the client was doing.
        context: &'static str,
        /// What is wrong.
        #[source]
        source: ProtocolError,
    },
    /// The controller answered a handshake request with another package.
    #[error("the UR controller sent {got} while the client waited for {expected}")]
    UnexpectedPackage {
        /// The reply waited for.
        expected: &'static str,
        /// The package type received.
        got: &'static str,
    },
    /// `CONTROL_PACKAGE_START` was refused.
    #[error("the UR controller refused to start RTDE synchronization")]
    StartRefused,
    /// `CONTROL_PACKAGE_PAUSE` was refused.
    #[error("the UR controller refused to pause RTDE synchronization")]
    PauseRefused,
    /// Receive or send while paused.
    #[error("RTDE synchronization is paused: call start() first")]
    NotStarted,
    /// The connection is gone (closed by the controller, reset, or a failed send).
    #[error("the UR controller closed the RTDE connection")]
    Disconnected,
}

fn io(context: &'static str) -> impl FnOnce(std::io::Error) -> RtdeError {
    move |source| RtdeError::Io { context, source }
}

fn malformed(context: &'static str) -> impl FnOnce(ProtocolError) -> RtdeError {
    move |source| RtdeError::Malformed { context, source }
}

fn is_disconnect(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        ErrorKind::ConnectionReset
            | ErrorKind::ConnectionAborted
            | ErrorKind::BrokenPipe
            | ErrorKind::UnexpectedEof
            | ErrorKind::NotConnected
    )
}

/// Counters of one client since it connected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RtdeCounters {
    /// Output packages accepted (newer timestamp than every earlier one).
    pub states: u64,
    /// Output packages dropped because their timestamp was not newer than the last accepted.
    pub out_of_order: u64,
    /// Accepted states passed over: by [`RtdeClient::receive_newest_state`] for a newer one,
    /// or received while pausing.
    pub skipped: u64,
    /// Text messages received.
    pub text_messages: u64,
    /// Text messages dropped from the bounded queue before being taken.
    pub text_messages_dropped: u64,
    /// Packages of a type not expected after the handshake (skipped).
    pub unexpected_packages: u64,
    /// Input data packages sent.
    pub commands_sent: u64,
}

/// An owned handshake reply.
enum Reply {
    Accepted(bool),
    Version(ControllerVersion),
    Setup(SetupReply),
}

/// Bytes the reader thread buffers before it stops reading (TCP then holds the rest back).
const READER_BUFFER_LIMIT: usize = 8 << 20;

/// What the reader thread hands over.
#[derive(Debug, Default)]
struct Incoming {
    bytes: Vec<u8>,
    /// How the stream ended, once it has.
    end: Option<std::io::Result<()>>,
    /// The client is dropping: stop.
    quit: bool,
}

#[derive(Debug, Default)]
struct Shared {
    incoming: Mutex<Incoming>,
    /// Bytes arrived or the stream ended.
    data: Condvar,
    /// The client took the bytes.
    space: Condvar,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, Incoming> {
        // Neither side panics while holding the lock; a poisoned one still holds valid bytes.
        self.incoming.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// The reader thread: blocking reads until the stream ends.
fn read_stream(mut stream: TcpStream, shared: &Shared) {
    let mut buf = vec![0u8; 64 * 1024];
    loop {
        let result = stream.read(&mut buf);
        let mut incoming = shared.lock();
        match result {
            Ok(0) => incoming.end = Some(Ok(())),
            Ok(n) => incoming.bytes.extend_from_slice(&buf[..n]),
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) => incoming.end = Some(Err(e)),
        }
        shared.data.notify_all();
        while incoming.bytes.len() >= READER_BUFFER_LIMIT && !incoming.quit {
            incoming = shared
                .space
                .wait(incoming)
                .unwrap_or_else(PoisonError::into_inner);
        }
        if incoming.end.is_some() || incoming.quit {
            return;
        }
    }
}

/// An RTDE client with the driver's recipes. One loop receives and sends; a reader thread
/// (stopped on drop) feeds it.
#[derive(Debug)]
pub struct RtdeClient {
    stream: TcpStream,
    shared: Arc<Shared>,
    reader: Option<JoinHandle<()>>,
    framer: Framer,
    out: Vec<u8>,
    version: ControllerVersion,
    output_recipe: u8,
    input_recipe: u8,
    connect_timeout: Duration,
    receive_timeout: Duration,
    started: bool,
    closed: bool,
    last_timestamp: f64,
    texts: VecDeque<String>,
    counters: RtdeCounters,
}

fn record_text(texts: &mut VecDeque<String>, counters: &mut RtdeCounters, m: &TextMessage) {
    counters.text_messages += 1;
    if texts.len() >= MAX_TEXT_MESSAGES {
        texts.pop_front();
        counters.text_messages_dropped += 1;
    }
    texts.push_back(format!(
        "{} from {}: {}",
        m.level.word(),
        m.source,
        m.message
    ));
}

fn package_name(code: u8) -> &'static str {
    PackageType::from_code(code).map_or("an unknown package type", PackageType::name)
}

/// Checks a setup reply against the names asked for and the recipe's types.
fn check_setup(
    recipe: &'static str,
    names: &[String],
    expected: &[DataType],
    reply: &SetupReply,
) -> Result<(), RtdeError> {
    if reply.types.len() != names.len() {
        return Err(RtdeError::SetupReplyLength {
            recipe,
            expected: names.len(),
            got: reply.types.len(),
        });
    }
    for ((name, want), got) in names.iter().zip(expected).zip(&reply.types) {
        let name = name.clone();
        match got.as_str() {
            NOT_FOUND if recipe == "output" => return Err(RtdeError::UnknownOutput { name }),
            NOT_FOUND => return Err(RtdeError::UnknownInput { name }),
            IN_USE => return Err(RtdeError::InputInUse { name }),
            t if t == want.name() => {}
            t => {
                return Err(RtdeError::TypeMismatch {
                    name,
                    expected: want.name(),
                    got: t.to_owned(),
                });
            }
        }
    }
    Ok(())
}

impl RtdeClient {
    /// Validates `config`, connects, negotiates protocol 2, reads the controller version, sets
    /// up the output recipe at `frequency_hz` and the input recipe, and starts synchronization.
    pub fn connect(config: &RtdeClientConfig) -> Result<Self, RtdeError> {
        config
            .validate()
            .map_err(|reason| RtdeError::Config { reason })?;
        let resolve_error = || RtdeError::Resolve {
            address: config.address.clone(),
            port: config.port,
        };
        let addrs: Vec<SocketAddr> = (config.address.as_str(), config.port)
            .to_socket_addrs()
            .map_err(|_| resolve_error())?
            .collect();
        let mut last_error = None;
        let mut stream = None;
        for addr in &addrs {
            match TcpStream::connect_timeout(addr, config.connect_timeout) {
                Ok(s) => {
                    stream = Some(s);
                    break;
                }
                Err(e) => last_error = Some(e),
            }
        }
        let stream = match (stream, last_error) {
            (Some(s), _) => s,
            (None, Some(e)) => return Err(io("connect")(e)),
            (None, None) => return Err(resolve_error()),
        };
        stream.set_nodelay(true).map_err(io("set TCP_NODELAY"))?;
        stream
            .set_write_timeout(Some(config.receive_timeout))
            .map_err(io("set write timeout"))?;
        let shared = Arc::new(Shared::default());
        let reader = {
            let (stream, shared) = (
                stream.try_clone().map_err(io("clone the socket"))?,
                Arc::clone(&shared),
            );
            std::thread::Builder::new()
                .name("rtde-reader".to_owned())
                .spawn(move || read_stream(stream, &shared))
                .map_err(io("spawn the reader thread"))?
        };
        let mut client = Self {
            stream,
            shared,
            reader: Some(reader),
            framer: Framer::new(),
            out: Vec::with_capacity(256),
            version: ControllerVersion::default(),
            output_recipe: 0,
            input_recipe: 0,
            connect_timeout: config.connect_timeout,
            receive_timeout: config.receive_timeout,
            started: false,
            closed: false,
            last_timestamp: f64::NEG_INFINITY,
            texts: VecDeque::new(),
            counters: RtdeCounters::default(),
        };
        client.handshake(config)?;
        Ok(client)
    }

    fn handshake(&mut self, config: &RtdeClientConfig) -> Result<(), RtdeError> {
        self.request(Request::RequestProtocolVersion {
            version: PROTOCOL_VERSION,
        })?;
        if !matches!(
            self.wait_reply(PackageType::RequestProtocolVersion)?,
            Reply::Accepted(true)
        ) {
            return Err(RtdeError::ProtocolRefused {
                version: PROTOCOL_VERSION,
            });
        }

        self.request(Request::GetUrcontrolVersion)?;
        if let Reply::Version(v) = self.wait_reply(PackageType::GetUrcontrolVersion)? {
            self.version = v;
        }

        let outputs = output_variable_names(config.register_offset);
        self.request(Request::SetupOutputs {
            frequency_hz: config.frequency_hz,
            names: &outputs,
        })?;
        if let Reply::Setup(reply) = self.wait_reply(PackageType::ControlPackageSetupOutputs)? {
            check_setup("output", &outputs, &OUTPUT_TYPES, &reply)?;
            self.output_recipe = reply.recipe_id;
        }

        let inputs = input_variable_names(config.register_offset);
        self.request(Request::SetupInputs { names: &inputs })?;
        if let Reply::Setup(reply) = self.wait_reply(PackageType::ControlPackageSetupInputs)? {
            check_setup("input", &inputs, &INPUT_TYPES, &reply)?;
            self.input_recipe = reply.recipe_id;
        }

        self.start()
    }

    /// (Re)starts synchronization (after [`pause`](Self::pause)); a no-op when started.
    pub fn start(&mut self) -> Result<(), RtdeError> {
        if self.started {
            return Ok(());
        }
        self.request(Request::Start)?;
        match self.wait_reply(PackageType::ControlPackageStart)? {
            Reply::Accepted(true) => {
                self.started = true;
                Ok(())
            }
            _ => Err(RtdeError::StartRefused),
        }
    }

    /// Pauses synchronization: the controller stops sending states and ignores inputs. States
    /// still in flight are discarded (counted as skipped). A no-op when paused.
    pub fn pause(&mut self) -> Result<(), RtdeError> {
        if !self.started {
            return Ok(());
        }
        self.request(Request::Pause)?;
        match self.wait_reply(PackageType::ControlPackagePause)? {
            Reply::Accepted(true) => {
                self.started = false;
                Ok(())
            }
            _ => Err(RtdeError::PauseRefused),
        }
    }

    /// The controller's software version read at connect.
    #[must_use]
    pub fn controller_version(&self) -> ControllerVersion {
        self.version
    }

    /// The output recipe id the controller assigned.
    #[must_use]
    pub fn output_recipe_id(&self) -> u8 {
        self.output_recipe
    }

    /// The input recipe id the controller assigned.
    #[must_use]
    pub fn input_recipe_id(&self) -> u8 {
        self.input_recipe
    }

    /// The counters.
    #[must_use]
    pub fn counters(&self) -> RtdeCounters {
        self.counters
    }

    /// Text messages received since the last call, oldest first, as `"<level> from <source>:
    /// <message>"` (at most [`MAX_TEXT_MESSAGES`] kept).
    pub fn take_text_messages(&mut self) -> Vec<String> {
        self.texts.drain(..).collect()
    }

    /// The next output package, in order: blocks up to `receive_timeout` for it; `Ok(None)` on
    /// timeout. Text messages are queued (see [`take_text_messages`](Self::take_text_messages))
    /// and skipped; a package whose timestamp is not newer than the last accepted one is
    /// dropped and counted (`out_of_order`).
    pub fn receive_state(&mut self) -> Result<Option<RobotState>, RtdeError> {
        self.check_started()?;
        let deadline = Instant::now() + self.receive_timeout;
        loop {
            if let Some(state) = self.next_buffered_state()? {
                return Ok(Some(state));
            }
            if Instant::now() >= deadline {
                return Ok(None);
            }
            self.fill(Some(deadline))?;
        }
    }

    /// The newest output package: waits up to `receive_timeout` for one like
    /// [`receive_state`](Self::receive_state), then takes every further package already
    /// buffered or readable without blocking and returns the newest (the others counted as
    /// `skipped`). A disconnect noticed while draining is reported by the next call.
    pub fn receive_newest_state(&mut self) -> Result<Option<RobotState>, RtdeError> {
        let Some(mut newest) = self.receive_state()? else {
            return Ok(None);
        };
        loop {
            if let Some(state) = self.next_buffered_state()? {
                self.counters.skipped += 1;
                newest = state;
                continue;
            }
            match self.fill(None) {
                Ok(true) => {}
                Ok(false) | Err(RtdeError::Disconnected) => return Ok(Some(newest)),
                Err(e) => return Err(e),
            }
        }
    }

    /// Writes the input registers (one input data package).
    pub fn send(&mut self, registers: &ServoRegisters) -> Result<(), RtdeError> {
        self.check_started()?;
        self.out.clear();
        registers.encode_into(self.input_recipe, &mut self.out);
        self.write_out()?;
        self.counters.commands_sent += 1;
        Ok(())
    }

    fn check_started(&self) -> Result<(), RtdeError> {
        if self.closed {
            Err(RtdeError::Disconnected)
        } else if !self.started {
            Err(RtdeError::NotStarted)
        } else {
            Ok(())
        }
    }

    /// The next accepted state among the complete packages buffered.
    fn next_buffered_state(&mut self) -> Result<Option<RobotState>, RtdeError> {
        while let Some(frame) = self
            .framer
            .next_package()
            .map_err(malformed("splitting the stream"))?
        {
            if frame.type_code == PackageType::DataPackage.code() {
                let state = RobotState::decode(frame.payload, self.output_recipe)
                    .map_err(malformed("decoding a state"))?;
                // Not newer, or NaN (incomparable): dropped.
                if state.timestamp_s.partial_cmp(&self.last_timestamp)
                    != Some(std::cmp::Ordering::Greater)
                {
                    self.counters.out_of_order += 1;
                    continue;
                }
                self.last_timestamp = state.timestamp_s;
                self.counters.states += 1;
                return Ok(Some(state));
            }
            match decode_controller_package(frame.type_code, frame.payload)
                .map_err(malformed("decoding a package"))?
            {
                ControllerPackage::TextMessage(m) => {
                    record_text(&mut self.texts, &mut self.counters, &m);
                }
                _ => self.counters.unexpected_packages += 1,
            }
        }
        Ok(None)
    }

    /// Moves what the reader thread received into the framer, waiting until `deadline` (not at
    /// all for `None`) if nothing is there: `Ok(false)` when nothing came.
    fn fill(&mut self, deadline: Option<Instant>) -> Result<bool, RtdeError> {
        let shared = &self.shared;
        let mut incoming = shared.lock();
        loop {
            if !incoming.bytes.is_empty() {
                self.framer.push(&incoming.bytes);
                incoming.bytes.clear();
                shared.space.notify_all();
                return Ok(true);
            }
            if let Some(end) = incoming.end.take() {
                self.closed = true;
                return Err(match end {
                    Ok(()) => RtdeError::Disconnected,
                    Err(e) if is_disconnect(&e) => RtdeError::Disconnected,
                    Err(e) => io("receive")(e),
                });
            }
            let Some(deadline) = deadline else {
                return Ok(false);
            };
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Ok(false);
            }
            incoming = shared
                .data
                .wait_timeout(incoming, left)
                .unwrap_or_else(PoisonError::into_inner)
                .0;
        }
    }

    fn request(&mut self, request: Request<'_>) -> Result<(), RtdeError> {
        self.out.clear();
        request
            .encode_into(&mut self.out)
            .map_err(malformed("encoding a request"))?;
        self.write_out()
    }

    /// Writes `self.out`; any failure leaves the stream unusable (a partial package may be
    /// on the wire), so the client is closed.
    fn write_out(&mut self) -> Result<(), RtdeError> {
        if self.closed {
            return Err(RtdeError::Disconnected);
        }
        match self.stream.write_all(&self.out) {
            Ok(()) => Ok(()),
            Err(e) => {
                self.closed = true;
                if is_disconnect(&e) {
                    Err(RtdeError::Disconnected)
                } else if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) {
                    Err(RtdeError::Io {
                        context: "send timed out (the controller stopped reading)",
                        source: e,
                    })
                } else {
                    Err(io("send")(e))
                }
            }
        }
    }

    /// Waits up to `connect_timeout` for the reply to a request of `expected`, queueing text
    /// messages and discarding states meanwhile.
    fn wait_reply(&mut self, expected: PackageType) -> Result<Reply, RtdeError> {
        let deadline = Instant::now() + self.connect_timeout;
        loop {
            while let Some(frame) = self
                .framer
                .next_package()
                .map_err(malformed("splitting the stream"))?
            {
                let package = decode_controller_package(frame.type_code, frame.payload)
                    .map_err(malformed("decoding a reply"))?;
                let reply = match package {
                    ControllerPackage::TextMessage(m) => {
                        record_text(&mut self.texts, &mut self.counters, &m);
                        continue;
                    }
                    ControllerPackage::Data { .. } => {
                        self.counters.skipped += 1;
                        continue;
                    }
                    ControllerPackage::ProtocolVersionReply { accepted }
                        if expected == PackageType::RequestProtocolVersion =>
                    {
                        Reply::Accepted(accepted)
                    }
                    ControllerPackage::ControllerVersion(v)
                        if expected == PackageType::GetUrcontrolVersion =>
                    {
                        Reply::Version(v)
                    }
                    ControllerPackage::SetupOutputsReply(r)
                        if expected == PackageType::ControlPackageSetupOutputs =>
                    {
                        Reply::Setup(r)
                    }
                    ControllerPackage::SetupInputsReply(r)
                        if expected == PackageType::ControlPackageSetupInputs =>
                    {
                        Reply::Setup(r)
                    }
                    ControllerPackage::StartReply { accepted }
                        if expected == PackageType::ControlPackageStart =>
                    {
                        Reply::Accepted(accepted)
                    }
                    ControllerPackage::PauseReply { accepted }
                        if expected == PackageType::ControlPackagePause =>
                    {
                        Reply::Accepted(accepted)
                    }
                    _ => {
                        return Err(RtdeError::UnexpectedPackage {
                            expected: expected.name(),
                            got: package_name(frame.type_code),
                        });
                    }
                };
                return Ok(reply);
            }
            if Instant::now() >= deadline {
                return Err(RtdeError::Timeout {
                    waiting_for: expected.name(),
                    timeout: self.connect_timeout,
                });
            }
            self.fill(Some(deadline))?;
        }
    }
}

impl Drop for RtdeClient {
    /// Closes the connection and stops the reader thread.
    fn drop(&mut self) {
        self.shared.lock().quit = true;
        self.shared.space.notify_all();
        let _ = self.stream.shutdown(Shutdown::Both);
        if let Some(reader) = self.reader.take() {
            let _ = reader.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn config_validation() {
        let good = RtdeClientConfig {
            address: "127.0.0.1".to_owned(),
            ..RtdeClientConfig::default()
        };
        assert_eq!(good.validate(), Ok(()));
        let bad = [
            RtdeClientConfig::default(),
            RtdeClientConfig {
                frequency_hz: 501.0,
                ..good.clone()
            },
            RtdeClientConfig {
                frequency_hz: 0.0,
                ..good.clone()
            },
            RtdeClientConfig {
                frequency_hz: f64::NAN,
                ..good.clone()
            },
            RtdeClientConfig {
                register_offset: 10,
                ..good.clone()
            },
            RtdeClientConfig {
                connect_timeout: Duration::ZERO,
                ..good.clone()
            },
            RtdeClientConfig {
                receive_timeout: Duration::ZERO,
                ..good.clone()
            },
        ];
        for c in bad {
            assert!(c.validate().is_err(), "{c:?}");
            assert!(matches!(
                RtdeClient::connect(&c),
                Err(RtdeError::Config { .. })
            ));
        }
    }

    #[test]
    fn setup_check_names_the_variable() {
        let names: Vec<String> = ["a", "b"].iter().map(|s| (*s).to_owned()).collect();
        let types = [DataType::Double, DataType::Int32];
        let reply = |t: &[&str]| SetupReply {
            recipe_id: 1,
            types: t.iter().map(|s| (*s).to_owned()).collect(),
        };
        assert!(check_setup("output", &names, &types, &reply(&["DOUBLE", "INT32"])).is_ok());
        assert!(matches!(
            check_setup("output", &names, &types, &reply(&["DOUBLE", "NOT_FOUND"])),
            Err(RtdeError::UnknownOutput { name }) if name == "b"
        ));
        assert!(matches!(
            check_setup("input", &names, &types, &reply(&["NOT_FOUND", "INT32"])),
            Err(RtdeError::UnknownInput { name }) if name == "a"
        ));
        assert!(matches!(
            check_setup("input", &names, &types, &reply(&["DOUBLE", "IN_USE"])),
            Err(RtdeError::InputInUse { name }) if name == "b"
        ));
        assert!(matches!(
            check_setup("output", &names, &types, &reply(&["DOUBLE", "UINT32"])),
            Err(RtdeError::TypeMismatch { name, expected: "INT32", got }) if name == "b" && got == "UINT32"
        ));
        assert!(matches!(
            check_setup("output", &names, &types, &reply(&["DOUBLE"])),
            Err(RtdeError::SetupReplyLength {
                expected: 2,
                got: 1,
                ..
            })
        ));
    }

    #[test]
    fn in_use_message_tells_what_to_do() {
        let msg = RtdeError::InputInUse {
            name: "input_int_register_24".to_owned(),
        }
        .to_string();
        assert!(msg.contains("input_int_register_24 is IN_USE"), "{msg}");
        assert!(msg.contains("choose another register_offset"), "{msg}");
    }
}
