//! `foxglove_node`: serves the node graph's topics to the Foxglove app over a WebSocket
//! (ws://127.0.0.1:8765 by default) until Ctrl-C / SIGTERM. Parameters (`--ros-args -p name:=value`):
//! host, port, topics, depth (see `foxglove_node::bridge::FoxgloveConfig`).

fn main() {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    magscan_ros::exit_on_error(foxglove_node::dds::NODE_NAME, foxglove_node::dds::main(argv));
}
