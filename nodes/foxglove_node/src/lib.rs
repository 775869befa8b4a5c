//! `foxglove_node`: the node graph live in the Foxglove app, without ROS. It subscribes to the topic
//! table's topics (raw CDR, as the recorder does) and serves them on a Foxglove WebSocket server
//! (`foxglove.sdk.v1`, the Foxglove WebSocket protocol), each channel with its `ros2msg` schema (the full concatenated `.msg`
//! definition rosbag2 stores in a bag) and `cdr` messages: the very bytes a bag records.
//!
//! - [`bridge`]: what is served (the channels, their schemas, latched topics) and the forwarding,
//!   behind the [`bridge::Sink`] trait; no DDS, no sockets.
//! - [`server`]: the [`bridge::Sink`] over the `foxglove` crate's WebSocket server.
//! - [`dds`]: the node: parameters, DDS subscriptions, the loop.
#![warn(missing_docs)]

pub mod bridge;
pub mod dds;
pub mod server;
