//! Per-topic QoS, one function per topic, used by publisher and subscriber alike so both ends
//! always agree (a service opened rather than created treats these values as minimum
//! requirements).
//!
//! Every topic is **latest-value**: `enable_safe_overflow(true)`, subscriber buffer
//! [`SUBSCRIBER_MAX_BUFFER_SIZE`] = 1, history [`HISTORY_SIZE`] = 1. A publisher never blocks and
//! never fails because of a slow subscriber; a subscriber that falls behind sees only the newest
//! sample and detects what it missed from `seq`. A subscriber may hold at most
//! [`SUBSCRIBER_MAX_BORROWED_SAMPLES`] samples at once: copy the payload out
//! (`*sample.payload()`) and drop the sample.
//!
//! Every control topic has exactly one writer (`max_publishers = 1`): a second publisher (say
//! the simulator started next to the real driver) fails to create its port instead of
//! interleaving samples. Only the operator's `sg/executor/request` allows two.

use core::fmt::Debug;

use iceoryx2::node::Node;
use iceoryx2::prelude::{ServiceName, ZeroCopySend};
use iceoryx2::service::Service;
use iceoryx2::service::builder::publish_subscribe::{Builder, PublishSubscribeOpenOrCreateError};
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use iceoryx2::service::service_name::ServiceNameError;

use crate::{
    ArmCommand, ArmState, ExecutorRequest, ExecutorStatus, FtSample, HfvcAction, ObjectEstimate,
    PlannerStatus, SimTruth, services,
};

/// Subscriber buffer capacity of every topic: only the newest sample is kept.
pub const SUBSCRIBER_MAX_BUFFER_SIZE: usize = 1;
/// History delivered to a late subscriber: the newest sample.
pub const HISTORY_SIZE: usize = 1;
/// Samples one subscriber may hold at once (iceoryx2's default, set explicitly).
pub const SUBSCRIBER_MAX_BORROWED_SAMPLES: usize = 2;

/// The iceoryx2 publish-subscribe service builder of payload `T` (no user header).
pub type TopicBuilder<T, S> = Builder<T, (), S>;
/// The port factory [`open`] returns; create publishers and subscribers from it.
pub type TopicPort<T, S> = PortFactory<S, T, ()>;

/// A payload type bound to its service name and subscriber count.
pub trait Topic: Debug + Copy + ZeroCopySend + 'static {
    /// The service name (from [`services`]).
    const SERVICE: &'static str;
    /// Writers allowed (1 for every topic of ARCHITECTURE.md §3).
    const MAX_PUBLISHERS: usize = 1;
    /// Readers allowed: the consumers of §3 plus room for a recorder and a viewer.
    const MAX_SUBSCRIBERS: usize;
}

impl Topic for ArmState {
    const SERVICE: &'static str = services::ARM_STATE;
    /// executor, pose-est, recorder, viewer.
    const MAX_SUBSCRIBERS: usize = 4;
}
impl Topic for FtSample {
    const SERVICE: &'static str = services::ARM_FT;
    /// executor, pose-est, recorder, viewer.
    const MAX_SUBSCRIBERS: usize = 4;
}
impl Topic for ArmCommand {
    const SERVICE: &'static str = services::ARM_COMMAND;
    /// driver, recorder.
    const MAX_SUBSCRIBERS: usize = 2;
}
impl Topic for ObjectEstimate {
    const SERVICE: &'static str = services::OBJECT_ESTIMATE;
    /// planner, recorder, viewer, spare.
    const MAX_SUBSCRIBERS: usize = 4;
}
impl Topic for HfvcAction {
    const SERVICE: &'static str = services::PLAN_ACTION;
    /// executor, pose-est, recorder, viewer.
    const MAX_SUBSCRIBERS: usize = 4;
}
impl Topic for ExecutorStatus {
    const SERVICE: &'static str = services::EXECUTOR_STATUS;
    /// launcher, recorder, viewer, spare.
    const MAX_SUBSCRIBERS: usize = 4;
}
impl Topic for ExecutorRequest {
    const SERVICE: &'static str = services::EXECUTOR_REQUEST;
    /// Operators take turns: the CLI's publisher lives only while it sends.
    const MAX_PUBLISHERS: usize = 2;
    /// executor, recorder.
    const MAX_SUBSCRIBERS: usize = 2;
}
impl Topic for PlannerStatus {
    const SERVICE: &'static str = services::PLAN_STATUS;
    /// launcher, recorder, viewer, spare.
    const MAX_SUBSCRIBERS: usize = 4;
}
impl Topic for SimTruth {
    const SERVICE: &'static str = services::SIM_TRUTH;
    /// tests, recorder, viewer, spare.
    const MAX_SUBSCRIBERS: usize = 4;
}

/// Sets the latest-value QoS of topic `T` (see the module docs).
pub fn latest_value<T: Topic, S: Service>(builder: TopicBuilder<T, S>) -> TopicBuilder<T, S> {
    builder
        .enable_safe_overflow(true)
        .subscriber_max_buffer_size(SUBSCRIBER_MAX_BUFFER_SIZE)
        .history_size(HISTORY_SIZE)
        .subscriber_max_borrowed_samples(SUBSCRIBER_MAX_BORROWED_SAMPLES)
        .max_publishers(T::MAX_PUBLISHERS)
        .max_subscribers(T::MAX_SUBSCRIBERS)
}

/// Why a topic could not be opened.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum OpenTopicError {
    /// The service name is not a valid iceoryx2 service name.
    #[error("invalid service name {service:?}")]
    InvalidName {
        /// The name.
        service: &'static str,
        /// iceoryx2's reason.
        #[source]
        source: ServiceNameError,
    },
    /// iceoryx2 could neither open nor create the service (e.g. incompatible QoS or types).
    #[error("cannot open or create service {service:?}")]
    OpenOrCreate {
        /// The name.
        service: &'static str,
        /// iceoryx2's reason.
        #[source]
        source: PublishSubscribeOpenOrCreateError,
    },
}

/// Opens (or creates) the service of topic `T` on `node` with its QoS.
pub fn open<T: Topic, S: Service>(node: &Node<S>) -> Result<TopicPort<T, S>, OpenTopicError> {
    let name = ServiceName::new(T::SERVICE).map_err(|source| OpenTopicError::InvalidName {
        service: T::SERVICE,
        source,
    })?;
    latest_value(node.service_builder(&name).publish_subscribe::<T>())
        .open_or_create()
        .map_err(|source| OpenTopicError::OpenOrCreate {
            service: T::SERVICE,
            source,
        })
}
