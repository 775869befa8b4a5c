//! The closed loop over DDS (loopback, one domain per test): lock-step reproduces the in-process
//! rollout bit for bit, and every start order of sim, actuator and policy reaches a running loop.

use std::time::Duration;

use magscan_e2e::{in_process_rollout, sim_summaries, Graph, NodeKind};
use sim_core::world::WorldConfig;

const POLICY: &str = "lawnmower";

fn lockstep_params(steps: u64) -> (Vec<String>, Vec<String>, Vec<String>) {
    (
        vec!["mode:=lockstep".into(), format!("steps:={steps}"), "seed:=7".into(), "coverage_map_period_s:=0.0".into(), "publish_mesh:=false".into()],
        vec!["mode:=lockstep".into()],
        vec!["mode:=lockstep".into(), format!("policy:={POLICY}")],
    )
}

#[test]
fn lockstep_over_dds_reproduces_the_in_process_rollout_bit_for_bit() {
    let steps = 1500;
    let (sim, act, pol) = lockstep_params(steps);
    let mut g = Graph::new(61);
    g.start(NodeKind::Sim, &sim);
    g.start(NodeKind::Actuator, &act);
    g.start(NodeKind::Policy, &pol);
    let results = g.finish(Duration::from_secs(120));
    let dds = sim_summaries(&results);
    assert_eq!(dds.len(), 1);
    let reference = in_process_rollout(&WorldConfig::default(), 7, steps, POLICY);
    // The sim runs the full step count; the environment may end the episode earlier (bounds).
    assert!(reference.len() > 100, "the reference episode ended after {} steps", reference.len());
    for (k, (a, b)) in dds[0].coverage_trace.iter().zip(&reference).enumerate() {
        assert_eq!(a.to_bits(), b.to_bits(), "coverage differs at step {k}: DDS {a} vs in-process {b}");
    }
    assert!(reference.last().unwrap() > &reference[0], "the capsule should have seen more of the wall");
}

#[test]
fn every_start_order_reaches_a_running_loop() {
    use NodeKind::*;
    let orders = [[Sim, Actuator, Policy], [Sim, Policy, Actuator], [Actuator, Sim, Policy], [Actuator, Policy, Sim], [Policy, Sim, Actuator], [Policy, Actuator, Sim]];
    let (sim, act, pol) = lockstep_params(20);
    for (i, order) in orders.iter().enumerate() {
        let mut g = Graph::new(70 + i as u16);
        for kind in order {
            let p = match kind {
                Sim => &sim,
                Actuator => &act,
                Policy => &pol,
            };
            g.start(*kind, p);
            std::thread::sleep(Duration::from_millis(300));
        }
        let results = g.finish(Duration::from_secs(60));
        let s = sim_summaries(&results);
        assert_eq!(s[0].coverage_trace.len(), 21, "order {order:?} did not complete 20 steps");
    }
}
