//! DDS wiring (ros2-client via magscan_ros): the recorder node and the bag player.
//!
//! Recording subscribes with raw CDR passthrough ([`RawCdr`]): reliable (best effort for the
//! best-effort topics of the design table, whose publishers offer nothing more), volatile or
//! transient local as the topic's publishers offer, keep last `depth` (default 1000) so that a
//! burst waits in the reader's cache until it is taken. Topics are `magscan_bag::record::design_topics`
//! (the topic table's, subscribed at once) plus any discovered later whose type magscan_msgs knows.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::anyhow;
use magscan_ros::{live_params::NodeParameters, RosNode, TypeName, Waiter};
use ros2_client::log::LogLevel;
use ros2_client::{Publisher, QosProfile, Subscription};

use magscan_bag::play::{PlayError, PlayStats, Publish, Replay};
use magscan_bag::qos::{design_qos_in, Durability, Reliability};
use magscan_bag::raw::{ros_topic_from_dds, ros_type_from_dds, split_type_name, RawCdr};
use magscan_bag::record::{check_config, design_topics, default_bag_name, wall_ns, RecordStats, Recorder, RecorderConfig, TopicFilter};
use magscan_bag::{BagError, BagSummary};

/// The node's name.
pub const NODE_NAME: &str = "recorder_node";

/// ros2-client QoS for a topic of a recorder in `namespace`: the design table's reliability and
/// durability, keep last `depth`.
pub fn subscription_qos(namespace: &str, topic: &str, depth: usize) -> QosProfile {
    let design = design_qos_in(namespace, topic);
    let base = match design.reliability {
        Reliability::BestEffort => magscan_ros::qos::best_effort(depth),
        _ => magscan_ros::qos::reliable(depth),
    };
    match design.durability {
        Durability::TransientLocal => base.durability(ros2_client::qos::Durability::TransientLocal),
        _ => base,
    }
}

/// A type name with 'static parts, as ros2-client wants (a few per process: leaked once).
fn static_type_name(type_name: &str) -> Option<TypeName> {
    let (pkg, ty) = split_type_name(type_name)?;
    Some((Box::leak(pkg.into_boxed_str()), Box::leak(ty.into_boxed_str())))
}

/// A bag error as a one-line message: `BagError::Io`/`Mcap` print their cause and also keep it as
/// `source`, so `?` would show it twice under `{:#}`.
fn bag_error(e: BagError) -> anyhow::Error {
    anyhow!("{e}")
}

/// The node's `main`: parse `--ros-args`, record until Ctrl-C / SIGTERM, close the bag.
pub fn main(argv: Vec<String>) -> anyhow::Result<()> {
    let (summary, stats, close_time) = run_node(argv, magscan_ros::NetworkConfig::from_env()?, magscan_ros::stop_on_signal())?;
    eprintln!(
        "[INFO] [{NODE_NAME}]: closed {} in {:.3} s: {} messages on {} topics, {} bytes{}",
        summary.dir.display(),
        close_time.as_secs_f64(),
        summary.message_count,
        stats.topics,
        summary.file_bytes,
        if stats.skipped_topics.is_empty() { String::new() } else { format!(" (skipped, no definition: {})", stats.skipped_topics.join(", ")) }
    );
    Ok(())
}

/// The parameters `ros2 param set` changes while the node records: the topic selection.
pub const LIVE_PARAMETERS: &[&str] = &["topics", "regex"];

/// Record on network `net` until `stop` is set; returns the bag summary, the counters and the
/// time it took to close the bag.
pub fn run_node(argv: Vec<String>, net: magscan_ros::NetworkConfig, stop: Arc<AtomicBool>) -> anyhow::Result<(BagSummary, RecordStats, Duration)> {
    let s = magscan_ros::startup_with(NODE_NAME, argv, RecorderConfig::default(), net)?;
    check_config(&s.config)?;
    let config = s.config.clone();
    let dir = PathBuf::from(if config.bag.is_empty() { default_bag_name(wall_ns() / 1_000_000_000) } else { config.bag.clone() });
    // The topic selection (`topics`, `regex`) may change while recording; everything else is read once.
    let (parameters, mut live) = NodeParameters::live(&config, LIVE_PARAMETERS, |c| check_config(c).and_then(|_| TopicFilter::new(c).map(|_| ())));
    let mut node = RosNode::new(NODE_NAME, &s.args, &s.net, parameters)?;
    let namespace = node.namespace();
    let mut filter = TopicFilter::new(&config)?.in_namespace(&namespace);
    let mut recorder = Recorder::create(&dir, &config).map_err(bag_error)?.in_namespace(&namespace);
    // A second participant only to read DDS discovery (RosNode does not expose its context).
    let discovery = s.net.context()?;
    let mut waiter = Waiter::new()?;
    let mut subs: BTreeMap<String, Subscription<RawCdr>> = BTreeMap::new();
    // Topics the bag has a channel for (a topic deselected and selected again keeps its channel).
    let mut in_bag: BTreeSet<String> = BTreeSet::new();
    let depth = config.depth as usize;

    let subscribe = |topic: &str, type_name: &str, filter: &TopicFilter, node: &mut RosNode, recorder: &mut Recorder,
                     subs: &mut BTreeMap<String, Subscription<RawCdr>>, in_bag: &mut BTreeSet<String>, waiter: &mut Waiter|
     -> anyhow::Result<()> {
        if subs.contains_key(topic) || !filter.matches(topic) {
            return Ok(());
        }
        if !in_bag.contains(topic) {
            if !recorder.add_topic(topic, type_name).map_err(bag_error)? {
                return Ok(());
            }
            in_bag.insert(topic.to_string());
        }
        let ty = static_type_name(type_name).ok_or_else(|| anyhow!("bad type name {type_name}"))?;
        let mut sub = node.subscription_as::<RawCdr>(topic, ty, subscription_qos(&namespace, topic, depth))?;
        waiter.register(&mut sub)?;
        subs.insert(topic.to_string(), sub);
        Ok(())
    };
    for t in design_topics() {
        let topic = node.resolve(t.name);
        subscribe(&topic, t.type_name, &filter, &mut node, &mut recorder, &mut subs, &mut in_bag, &mut waiter)?;
    }
    node.log(LogLevel::Info, &format!("recording into {} ({} topics so far)", dir.display(), subs.len()));

    let discovery_every = Duration::from_secs_f64(config.discovery_interval_s);
    let mut last_discovery = Instant::now();
    while !stop.load(Ordering::SeqCst) {
        waiter.wait(Duration::from_millis(50));
        take_all(&subs, &mut recorder).map_err(bag_error)?;
        recorder.tick().map_err(bag_error)?;
        let mut look_now = false;
        if let Some(c) = live.poll() {
            // Checked before it was accepted; from now on only the new selection is recorded.
            filter = TopicFilter::new(&c)?.in_namespace(&namespace);
            subs.retain(|topic, _| filter.matches(topic));
            for t in design_topics() {
                let topic = node.resolve(t.name);
                subscribe(&topic, t.type_name, &filter, &mut node, &mut recorder, &mut subs, &mut in_bag, &mut waiter)?;
            }
            node.log(LogLevel::Info, &format!("topic selection changed (topics `{}`, regex `{}`): recording {} topics", c.topics, c.regex, subs.len()));
            look_now = true;
        }
        if look_now || last_discovery.elapsed() >= discovery_every {
            last_discovery = Instant::now();
            for t in discovery.discovered_topics() {
                if let (Some(topic), Some(type_name)) = (ros_topic_from_dds(&t.name), ros_type_from_dds(&t.type_name)) {
                    subscribe(&topic, &type_name, &filter, &mut node, &mut recorder, &mut subs, &mut in_bag, &mut waiter)?;
                }
            }
        }
    }
    take_all(&subs, &mut recorder).map_err(bag_error)?;
    let closing = Instant::now();
    let (summary, stats) = recorder.close().map_err(bag_error)?;
    Ok((summary, stats, closing.elapsed()))
}

fn take_all(subs: &BTreeMap<String, Subscription<RawCdr>>, recorder: &mut Recorder) -> Result<(), BagError> {
    for (topic, sub) in subs {
        loop {
            match sub.take() {
                Ok(Some((sample, info))) => {
                    let received = info.received_timestamp().map_or_else(wall_ns, |t| t.to_nanos().max(0) as u64);
                    let source = info.source_timestamp().map(|t| t.to_nanos().max(0) as u64);
                    recorder.on_sample(topic, &sample, received, source)?;
                }
                Ok(None) => break,
                Err(e) => log::warn!("{topic}: dropping an unreadable sample: {e:?}"),
            }
        }
    }
    Ok(())
}

/// `magscan play`: republish every message of the bag on its topic with its recorded type and
/// QoS profile class, at the recorded timing × 1/`rate`, until done or `stop` is set. The first
/// message goes out `delay` after the publishers exist (time for subscribers to match, as
/// `ros2 bag play --delay`). What goes out when is [`Replay`]'s; this makes the publishers.
pub fn play_bag(
    path: &std::path::Path,
    rate: f64,
    delay: Duration,
    net: magscan_ros::NetworkConfig,
    stop: Arc<AtomicBool>,
) -> anyhow::Result<PlayStats> {
    let replay = Replay::open(path, rate)?;
    let args = magscan_ros::RosArgs::parse(Vec::<String>::new())?;
    let mut node = RosNode::new("magscan_player", &args, &net, Vec::new())?;
    let mut publishers = Publishers(BTreeMap::new());
    for (topic, type_name) in replay.topics() {
        let ty = static_type_name(type_name).ok_or_else(|| anyhow!("{}: topic {topic} has no usable type name {type_name:?}", replay.name()))?;
        let publisher = node.publisher_as::<RawCdr>(topic, ty, subscription_qos("/", topic, 10))?;
        publishers.0.insert(topic.to_string(), publisher);
    }
    Ok(replay.run(&mut publishers, delay, &stop)?)
}

/// The player's publishers, by topic.
struct Publishers(BTreeMap<String, Publisher<RawCdr>>);

impl Publish for Publishers {
    fn publish(&mut self, topic: &str, payload: RawCdr) -> Result<(), PlayError> {
        self.0[topic].publish(payload).map_err(|e| PlayError::Publish { topic: topic.to_string(), message: format!("{e:?}") })
    }
}
