//! What the bridge serves and how samples reach a viewer, without DDS or sockets.
//!
//! The channels are the topic table's (`magscan_msgs::topics::NODE_GRAPH`, or the `topics` the
//! user lists), resolved in the node's namespace as every other node resolves them. Each carries
//! the schema a rosbag2 bag stores for its type (`magscan_msgs::definition`: the type's `.msg`
//! text followed by every nested type's, `ros2msg` encoding), and each message goes out as the
//! recorder writes it into a bag (`RawCdr::to_bag_bytes`: the CDR encapsulation header and the
//! publisher's bytes, never decoded), so a viewer decodes the live stream exactly as it decodes a
//! bag. Where the bytes go is a [`Sink`]'s business ([`crate::server::FoxgloveServer`] in the node,
//! a recording fake in the tests).

use std::collections::BTreeMap;
use std::net::IpAddr;

use magscan_bag::raw::RawCdr;
use magscan_msgs::topics::{self, Durability, Qos, TopicInfo};
use serde::{Deserialize, Serialize};

/// The Foxglove WebSocket protocol's usual port (the Foxglove app's default for a new connection).
pub const DEFAULT_PORT: u16 = 8765;

/// The node's parameters (`--ros-args -p name:=value`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FoxgloveConfig {
    /// The address to listen on: an IP address or `localhost`. 127.0.0.1 by default, so only this
    /// machine sees the stream (the server has no authentication); a wider interface such as
    /// 0.0.0.0 only when asked for, with a warning.
    pub host: String,
    /// The TCP port; 0 picks a free one (the log line says which).
    #[schemars(range(min = 0, max = u16::MAX))]
    pub port: i64,
    /// Comma-separated topics of the table to serve (`coverage,capsule/odom`, relative or with a
    /// leading `/`, resolved in the node's namespace); "" = every topic of the node graph.
    pub topics: String,
    /// Reader history depth (samples) of each subscription: what may wait between two passes of
    /// the loop.
    #[schemars(range(min = MIN_DEPTH, max = MAX_DEPTH))]
    pub depth: i64,
}

/// Reader history depth limits (samples).
pub const MIN_DEPTH: i64 = 1;
/// See [`MIN_DEPTH`].
pub const MAX_DEPTH: i64 = 100_000;

/// Why the bridge cannot start (one line, naming the parameter or topic).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BridgeError {
    /// `host` is not an address.
    #[error("host must be an IP address (127.0.0.1, ::1, 0.0.0.0, ...) or localhost, got {0:?}")]
    Host(String),
    /// `port` out of range.
    #[error("port must be in 0..=65535 (0 = any free port), got {0}")]
    Port(i64),
    /// `depth` out of range.
    #[error("depth must be in {MIN_DEPTH}..={MAX_DEPTH} samples, got {0}")]
    Depth(i64),
    /// A name in `topics` is not in the table.
    #[error("topics: {name:?} is not a topic of the table (known: {known})")]
    UnknownTopic {
        /// The name given.
        name: String,
        /// The table's names, comma-separated.
        known: String,
    },
    /// Remaps send two table topics to one name.
    #[error("two topics of the table are remapped to {0}")]
    SameTopic(String),
    /// A type without a message definition (a table defect).
    #[error("{topic}: no definition of {type_name}")]
    NoDefinition {
        /// The resolved topic.
        topic: String,
        /// Its type.
        type_name: &'static str,
    },
    /// The sink refused (the server could not listen, or make a channel).
    #[error("{0}")]
    Sink(String),
}

impl Default for FoxgloveConfig {
    fn default() -> Self {
        FoxgloveConfig { host: "127.0.0.1".into(), port: DEFAULT_PORT as i64, topics: String::new(), depth: 100 }
    }
}

/// Check the config: one-line errors naming the parameter. Returns the port.
pub fn check_config(c: &FoxgloveConfig) -> Result<u16, BridgeError> {
    if c.host != "localhost" && c.host.parse::<IpAddr>().is_err() {
        return Err(BridgeError::Host(c.host.clone()));
    }
    let port = u16::try_from(c.port).map_err(|_| BridgeError::Port(c.port))?;
    if !(MIN_DEPTH..=MAX_DEPTH).contains(&c.depth) {
        return Err(BridgeError::Depth(c.depth));
    }
    selected_topics(&c.topics)?;
    Ok(port)
}

/// Whether `host` is a loopback address (only this machine can connect).
pub fn is_loopback(host: &str) -> bool {
    host == "localhost" || host.parse::<IpAddr>().is_ok_and(|ip| ip.is_loopback())
}

/// The table entries `list` names ("" = the node graph's), in table order; an unknown name is a
/// one-line error listing the known ones.
pub fn selected_topics(list: &str) -> Result<Vec<&'static TopicInfo>, BridgeError> {
    let names: Vec<&str> = list.split(',').map(str::trim).filter(|t| !t.is_empty()).collect();
    if names.is_empty() {
        return Ok(topics::NODE_GRAPH.iter().collect());
    }
    let mut selected = Vec::new();
    for name in names {
        let t = topics::find(name).ok_or_else(|| {
            let known: Vec<&str> = topics::ALL.iter().map(|t| t.name).collect();
            BridgeError::UnknownTopic { name: name.to_string(), known: known.join(", ") }
        })?;
        if !selected.contains(&t) {
            selected.push(t);
        }
    }
    selected.sort_by_key(|t| topics::ALL.iter().position(|u| u == *t));
    Ok(selected)
}

/// One served channel.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelSpec {
    /// The resolved topic (`/capsule/odom`, `/robot1/capsule/odom`).
    pub topic: String,
    /// `pkg/msg/Type`: also the schema's name, as rosbag2 names a bag's schemas.
    pub type_name: &'static str,
    /// The `ros2msg` schema text: the type's `.msg` definition and every nested type's, as rosbag2
    /// stores it.
    pub schema: &'static str,
    /// Published transient local ("latched": the mesh, /tf_static, /episode): a viewer that
    /// subscribes late must still get the latest message, as a late DDS subscriber does.
    pub latched: bool,
    /// The table's QoS (what the bridge's subscription asks for).
    pub qos: Qos,
}

/// The channels for `config`'s topics, each resolved by `resolve` (the node's namespace and remaps).
pub fn channels(config: &FoxgloveConfig, resolve: impl Fn(&str) -> String) -> Result<Vec<ChannelSpec>, BridgeError> {
    let mut out: Vec<ChannelSpec> = Vec::new();
    for t in selected_topics(&config.topics)? {
        let topic = resolve(t.name);
        if out.iter().any(|c| c.topic == topic) {
            return Err(BridgeError::SameTopic(topic));
        }
        let schema = magscan_msgs::definition(t.type_name).ok_or_else(|| BridgeError::NoDefinition { topic: topic.clone(), type_name: t.type_name })?;
        out.push(ChannelSpec { topic, type_name: t.type_name, schema, latched: t.qos.durability == Durability::TransientLocal, qos: t.qos });
    }
    Ok(out)
}

/// Where the bridge's channels and messages go.
pub trait Sink {
    /// Make `channel` known to viewers (once per topic, before its first message).
    fn advertise(&mut self, channel: &ChannelSpec) -> Result<(), BridgeError>;
    /// Forward one message of `topic` (CDR with its encapsulation header), logged at `log_time_ns`
    /// (ns since the epoch). On a latched channel the sink keeps the latest message and gives it
    /// to every viewer that subscribes later.
    fn send(&mut self, topic: &str, cdr: &[u8], log_time_ns: u64);
}

/// Counters of a bridge.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct BridgeStats {
    /// Messages forwarded, per topic.
    pub messages: BTreeMap<String, u64>,
    /// Bytes forwarded (CDR, header included).
    pub bytes: u64,
}

impl BridgeStats {
    /// Messages forwarded on every topic.
    pub fn total(&self) -> u64 {
        self.messages.values().sum()
    }
}

/// Forwards samples to a [`Sink`].
pub struct Bridge<S: Sink> {
    sink: S,
    channels: Vec<ChannelSpec>,
    stats: BridgeStats,
}

impl<S: Sink> Bridge<S> {
    /// Advertise every channel on `sink`.
    pub fn new(mut sink: S, channels: Vec<ChannelSpec>) -> Result<Bridge<S>, BridgeError> {
        for c in &channels {
            sink.advertise(c)?;
        }
        Ok(Bridge { sink, channels, stats: BridgeStats::default() })
    }

    /// The channels served.
    pub fn channels(&self) -> &[ChannelSpec] {
        &self.channels
    }

    /// One sample received on `topic` at `received_ns`: forwarded as a bag records it. False (and
    /// nothing sent) for a topic that is not served.
    pub fn on_sample(&mut self, topic: &str, sample: &RawCdr, received_ns: u64) -> bool {
        if !self.channels.iter().any(|c| c.topic == topic) {
            return false;
        }
        let cdr = sample.to_bag_bytes();
        self.sink.send(topic, &cdr, received_ns);
        *self.stats.messages.entry(topic.to_string()).or_default() += 1;
        self.stats.bytes += cdr.len() as u64;
        true
    }

    /// The counters so far.
    pub fn stats(&self) -> &BridgeStats {
        &self.stats
    }

    /// The sink.
    pub fn sink(&self) -> &S {
        &self.sink
    }

    /// The sink and the counters.
    pub fn into_parts(self) -> (S, BridgeStats) {
        (self.sink, self.stats)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Records what a viewer would get.
    #[derive(Default)]
    struct Fake {
        advertised: Vec<ChannelSpec>,
        sent: Vec<(String, Vec<u8>, u64)>,
    }

    impl Sink for Fake {
        fn advertise(&mut self, channel: &ChannelSpec) -> Result<(), BridgeError> {
            self.advertised.push(channel.clone());
            Ok(())
        }
        fn send(&mut self, topic: &str, cdr: &[u8], log_time_ns: u64) {
            self.sent.push((topic.to_string(), cdr.to_vec(), log_time_ns));
        }
    }

    fn root(name: &str) -> String {
        format!("/{name}")
    }

    #[test]
    fn defaults_serve_the_node_graph_on_loopback_port_8765() {
        let c = FoxgloveConfig::default();
        assert_eq!(check_config(&c), Ok(8765));
        assert!(is_loopback(&c.host));
        let specs = channels(&c, root).unwrap();
        let names: Vec<&str> = specs.iter().map(|s| s.topic.as_str()).collect();
        let table: Vec<String> = topics::NODE_GRAPH.iter().map(|t| root(t.name)).collect();
        assert_eq!(names, table);
        for want in ["/capsule/odom", "/coverage", "/coverage/map", "/stomach/mesh", "/tf", "/tf_static"] {
            assert!(names.contains(&want), "{want}");
        }
        assert!(!names.iter().any(|n| n.starts_with("/training/")), "training topics are not the graph's: {names:?}");
    }

    #[test]
    fn schemas_are_the_bags_and_latched_topics_are_the_transient_local_ones() {
        let specs = channels(&FoxgloveConfig::default(), root).unwrap();
        let odom = specs.iter().find(|s| s.topic == "/capsule/odom").unwrap();
        assert_eq!(odom.type_name, "nav_msgs/msg/Odometry");
        assert_eq!(odom.schema, magscan_msgs::definition("nav_msgs/msg/Odometry").unwrap());
        // The concatenated form: nested types follow, each after a separator line.
        assert!(odom.schema.contains("\n================================================================================\nMSG: geometry_msgs/PoseWithCovariance\n"), "{}", odom.schema);
        let latched: Vec<&str> = specs.iter().filter(|s| s.latched).map(|s| s.topic.as_str()).collect();
        assert_eq!(latched, ["/stomach/mesh", "/magnet/initial_pose", "/tf_static", "/episode"]);
    }

    #[test]
    fn topics_are_selected_resolved_in_the_namespace_and_checked() {
        let c = FoxgloveConfig { topics: "/coverage, capsule/odom,coverage".into(), ..Default::default() };
        let specs = channels(&c, |n| format!("/robot1/{n}")).unwrap();
        let names: Vec<&str> = specs.iter().map(|s| s.topic.as_str()).collect();
        assert_eq!(names, ["/robot1/capsule/odom", "/robot1/coverage"], "table order, once each");
        let err = channels(&FoxgloveConfig { topics: "/image".into(), ..Default::default() }, root).unwrap_err().to_string();
        assert!(err.starts_with("topics: \"/image\" is not a topic of the table (known: clock, capsule/odom"), "{err}");
        let err = channels(&FoxgloveConfig { topics: "coverage,episode".into(), ..Default::default() }, |_| "/same".into()).unwrap_err().to_string();
        assert_eq!(err, "two topics of the table are remapped to /same");
    }

    #[test]
    fn bad_parameters_are_one_line_errors() {
        let bad = |c: FoxgloveConfig, word: &str| {
            let e = check_config(&c).unwrap_err().to_string();
            assert!(e.contains(word) && !e.contains('\n'), "{e}");
        };
        bad(FoxgloveConfig { host: "example.com".into(), ..Default::default() }, "host");
        bad(FoxgloveConfig { host: "".into(), ..Default::default() }, "host");
        bad(FoxgloveConfig { port: 65_536, ..Default::default() }, "port");
        bad(FoxgloveConfig { port: -1, ..Default::default() }, "port");
        bad(FoxgloveConfig { depth: 0, ..Default::default() }, "depth");
        bad(FoxgloveConfig { topics: "nope".into(), ..Default::default() }, "topics");
        assert_eq!(check_config(&FoxgloveConfig { port: 0, host: "::1".into(), ..Default::default() }), Ok(0));
        assert!(is_loopback("::1") && is_loopback("localhost") && is_loopback("127.0.0.2"));
        assert!(!is_loopback("0.0.0.0") && !is_loopback("192.0.2.1"));
    }

    #[test]
    fn samples_go_out_as_a_bag_records_them() {
        let specs = channels(&FoxgloveConfig { topics: "coverage,capsule/odom".into(), ..Default::default() }, root).unwrap();
        let mut bridge = Bridge::new(Fake::default(), specs.clone()).unwrap();
        assert_eq!(bridge.sink().advertised, specs);
        let mut expected_bytes = 0;
        for type_name in ["magscan_msgs/msg/Coverage", "nav_msgs/msg/Odometry"] {
            let sample = magscan_msgs::samples::of_type(type_name);
            let raw = RawCdr::from_bag_bytes(&sample.cdr).unwrap();
            let topic = if type_name.contains("Coverage") { "/coverage" } else { "/capsule/odom" };
            assert!(bridge.on_sample(topic, &raw, 42));
            expected_bytes += sample.cdr.len() as u64;
            let (t, bytes, time) = bridge.sink().sent.last().unwrap();
            assert_eq!((t.as_str(), bytes, *time), (topic, &sample.cdr, 42), "{type_name}: the bag's bytes, header included");
        }
        assert!(!bridge.on_sample("/clock", &RawCdr(vec![0; 8]), 43), "not served");
        let (sink, stats) = bridge.into_parts();
        assert_eq!(sink.sent.len(), 2);
        assert_eq!((stats.total(), stats.bytes), (2, expected_bytes));
        assert_eq!(stats.messages["/coverage"], 1);
    }
}

#[cfg(test)]
mod layout_tests {
    use super::*;

    /// The shipped layout (docs/foxglove/magscan_layout.json) shows only topics the bridge serves by
    /// default, each as the panel expects (3D: the mesh marker, the coverage cloud with its rgb
    /// field; Plot: /coverage.ratio), and has a 3D and a Plot panel in its mosaic.
    #[test]
    fn the_shipped_layout_shows_served_topics() {
        let text = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/foxglove/magscan_layout.json"));
        let layout: serde_json::Value = serde_json::from_str(text).unwrap();
        let specs = channels(&FoxgloveConfig::default(), |n| format!("/{n}")).unwrap();
        let type_of = |topic: &str| specs.iter().find(|s| s.topic == topic).map(|s| s.type_name).unwrap_or_else(|| panic!("{topic} is not served"));
        let config = layout["configById"].as_object().unwrap();
        let three_d = &config["3D!magscan"];
        assert_eq!(three_d["followTf"], "world");
        let shown: Vec<&str> = three_d["topics"].as_object().unwrap().iter().filter(|(_, v)| v["visible"] == true).map(|(k, _)| k.as_str()).collect();
        for (topic, ty) in [("/stomach/mesh", "visualization_msgs/msg/Marker"), ("/coverage/map", "sensor_msgs/msg/PointCloud2")] {
            assert!(shown.contains(&topic), "{topic} not shown");
            assert_eq!(type_of(topic), ty);
        }
        for topic in shown {
            type_of(topic);
        }
        assert_eq!(three_d["topics"]["/coverage/map"]["colorField"], "rgb");
        let paths: Vec<&str> = config["Plot!coverage"]["paths"].as_array().unwrap().iter().map(|p| p["value"].as_str().unwrap()).collect();
        assert_eq!(paths, ["/coverage.ratio"]);
        assert_eq!(type_of("/coverage"), "magscan_msgs/msg/Coverage");
        assert!(magscan_msgs::definition("magscan_msgs/msg/Coverage").unwrap().contains("float64 ratio"));
        assert_eq!(type_of(config["RawMessages!episode"]["topicPath"].as_str().unwrap()), "magscan_msgs/msg/Episode");
        let mosaic = layout["layout"].to_string();
        for id in config.keys() {
            assert!(mosaic.contains(&format!("\"{id}\"")), "{id} is configured but not in the layout");
        }
    }
}
