//! The runtime side of the `sg` command: publishing a fixed action (`sg action publish`) and
//! operator requests to the executor (`sg executor arm|disarm`) over iceoryx2.

use std::time::Duration;

use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::service::ipc;
use sg_ipc::{IpcContext, Shutdown, monotonic_now_ns};
use sg_msgs::ports::{self, PortError};
use sg_msgs::{ArmState, ExecutorRequest, HfvcAction, RequestKind};
use thiserror::Error;

/// Why publishing failed.
#[derive(Debug, Error)]
pub enum PublishError {
    /// Setting up iceoryx2 failed.
    #[error(transparent)]
    Ipc(#[from] sg_ipc::IpcError),
    /// The topic or its publisher could not be opened (another publisher holds the topic?), or
    /// a send failed.
    #[error(transparent)]
    Port(#[from] PortError),
}

/// How long `sg action publish` waits for the driver's first `ArmState` (its clock) before the
/// first send (ns).
const FIRST_STATE_WAIT_NS: u64 = 200_000_000;

/// How `sg action publish` repeats and when it stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PublishOptions {
    /// Re-send a freshly stamped copy (seq + 1) at this rate; `None`: send once and keep the
    /// sample available to late subscribers (history) until stopped.
    pub repeat_hz: Option<f64>,
    /// Stop after this long; `None`: until Ctrl-C or SIGTERM.
    pub duration: Option<Duration>,
}

/// What a publishing run did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PublishSummary {
    /// Samples sent.
    pub sent: u64,
}

/// Publishes `action` on `sg/plan/action` (seq from 1) until `shutdown` or the duration. While
/// waiting it keeps refreshing its connections so a subscriber that starts later still gets the
/// newest sample from the topic's history.
///
/// Each send is stamped on the driver's clock, as the planner stamps its actions (with the
/// estimate's, i.e. an arm state's, stamp): the newest `ArmState` on `sg/arm/state`, or
/// `CLOCK_MONOTONIC` before the first (a robot driver's clock). A lockstep simulator's clock
/// stands still while it waits, so a wall-clock stamp would lie in its future, and the executor
/// rejects actions stamped in the future.
///
/// # Errors
///
/// [`PublishError`] when iceoryx2 refuses the node, the topic, the port or a send.
pub fn publish_action(
    ctx: &IpcContext,
    action: &HfvcAction,
    options: &PublishOptions,
    shutdown: &Shutdown,
) -> Result<PublishSummary, PublishError> {
    let node = ctx.create_node("sg_action_publish")?;
    let publisher = ports::open_publisher(&node)?;
    let states: ports::TopicSubscriber<ArmState, ipc::Service> = ports::open_subscriber(&node)?;
    let mut driver_clock: Option<u64> = None;
    let start_ns = monotonic_now_ns();
    let period_ns = options
        .repeat_hz
        .filter(|hz| *hz > 0.0)
        .map(|hz| (1e9 / hz) as u64);
    let mut next_send_ns = start_ns;
    let mut sent = 0u64;
    loop {
        let now = monotonic_now_ns();
        if shutdown.requested()
            || options
                .duration
                .is_some_and(|d| now.saturating_sub(start_ns) >= d.as_nanos() as u64)
        {
            break;
        }
        if let Some(state) = ports::newest(&states)? {
            driver_clock = Some(state.stamp_ns);
        }
        // A running driver's newest state arrives (from the topic's history) within a few
        // refreshes of its publisher; without one after FIRST_STATE_WAIT, the monotonic clock.
        let first_state_due =
            driver_clock.is_some() || now.saturating_sub(start_ns) >= FIRST_STATE_WAIT_NS;
        if (sent == 0 && first_state_due)
            || (sent > 0 && period_ns.is_some_and(|_| now >= next_send_ns))
        {
            let mut sample = *action;
            sent += 1;
            sample.seq = sent;
            sample.stamp_ns = driver_clock.unwrap_or(now);
            ports::send(&publisher, sample)?;
            if let Some(p) = period_ns {
                next_send_ns = next_send_ns.saturating_add(p).max(now);
            }
        } else {
            // Late subscribers only get the history sample when the publisher updates its
            // connections (RUNTIME.md §A.2).
            let _ = publisher.update_connections();
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    Ok(PublishSummary { sent })
}

/// Sends one [`ExecutorRequest`] and keeps the publisher alive for `linger` so the executor
/// picks it up.
///
/// # Errors
///
/// [`PublishError`] when iceoryx2 refuses the node, the topic, the port or the send.
pub fn send_executor_request(
    ctx: &IpcContext,
    kind: RequestKind,
    linger: Duration,
) -> Result<(), PublishError> {
    let node = ctx.create_node("sg_executor_request")?;
    let publisher = ports::open_publisher(&node)?;
    let request = ExecutorRequest {
        seq: 1,
        stamp_ns: monotonic_now_ns(),
        kind: kind.as_u8(),
    };
    ports::send(&publisher, request)?;
    let until = monotonic_now_ns().saturating_add(linger.as_nanos() as u64);
    while monotonic_now_ns() < until {
        let _ = publisher.update_connections();
        std::thread::sleep(Duration::from_millis(1));
    }
    Ok(())
}
