//! What a ROS 2 graph tool sees of our nodes (loopback, one domain per test).

use std::collections::BTreeSet;
use std::time::{Duration, Instant};

use magscan_e2e::{Graph, NodeKind};

/// `ros2 topic echo /clock` refuses a topic with more than one type. ros2-client's spinner subscribed
/// to /clock as builtin_interfaces/Time while sim_node publishes rosgraph_msgs/Clock (patches/README.md).
#[test]
fn clock_has_one_type_on_the_graph() {
    let mut g = Graph::new(magscan_ros::test_domains::E2E_GRAPH_CLOCK_TYPE);
    g.start(NodeKind::Actuator, &["mode:=lockstep".into()]);
    g.start(NodeKind::Policy, &["mode:=lockstep".into(), "policy:=lawnmower".into()]);
    g.start(NodeKind::Sim, &["mode:=lockstep".into(), "steps:=300".into(), "publish_mesh:=false".into()]);
    let discovery = g.net.context().unwrap();
    let participant = discovery.domain_participant();
    // Every node's spinner reads /clock and the sim writes it: wait for all four endpoints.
    let deadline = Instant::now() + Duration::from_secs(20);
    let (mut readers, mut writers) = (Vec::new(), Vec::new());
    while Instant::now() < deadline {
        readers = participant
            .discovered_readers()
            .into_iter()
            .filter(|r| r.subscription_topic_data.topic_name() == "rt/clock")
            .map(|r| r.subscription_topic_data.type_name().clone())
            .collect::<Vec<_>>();
        writers = participant
            .discovered_writers()
            .into_iter()
            .filter(|w| w.publication_topic_data.topic_name == "rt/clock")
            .map(|w| w.publication_topic_data.type_name.clone())
            .collect::<Vec<_>>();
        if readers.len() >= 3 && !writers.is_empty() {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let _ = g.stop();
    assert!(readers.len() >= 3 && !writers.is_empty(), "discovered {} /clock readers and {} writers", readers.len(), writers.len());
    let types: BTreeSet<&String> = readers.iter().chain(&writers).collect();
    assert_eq!(types.into_iter().collect::<Vec<_>>(), vec!["rosgraph_msgs::msg::dds_::Clock_"], "types on /clock");
}
