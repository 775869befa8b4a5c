//! `magnet_actuator_node [--ros-args -p mode:=lockstep -p cmd_timeout_s:=0.2 ...]`

fn main() {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    magscan_ros::exit_on_error(magnet_actuator_node::NODE_NAME, magnet_actuator_node::dds::main(argv));
}
