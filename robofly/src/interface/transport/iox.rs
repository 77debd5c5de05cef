//! iceoryx2 transport: same host, shared memory (`/dev/shm`), no sockets.
//!
//! Every topic is an iceoryx2 publish-subscribe service of `[u8]` named after the ROS topic
//! (`robofly/wrench`); a sample is the message's serialized ROS 2 payload (CDR_LE header +
//! CDR), written once by the encoder into a sample loaned from shared memory and read in
//! place by each subscriber — no kernel copy, no socket. The same bytes are what a ROS 2
//! node or the recorder would see, so the recorder can store them unchanged.
//!
//! Service settings are fixed so that every participant opens a compatible service:
//! 4 publishers, 16 subscribers, subscriber buffer ≤ [`MAX_BUFFER`] samples, safe overflow
//! (a full subscriber queue drops its oldest sample, like a DDS KeepLast reader).

use super::{
    Qos, RawBus, RawPublisher, RawSample, RawSubscriber, RawTransport, Reliability, TransportError,
    WriterId,
};
use iceoryx2::port::publisher::Publisher as IoxPublisher;
use iceoryx2::port::subscriber::Subscriber as IoxSubscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::ipc_threadsafe;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;
use std::collections::HashMap;
use std::sync::Arc;

type Svc = ipc_threadsafe::Service;

/// Largest subscriber queue (samples).
pub const MAX_BUFFER: usize = 4096;

/// The iceoryx2 [`super::Transport`].
pub type IoxTransport = RawTransport<IoxParticipant>;

/// One iceoryx2 node.
pub struct IoxParticipant {
    node: Arc<Node<Svc>>,
    services: HashMap<String, Arc<PubSubFactory<Svc, [u8], ()>>>,
}

impl IoxTransport {
    /// Create an iceoryx2 node named `name`.
    pub fn create(name: &str) -> Result<Self, TransportError> {
        let err = |detail: String| TransportError::Create {
            transport: "iceoryx2",
            what: "node",
            name: name.into(),
            detail,
        };
        let node_name = NodeName::new(name).map_err(|e| err(format!("{e:?}")))?;
        let node = NodeBuilder::new()
            .name(&node_name)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<Svc>()
            .map_err(|e| err(format!("{e:?}")))?;
        Ok(RawTransport::new(IoxParticipant {
            node: Arc::new(node),
            services: HashMap::new(),
        }))
    }
}

fn service_name(topic: &str) -> &str {
    topic.trim_start_matches('/')
}

impl IoxParticipant {
    fn service(
        &mut self,
        topic: &str,
    ) -> Result<Arc<PubSubFactory<Svc, [u8], ()>>, TransportError> {
        if !self.services.contains_key(topic) {
            let err = |detail: String| TransportError::Create {
                transport: "iceoryx2",
                what: "service",
                name: topic.into(),
                detail,
            };
            let name = ServiceName::new(service_name(topic)).map_err(|e| err(format!("{e:?}")))?;
            let svc = self
                .node
                .service_builder(&name)
                .publish_subscribe::<[u8]>()
                .max_publishers(4)
                .max_subscribers(16)
                .subscriber_max_buffer_size(MAX_BUFFER)
                .history_size(0)
                .enable_safe_overflow(true)
                .open_or_create()
                .map_err(|e| err(format!("{e:?}")))?;
            self.services.insert(topic.to_string(), Arc::new(svc));
        }
        // Inserted just above when absent.
        self.services
            .get(topic)
            .cloned()
            .ok_or_else(|| TransportError::Create {
                transport: "iceoryx2",
                what: "service",
                name: topic.into(),
                detail: "service vanished".into(),
            })
    }
}

struct Pub {
    topic: String,
    publisher: IoxPublisher<Svc, [u8], ()>,
    service: Arc<PubSubFactory<Svc, [u8], ()>>,
    /// Samples the middleware reported as delivered to no subscriber although one was
    /// matched (an overflow); counted, and an error for reliable topics.
    reliable: bool,
    _node: Arc<Node<Svc>>,
}

impl RawPublisher for Pub {
    fn id(&self) -> WriterId {
        WriterId(self.publisher.id().value().to_be_bytes())
    }
    fn matched(&self) -> usize {
        self.service.dynamic_config().number_of_subscribers()
    }
    fn send(&mut self, payload: &[u8]) -> Result<(), TransportError> {
        let err = |detail: String| TransportError::Send {
            transport: "iceoryx2",
            topic: self.topic.clone(),
            detail,
        };
        let sample = self
            .publisher
            .loan_slice_uninit(payload.len())
            .map_err(|e| err(format!("{e:?}")))?;
        let sample = sample.write_from_slice(payload);
        let expected = if self.reliable { self.matched() } else { 0 };
        let delivered = sample.send().map_err(|e| err(format!("{e:?}")))?;
        if delivered < expected {
            return Err(err(format!(
                "delivered to {delivered} of {expected} subscribers (reliable topic)"
            )));
        }
        Ok(())
    }
}

struct Sub {
    topic: String,
    subscriber: IoxSubscriber<Svc, [u8], ()>,
    service: Arc<PubSubFactory<Svc, [u8], ()>>,
    _node: Arc<Node<Svc>>,
}

impl RawSubscriber for Sub {
    fn matched(&self) -> usize {
        self.service.dynamic_config().number_of_publishers()
    }
    fn try_recv(&mut self) -> Result<Option<RawSample>, TransportError> {
        match self.subscriber.receive() {
            Ok(Some(sample)) => Ok(Some((
                sample.payload().to_vec(),
                WriterId(sample.header().publisher_id().value().to_be_bytes()),
            ))),
            Ok(None) => Ok(None),
            Err(e) => Err(TransportError::Receive {
                transport: "iceoryx2",
                topic: self.topic.clone(),
                detail: format!("{e:?}"),
            }),
        }
    }
}

impl RawBus for IoxParticipant {
    fn name(&self) -> &'static str {
        "iceoryx2"
    }
    fn raw_publisher(
        &mut self,
        topic: &str,
        qos: Qos,
    ) -> Result<Box<dyn RawPublisher>, TransportError> {
        let node = self.node.clone();
        let svc = self.service(topic)?;
        let strategy = match qos.reliability {
            Reliability::Reliable => BackpressureStrategy::RetryUntilDelivered,
            Reliability::BestEffort => BackpressureStrategy::DiscardData,
        };
        let publisher = svc
            .publisher_builder()
            .initial_max_slice_len(4096)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .backpressure_strategy(strategy)
            .create()
            .map_err(|e| TransportError::Create {
                transport: "iceoryx2",
                what: "publisher",
                name: topic.into(),
                detail: format!("{e:?}"),
            })?;
        Ok(Box::new(Pub {
            topic: topic.into(),
            publisher,
            service: svc.clone(),
            reliable: qos.reliability == Reliability::Reliable,
            _node: node,
        }))
    }
    fn raw_subscriber(
        &mut self,
        topic: &str,
        qos: Qos,
    ) -> Result<Box<dyn RawSubscriber>, TransportError> {
        let node = self.node.clone();
        let svc = self.service(topic)?;
        let subscriber = svc
            .subscriber_builder()
            .buffer_size((qos.depth as usize).clamp(1, MAX_BUFFER))
            .create()
            .map_err(|e| TransportError::Create {
                transport: "iceoryx2",
                what: "subscriber",
                name: topic.into(),
                detail: format!("{e:?}"),
            })?;
        Ok(Box::new(Sub {
            topic: topic.into(),
            subscriber,
            service: svc.clone(),
            _node: node,
        }))
    }
    fn raw_subscriber_count(&self, topic: &str) -> usize {
        self.services
            .get(topic)
            .map_or(0, |s| s.dynamic_config().number_of_subscribers())
    }
    fn raw_publisher_count(&self, topic: &str) -> usize {
        self.services
            .get(topic)
            .map_or(0, |s| s.dynamic_config().number_of_publishers())
    }
}
