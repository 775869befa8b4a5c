//! `recorder_node`: records ROS 2 topics into a rosbag2 MCAP bag until Ctrl-C / SIGTERM.
//! Parameters (`--ros-args -p name:=value`): bag, topics, regex, depth, flush_interval_s,
//! discovery_interval_s (see `recorder_node::record::RecorderConfig`).

fn main() {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    magscan_ros::exit_on_error(recorder_node::dds::NODE_NAME, recorder_node::dds::main(argv));
}
