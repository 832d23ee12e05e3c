//! A ROS 2 node: name, namespace and domain from the ROS conventions, typed publishers and
//! subscriptions with remapping, and ros2-client's spinner (graph discovery, parameter
//! services) on a thread of its own, and the node's log lines on `/rosout`.

use crate::RosArgs;
use crate::names::parse_topic_name;
use crate::params::{self, ParamError, Parameters};
use crate::ros_args::fully_qualified;
use msgs::Message;
use ros2_client::{MessageTypeName, NodeName, NodeOptions, QosProfile};

/// The DDS participant of [`context_from_env`], named so callers can pass it on.
pub use ros2_client::Context;
pub use ros2_client::{Publisher, Subscription};

/// Errors of the node runtime.
#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    #[error("ROS_DOMAIN_ID='{0}' is not a domain id (0..=232)")]
    DomainId(String),
    #[error("bad node name or namespace '{0}': {1}")]
    Name(String, String),
    #[error("bad topic name '{0}': {1}")]
    Topic(String, String),
    #[error("DDS: {0}")]
    Dds(String),
    #[error(transparent)]
    Params(#[from] ParamError),
    #[error(transparent)]
    Args(#[from] crate::ros_args::RosArgsError),
    #[error(transparent)]
    Network(#[from] crate::network::NetworkError),
    /// A node's worker thread could not be started.
    #[error("starting the thread '{0}': {1}")]
    Thread(String, String),
}

/// The DDS domain from `ROS_DOMAIN_ID` (0 when unset), as every ROS 2 node does.
pub fn domain_id_from_env() -> Result<u16, RuntimeError> {
    match std::env::var("ROS_DOMAIN_ID") {
        Err(_) => Ok(0),
        Ok(s) if s.trim().is_empty() => Ok(0),
        Ok(s) => s
            .trim()
            .parse::<u16>()
            .ok()
            .filter(|d| *d <= 232)
            .ok_or(RuntimeError::DomainId(s)),
    }
}

/// Opens a DDS participant on the domain from `ROS_DOMAIN_ID`, on the networks that
/// `ROS_AUTOMATIC_DISCOVERY_RANGE`, `ROS_LOCALHOST_ONLY` and `WIA_DDS_INTERFACES` allow
/// ([`crate::network`]).
pub fn context_from_env() -> Result<Context, RuntimeError> {
    let domain = domain_id_from_env()?;
    let participant = crate::network::NetworkSelection::from_env()?
        .builder(domain)?
        .build()
        .map_err(|e| RuntimeError::Dds(e.to_string()))?;
    Context::from_domain_participant(participant).map_err(|e| RuntimeError::Dds(e.to_string()))
}

/// A running node.
pub struct Node {
    // Shutdown order matters (see `Drop`): the ros2-client node and its spinner (which owns
    // the parameter services) must be gone before the participant's event loop stops, or
    // RustDDS logs "Cannot remove Reader/Writer" for each of their endpoints.
    /// The `/rosout` feed goes first: its thread owns a publisher of the node.
    rosout: Option<crate::logging::rosout::Rosout>,
    /// `Some` until the node is dropped.
    inner: Option<ros2_client::Node>,
    spinner: Option<std::thread::JoinHandle<()>>,
    context: Context,
    args: RosArgs,
    fq_name: String,
    clock: crate::clock::Clock,
    live: Option<Box<dyn std::any::Any + Send + Sync>>,
}

impl Drop for Node {
    fn drop(&mut self) {
        drop(self.rosout.take());
        drop(self.inner.take());
        // Dropping the ros2-client node told the spinner to stop; wait until it has dropped
        // its endpoints. Then `context` (the participant) goes.
        if let Some(spinner) = self.spinner.take() {
            let _ = spinner.join();
        }
    }
}

impl Node {
    /// Creates a node named `default_name` (or `-r __node:=…`) in the namespace given by
    /// `-r __ns:=…` (default `/`), on a fresh participant, and starts its spinner.
    pub fn new(default_name: &str, args: &RosArgs) -> Result<Node, RuntimeError> {
        Self::with_options(default_name, args, NodeOptions::new())
    }

    /// Like [`Node::new`], and also loads the node's parameters (declared on the node, so
    /// `ros2 param list` shows them).
    pub fn with_parameters<P: Parameters>(
        default_name: &str,
        args: &RosArgs,
    ) -> Result<(Node, P), RuntimeError> {
        let (name, namespace) = args.name_and_namespace(default_name);
        let fq = fully_qualified(&namespace, &name);
        let p: P = params::load(&name, &fq, args)?;
        let live = params::Live::new(p.clone());
        let mut options = NodeOptions::new();
        for (pname, value) in params::flatten(&p) {
            options = options.declare_parameter(&pname, value);
        }
        // `ros2 param set`: refused for what cannot change while running, checked as at
        // start for what can, then applied to the live values the node polls.
        let (check, apply) = (live.clone(), live.clone());
        options = options
            .parameter_validator(Box::new(move |n, v| {
                check.check(n, v).map(|_| ()).map_err(|e| e.to_string())
            }))
            .parameter_set_action(Box::new(move |n, v| {
                apply.set(n, v).map_err(|e| e.to_string())?;
                tracing::info!(parameter = n, value = ?v, "parameter set");
                Ok(())
            }));
        let mut node = Self::with_options(default_name, args, options)?;
        node.live = Some(Box::new(live));
        Ok((node, p))
    }

    /// The node's live parameters (those [`Node::with_parameters`] loaded as `P`), which
    /// `ros2 param set` changes.
    pub fn live_parameters<P: Parameters>(&self) -> Option<params::Live<P>> {
        self.live
            .as_ref()
            .and_then(|l| l.downcast_ref::<params::Live<P>>())
            .cloned()
    }

    fn with_options(
        default_name: &str,
        args: &RosArgs,
        options: NodeOptions,
    ) -> Result<Node, RuntimeError> {
        let (name, namespace) = args.name_and_namespace(default_name);
        // Our own /rosout writer (`start_rosout`) has rclcpp's QoS; ros2-client's would be a
        // second writer of the node on the topic, with another QoS.
        let options = options.enable_rosout(false);
        let node_name = NodeName::new(&namespace, &name)
            .map_err(|e| RuntimeError::Name(format!("{namespace}/{name}"), format!("{e:?}")))?;
        let context = context_from_env()?;
        let mut inner = context
            .new_node(node_name, options)
            .map_err(|e| RuntimeError::Dds(format!("{e:?}")))?;
        let spinner = inner
            .spinner()
            .map_err(|e| RuntimeError::Dds(format!("{e:?}")))?;
        let spinner = std::thread::Builder::new()
            .name(format!("spinner {name}"))
            .spawn(move || {
                if let Err(e) = futures::executor::block_on(spinner.spin()) {
                    tracing::error!("node spinner stopped: {e:?}");
                }
            })
            .map_err(|e| RuntimeError::Dds(e.to_string()))?;
        let fq_name = fully_qualified(&namespace, &name);
        let mut node = Node {
            rosout: None,
            context,
            inner: Some(inner),
            spinner: Some(spinner),
            args: args.clone(),
            fq_name,
            clock: crate::clock::Clock::wall(),
            live: None,
        };
        node.start_rosout()?;
        // After the /rosout feed, so that this line is on it too.
        tracing::debug!(node = %node.fq_name, domain = node.context.domain_id(), "node started");
        if params::use_sim_time(&name, &node.fq_name, args)? {
            let clock = node.subscribe_to(&crate::topics::CLOCK)?;
            node.clock = crate::clock::Clock::simulated(clock);
            // ros2-client's own time (parameter events) follows too.
            let _ = node
                .inner()
                .set_parameter("use_sim_time", ros2_client::ParameterValue::Boolean(true));
        }
        Ok(node)
    }

    /// Publishes the node's log lines on `/rosout` from now on (see [`crate::logging::rosout`]).
    fn start_rosout(&mut self) -> Result<(), RuntimeError> {
        let publisher = self.publish_on(&crate::topics::ROSOUT)?;
        let logger = crate::logging::logger_name(&self.fq_name);
        let rosout =
            crate::logging::rosout::Rosout::start(&logger, crate::logging::rosout::QUEUE, {
                move |log| {
                    // A line that cannot be sent has nowhere else to go: DDS said why on
                    // stderr, where it is not sent again.
                    let _ = publisher.publish(log);
                }
            })
            .map_err(|e| RuntimeError::Dds(format!("starting the /rosout thread: {e}")))?;
        self.rosout = Some(rosout);
        Ok(())
    }

    /// Log lines not sent to `/rosout` because its queue was full.
    pub fn rosout_dropped(&self) -> u64 {
        self.rosout.as_ref().map_or(0, |r| r.dropped())
    }

    /// The node's fully qualified name, e.g. `/robot1/digit_sim`.
    pub fn fully_qualified_name(&self) -> &str {
        &self.fq_name
    }

    /// The node's time source (simulated with `use_sim_time`), for message stamps.
    pub fn clock(&self) -> crate::clock::Clock {
        self.clock.clone()
    }

    /// The absolute name of a topic: relative names live in the node's namespace.
    pub fn resolve(&self, topic: &str) -> String {
        resolve_topic(&self.fq_name, topic)
    }

    /// The absolute name of a topic or action after the node's `-r from:=to` remappings.
    pub fn resolve_remapped(&self, name: &str) -> String {
        self.resolve(self.args.remap(name))
    }

    /// The DDS participant's context (for discovery and tools).
    pub fn context(&self) -> &Context {
        &self.context
    }

    /// The underlying ros2-client node.
    pub fn inner(&mut self) -> &mut ros2_client::Node {
        self.inner
            .as_mut()
            .expect("the ros2-client node lives until drop")
    }

    fn topic(
        &mut self,
        topic: &str,
        type_name: &str,
        qos: &QosProfile,
    ) -> Result<ros2_client::dds::rustdds::Topic, RuntimeError> {
        let name = parse_topic_name(&self.resolve_remapped(topic))?;
        let t = msgs::TypeName::parse(type_name)
            .map_err(|e| RuntimeError::Topic(topic.into(), e.to_string()))?;
        self.inner()
            .create_topic(&name, MessageTypeName::new(&t.package, &t.name), qos)
            .map_err(|e| RuntimeError::Dds(format!("{e:?}")))
    }

    /// A publisher of `M` on `topic` (relative names resolve in the node's namespace).
    pub fn publisher<M: Message>(
        &mut self,
        topic: &str,
        qos: QosProfile,
    ) -> Result<Publisher<M>, RuntimeError> {
        let t = self.topic(topic, M::TYPE_NAME, &qos)?;
        self.inner()
            .create_publisher(&t, Some(qos))
            .map_err(|e| RuntimeError::Dds(format!("{e:?}")))
    }

    /// A publisher on a topic of the project's table, with its QoS.
    pub fn publish_on<M: Message>(
        &mut self,
        topic: &crate::topics::Topic<M>,
    ) -> Result<Publisher<M>, RuntimeError> {
        self.publisher(topic.name, topic.qos())
    }

    /// A subscription to a topic of the project's table, with its QoS.
    pub fn subscribe_to<M: Message>(
        &mut self,
        topic: &crate::topics::Topic<M>,
    ) -> Result<Subscription<M>, RuntimeError> {
        self.subscription(topic.name, topic.qos())
    }

    /// A subscription to `M` on `topic`.
    pub fn subscription<M: Message>(
        &mut self,
        topic: &str,
        qos: QosProfile,
    ) -> Result<Subscription<M>, RuntimeError> {
        let t = self.topic(topic, M::TYPE_NAME, &qos)?;
        self.inner()
            .create_subscription(&t, Some(qos))
            .map_err(|e| RuntimeError::Dds(format!("{e:?}")))
    }
}

/// Most unreadable samples one [`drain`] skips before it returns what it has (a peer sending
/// garbage must not hold the caller's loop).
const MAX_BAD_SAMPLES_PER_DRAIN: usize = 64;

/// Every sample waiting on `sub`, oldest first. A sample that cannot be read (bad CDR, a DDS
/// error) is logged with `topic` and skipped, so a bad peer never silently ends the drain.
pub fn drain<M: Message>(sub: &Subscription<M>, topic: &str) -> Vec<M> {
    let (mut out, mut bad) = (Vec::new(), 0);
    loop {
        match sub.take() {
            Ok(Some((m, _))) => out.push(m),
            Ok(None) => break,
            Err(e) => {
                tracing::warn!(topic, error = ?e, "unreadable sample skipped");
                bad += 1;
                if bad >= MAX_BAD_SAMPLES_PER_DRAIN {
                    break;
                }
            }
        }
    }
    out
}

/// The absolute name of `topic` for the node `fq_name` (`/ns/node`): ROS resolves relative
/// names in the node's namespace.
pub fn resolve_topic(fq_name: &str, topic: &str) -> String {
    if topic.starts_with('/') {
        return topic.to_string();
    }
    let namespace = fq_name.rsplit_once('/').map(|(ns, _)| ns).unwrap_or("");
    format!("{namespace}/{topic}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_topics_resolve_in_the_namespace() {
        assert_eq!(resolve_topic("/talker", "command"), "/command");
        assert_eq!(
            resolve_topic("/robot1/talker", "command"),
            "/robot1/command"
        );
        assert_eq!(resolve_topic("/robot1/talker", "/command"), "/command");
        assert_eq!(resolve_topic(&fully_qualified("/", "sim"), "odom"), "/odom");
        assert_eq!(
            resolve_topic(&fully_qualified("/a/b", "sim"), "odom"),
            "/a/b/odom"
        );
    }

    use crate::params::tests::RunnerParams;

    crate::dds_test!(
        fn setting_a_parameter_is_refused_or_checked_and_applied() {
            // What the node's set_parameters service (`ros2 param set`) runs.
            use ros2_client::ParameterValue as V;
            let (mut node, p) =
                Node::with_parameters::<RunnerParams>("param_node", &RosArgs::default()).unwrap();
            assert_eq!(p, RunnerParams::default());
            let live = node.live_parameters::<RunnerParams>().unwrap();
            let e = node
                .inner()
                .set_parameter("rate_hz", V::Double(10.0))
                .unwrap_err();
            assert!(e.contains("cannot change while the node runs"), "{e}");
            let e = node
                .inner()
                .set_parameter("max_step", V::Double(-1.0))
                .unwrap_err();
            assert!(e.contains("max_step must be positive"), "{e}");
            node.inner()
                .set_parameter("max_step", V::Double(0.5))
                .unwrap();
            assert_eq!(live.get().max_step, 0.5);
            assert_eq!(live.version(), 1);
            assert_eq!(node.inner().get_parameter("max_step"), Some(V::Double(0.5)));
            assert_eq!(node.inner().get_parameter("rate_hz"), Some(V::Double(50.0)));
            // ROS's own use_sim_time is settable.
            node.inner()
                .set_parameter("use_sim_time", V::Boolean(false))
                .unwrap();
        }
    );
}
