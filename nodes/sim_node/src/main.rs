//! `sim_node [--ros-args -p mode:=lockstep -p seed:=3 -p world.stomach:=builtin ...]`

fn main() {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    magscan_ros::exit_on_error(sim_node::NODE_NAME, sim_node::dds::main(argv));
}
