//! The bridge's [`Sink`] over the Foxglove SDK's WebSocket server (`foxglove` crate, protocol
//! `foxglove.sdk.v1`, the Foxglove WebSocket protocol): one raw channel per topic with a `ros2msg` schema and `cdr` message
//! encoding, as the Foxglove app expects of a ROS 2 source (and as `foxglove_bridge` serves).
//!
//! The server advertises no capability: viewers can only watch (no client publishing into the
//! graph, no parameters, no services). Its own context (not the SDK's global one), so two bridges
//! in one process (the tests) stay apart.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use foxglove::websocket::{ChannelView, Client, ServerListener};
use foxglove::{ChannelId, Context, PartialMetadata, RawChannel, Schema, WebSocketServer, WebSocketServerHandle};

use crate::bridge::{BridgeError, ChannelSpec, Sink};

/// The latest message of each latched channel, replayed to each viewer that subscribes to it.
#[derive(Default)]
struct Latched(Mutex<HashMap<ChannelId, (Arc<RawChannel>, Option<(Vec<u8>, u64)>)>>);

impl Latched {
    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<ChannelId, (Arc<RawChannel>, Option<(Vec<u8>, u64)>)>> {
        // A panic elsewhere while holding the lock leaves a map that is still consistent.
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// Replays a latched channel's latest message to a new subscriber: the mesh is published once,
/// at the start, and a viewer connects whenever it likes. (The SDK registers the subscription
/// before it calls `on_subscribe`, so the message reaches this client; one also logged meanwhile
/// just arrives twice.)
struct Replay(Arc<Latched>);

impl ServerListener for Replay {
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        let latest = self.0.lock().get(&channel.id()).and_then(|(ch, m)| m.clone().map(|m| (ch.clone(), m)));
        if let Some((ch, (bytes, log_time))) = latest {
            ch.log_with_meta_to_sink(&bytes, PartialMetadata { log_time: Some(log_time) }, client.sink_id());
        }
    }
}

/// A running Foxglove WebSocket server with the bridge's channels.
pub struct FoxgloveServer {
    context: Arc<Context>,
    handle: Option<WebSocketServerHandle>,
    channels: HashMap<String, (Arc<RawChannel>, bool)>,
    latched: Arc<Latched>,
    host: String,
    port: u16,
}

impl FoxgloveServer {
    /// Listen on `host`:`port` (0 = a free port). A port in use or an address not on this machine
    /// is a one-line error.
    pub fn start(host: &str, port: u16) -> Result<FoxgloveServer, BridgeError> {
        let context = Context::new();
        let latched = Arc::new(Latched::default());
        let handle = WebSocketServer::new()
            .name("magscan")
            .bind(host, port)
            .context(&context)
            .listener(Arc::new(Replay(latched.clone())))
            .start_blocking()
            .map_err(|e| BridgeError::Sink(format!("cannot serve Foxglove on {host}:{port}: {e}")))?;
        let port = handle.port();
        Ok(FoxgloveServer { context, handle: Some(handle), channels: HashMap::new(), latched, host: host.to_string(), port })
    }

    /// The port it listens on.
    pub fn port(&self) -> u16 {
        self.port
    }

    /// The URL a viewer connects to (`ws://127.0.0.1:8765`).
    pub fn url(&self) -> String {
        match self.host.parse::<std::net::IpAddr>() {
            Ok(std::net::IpAddr::V6(ip)) => format!("ws://[{ip}]:{}", self.port),
            _ => format!("ws://{}:{}", self.host, self.port),
        }
    }

    /// Viewers connected now.
    pub fn client_count(&self) -> usize {
        self.handle.as_ref().map_or(0, |h| h.client_count())
    }

    /// Close every connection and stop listening.
    pub fn stop(mut self) {
        if let Some(h) = self.handle.take() {
            h.stop().wait_blocking();
        }
    }
}

impl Drop for FoxgloveServer {
    fn drop(&mut self) {
        if let Some(h) = self.handle.take() {
            h.stop().wait_blocking();
        }
    }
}

impl Sink for FoxgloveServer {
    fn advertise(&mut self, spec: &ChannelSpec) -> Result<(), BridgeError> {
        let channel = self
            .context
            .channel_builder(spec.topic.clone())
            .message_encoding("cdr")
            .schema(Schema::new(spec.type_name, "ros2msg", spec.schema.as_bytes()))
            .build_raw()
            .map_err(|e| BridgeError::Sink(format!("{}: cannot make its Foxglove channel: {e}", spec.topic)))?;
        if spec.latched {
            self.latched.lock().insert(channel.id(), (channel.clone(), None));
        }
        self.channels.insert(spec.topic.clone(), (channel, spec.latched));
        Ok(())
    }

    fn send(&mut self, topic: &str, cdr: &[u8], log_time_ns: u64) {
        let Some((channel, latched)) = self.channels.get(topic) else { return };
        if *latched {
            if let Some(entry) = self.latched.lock().get_mut(&channel.id()) {
                entry.1 = Some((cdr.to_vec(), log_time_ns));
            }
        }
        channel.log_with_meta(cdr, PartialMetadata { log_time: Some(log_time_ns) });
    }
}
