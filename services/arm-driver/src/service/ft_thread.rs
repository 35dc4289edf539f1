//! The FT thread: the Net F/T client's poll loop publishing `FtSample` on `sg/arm/ft` at the
//! sensor's rate, on its own iceoryx2 node (ports stay on the thread that
//! made them), with the tool orientation for gravity compensation taken from the arm thread.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::Duration;

use nalgebra::UnitQuaternion;
use sg_ipc::IpcContext;
use sg_msgs::{FtSample, FtStatus, ports};

use super::ServiceError;
use crate::netft::{NetFtClient, NetFtCounters};

/// Name of the FT thread's iceoryx2 node.
pub const NODE_NAME: &str = "sg-arm-driver-ft";

/// The tool orientation `base_from_tool` shared by the arm thread (writer) and the FT thread.
pub type SharedOrientation = Arc<Mutex<UnitQuaternion<f64>>>;

/// A running FT thread.
#[derive(Debug)]
pub struct FtThread {
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<Result<NetFtCounters, ServiceError>>>,
}

impl FtThread {
    /// Starts the thread with a streaming `client`; returns once its publisher exists.
    ///
    /// # Errors
    ///
    /// [`ServiceError`] when the node or the publisher cannot be created (another driver
    /// already publishes `sg/arm/ft`).
    pub fn spawn(
        context: IpcContext,
        client: NetFtClient,
        orientation: SharedOrientation,
    ) -> Result<Self, ServiceError> {
        let stop = Arc::new(AtomicBool::new(false));
        let (ready_tx, ready_rx) = mpsc::channel::<Result<(), ServiceError>>();
        let thread_stop = Arc::clone(&stop);
        let handle = std::thread::Builder::new()
            .name("sg-arm-driver-ft".to_owned())
            .spawn(move || run(&context, client, &orientation, &thread_stop, &ready_tx))
            .map_err(ServiceError::Thread)?;
        match ready_rx.recv() {
            Ok(Ok(())) => Ok(Self {
                stop,
                handle: Some(handle),
            }),
            Ok(Err(e)) => {
                let _ = handle.join();
                Err(e)
            }
            Err(_) => Err(join(handle).err().unwrap_or(ServiceError::FtThreadEnded)),
        }
    }

    /// Whether the thread has ended (an error: it runs until [`FtThread::stop`]).
    #[must_use]
    pub fn has_ended(&self) -> bool {
        self.handle.as_ref().is_none_or(JoinHandle::is_finished)
    }

    /// Stops the thread (it sends the box "stop streaming") and returns its counters.
    ///
    /// # Errors
    ///
    /// The error the thread ended with.
    pub fn stop(mut self) -> Result<NetFtCounters, ServiceError> {
        self.stop.store(true, Ordering::Relaxed);
        match self.handle.take() {
            Some(handle) => join(handle),
            None => Err(ServiceError::FtThreadEnded),
        }
    }
}

impl Drop for FtThread {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(handle) = self.handle.take() {
            let _ = handle.join();
        }
    }
}

fn join(
    handle: JoinHandle<Result<NetFtCounters, ServiceError>>,
) -> Result<NetFtCounters, ServiceError> {
    handle.join().unwrap_or(Err(ServiceError::FtThreadEnded))
}

fn run(
    context: &IpcContext,
    mut client: NetFtClient,
    orientation: &SharedOrientation,
    stop: &AtomicBool,
    ready: &mpsc::Sender<Result<(), ServiceError>>,
) -> Result<NetFtCounters, ServiceError> {
    let opened = context
        .create_node(NODE_NAME)
        .map_err(ServiceError::from)
        .and_then(|node| {
            let publisher = ports::open_publisher::<FtSample, _>(&node)?;
            Ok((node, publisher))
        });
    let (_node, publisher) = match opened {
        Ok(ports) => {
            let _ = ready.send(Ok(()));
            ports
        }
        Err(e) => {
            let _ = ready.send(Err(e));
            return Err(ServiceError::FtThreadEnded);
        }
    };
    // Non-blocking polls a quarter period apart (at most 250 µs): a socket read timeout is
    // counted in kernel ticks (several ms on some kernels), which would make the Stale status
    // late; nanosleep is not. A stale stream yields a Stale sample on every poll: those are
    // published at the sensor period only.
    let period = Duration::try_from_secs_f64(1.0 / client.config().sample_rate_hz)
        .unwrap_or(Duration::from_millis(1));
    let poll_interval = (period / 4).min(Duration::from_micros(250));
    let mut last_stale_publish: Option<std::time::Instant> = None;
    let result = loop {
        if stop.load(Ordering::Relaxed) {
            break Ok(());
        }
        let base_from_tool = *orientation.lock().unwrap_or_else(PoisonError::into_inner);
        client.set_base_from_tool(base_from_tool);
        match client.poll() {
            Ok(Some(sample)) => {
                let fresh = sample.status == FtStatus::Ok.as_u8()
                    || sample.status == FtStatus::Saturated.as_u8();
                let due = last_stale_publish.is_none_or(|at| at.elapsed() >= period);
                if fresh || due {
                    if let Err(e) = ports::send(&publisher, sample) {
                        break Err(ServiceError::from(e));
                    }
                    last_stale_publish = (!fresh).then(std::time::Instant::now);
                }
            }
            Ok(None) => {}
            Err(e) => break Err(ServiceError::from(e)),
        }
        std::thread::sleep(poll_interval);
    };
    let _ = client.stop_streaming();
    result.map(|()| client.counters())
}
