//! A loopback ATI Net F/T emulator written from the RDT description (RUNTIME.md §B.6): answers
//! start (`0x0002`, honouring a finite `sample_count`), stop (`0x0000`) and set-bias (`0x0042`)
//! requests on a UDP port of 127.0.0.1, and streams 36-byte records at a configurable rate from
//! a scripted wrench (counts, sensor frame). Faults: drop, reorder or repeat chosen sequence
//! numbers, ignore the first start requests, delay (hold the stream and release it as a burst),
//! freeze (repeat the last record or go silent), set the status word, and disconnect (close the
//! socket).

use std::collections::BTreeSet;
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use sg_arm_driver::netft::rdt::{RdtCommand, RdtRecord, RdtRequest};

/// The wrench in counts, sensor frame, as a function of the record's `rdt_sequence`.
pub type Script = Arc<dyn Fn(u32) -> [i32; 6] + Send + Sync>;

/// How a frozen stream misbehaves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Freeze {
    /// Streaming normally.
    No,
    /// Keeps sending the last record, same `rdt_sequence`.
    RepeatLast,
    /// Sends nothing while "streaming".
    Silent,
}

/// What the tests can change while the emulator runs.
pub struct Control {
    /// Records per second.
    pub rate_hz: f64,
    /// The scripted wrench.
    pub script: Script,
    /// Status word put into every record.
    pub status: u32,
    /// Sequence numbers never sent.
    pub drop: BTreeSet<u32>,
    /// Sequence numbers sent after their successor.
    pub reorder: BTreeSet<u32>,
    /// Sequence numbers sent twice.
    pub duplicate: BTreeSet<u32>,
    /// Start requests still to be ignored (as if UDP dropped them).
    pub ignore_starts: u32,
    /// Hold every record until this instant, then send the backlog at once.
    pub hold_until: Option<Instant>,
    /// Freeze mode.
    pub freeze: Freeze,
    /// Every request received, in order.
    pub requests: Vec<RdtRequest>,
    /// Datagrams that were not valid requests.
    pub bad_requests: u64,
    /// Records put on the wire (repeats and duplicates included).
    pub records_sent: u64,
    /// Current box bias (counts), set by `0x0042`.
    bias: [i32; 6],
}

/// A running emulator; dropping it stops the thread.
pub struct NetFtEmulator {
    addr: SocketAddr,
    control: Arc<Mutex<Control>>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl NetFtEmulator {
    /// Binds 127.0.0.1 on an ephemeral port and starts serving.
    pub fn start(rate_hz: f64, script: Script) -> Self {
        let socket = UdpSocket::bind("127.0.0.1:0").expect("bind emulator");
        // Non-blocking plus a short sleep: a socket read timeout has a floor of several
        // milliseconds on some kernels, which would make the stream burst instead of flowing.
        socket.set_nonblocking(true).expect("non-blocking");
        let addr = socket.local_addr().expect("local addr");
        let control = Arc::new(Mutex::new(Control {
            rate_hz,
            script,
            status: 0,
            drop: BTreeSet::new(),
            reorder: BTreeSet::new(),
            duplicate: BTreeSet::new(),
            ignore_starts: 0,
            hold_until: None,
            freeze: Freeze::No,
            requests: Vec::new(),
            bad_requests: 0,
            records_sent: 0,
            bias: [0; 6],
        }));
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let (control, stop) = (Arc::clone(&control), Arc::clone(&stop));
            std::thread::spawn(move || serve(&socket, &control, &stop))
        };
        Self {
            addr,
            control,
            stop,
            thread: Some(thread),
        }
    }

    /// Where the emulator listens.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Locks the control block.
    pub fn control(&self) -> MutexGuard<'_, Control> {
        self.control.lock().expect("emulator control")
    }

    /// Closes the socket and stops the thread: the box is gone.
    pub fn disconnect(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            t.join().expect("emulator thread");
        }
    }
}

impl Drop for NetFtEmulator {
    fn drop(&mut self) {
        self.disconnect();
    }
}

/// Streaming state of the serving thread.
struct Stream {
    client: SocketAddr,
    next_seq: u32,
    left: Option<u32>,
    next_due: Instant,
    held: Vec<RdtRecord>,
    reordered: Option<RdtRecord>,
    last: Option<RdtRecord>,
}

fn serve(socket: &UdpSocket, control: &Mutex<Control>, stop: &AtomicBool) {
    let mut stream: Option<Stream> = None;
    let mut buf = [0u8; 64];
    while !stop.load(Ordering::Relaxed) {
        let received = socket.recv_from(&mut buf);
        if received.is_err() {
            std::thread::sleep(Duration::from_micros(100));
        }
        if let Ok((n, from)) = received {
            let mut c = control.lock().expect("control");
            match RdtRequest::decode(&buf[..n]) {
                Err(_) => c.bad_requests += 1,
                Ok(req) => {
                    c.requests.push(req);
                    match req.command {
                        RdtCommand::StartHighSpeed if c.ignore_starts > 0 => c.ignore_starts -= 1,
                        RdtCommand::StartHighSpeed => {
                            stream = Some(Stream {
                                client: from,
                                next_seq: 1, // the box restarts its RDT sequence
                                left: (req.sample_count != 0).then_some(req.sample_count),
                                next_due: Instant::now(),
                                held: Vec::new(),
                                reordered: None,
                                last: None,
                            });
                        }
                        RdtCommand::Stop => stream = None,
                        RdtCommand::SetSoftwareBias => {
                            let seq = stream.as_ref().map_or(1, |s| s.next_seq);
                            c.bias = (c.script)(seq);
                        }
                        RdtCommand::ResetThresholdLatch => {}
                    }
                }
            }
        }
        if let Some(s) = &mut stream {
            let mut c = control.lock().expect("control");
            let period = Duration::from_secs_f64(1.0 / c.rate_hz);
            let now = Instant::now();
            while s.next_due <= now && s.left != Some(0) {
                s.next_due += period;
                tick(socket, s, &mut c, now);
            }
            if now.duration_since(s.next_due) > 20 * period {
                s.next_due = now; // far behind (loaded machine): skip rather than burst
            }
        }
    }
}

/// One record period.
fn tick(socket: &UdpSocket, s: &mut Stream, c: &mut Control, now: Instant) {
    let client = s.client;
    let send = |rec: &RdtRecord, c: &mut Control| {
        // A send error (client gone) is the client's problem, not the box's.
        let _ = socket.send_to(&rec.encode(), client);
        c.records_sent += 1;
    };
    match c.freeze {
        Freeze::Silent => return,
        Freeze::RepeatLast => {
            if let Some(last) = s.last {
                send(&last, c);
            }
            return;
        }
        Freeze::No => {}
    }
    let seq = s.next_seq;
    s.next_seq = s.next_seq.wrapping_add(1);
    if let Some(left) = &mut s.left {
        *left -= 1;
    }
    let raw = (c.script)(seq);
    let mut counts = [0i32; 6];
    for k in 0..6 {
        counts[k] = raw[k].wrapping_sub(c.bias[k]);
    }
    let rec = RdtRecord {
        rdt_sequence: seq,
        ft_sequence: seq.wrapping_mul(3),
        status: c.status,
        counts_in_sensor: counts,
    };
    s.last = Some(rec);
    let mut out = Vec::new();
    if c.drop.contains(&seq) {
        // lost on the wire
    } else if c.reorder.contains(&seq) {
        s.reordered = Some(rec);
    } else {
        out.push(rec);
        if c.duplicate.contains(&seq) {
            out.push(rec);
        }
        out.extend(s.reordered.take());
    }
    match c.hold_until {
        Some(t) if now < t => s.held.extend(out),
        _ => {
            c.hold_until = None;
            for rec in s.held.drain(..).chain(out) {
                send(&rec, c);
            }
        }
    }
}
