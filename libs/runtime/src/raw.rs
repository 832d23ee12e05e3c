//! Type-agnostic readers and writers: serialized messages (encapsulation header included,
//! exactly the bytes a bag stores) in and out of DDS, for tools that handle any type —
//! `wia topic`, `wia bag`. Nodes use typed publishers from [`crate::node`] instead.

use crate::RuntimeError;
use crate::names::parse_topic_name;
use bytes_adapter::{RawDeserializer, RawSerializer};
use ros2_client::{Context, QosProfile};
use rustdds::{DomainParticipant, RepresentationIdentifier, TopicKind};

/// How long a tool's writer stays, after its last message, for every subscriber to
/// acknowledge it: a reliable sample lost on the wire is resent only while the writer lives,
/// and on a loaded 2-core machine a reader's ACKNACK took longer than 2 s (a bag replay lost
/// its last message).
pub const LAST_ACK_WAIT: std::time::Duration = std::time::Duration::from_secs(10);

/// Keeps `writer` alive until every matched reader acknowledged what it wrote (at most
/// [`LAST_ACK_WAIT`]), then a little longer; returns whether they acknowledged. The linger
/// matters: when a writer leaves, a reader may drop the samples of that writer its
/// application has not taken yet, and on a loaded machine a replayed bag lost its last
/// message that way (2 of 4 CI runs) even after the acknowledgment.
pub fn wait_for_delivery(writer: &RawWriter) -> bool {
    let acked = matches!(writer.wait_for_acknowledgments(LAST_ACK_WAIT), Ok(true));
    std::thread::sleep(std::time::Duration::from_millis(500));
    acked
}

/// One serialized message: the 4-byte CDR encapsulation header, then the payload.
#[derive(Debug, Clone, PartialEq)]
pub struct SerializedMessage(pub Vec<u8>);

/// The rustdds adapters that pass bytes through untouched.
mod bytes_adapter {
    use super::SerializedMessage;
    use rustdds::RepresentationIdentifier;
    use rustdds::no_key::{Decode, DefaultDecoder, DeserializerAdapter, SerializerAdapter};

    pub struct RawSerializer;
    pub struct RawDeserializer;

    #[derive(Debug, thiserror::Error)]
    #[error("{0}")]
    pub struct RawError(pub String);

    impl SerializerAdapter<SerializedMessage> for RawSerializer {
        type Error = RawError;
        fn output_encoding() -> RepresentationIdentifier {
            RepresentationIdentifier::CDR_LE
        }
        fn to_bytes(value: &SerializedMessage) -> Result<bytes::Bytes, RawError> {
            // rustdds writes the encapsulation header itself, from output_encoding().
            match value.0.get(..2) {
                Some([0x00, 0x01]) => Ok(bytes::Bytes::copy_from_slice(&value.0[4..])),
                _ => Err(RawError(
                    "only little-endian CDR messages can be published".into(),
                )),
            }
        }
    }

    const ENCODINGS: [RepresentationIdentifier; 2] = [
        RepresentationIdentifier::CDR_LE,
        RepresentationIdentifier::CDR_BE,
    ];

    impl DeserializerAdapter<SerializedMessage> for RawDeserializer {
        type Error = RawError;
        type Decoded = SerializedMessage;
        fn supported_encodings() -> &'static [RepresentationIdentifier] {
            &ENCODINGS
        }
        fn transform_decoded(decoded: SerializedMessage) -> SerializedMessage {
            decoded
        }
    }

    #[derive(Clone)]
    pub struct RawDecoder;

    impl<'de> Decode<'de, SerializedMessage> for RawDecoder {
        type Error = RawError;
        fn decode_bytes(
            self,
            input: &'de [u8],
            encoding: RepresentationIdentifier,
        ) -> Result<SerializedMessage, RawError> {
            let mut out = Vec::with_capacity(input.len() + 4);
            out.extend_from_slice(&encoding.to_bytes());
            out.extend_from_slice(&[0, 0]);
            out.extend_from_slice(input);
            Ok(SerializedMessage(out))
        }
    }

    impl DefaultDecoder<SerializedMessage> for RawDeserializer {
        type Decoder = RawDecoder;
        const DECODER: RawDecoder = RawDecoder;
    }
}

/// A reader of serialized messages of one topic.
pub type RawReader = rustdds::no_key::SimpleDataReader<SerializedMessage, RawDeserializer>;
/// A writer of serialized messages to one topic.
pub type RawWriter = rustdds::no_key::DataWriter<SerializedMessage, RawSerializer>;

fn dds_topic(
    participant: &DomainParticipant,
    topic: &str,
    type_name: &msgs::TypeName,
    qos: &QosProfile,
) -> Result<rustdds::Topic, RuntimeError> {
    let name = parse_topic_name(topic)?;
    let node = ros2_client::NodeName::new("/", "wia")
        .map_err(|e| RuntimeError::Name("wia".into(), format!("{e:?}")))?;
    let dds_name = name.to_dds_name("rt", &node, "");
    participant
        .create_topic(dds_name, type_name.dds(), &qos.into(), TopicKind::NoKey)
        .map_err(|e| RuntimeError::Dds(format!("{e:?}")))
}

/// Opens a reader of `topic` (absolute name) carrying `type_name`.
pub fn reader(
    context: &Context,
    topic: &str,
    type_name: &msgs::TypeName,
    qos: &QosProfile,
) -> Result<RawReader, RuntimeError> {
    let dp = context.domain_participant();
    let t = dds_topic(&dp, topic, type_name, qos)?;
    let sub = dp
        .create_subscriber(&qos.into())
        .map_err(|e| RuntimeError::Dds(format!("{e:?}")))?;
    sub.create_simple_datareader_no_key::<SerializedMessage, RawDeserializer>(&t, Some(qos.into()))
        .map_err(|e| RuntimeError::Dds(format!("{e:?}")))
}

/// Opens a writer to `topic` (absolute name) carrying `type_name`.
pub fn writer(
    context: &Context,
    topic: &str,
    type_name: &msgs::TypeName,
    qos: &QosProfile,
) -> Result<RawWriter, RuntimeError> {
    let dp = context.domain_participant();
    let t = dds_topic(&dp, topic, type_name, qos)?;
    let publisher = dp
        .create_publisher(&qos.into())
        .map_err(|e| RuntimeError::Dds(format!("{e:?}")))?;
    publisher
        .create_datawriter_no_key::<SerializedMessage, RawSerializer>(&t, Some(qos.into()))
        .map_err(|e| RuntimeError::Dds(format!("{e:?}")))
}

/// Takes the next message, if one has arrived: its bytes and the writer's source time.
pub fn take(reader: &RawReader) -> Result<Option<(SerializedMessage, Option<u64>)>, RuntimeError> {
    match reader.try_take_one() {
        Ok(Some(change)) => {
            let stamp = change.source_timestamp().map(to_nanos);
            Ok(Some((change.into_value(), stamp)))
        }
        Ok(None) => Ok(None),
        Err(e) => Err(RuntimeError::Dds(format!("{e:?}"))),
    }
}

/// The encapsulation a message was sent with.
pub fn encoding(message: &SerializedMessage) -> Option<RepresentationIdentifier> {
    RepresentationIdentifier::from_bytes(message.0.get(..2)?).ok()
}

/// Nanoseconds since the Unix epoch of an RTPS timestamp.
fn to_nanos(t: rustdds::Timestamp) -> u64 {
    let ticks = t.to_ticks();
    (ticks >> 32) * 1_000_000_000 + (((ticks & 0xFFFF_FFFF) * 1_000_000_000) >> 32)
}

/// An RTPS timestamp from nanoseconds since the Unix epoch.
pub fn from_nanos(nanos: u64) -> rustdds::Timestamp {
    let secs = nanos / 1_000_000_000;
    let frac = ((nanos % 1_000_000_000) << 32) / 1_000_000_000;
    rustdds::Timestamp::from_ticks((secs << 32) | frac)
}

/// Waits for readers (or subscriptions) to have data, without spinning.
pub struct Waiter {
    poll: crate::mio::Poll,
    events: crate::mio::Events,
}

impl Waiter {
    /// A waiter with nothing registered.
    pub fn new() -> std::io::Result<Waiter> {
        Ok(Waiter {
            poll: crate::mio::Poll::new()?,
            events: crate::mio::Events::with_capacity(64),
        })
    }

    /// Registers a reader under a token.
    pub fn register<S: crate::mio::event::Source>(
        &self,
        source: &mut S,
        token: usize,
    ) -> std::io::Result<()> {
        self.poll.registry().register(
            source,
            crate::mio::Token(token),
            crate::mio::Interest::READABLE,
        )
    }

    /// Waits up to `timeout` and returns the tokens that became readable. Readiness is
    /// edge-triggered: take everything from a ready reader before waiting again.
    pub fn wait(&mut self, timeout: std::time::Duration) -> Vec<usize> {
        if let Err(e) = self.poll.poll(&mut self.events, Some(timeout))
            && e.kind() != std::io::ErrorKind::Interrupted
        {
            tracing::warn!("poll failed: {e}");
        }
        self.events.iter().map(|e| e.token().0).collect()
    }
}

/// Waits until `writer` has matched at least `min` subscribers, or `timeout` passes;
/// returns the number matched. Volatile messages sent before a match are lost.
pub fn wait_for_subscribers(
    writer: &RawWriter,
    min: i32,
    timeout: std::time::Duration,
    shutdown: &crate::shutdown::Shutdown,
) -> i32 {
    use rustdds::StatusEvented;
    let start = std::time::Instant::now();
    let mut matched = 0;
    loop {
        while let Some(status) = writer.try_recv_status() {
            if let rustdds::DataWriterStatus::PublicationMatched { current, .. } = status {
                matched = current.count();
            }
        }
        if matched >= min || start.elapsed() >= timeout || shutdown.is_requested() {
            return matched;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
}

/// `count` samples of garbage for fault tests: the little-endian CDR header (the only one
/// RustDDS writes), then 0–199 pseudo-random bytes (xorshift from `seed`, so a failing run
/// reproduces).
pub fn garbage_samples(seed: u64, count: usize) -> Vec<SerializedMessage> {
    let mut x = seed | 1;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    (0..count)
        .map(|_| {
            let mut bytes = msgs::dynamic::CDR_LE_HEADER.to_vec();
            let len = (next() % 200) as usize;
            bytes.extend((0..len).map(|_| next() as u8));
            SerializedMessage(bytes)
        })
        .collect()
}

/// Publishes [`garbage_samples`] on `topic` (with the table's type and QoS, so that its
/// subscribers match) from `context`: a peer sending bytes that do not decode as the type.
/// The samples go out once a subscriber has matched (one written before is not delivered);
/// no subscriber within 10 s is an error.
pub fn publish_garbage<M: msgs::Message>(
    context: &Context,
    topic: &crate::topics::Topic<M>,
    seed: u64,
    count: usize,
) -> Result<(), RuntimeError> {
    let name = topic.absolute();
    let ty = msgs::TypeName::parse(topic.type_name())
        .map_err(|e| RuntimeError::Topic(name.clone(), e.to_string()))?;
    let w = writer(context, &name, &ty, &topic.qos())?;
    let never = crate::shutdown::Shutdown::manual();
    if wait_for_subscribers(&w, 1, std::time::Duration::from_secs(10), &never) < 1 {
        return Err(RuntimeError::Topic(
            name,
            "no subscriber matched within 10 s; the garbage would reach nobody".into(),
        ));
    }
    // The subscriber may not have matched this writer yet: a reliable reader drops samples
    // from writers it does not know.
    std::thread::sleep(std::time::Duration::from_millis(300));
    for s in garbage_samples(seed, count) {
        w.write(s, None)
            .map_err(|e| RuntimeError::Dds(format!("{e:?}")))?;
    }
    // Let the samples go out before the writer is dropped.
    wait_for_delivery(&w);
    Ok(())
}
