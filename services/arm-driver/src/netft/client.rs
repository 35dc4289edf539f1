//! [`NetFtClient`]: the RDT client over a connected `std::net::UdpSocket`. It starts streaming
//! (retrying, since UDP can drop the request), receives records, runs them through
//! [`sequence`](super::sequence) and [`compensation`](super::compensation) and yields
//! `sg_msgs::FtSample`s with the wrench in the tool frame.

use std::io::ErrorKind;
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::time::{Duration, Instant};

use nalgebra::{Isometry3, UnitQuaternion};
use sg_config::{ConfigError, NetFtConfig, seconds_to_ns};
use sg_msgs::{FtSample, FtStatus};
use thiserror::Error;

use super::compensation::{
    LowPass, SoftwareBias, ToolCompensation, Wrench, wrench_from_counts, wrench_in_tool,
};
use super::config;
use super::rdt::{RECORD_LEN, RdtRecord, RdtRequest};
use super::sequence::{Acceptance, DeviceErrorLatch, Freshness, SequenceCounters, SequenceTracker};

/// Why the client failed.
#[derive(Debug, Error)]
pub enum NetFtError {
    /// The config is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// `address:port` does not resolve.
    #[error("cannot resolve Net F/T address {address}:{port}")]
    Resolve {
        /// The configured address.
        address: String,
        /// The configured port.
        port: u16,
    },
    /// A socket call failed.
    #[error("Net F/T socket, {context}: {source}")]
    Io {
        /// What the client was doing.
        context: &'static str,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// No record arrived after every start request.
    #[error("Net F/T did not stream after {attempts} start requests")]
    NoStream {
        /// Start requests sent.
        attempts: u32,
    },
}

fn io(context: &'static str) -> impl FnOnce(std::io::Error) -> NetFtError {
    move |source| NetFtError::Io { context, source }
}

/// Counters of one client since it was created.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NetFtCounters {
    /// Accepted, out-of-order, repeated and lost records (§B.6 handling).
    pub sequence: SequenceCounters,
    /// Datagrams that are not a 36-byte record.
    pub malformed: u64,
    /// Accepted records with a nonzero status word.
    pub device_error_records: u64,
    /// Start-streaming requests sent.
    pub start_requests: u64,
    /// Receive errors other than "no data" (e.g. ICMP port unreachable), treated as no data.
    pub receive_errors: u64,
    /// Samples yielded, fresh or stale.
    pub samples: u64,
}

/// An ATI Net F/T client. Single-threaded: the caller's loop calls [`poll`](Self::poll) (never
/// blocks) or [`receive`](Self::receive) (blocks up to `receive_timeout_s`).
///
/// Pipeline for every accepted record: counts → SI (`counts_per_*`) → tool frame
/// (`tool_from_sensor`) → `+ offset − gravity` at the orientation given by
/// [`set_base_from_tool`](Self::set_base_from_tool) → minus the software bias → optional
/// low-pass. The status is `DeviceError` once a nonzero status word was seen (latched until
/// [`clear_device_error`](Self::clear_device_error)), else `Saturated` if a raw sensor-frame axis
/// reaches its configured range, else `Ok`. When no new record arrived for longer than
/// `stale_after_s`, a call yields a `Stale` sample (unless a device error is latched) carrying
/// the last wrench and the last record's receive time as `stamp_ns`.
///
/// Sign: every stage up to the filter keeps the sensor's convention, the load *on* the sensor
/// (what the environment and the tool's weight apply to the robot; the gravity formula of §B.5
/// is written in it). The yielded `FtSample` is its negation, the wrench the robot applies on
/// the environment, as `sg_msgs::FtSample` documents.
#[derive(Debug)]
pub struct NetFtClient {
    socket: UdpSocket,
    config: NetFtConfig,
    tool_from_sensor: Isometry3<f64>,
    compensation: ToolCompensation,
    base_from_tool: UnitQuaternion<f64>,
    bias: SoftwareBias,
    filter: Option<LowPass>,
    tracker: SequenceTracker,
    latch: DeviceErrorLatch,
    freshness: Freshness,
    last_wrench_in_tool: Wrench,
    counters: NetFtCounters,
    next_seq: u64,
}

impl NetFtClient {
    /// Validates `config`, binds an ephemeral local UDP port and connects it to the box. Sends
    /// nothing yet.
    pub fn connect(config: NetFtConfig) -> Result<Self, NetFtError> {
        config.validate()?;
        let resolve_error = || NetFtError::Resolve {
            address: config.address.clone(),
            port: config.port,
        };
        let remote: SocketAddr = (config.address.as_str(), config.port)
            .to_socket_addrs()
            .map_err(|_| resolve_error())?
            .next()
            .ok_or_else(resolve_error)?;
        let local: SocketAddr = if remote.is_ipv4() {
            (std::net::Ipv4Addr::UNSPECIFIED, 0).into()
        } else {
            (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
        };
        let socket = UdpSocket::bind(local).map_err(io("bind"))?;
        socket.connect(remote).map_err(io("connect"))?;
        Ok(Self {
            socket,
            tool_from_sensor: config::isometry(&config.tool_from_sensor),
            compensation: config::tool_compensation(&config),
            base_from_tool: UnitQuaternion::identity(),
            bias: SoftwareBias::new(),
            filter: config.low_pass_cutoff_hz.map(LowPass::new),
            tracker: SequenceTracker::new(),
            latch: DeviceErrorLatch::default(),
            freshness: Freshness::new(seconds_to_ns(config.stale_after_s)),
            last_wrench_in_tool: Wrench::zero(),
            counters: NetFtCounters::default(),
            next_seq: 1,
            config,
        })
    }

    /// The config in use.
    #[must_use]
    pub fn config(&self) -> &NetFtConfig {
        &self.config
    }

    /// The counters so far.
    #[must_use]
    pub fn counters(&self) -> NetFtCounters {
        NetFtCounters {
            sequence: self.tracker.counters(),
            ..self.counters
        }
    }

    /// The latched nonzero status word, if any.
    #[must_use]
    pub fn device_error(&self) -> Option<u32> {
        self.latch.latched()
    }

    /// Clears a latched device error (an operator's re-arm).
    pub fn clear_device_error(&mut self) {
        self.latch.clear();
    }

    /// The tool orientation `R_WT` in the robot base frame used by gravity compensation
    /// (default: identity). Set it from the newest `ArmState` before each poll.
    pub fn set_base_from_tool(&mut self, base_from_tool: UnitQuaternion<f64>) {
        self.base_from_tool = base_from_tool;
    }

    /// Averages the next `samples` compensated wrenches into the software bias (0 clears it).
    pub fn start_software_bias(&mut self, samples: usize) {
        self.bias.start(samples);
    }

    /// Whether a software-bias average is still in progress.
    #[must_use]
    pub fn is_biasing(&self) -> bool {
        self.bias.is_collecting()
    }

    /// The software bias now subtracted, tool frame, sensor sign convention (load on the sensor).
    #[must_use]
    pub fn software_bias(&self) -> Wrench {
        self.bias.bias()
    }

    fn send(&self, request: RdtRequest) -> Result<(), NetFtError> {
        self.socket
            .send(&request.encode())
            .map(|_| ())
            .map_err(io("send request"))
    }

    /// Sends stop (`0x0000`) once.
    pub fn stop_streaming(&self) -> Result<(), NetFtError> {
        self.send(RdtRequest::stop())
    }

    /// Sends "set software bias" (`0x0042`): the box zeroes its own reading.
    pub fn set_device_bias(&self) -> Result<(), NetFtError> {
        self.send(RdtRequest::set_bias())
    }

    /// Sends start high-speed streaming (`0x0002`, infinite) and waits `start_wait_s` for the
    /// first new record, up to `start_attempts` times. The sequence tracker and filter restart
    /// (the box restarts its sequence). Returns the first sample.
    pub fn start_streaming(&mut self) -> Result<FtSample, NetFtError> {
        self.tracker.reset();
        if let Some(f) = &mut self.filter {
            f.reset();
        }
        let wait = Duration::try_from_secs_f64(self.config.start_wait_s)
            .unwrap_or(Duration::from_millis(50));
        for _ in 0..self.config.start_attempts {
            self.counters.start_requests += 1;
            // A refused send (nothing listening yet) is just a dropped request: retry.
            if let Err(NetFtError::Io { source, .. }) = self.send(RdtRequest::start_streaming())
                && !is_transient(&source)
            {
                return Err(NetFtError::Io {
                    context: "send start",
                    source,
                });
            }
            if let Some(sample) = self.receive_new_until(Instant::now() + wait)? {
                return Ok(sample);
            }
        }
        Err(NetFtError::NoStream {
            attempts: self.config.start_attempts,
        })
    }

    /// Drains every queued datagram without blocking. Returns the newest new sample; else a
    /// `Stale` sample when the stream is stale; else `None` (nothing new, not yet stale).
    pub fn poll(&mut self) -> Result<Option<FtSample>, NetFtError> {
        let newest = self.drain()?;
        Ok(newest.or_else(|| self.stale_sample()))
    }

    /// Like [`poll`](Self::poll), but first waits up to `receive_timeout_s` (or until the stream
    /// turns stale, whichever is sooner) for a new record.
    pub fn receive(&mut self) -> Result<Option<FtSample>, NetFtError> {
        // Records already queued come first: a caller that was away longer than
        // `stale_after_s` must get them, not a Stale sample.
        if let Some(sample) = self.drain()? {
            return Ok(Some(sample));
        }
        let now = Instant::now();
        let mut deadline = now
            + Duration::try_from_secs_f64(self.config.receive_timeout_s)
                .unwrap_or(Duration::from_millis(100));
        if let Some(last_ns) = self.freshness.last_new_ns() {
            let age_ns = sg_ipc::monotonic_now_ns().saturating_sub(last_ns);
            let left_ns = seconds_to_ns(self.config.stale_after_s).saturating_sub(age_ns);
            deadline = deadline.min(now + Duration::from_nanos(left_ns) + Duration::from_micros(1));
        }
        let newest = self.receive_new_until(deadline)?;
        Ok(newest.or_else(|| self.stale_sample()))
    }

    /// Blocks until the first new record or `deadline`, then drains without blocking.
    fn receive_new_until(&mut self, deadline: Instant) -> Result<Option<FtSample>, NetFtError> {
        self.socket
            .set_nonblocking(false)
            .map_err(io("set blocking"))?;
        let mut buf = [0u8; 2 * RECORD_LEN];
        let mut newest = None;
        while newest.is_none() {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Ok(None);
            }
            self.socket
                .set_read_timeout(Some(left))
                .map_err(io("set read timeout"))?;
            match self.socket.recv(&mut buf) {
                Ok(n) => newest = self.handle_datagram(&buf[..n]),
                Err(e) if is_no_data(&e) => {}
                Err(e) if is_transient(&e) => {
                    self.counters.receive_errors += 1;
                    // An ICMP error returns at once: do not spin on it.
                    std::thread::sleep(left.min(Duration::from_micros(200)));
                }
                Err(e) => return Err(io("receive")(e)),
            }
        }
        Ok(self.drain()?.or(newest))
    }

    /// Reads every queued datagram without blocking; the newest new sample.
    fn drain(&mut self) -> Result<Option<FtSample>, NetFtError> {
        self.socket
            .set_nonblocking(true)
            .map_err(io("set non-blocking"))?;
        let mut buf = [0u8; 2 * RECORD_LEN];
        let mut newest = None;
        loop {
            match self.socket.recv(&mut buf) {
                Ok(n) => {
                    if let Some(s) = self.handle_datagram(&buf[..n]) {
                        newest = Some(s);
                    }
                }
                Err(e) if is_no_data(&e) => return Ok(newest),
                Err(e) if is_transient(&e) => {
                    self.counters.receive_errors += 1;
                    return Ok(newest);
                }
                Err(e) => return Err(io("receive")(e)),
            }
        }
    }

    /// One datagram: decode, sequence check, compensation. `Some` for a new record.
    fn handle_datagram(&mut self, bytes: &[u8]) -> Option<FtSample> {
        let Ok(record) = RdtRecord::decode(bytes) else {
            self.counters.malformed += 1;
            return None;
        };
        let Acceptance::New { lost } = self.tracker.accept(record.rdt_sequence) else {
            return None;
        };
        let now_ns = sg_ipc::monotonic_now_ns();
        self.freshness.mark_new(now_ns);
        if record.status != 0 {
            self.counters.device_error_records += 1;
        }
        let device_error = self.latch.observe(record.status);

        let c = &self.config;
        let wrench_in_sensor = wrench_from_counts(
            &record.counts_in_sensor,
            c.counts_per_force,
            c.counts_per_torque,
        );
        let saturated = c
            .saturation_force_n
            .is_some_and(|limit| wrench_in_sensor.force_n.iter().any(|f| f.abs() >= limit))
            || c.saturation_torque_n_m
                .is_some_and(|limit| wrench_in_sensor.torque_n_m.iter().any(|t| t.abs() >= limit));
        let in_tool = wrench_in_tool(&self.tool_from_sensor, &wrench_in_sensor);
        let net = self
            .compensation
            .net_wrench_in_tool(&in_tool, &self.base_from_tool);
        let unbiased = self.bias.apply(&net);
        let dt_s = (f64::from(lost) + 1.0) / c.sample_rate_hz;
        let wrench = match &mut self.filter {
            Some(f) => f.update(&unbiased, dt_s),
            None => unbiased,
        };
        self.last_wrench_in_tool = wrench;
        let status = if device_error {
            FtStatus::DeviceError
        } else if saturated {
            FtStatus::Saturated
        } else {
            FtStatus::Ok
        };
        Some(self.sample(now_ns, u64::from(record.rdt_sequence), status))
    }

    /// A `Stale` (or, latched, `DeviceError`) sample when the stream is stale now.
    fn stale_sample(&mut self) -> Option<FtSample> {
        if !self.freshness.is_stale(sg_ipc::monotonic_now_ns()) {
            return None;
        }
        let status = if self.latch.latched().is_some() {
            FtStatus::DeviceError
        } else {
            FtStatus::Stale
        };
        let stamp_ns = self.freshness.last_new_ns().unwrap_or(0);
        let device_seq = self.tracker.last().map_or(0, u64::from);
        Some(self.sample(stamp_ns, device_seq, status))
    }

    fn sample(&mut self, stamp_ns: u64, device_seq: u64, status: FtStatus) -> FtSample {
        let w = self.last_wrench_in_tool;
        let seq = self.next_seq;
        self.next_seq += 1;
        self.counters.samples += 1;
        // The sensor reports the load on itself (environment on robot; the authors negate it in
        // their controller, `w_fb_T = −wrench_net_tool`, §B.2); `FtSample` carries the wrench
        // the robot applies on the environment.
        FtSample {
            seq,
            stamp_ns,
            device_seq,
            force_n_in_tool: [-w.force_n.x, -w.force_n.y, -w.force_n.z],
            torque_n_m_in_tool: [-w.torque_n_m.x, -w.torque_n_m.y, -w.torque_n_m.z],
            status: status.as_u8(),
        }
    }
}

/// "Nothing to read yet".
fn is_no_data(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted
    )
}

/// Errors a connected UDP socket reports for a peer that is (for now) gone.
fn is_transient(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        ErrorKind::ConnectionRefused
            | ErrorKind::ConnectionReset
            | ErrorKind::HostUnreachable
            | ErrorKind::NetworkUnreachable
    )
}
