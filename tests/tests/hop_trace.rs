//! The lock-step loop's marks (`magscan_ros::hop_trace`), which `magscan_dds_bench` splits a step's
//! wait by: each node marks its part of every step. Its own test binary, so no other graph's nodes
//! mark the process-wide timeline while it records.

use std::time::Duration;

use magscan_e2e::{sim_summaries, Graph, NodeKind};
use magscan_ros::hop_trace;

#[test]
fn every_step_of_a_lockstep_loop_has_its_five_legs() {
    let steps = 200;
    hop_trace::start();
    let mut g = Graph::new(magscan_ros::test_domains::E2E_HOP_TRACE);
    g.start(NodeKind::Actuator, &["mode:=lockstep".into()]);
    g.start(NodeKind::Policy, &["mode:=lockstep".into(), "policy:=lawnmower".into()]);
    g.start(NodeKind::Sim, &["mode:=lockstep".into(), format!("steps:={steps}"), "publish_mesh:=false".into()]);
    let results = g.finish(Duration::from_secs(120));
    let legs = hop_trace::leg_durations(&hop_trace::stop());
    assert_eq!(sim_summaries(&results)[0].coverage_trace.len(), steps + 1, "the loop should run every step");
    for ((name, _, _), durations) in hop_trace::LEGS.iter().zip(&legs) {
        // Steps 0..steps each have the leg; the final state's may too (the policy answers it).
        assert!((steps..=steps + 1).contains(&durations.len()), "{name}: {} of {steps} steps", durations.len());
        assert!(durations.iter().all(|d| (0.0..10.0).contains(d)), "{name}: a leg outside 0..10 s");
    }
    assert!(!hop_trace::recording(), "stop() ends the recording");
}
