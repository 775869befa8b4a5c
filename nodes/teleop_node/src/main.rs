//! `teleop_node [--keys FILE] [--ros-args -p speed:=0.05 -p repeat_rate_hz:=10.0 ...]`

fn main() {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let result = teleop_node::dds::main(argv);
    let _ = crossterm::terminal::disable_raw_mode();
    magscan_ros::exit_on_error(teleop_node::NODE_NAME, result);
}
