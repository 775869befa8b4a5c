//! A ROS node on a loopback-restricted participant: name/namespace from `--ros-args`, the node's
//! config declared as ROS parameters (served by ros2-client's parameter services in a spinner
//! thread, so `ros2 param list/get` work), rosout logging, topic remapping, explicit QoS, and a
//! [`Waiter`] that blocks until any registered subscription has data.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use ros2_client::{
    dds::rustdds::mio1::{event::Source, Events, Interest, Poll, Token},
    log::LogLevel,
    MessageTypeName, Name, NodeName, NodeOptions, Publisher, QosProfile, Subscription,
};
use serde::{de::DeserializeOwned, Serialize};

use crate::args::RosArgs;
use magscan_msgs::topics::Topic;
use magscan_msgs::RosMessage;
use crate::net::NetworkConfig;

/// A ROS 2 message type name, e.g. `("nav_msgs", "Odometry")`.
pub type TypeName = (&'static str, &'static str);

/// `(package, Type)` of a message type named `package/msg/Type`.
pub fn type_name_of<M: RosMessage>() -> TypeName {
    let mut parts = M::TYPE_NAME.split('/');
    let pkg = parts.next().unwrap_or("");
    let name = parts.last().unwrap_or("");
    (pkg, name)
}

/// Why a node, an endpoint or a waiter could not be made (one line; ros2-client's errors in their
/// debug form, as `detail`).
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// No DDS participant or ROS context.
    #[error(transparent)]
    Net(#[from] crate::net::NetError),
    /// The node name or namespace is not a valid ROS name.
    #[error("bad node name `{namespace}/{name}`: {detail}")]
    NodeName {
        /// Namespace.
        namespace: String,
        /// Node name.
        name: String,
        /// ros2-client's error.
        detail: String,
    },
    /// ros2-client could not create the node.
    #[error("cannot create node {name}: {detail}")]
    Node {
        /// Node name.
        name: String,
        /// ros2-client's error.
        detail: String,
    },
    /// ros2-client could not create the spinner.
    #[error("cannot create spinner: {0}")]
    Spinner(String),
    /// The spinner thread could not start.
    #[error("cannot start spinner thread: {0}")]
    SpinnerThread(std::io::Error),
    /// The (remapped) topic is not a valid ROS name.
    #[error("bad topic name `{topic}`: {detail}")]
    TopicName {
        /// The remapped topic.
        topic: String,
        /// ros2-client's error.
        detail: String,
    },
    /// ros2-client could not create the topic.
    #[error("cannot create topic {topic}: {detail}")]
    Topic {
        /// The remapped topic.
        topic: String,
        /// ros2-client's error.
        detail: String,
    },
    /// ros2-client could not create the publisher.
    #[error("cannot publish {topic}: {detail}")]
    Publisher {
        /// The topic as given.
        topic: String,
        /// ros2-client's error.
        detail: String,
    },
    /// ros2-client could not create the subscription.
    #[error("cannot subscribe {topic}: {detail}")]
    Subscription {
        /// The topic as given.
        topic: String,
        /// ros2-client's error.
        detail: String,
    },
    /// The mio poll could not be created.
    #[error("mio poll: {0}")]
    Poll(std::io::Error),
    /// A subscription could not be registered with the poll.
    #[error("mio register: {0}")]
    Register(std::io::Error),
}

/// A running ROS node (context + node + spinner thread).
pub struct RosNode {
    node: ros2_client::Node,
    name: String,
    args: RosArgs,
    _context: ros2_client::Context,
}

impl RosNode {
    /// Creates the node `default_name` (or `-r __node:=`) in `/` (or `-r __ns:=`) with `parameters`
    /// declared and rosout enabled, on a participant restricted by `net`.
    pub fn new(
        default_name: &str,
        args: &RosArgs,
        net: &NetworkConfig,
        parameters: impl Into<crate::live_params::NodeParameters>,
    ) -> Result<RosNode, NodeError> {
        let parameters = parameters.into();
        let name = args.node_name.clone().unwrap_or_else(|| default_name.to_string());
        let namespace = args.namespace.clone().unwrap_or_else(|| "/".to_string());
        let context = net.context()?;
        if std::env::var("ROS_DISTRO").is_ok_and(|d| d.trim() == "humble") {
            // ros2-client's `jazzy` feature fixes the GID size at build time (README, "Humble").
            eprintln!("[WARN] [{name}]: ROS_DISTRO=humble: our graph information (ros_discovery_info) has Jazzy's 16-byte GIDs, Humble's tools expect 24-byte ones, so `ros2 node list` on Humble will not list this node; topics and messages work");
        }
        let mut options = NodeOptions::new().enable_rosout(true).start_parameter_services(true);
        let live_names = parameters.live_names();
        let crate::live_params::NodeParameters { values, docs, live } = parameters;
        for (k, v) in values {
            options = options.declare_parameter(&k, v);
        }
        options = options.parameter_describer(Box::new(move |name: &str| {
            docs.get(name).map(|d| d.descriptor(name, !live_names.iter().any(|n| n == name)))
        }));
        // A node reads most of its config once at start-up, so `ros2 param set` of those is refused with the
        // reason rather than accepted and ignored; the node's live parameters are checked on a copy of its
        // config and then handed to it (the declarations above pass through the validator too).
        let live = live.map(Arc::new);
        let started = Arc::new(AtomicBool::new(false));
        let running = started.clone();
        let validating = live.clone();
        options = options.parameter_validator(Box::new(move |name: &str, value: &ros2_client::ParameterValue| {
            if !running.load(Ordering::SeqCst) {
                return Ok(());
            }
            match &validating {
                Some(l) if l.covers(name) => (l.validate)(name, value),
                _ => Err(format!("parameter `{name}` is read-only: the node reads it once at start-up (restart it with -p {name}:=VALUE)")),
            }
        }));
        let applying = started.clone();
        options = options.parameter_set_action(Box::new(move |name: &str, value: &ros2_client::ParameterValue| {
            if let Some(l) = &live {
                if applying.load(Ordering::SeqCst) && l.covers(name) {
                    (l.apply)(name, value);
                }
            }
            Ok(())
        }));
        let node_name = NodeName::new(&namespace, &name).map_err(|e| NodeError::NodeName { namespace: namespace.clone(), name: name.clone(), detail: format!("{e:?}") })?;
        let mut node = context.new_node(node_name, options).map_err(|e| NodeError::Node { name: name.clone(), detail: format!("{e:?}") })?;
        started.store(true, Ordering::SeqCst);
        let spinner = node.spinner().map_err(|e| NodeError::Spinner(format!("{e:?}")))?;
        std::thread::Builder::new()
            .name(format!("{name}-spinner"))
            .spawn(move || {
                if let Err(e) = futures::executor::block_on(spinner.spin()) {
                    log::warn!("spinner stopped: {e:?}");
                }
            })
            .map_err(NodeError::SpinnerThread)?;
        Ok(RosNode { node, name, args: args.clone(), _context: context })
    }

    /// The node's (possibly remapped) name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The underlying ros2-client node.
    pub fn inner(&mut self) -> &mut ros2_client::Node {
        &mut self.node
    }

    /// The node's namespace (`/` unless `-r __ns:=`).
    pub fn namespace(&self) -> String {
        self.args.namespace.clone().unwrap_or_else(|| "/".to_string())
    }

    /// `topic` (relative names in the node's namespace) resolved and remapped as rcl does.
    pub fn resolve(&self, topic: &str) -> String {
        self.args.resolve_topic(&self.name, &self.namespace(), topic)
    }

    fn topic(&mut self, topic: &str, ty: TypeName, qos: &QosProfile) -> Result<ros2_client::dds::rustdds::Topic, NodeError> {
        let remapped = self.resolve(topic);
        let (ns, base) = match remapped.rsplit_once('/') {
            Some((ns, base)) => (if ns.is_empty() { "/" } else { ns }, base),
            None => ("/", remapped.as_str()),
        };
        let name = Name::new(ns, base).map_err(|e| NodeError::TopicName { topic: remapped.clone(), detail: format!("{e:?}") })?;
        self.node
            .create_topic(&name, MessageTypeName::new(ty.0, ty.1), qos)
            .map_err(|e| NodeError::Topic { topic: remapped.clone(), detail: format!("{e:?}") })
    }

    /// A publisher of `M` on `topic` (remapped) with exactly `qos`.
    pub fn publisher<M: RosMessage>(&mut self, topic: &str, qos: QosProfile) -> Result<Publisher<M>, NodeError> {
        self.publisher_as(topic, type_name_of::<M>(), qos)
    }

    /// A subscription to `M` on `topic` (remapped) with exactly `qos`.
    pub fn subscription<M: RosMessage + 'static>(&mut self, topic: &str, qos: QosProfile) -> Result<Subscription<M>, NodeError> {
        self.subscription_as(topic, type_name_of::<M>(), qos)
    }

    /// A publisher on a topic of the table (`magscan_msgs::topics`), with its name (relative,
    /// resolved and remapped here), message type and QoS.
    pub fn publisher_on<M: RosMessage>(&mut self, topic: &Topic<M>) -> Result<Publisher<M>, NodeError> {
        self.publisher(topic.name(), crate::qos::profile(topic.qos()))
    }

    /// A subscription to a topic of the table (`magscan_msgs::topics`), with its name (relative,
    /// resolved and remapped here), message type and QoS.
    pub fn subscription_on<M: RosMessage + 'static>(&mut self, topic: &Topic<M>) -> Result<Subscription<M>, NodeError> {
        self.subscription(topic.name(), crate::qos::profile(topic.qos()))
    }

    /// A publisher on `topic` (remapped) with exactly `qos`, under an explicit type name.
    pub fn publisher_as<M: Serialize>(&mut self, topic: &str, ty: TypeName, qos: QosProfile) -> Result<Publisher<M>, NodeError> {
        let t = self.topic(topic, ty, &qos)?;
        self.node.create_publisher(&t, Some(qos)).map_err(|e| NodeError::Publisher { topic: topic.to_string(), detail: format!("{e:?}") })
    }

    /// A subscription on `topic` (remapped) with exactly `qos`, under an explicit type name.
    pub fn subscription_as<M: DeserializeOwned + 'static>(
        &mut self,
        topic: &str,
        ty: TypeName,
        qos: QosProfile,
    ) -> Result<Subscription<M>, NodeError> {
        let t = self.topic(topic, ty, &qos)?;
        self.node.create_subscription(&t, Some(qos)).map_err(|e| NodeError::Subscription { topic: topic.to_string(), detail: format!("{e:?}") })
    }

    /// Logs to /rosout and stderr, unless `level` is below the node's `--log-level`.
    pub fn log(&self, level: LogLevel, msg: &str) {
        if level < self.args.log_threshold(&self.name) {
            return;
        }
        eprintln!("[{}] [{}]: {msg}", level_name(level), self.name);
        ros2_client::rosout!(self.node, level, "{}", msg);
    }
}

fn level_name(l: LogLevel) -> &'static str {
    match l {
        LogLevel::Fatal => "FATAL",
        LogLevel::Error => "ERROR",
        LogLevel::Warn => "WARN",
        LogLevel::Info => "INFO",
        LogLevel::Debug => "DEBUG",
    }
}

/// Blocks until one of the registered subscriptions has data (or a timeout). Registrations are
/// edge-triggered: after `wait` returns, drain every subscription with `take()` until `None`.
pub struct Waiter {
    poll: Poll,
    events: Events,
    next: usize,
}

impl Waiter {
    /// An empty waiter.
    pub fn new() -> Result<Waiter, NodeError> {
        Ok(Waiter { poll: Poll::new().map_err(NodeError::Poll)?, events: Events::with_capacity(64), next: 0 })
    }

    /// Registers a subscription.
    pub fn register<S: Source>(&mut self, source: &mut S) -> Result<(), NodeError> {
        self.next += 1;
        self.poll
            .registry()
            .register(source, Token(self.next), Interest::READABLE)
            .map_err(NodeError::Register)
    }

    /// Waits up to `timeout` for data on any registered subscription.
    pub fn wait(&mut self, timeout: Duration) {
        if let Err(e) = self.poll.poll(&mut self.events, Some(timeout)) {
            if e.kind() != std::io::ErrorKind::Interrupted {
                log::warn!("poll: {e}");
            }
        }
    }
}

/// The node was asked to stop (Ctrl-C, SIGTERM or its owner's stop flag): its run loop ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the node was asked to stop")]
pub struct Stopped;

/// A node's inputs from its subscriptions, handed to its `run` loop one at a time (the `recv` of
/// every node's transport): `fill` queues what the subscriptions hold; when nothing is queued the
/// inbox waits up to the timeout for data on any subscription registered with its [`Waiter`].
pub struct Inbox<T> {
    pending: VecDeque<T>,
    waiter: Waiter,
    stop: Arc<AtomicBool>,
}

impl<T> Inbox<T> {
    /// An inbox woken by `waiter` (with every subscription registered) that stops once `stop` is set.
    pub fn new(waiter: Waiter, stop: Arc<AtomicBool>) -> Self {
        Inbox { pending: VecDeque::new(), waiter, stop }
    }

    /// The next input (`Ok(None)` when nothing came within `timeout`); [`Stopped`] once stopped.
    pub fn recv(&mut self, timeout: Duration, mut fill: impl FnMut(&mut VecDeque<T>)) -> Result<Option<T>, Stopped> {
        if self.stop.load(Ordering::SeqCst) {
            return Err(Stopped);
        }
        if self.pending.is_empty() {
            fill(&mut self.pending);
        }
        if self.pending.is_empty() {
            self.waiter.wait(timeout);
            fill(&mut self.pending);
        }
        Ok(self.pending.pop_front())
    }
}

/// Takes every pending sample from `sub` (logging, not failing, on a deserialization error).
pub fn drain<M: DeserializeOwned + 'static>(sub: &Subscription<M>) -> Vec<M> {
    let mut out = Vec::new();
    loop {
        match sub.take() {
            Ok(Some((m, _info))) => out.push(m),
            Ok(None) => break,
            Err(e) => {
                log::warn!("dropping an undecodable sample: {e:?}");
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// CI (stops 30 and 31): a rollout worker ran on after its SAC learner had exited, though the learner had
    /// seen every worker acknowledge its last message. RustDDS hid every sample not yet taken from a Writer
    /// once that Writer was gone; the worker had received the end of training but took it too late. Fixed in
    /// the rustdds patch (patches/README.md).
    #[test]
    fn regression_a_sample_received_before_its_writer_left_can_still_be_taken() {
        use magscan_msgs::{topics::POLICY_WEIGHTS, PolicyWeights};
        let net = NetworkConfig::loopback(crate::test_domains::ROS_NODE_WRITER_LEFT);
        let node = |name: &str| RosNode::new(name, &RosArgs::parse(["--ros-args"]).unwrap(), &net, vec![]).unwrap();
        let (mut reading, mut writing) = (node("left_reader"), node("left_writer"));
        let sub = reading.subscription_on(&POLICY_WEIGHTS).unwrap();
        let publisher = writing.publisher_on(&POLICY_WEIGHTS).unwrap();
        let until = |what: &str, done: &mut dyn FnMut() -> bool| {
            let t0 = std::time::Instant::now();
            while !done() {
                assert!(t0.elapsed() < Duration::from_secs(30), "{what} within 30 s");
                std::thread::sleep(Duration::from_millis(10));
            }
        };
        until("the reader matched", &mut || publisher.get_subscription_count(writing.inner()) > 0);
        publisher.publish(PolicyWeights { version: 7, step: 42, checkpoint: Vec::new() }).unwrap();
        assert_eq!(publisher.wait_for_acknowledgments(Duration::from_secs(10)).ok(), Some(true), "the reader has the sample");
        drop(publisher);
        until("the reader saw the writer leave", &mut || sub.get_publisher_count(reading.inner()) == 0);
        // The graph count and the reader's own writer list are updated by the same discovery pass, not at the
        // same instant.
        std::thread::sleep(Duration::from_millis(500));
        let taken = drain(&sub);
        assert_eq!(taken.iter().map(|w| (w.version, w.step)).collect::<Vec<_>>(), [(7, 42)], "the sample received before the writer left");
    }

    #[test]
    fn regression_param_set_is_refused_with_a_reason_not_accepted_and_ignored() {
        let args = RosArgs::parse(["--ros-args", "-r", "__node:=param_probe"]).unwrap();
        let node = RosNode::new("param_probe", &args, &NetworkConfig::loopback(crate::test_domains::ROS_NODE_PARAM_PROBE), vec![("seed".into(), ros2_client::ParameterValue::Integer(3))]).unwrap();
        let err = node.node.set_parameter("seed", ros2_client::ParameterValue::Integer(5)).unwrap_err();
        assert!(err.contains("read-only") && err.contains("seed"), "{err}");
        assert_eq!(node.node.get_parameter("seed"), Some(ros2_client::ParameterValue::Integer(3)), "the value is unchanged");
    }

    #[test]
    fn inbox_hands_out_queued_inputs_in_order_then_waits_then_stops() {
        let stop = Arc::new(AtomicBool::new(false));
        let mut inbox = Inbox::new(Waiter::new().unwrap(), stop.clone());
        let mut fills = 0;
        let mut fill = |q: &mut VecDeque<u32>| {
            fills += 1;
            if fills == 1 {
                q.extend([1, 2]);
            }
        };
        assert_eq!(inbox.recv(Duration::from_millis(1), &mut fill), Ok(Some(1)));
        assert_eq!(inbox.recv(Duration::from_millis(1), &mut fill), Ok(Some(2)), "queued inputs first, no refill");
        let t0 = std::time::Instant::now();
        assert_eq!(inbox.recv(Duration::from_millis(30), &mut fill), Ok(None));
        assert!(t0.elapsed() >= Duration::from_millis(25), "waited for data");
        assert_eq!(fills, 3, "filled before and after the wait");
        stop.store(true, Ordering::SeqCst);
        assert_eq!(inbox.recv(Duration::from_millis(1), |_| panic!("no fill once stopped")), Err(Stopped));
    }
}
