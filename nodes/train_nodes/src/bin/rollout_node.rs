//! `rollout_node --ros-args -p config:=C -p worker_index:=K -p workers:=N [-p env:=capsule|pendulum ...]`

fn main() {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    magscan_ros::exit_on_error(train_nodes::ROLLOUT_NODE, train_nodes::dds::rollout_main(argv));
}
