//! Publishers and subscribers of a [`Topic`], with one error type that names the topic.
//!
//! Every service opens its topics with their QoS ([`qos::open`]), creates one port on each and
//! polls the latest-value topics the same way: receive until empty, keep the newest payload
//! (copied out, the sample dropped at once). These helpers do that once for all of them; a
//! failure is a [`PortError`] naming the topic and carrying iceoryx2's reason.

use iceoryx2::node::Node;
use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::port::subscriber::{Subscriber, SubscriberCreateError};
use iceoryx2::port::update_connections::{ConnectionFailure, UpdateConnections};
use iceoryx2::port::{ReceiveError, SendError};
use iceoryx2::service::Service;

use crate::qos::{self, OpenTopicError, Topic, TopicPort};

/// A publisher of topic `T` (no user header).
pub type TopicPublisher<T, S> = Publisher<S, T, ()>;
/// A subscriber of topic `T` (no user header).
pub type TopicSubscriber<T, S> = Subscriber<S, T, ()>;

/// Why a port of a topic could not be created or used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum PortError {
    /// The topic could not be opened (incompatible QoS or payload version?).
    #[error(transparent)]
    Topic(#[from] OpenTopicError),
    /// A publisher could not be created (another process already holds the single slot?).
    #[error("cannot create the publisher of {topic}: {source}")]
    Publisher {
        /// Service name.
        topic: String,
        /// iceoryx2's reason.
        #[source]
        source: PublisherCreateError,
    },
    /// A subscriber could not be created (the topic's subscriber slots are full?).
    #[error("cannot create the subscriber of {topic}: {source}")]
    Subscriber {
        /// Service name.
        topic: String,
        /// iceoryx2's reason.
        #[source]
        source: SubscriberCreateError,
    },
    /// Receiving from a topic failed.
    #[error("cannot receive from {topic}: {source}")]
    Receive {
        /// Service name.
        topic: String,
        /// iceoryx2's reason.
        #[source]
        source: ReceiveError,
    },
    /// Sending on a topic failed.
    #[error("cannot send on {topic}: {source}")]
    Send {
        /// Service name.
        topic: String,
        /// iceoryx2's reason.
        #[source]
        source: SendError,
    },
    /// A publisher could not refresh its connections to (late) subscribers.
    #[error("cannot update the connections of {topic}: {source}")]
    Connections {
        /// Service name.
        topic: String,
        /// iceoryx2's reason.
        #[source]
        source: ConnectionFailure,
    },
}

/// A publisher of topic `T` on `node` (the topic opened with its QoS).
///
/// # Errors
///
/// [`PortError::Topic`], [`PortError::Publisher`].
pub fn open_publisher<T: Topic, S: Service>(
    node: &Node<S>,
) -> Result<TopicPublisher<T, S>, PortError> {
    publisher(&qos::open::<T, S>(node)?)
}

/// A subscriber of topic `T` on `node` (the topic opened with its QoS).
///
/// # Errors
///
/// [`PortError::Topic`], [`PortError::Subscriber`].
pub fn open_subscriber<T: Topic, S: Service>(
    node: &Node<S>,
) -> Result<TopicSubscriber<T, S>, PortError> {
    subscriber(&qos::open::<T, S>(node)?)
}

/// A publisher on `port`, the service of topic `T`.
///
/// # Errors
///
/// [`PortError::Publisher`].
pub fn publisher<T: Topic, S: Service>(
    port: &TopicPort<T, S>,
) -> Result<TopicPublisher<T, S>, PortError> {
    port.publisher_builder()
        .create()
        .map_err(|source| PortError::Publisher {
            topic: T::SERVICE.to_owned(),
            source,
        })
}

/// A subscriber on `port`, the service of topic `T`.
///
/// # Errors
///
/// [`PortError::Subscriber`].
pub fn subscriber<T: Topic, S: Service>(
    port: &TopicPort<T, S>,
) -> Result<TopicSubscriber<T, S>, PortError> {
    subscriber_named(port, T::SERVICE)
}

/// [`subscriber`] on a service that carries `T` under another name, `topic` (e.g. an external
/// measurement topic with a standard payload).
///
/// # Errors
///
/// [`PortError::Subscriber`] naming `topic`.
pub fn subscriber_named<T: Topic, S: Service>(
    port: &TopicPort<T, S>,
    topic: &str,
) -> Result<TopicSubscriber<T, S>, PortError> {
    port.subscriber_builder()
        .create()
        .map_err(|source| PortError::Subscriber {
            topic: topic.to_owned(),
            source,
        })
}

/// Sends a copy of `value` on `publisher`.
///
/// # Errors
///
/// [`PortError::Send`].
pub fn send<T: Topic, S: Service>(
    publisher: &TopicPublisher<T, S>,
    value: T,
) -> Result<(), PortError> {
    publisher
        .send_copy(value)
        .map(|_| ())
        .map_err(|source| PortError::Send {
            topic: T::SERVICE.to_owned(),
            source,
        })
}

/// Lets late subscribers of `publisher` connect (they get the history sample).
///
/// # Errors
///
/// [`PortError::Connections`].
pub fn update_connections<T: Topic, S: Service>(
    publisher: &TopicPublisher<T, S>,
) -> Result<(), PortError> {
    publisher
        .update_connections()
        .map_err(|source| PortError::Connections {
            topic: T::SERVICE.to_owned(),
            source,
        })
}

/// The next waiting payload of `subscriber`, copied out (the sample is dropped at once).
///
/// # Errors
///
/// [`PortError::Receive`].
pub fn receive<T: Topic, S: Service>(
    subscriber: &TopicSubscriber<T, S>,
) -> Result<Option<T>, PortError> {
    receive_named(subscriber, T::SERVICE)
}

/// Receives until empty and keeps the newest payload (see [`receive`]).
///
/// # Errors
///
/// [`PortError::Receive`].
pub fn newest<T: Topic, S: Service>(
    subscriber: &TopicSubscriber<T, S>,
) -> Result<Option<T>, PortError> {
    newest_named(subscriber, T::SERVICE)
}

/// [`newest`] on a subscriber of [`subscriber_named`]: errors name `topic`.
///
/// # Errors
///
/// [`PortError::Receive`] naming `topic`.
pub fn newest_named<T: Topic, S: Service>(
    subscriber: &TopicSubscriber<T, S>,
    topic: &str,
) -> Result<Option<T>, PortError> {
    let mut newest = None;
    while let Some(payload) = receive_named(subscriber, topic)? {
        newest = Some(payload);
    }
    Ok(newest)
}

fn receive_named<T: Topic, S: Service>(
    subscriber: &TopicSubscriber<T, S>,
    topic: &str,
) -> Result<Option<T>, PortError> {
    match subscriber.receive() {
        Ok(sample) => Ok(sample.map(|sample| *sample.payload())),
        Err(source) => Err(PortError::Receive {
            topic: topic.to_owned(),
            source,
        }),
    }
}

#[cfg(test)]
mod tests {
    use iceoryx2::service::ipc;
    use sg_ipc::testing::IsolatedPrefix;

    use super::*;
    use crate::{ExecutorRequest, PlannerStatus, RequestKind, services};

    fn request(seq: u64) -> ExecutorRequest {
        ExecutorRequest {
            seq,
            stamp_ns: seq * 10,
            kind: RequestKind::Arm.as_u8(),
        }
    }

    #[test]
    fn newest_keeps_the_last_sample_sent() {
        let iso = IsolatedPrefix::new("ports");
        {
            let node = iso.context().create_node("ports_test").expect("node");
            let publisher = open_publisher::<ExecutorRequest, ipc::Service>(&node).expect("pub");
            let subscriber = open_subscriber::<ExecutorRequest, ipc::Service>(&node).expect("sub");
            assert_eq!(newest(&subscriber), Ok(None));
            send(&publisher, request(1)).expect("send");
            send(&publisher, request(2)).expect("send");
            update_connections(&publisher).expect("refresh");
            assert_eq!(newest(&subscriber), Ok(Some(request(2))));
            assert_eq!(receive(&subscriber), Ok(None));
        }
    }

    #[test]
    fn a_second_writer_is_refused_with_the_topic_named() {
        let iso = IsolatedPrefix::new("ports");
        {
            let node = iso.context().create_node("ports_test").expect("node");
            let _first = open_publisher::<PlannerStatus, ipc::Service>(&node).expect("first");
            let second = open_publisher::<PlannerStatus, ipc::Service>(&node);
            let Err(e @ PortError::Publisher { .. }) = second else {
                panic!("a second writer must be refused, got {second:?}");
            };
            assert!(
                e.to_string().starts_with(&format!(
                    "cannot create the publisher of {}: ",
                    services::PLAN_STATUS
                )),
                "{e}"
            );
        }
    }
}
