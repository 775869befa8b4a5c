//! `learner_node --ros-args -p config:=C -p out:=DIR -p workers:=N [-p resume:=CKPT ...]`

fn main() {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    magscan_ros::exit_on_error(train_nodes::LEARNER_NODE, train_nodes::dds::learner_main(argv));
}
