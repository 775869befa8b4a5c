//! Every node's parameters are described: `ros2 param describe` shows each declared parameter's doc comment
//! (read through the config struct's schema), and the live ones exist and are settable.

use magscan_ros::live_params::{docs, NodeParameters};
use magscan_ros::params::to_ros_parameters;

fn every_parameter_is_described<C: serde::Serialize + schemars::JsonSchema>(node: &str, config: &C) {
    let declared: Vec<String> = to_ros_parameters(config).into_iter().map(|(n, _)| n).collect();
    let d = docs::<C>();
    assert_eq!(declared, d.keys().cloned().collect::<Vec<_>>(), "{node}: declared parameters and described ones differ");
    let undocumented: Vec<&String> = d.iter().filter(|(_, doc)| doc.description.trim().is_empty()).map(|(n, _)| n).collect();
    assert!(undocumented.is_empty(), "{node}: parameters without a doc comment: {undocumented:?}");
}

#[test]
fn every_nodes_every_parameter_has_a_description() {
    every_parameter_is_described("sim_node", &sim_node::SimNodeConfig::default());
    every_parameter_is_described("policy_node", &policy_node::PolicyNodeConfig::default());
    every_parameter_is_described("magnet_actuator_node", &magnet_actuator_node::ActuatorNodeConfig::with_actuator(sim_core::world::default_actuator()));
    every_parameter_is_described("teleop_node", &teleop_node::TeleopConfig::default());
    every_parameter_is_described("recorder_node", &magscan_bag::record::RecorderConfig::default());
    every_parameter_is_described("foxglove_node", &foxglove_node::bridge::FoxgloveConfig::default());
    every_parameter_is_described("rollout_node", &train_nodes::RolloutNodeConfig::default());
    every_parameter_is_described("learner_node", &train_nodes::LearnerNodeConfig::default());
}

#[test]
fn the_live_parameters_are_parameters_of_their_node() {
    fn check<C: serde::Serialize + schemars::JsonSchema>(node: &str, config: &C, live: &[&str]) {
        let p = NodeParameters::of(config);
        for name in live {
            assert!(p.docs.contains_key(*name), "{node}: live parameter `{name}` is not one of its parameters");
        }
    }
    check("sim_node", &sim_node::SimNodeConfig::default(), sim_node::dds::LIVE_PARAMETERS);
    check("policy_node", &policy_node::PolicyNodeConfig::default(), policy_node::dds::LIVE_PARAMETERS);
    check("teleop_node", &teleop_node::TeleopConfig::default(), teleop_node::LIVE_PARAMETERS);
    check("recorder_node", &magscan_bag::record::RecorderConfig::default(), recorder_node::dds::LIVE_PARAMETERS);
}
