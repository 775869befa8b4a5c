//! `policy_node [--ros-args -p policy:=CKPT|random|lawnmower -p mode:=lockstep ...]`

fn main() {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    magscan_ros::exit_on_error(policy_node::NODE_NAME, policy_node::dds::main(argv));
}
