//! The ros2 CLI's most used topic verbs, for machines without ROS: list, echo, pub, hz.
//! Messages are handled as bytes plus a schema, so any type with a known definition works.

use crate::RuntimeError;
use crate::names::absolute;
use crate::raw::{self, SerializedMessage, Waiter};
use crate::shutdown::Shutdown;
use msgs::TypeName;
use msgs::schema::SchemaSet;
use ros2_client::qos::{Durability, History, Reliability, WhenFull};
use ros2_client::{Context, QosProfile};
use std::collections::BTreeMap;
use std::io::Write;
use std::time::{Duration, Instant};

/// Errors of the topic tools.
#[derive(Debug, thiserror::Error)]
pub enum TopicError {
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
    #[error(
        "no publisher of '{topic}' was discovered within {waited_s:.1} s; name its type to subscribe anyway"
    )]
    NoPublisher { topic: String, waited_s: f64 },
    #[error("'{topic}' is published with types {types:?}; name one")]
    AmbiguousType { topic: String, types: Vec<String> },
    #[error("type '{type_name}' is not known to wia: {why}")]
    UnknownType { type_name: String, why: String },
    #[error("message: {0}")]
    Message(#[from] msgs::dynamic::DynamicError),
    #[error("message YAML does not parse: {0}")]
    Yaml(String),
    #[error("output: {0}")]
    Io(#[from] std::io::Error),
}

/// A ROS topic seen in discovery: its name and the types it is published or subscribed with.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TopicInfo {
    pub name: String,
    pub types: Vec<String>,
}

/// The ROS 2 topic name of a DDS topic name (`rt/joint_states` → `/joint_states`), or None
/// for DDS-internal and service topics.
pub fn ros_topic_name(dds_name: &str) -> Option<String> {
    dds_name.strip_prefix("rt/").map(|t| format!("/{t}"))
}

/// Whether a ROS name is hidden: one of its parts starts with `_`, as an action's
/// `/train_skill/_action/feedback` (`ros2 topic list` leaves these out unless asked).
pub fn is_hidden(name: &str) -> bool {
    name.split('/').any(|part| part.starts_with('_'))
}

/// Lists the topics discovered within `wait`; hidden ones ([`is_hidden`]) only with
/// `include_hidden`.
pub fn list(context: &Context, wait: Duration, include_hidden: bool) -> Vec<TopicInfo> {
    std::thread::sleep(wait);
    let mut by_name: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for t in context.discovered_topics() {
        let Some(name) = ros_topic_name(&t.name) else {
            continue;
        };
        if is_hidden(&name) && !include_hidden {
            continue;
        }
        let ty = TypeName::from_dds(&t.type_name)
            .map(|t| t.to_string())
            .unwrap_or(t.type_name.clone());
        let types = by_name.entry(name).or_default();
        if !types.contains(&ty) {
            types.push(ty);
        }
    }
    by_name
        .into_iter()
        .map(|(name, types)| TopicInfo { name, types })
        .collect()
}

/// The publishers of a topic currently discovered: (type, reliable, transient local).
fn discovered_writers(context: &Context, topic: &str) -> Vec<(String, bool, bool)> {
    let dds = format!("rt{}", absolute(topic));
    context
        .domain_participant()
        .discovered_writers()
        .into_iter()
        .filter(|w| w.publication_topic_data.topic_name == dds)
        .map(|w| {
            let d = &w.publication_topic_data;
            let reliable = matches!(
                d.reliability,
                Some(rustdds::policy::Reliability::Reliable { .. })
            );
            let transient = matches!(
                d.durability,
                Some(
                    rustdds::policy::Durability::TransientLocal
                        | rustdds::policy::Durability::Transient
                        | rustdds::policy::Durability::Persistent
                )
            );
            (d.type_name.clone(), reliable, transient)
        })
        .collect()
}

/// The type of a topic and a reader QoS that matches every discovered publisher (reliable
/// only if all are, transient local only if all are), as `ros2 topic echo` and rosbag2 do.
pub fn discover(
    context: &Context,
    topic: &str,
    type_name: Option<&str>,
    timeout: Duration,
    shutdown: &Shutdown,
) -> Result<(TypeName, QosProfile), TopicError> {
    let start = Instant::now();
    loop {
        let writers = discovered_writers(context, topic);
        if !writers.is_empty() || (type_name.is_some() && start.elapsed() >= timeout) {
            let reliable = !writers.is_empty() && writers.iter().all(|w| w.1);
            let transient = !writers.is_empty() && writers.iter().all(|w| w.2);
            let qos = QosProfile::subscription_default()
                .reliability(if reliable {
                    Reliability::Reliable {
                        when_full: WhenFull::DEFAULT,
                    }
                } else {
                    Reliability::BestEffort
                })
                .durability(if transient {
                    Durability::TransientLocal
                } else {
                    Durability::Volatile
                })
                .history(History::KeepLast { depth: 100 });
            let ty = match type_name {
                Some(t) => parse_known_type(t)?,
                None => {
                    let mut types: Vec<String> = writers.iter().map(|w| w.0.clone()).collect();
                    types.dedup();
                    if types.len() > 1 {
                        return Err(TopicError::AmbiguousType {
                            topic: topic.into(),
                            types,
                        });
                    }
                    TypeName::from_dds(&types[0]).ok_or_else(|| TopicError::UnknownType {
                        type_name: types[0].clone(),
                        why: "not a ROS 2 message type name".into(),
                    })?
                }
            };
            return Ok((ty, qos));
        }
        if start.elapsed() >= timeout || shutdown.is_requested() {
            return Err(TopicError::NoPublisher {
                topic: topic.into(),
                waited_s: start.elapsed().as_secs_f64(),
            });
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Parses a type name and checks that wia knows its definition.
pub fn parse_known_type(t: &str) -> Result<TypeName, TopicError> {
    let unknown = |why: String| TopicError::UnknownType {
        type_name: t.to_string(),
        why,
    };
    let ty = TypeName::parse(t).map_err(|e| unknown(e.to_string()))?;
    SchemaSet::builtin(&ty.to_string()).map_err(|e| unknown(e.to_string()))?;
    Ok(ty)
}

/// Prints each message of `topic` as YAML followed by `---`, like `ros2 topic echo`, until
/// `count` messages (if given) or a shutdown. Returns how many were printed.
pub fn echo(
    context: &Context,
    topic: &str,
    type_name: Option<&str>,
    count: Option<usize>,
    discovery_timeout: Duration,
    out: &mut dyn Write,
    shutdown: &Shutdown,
) -> Result<usize, TopicError> {
    let topic = absolute(topic);
    let (ty, qos) = discover(context, &topic, type_name, discovery_timeout, shutdown)?;
    let schemas = SchemaSet::builtin(&ty.to_string()).map_err(|e| TopicError::UnknownType {
        type_name: ty.to_string(),
        why: e.to_string(),
    })?;
    let mut reader = raw::reader(context, &topic, &ty, &qos)?;
    let mut waiter = Waiter::new()?;
    waiter.register(&mut reader, 0)?;
    let mut printed = 0;
    while !shutdown.is_requested() && count.is_none_or(|c| printed < c) {
        waiter.wait(Duration::from_millis(100));
        reader.drain_read_notifications();
        while let Some((msg, _)) = raw::take(&reader)? {
            match msgs::dynamic::decode(&schemas, &ty, &msg.0) {
                Ok(value) => {
                    let text = serde_yaml::to_string(&value)
                        .map_err(|e| TopicError::Yaml(e.to_string()))?;
                    writeln!(out, "{text}---")?;
                    out.flush()?;
                }
                // A malformed message is reported and skipped; the stream goes on.
                Err(e) => tracing::error!("{topic}: cannot decode a message: {e}"),
            }
            printed += 1;
            if count.is_some_and(|c| printed >= c) {
                break;
            }
        }
    }
    Ok(printed)
}

/// How `wia topic pub` sends.
#[derive(Debug, Clone)]
pub struct PublishOptions {
    /// Messages per second; 0 publishes once.
    pub rate_hz: f64,
    /// Stop after this many messages (None: until shutdown, or 1 when `rate_hz` is 0).
    pub times: Option<usize>,
    /// How long to wait for a matching subscriber before the first message.
    pub wait_for_subscriber: Duration,
    /// Offer transient-local durability (late joiners get the last message).
    pub transient_local: bool,
}

/// Publishes a message given as YAML (`"{data: 'walk forward'}"`), like `ros2 topic pub`.
/// Returns how many messages were sent.
pub fn publish(
    context: &Context,
    topic: &str,
    type_name: &str,
    yaml: &str,
    options: &PublishOptions,
    shutdown: &Shutdown,
) -> Result<usize, TopicError> {
    let topic = absolute(topic);
    let ty = parse_known_type(type_name)?;
    let schemas = SchemaSet::builtin(&ty.to_string()).map_err(|e| TopicError::UnknownType {
        type_name: ty.to_string(),
        why: e.to_string(),
    })?;
    let value: serde_yaml::Value =
        serde_yaml::from_str(yaml).map_err(|e| TopicError::Yaml(e.to_string()))?;
    let bytes = msgs::dynamic::encode(&schemas, &ty, &value)?;
    let mut qos = crate::qos::reliable();
    if options.transient_local {
        qos = qos.durability(Durability::TransientLocal);
    }
    let writer = raw::writer(context, &topic, &ty, &qos)?;
    // Volatile messages sent before a subscriber has matched are lost: wait for one.
    if raw::wait_for_subscribers(&writer, 1, options.wait_for_subscriber, shutdown) == 0 {
        tracing::warn!(
            "no subscriber matched {topic} within {:.1} s; publishing anyway",
            options.wait_for_subscriber.as_secs_f64()
        );
    } else {
        // We have matched the subscriber, but it may not have matched us yet; a reliable
        // reader drops samples from writers it does not know. Give discovery a moment.
        shutdown.sleep(Duration::from_millis(300));
    }
    let times = options.times.or(if options.rate_hz <= 0.0 {
        Some(1)
    } else {
        None
    });
    let period = if options.rate_hz > 0.0 {
        Duration::from_secs_f64(1.0 / options.rate_hz)
    } else {
        Duration::ZERO
    };
    let mut sent = 0;
    let mut next = Instant::now();
    while !shutdown.is_requested() && times.is_none_or(|t| sent < t) {
        writer
            .write(SerializedMessage(bytes.clone()), None)
            .map_err(|e| RuntimeError::Dds(format!("write failed: {e:?}")))?;
        sent += 1;
        tracing::info!("publishing #{sent}: {}", yaml.trim());
        next += period;
        if let Some(wait) = next.checked_duration_since(Instant::now()) {
            shutdown.sleep(wait);
        }
    }
    // Reliable delivery of the last message before the writer goes away.
    crate::raw::wait_for_delivery(&writer);
    Ok(sent)
}

/// Message-rate statistics over a window, as `ros2 topic hz` prints them.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RateStats {
    pub average_hz: f64,
    pub min_period_s: f64,
    pub max_period_s: f64,
    pub std_dev_s: f64,
    pub window: usize,
}

/// Computes rate statistics from arrival times (seconds).
pub fn rate_stats(arrivals: &[f64]) -> Option<RateStats> {
    if arrivals.len() < 2 {
        return None;
    }
    let periods: Vec<f64> = arrivals.windows(2).map(|w| w[1] - w[0]).collect();
    let n = periods.len() as f64;
    let mean = periods.iter().sum::<f64>() / n;
    let var = periods.iter().map(|p| (p - mean).powi(2)).sum::<f64>() / n;
    Some(RateStats {
        average_hz: if mean > 0.0 {
            1.0 / mean
        } else {
            f64::INFINITY
        },
        min_period_s: periods.iter().cloned().fold(f64::INFINITY, f64::min),
        max_period_s: periods.iter().cloned().fold(0.0, f64::max),
        std_dev_s: var.sqrt(),
        window: periods.len(),
    })
}

/// How `wia topic hz` measures.
#[derive(Debug, Clone, Copy)]
pub struct HzOptions {
    /// Number of messages in the statistics window.
    pub window: usize,
    /// Stop after this long (None: until shutdown).
    pub duration: Option<Duration>,
    /// How long to wait for a publisher to appear.
    pub discovery_timeout: Duration,
}

/// Measures the rate of `topic`, calling `report` about once a second, until shutdown or
/// `duration`. Returns the statistics over the last `window` messages.
pub fn hz(
    context: &Context,
    topic: &str,
    type_name: Option<&str>,
    options: &HzOptions,
    report: &mut dyn FnMut(&RateStats),
    shutdown: &Shutdown,
) -> Result<Option<RateStats>, TopicError> {
    let HzOptions {
        window,
        duration,
        discovery_timeout,
    } = *options;
    let topic = absolute(topic);
    let (ty, qos) = discover(context, &topic, type_name, discovery_timeout, shutdown)?;
    let mut reader = raw::reader(context, &topic, &ty, &qos)?;
    let mut waiter = Waiter::new()?;
    waiter.register(&mut reader, 0)?;
    let start = Instant::now();
    let mut arrivals: Vec<f64> = Vec::new();
    let mut last_report = Instant::now();
    while !shutdown.is_requested() && duration.is_none_or(|d| start.elapsed() < d) {
        waiter.wait(Duration::from_millis(50));
        reader.drain_read_notifications();
        while raw::take(&reader)?.is_some() {
            arrivals.push(start.elapsed().as_secs_f64());
            if arrivals.len() > window + 1 {
                arrivals.remove(0);
            }
        }
        if last_report.elapsed() >= Duration::from_secs(1) {
            last_report = Instant::now();
            if let Some(s) = rate_stats(&arrivals) {
                report(&s);
            }
        }
    }
    Ok(rate_stats(&arrivals))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topic_names_and_rates() {
        assert_eq!(
            ros_topic_name("rt/joint_states").as_deref(),
            Some("/joint_states")
        );
        assert_eq!(ros_topic_name("rq/x/get_parametersRequest"), None);
        assert!(is_hidden("/train_skill/_action/feedback"));
        assert!(!is_hidden("/train_skill_progress") && !is_hidden("/rosout"));
        let s = rate_stats(&[0.0, 0.1, 0.2, 0.3]).unwrap();
        assert!((s.average_hz - 10.0).abs() < 1e-9 && s.std_dev_s < 1e-9);
        assert!(rate_stats(&[1.0]).is_none());
        assert!(parse_known_type("std_msgs/msg/String").is_ok());
        assert!(matches!(
            parse_known_type("std_msgs/msg/Nope"),
            Err(TopicError::UnknownType { .. })
        ));
    }
}
