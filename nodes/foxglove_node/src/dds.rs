//! The node: parameters, one raw-CDR subscription per served topic (as the recorder subscribes:
//! the publisher's bytes, never decoded), and the loop that hands each sample to the [`Bridge`].

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::anyhow;

use magscan_bag::raw::RawCdr;
use magscan_bag::record::wall_ns;
use magscan_msgs::topics::History;
use magscan_ros::{live_params::NodeParameters, RosNode, Waiter};
use ros2_client::log::LogLevel;
use ros2_client::Subscription;

use crate::bridge::{channels, check_config, is_loopback, Bridge, BridgeStats, ChannelSpec, FoxgloveConfig};
use crate::server::FoxgloveServer;

/// The node's name.
pub const NODE_NAME: &str = "foxglove_node";

/// The subscription profile of a channel: the table's reliability and durability (a latched
/// topic's last message reaches a bridge started late), keep last `depth`.
pub fn subscription_qos(spec: &ChannelSpec, depth: usize) -> ros2_client::QosProfile {
    let qos = match spec.qos.history {
        History::KeepLast(_) => magscan_msgs::topics::Qos { history: History::KeepLast(depth as u32), ..spec.qos },
        History::KeepAll => spec.qos,
    };
    magscan_ros::qos::profile(qos)
}

/// The node's `main`: parse `--ros-args`, serve until Ctrl-C / SIGTERM.
pub fn main(argv: Vec<String>) -> anyhow::Result<()> {
    let stats = run_node(argv, magscan_ros::NetworkConfig::from_env()?, magscan_ros::stop_on_signal())?;
    eprintln!("[INFO] [{NODE_NAME}]: stopped after forwarding {} messages ({} bytes)", stats.total(), stats.bytes);
    Ok(())
}

/// Serve on network `net` until `stop` is set; returns the counters.
pub fn run_node(argv: Vec<String>, net: magscan_ros::NetworkConfig, stop: Arc<AtomicBool>) -> anyhow::Result<BridgeStats> {
    let s = magscan_ros::startup_with(NODE_NAME, argv, FoxgloveConfig::default(), net)?;
    let port = check_config(&s.config)?;
    let config = s.config.clone();
    let mut node = RosNode::new(NODE_NAME, &s.args, &s.net, NodeParameters::of(&config))?;
    let specs = channels(&config, |name| node.resolve(name))?;
    let server = FoxgloveServer::start(&config.host, port)?;
    let url = server.url();
    let mut waiter = Waiter::new()?;
    let mut subs: Vec<(String, Subscription<RawCdr>)> = Vec::new();
    for spec in &specs {
        // Table type names are `pkg/msg/Type` (checked by magscan_msgs' tests).
        let ty = spec.type_name.split_once("/msg/").ok_or_else(|| anyhow!("{}: bad type name {}", spec.topic, spec.type_name))?;
        let mut sub = node.subscription_as::<RawCdr>(&spec.topic, ty, subscription_qos(spec, config.depth as usize))?;
        waiter.register(&mut sub)?;
        subs.push((spec.topic.clone(), sub));
    }
    let mut bridge = Bridge::new(server, specs)?;
    if !is_loopback(&config.host) {
        node.log(LogLevel::Warn, &format!("listening on {}: anyone who can reach this address can watch (the server has no authentication)", config.host));
    }
    // The launch scripts and the tests read the URL from this line.
    node.log(LogLevel::Info, &format!("Foxglove WebSocket server on {url} ({} topics): open it in Foxglove (Open connection → Foxglove WebSocket)", subs.len()));
    while !stop.load(Ordering::SeqCst) {
        waiter.wait(Duration::from_millis(50));
        take_all(&subs, &mut bridge);
    }
    let (server, stats) = bridge.into_parts();
    server.stop();
    Ok(stats)
}

fn take_all(subs: &[(String, Subscription<RawCdr>)], bridge: &mut Bridge<FoxgloveServer>) {
    for (topic, sub) in subs {
        loop {
            match sub.take() {
                Ok(Some((sample, info))) => {
                    let received = info.received_timestamp().map_or_else(wall_ns, |t| t.to_nanos().max(0) as u64);
                    bridge.on_sample(topic, &sample, received);
                }
                Ok(None) => break,
                Err(e) => log::warn!("{topic}: dropping an unreadable sample: {e:?}"),
            }
        }
    }
}
