//! The closed loop over DDS (loopback, one domain per test): lock-step reproduces the in-process
//! rollout bit for bit, and every start order of sim, actuator and policy reaches a running loop.

use std::time::Duration;

use magscan_e2e::{episode_probe, in_process_rollout, in_process_rollout_with, policy_with_mode, shipped_policy, sim_summaries, Graph, NodeKind};
use sim_core::env::{EndReason, EnvConfig, ObsSet};
use sim_core::world::WorldConfig;

const POLICY: &str = "lawnmower";
/// The shipped generalist (relative observation, trained on family:* stomachs in the tall-stomach world).
const GENERALIST: &str = "ppo_relative_family";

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
    let mut g = Graph::new(magscan_ros::test_domains::E2E_LOCKSTEP_BIT_FOR_BIT);
    g.start(NodeKind::Sim, &sim);
    g.start(NodeKind::Actuator, &act);
    g.start(NodeKind::Policy, &pol);
    let results = g.finish(Duration::from_secs(120));
    let dds = sim_summaries(&results);
    assert_eq!(dds.len(), 1);
    let reference = in_process_rollout(&WorldConfig::default(), 7, steps, POLICY);
    assert!(reference.coverage_trace.len() > 100, "the reference episode ended after {} steps", reference.coverage_trace.len());
    assert_same_trace(&dds[0].coverage_trace, &reference.coverage_trace);
    assert_eq!(Some(dds[0].reason), reference.reason);
    let trace = &reference.coverage_trace;
    assert!(trace.last().unwrap() > &trace[0], "the capsule should have seen more of the wall");
}

#[test]
fn two_closed_loops_in_two_namespaces_on_one_domain_each_equal_their_in_process_rollout() {
    // Topics are relative, so `-r __ns:=/a` moves every topic of a loop (its /clock, /tf and
    // /episode too) under /a; two loops with different seeds share one domain without cross-talk.
    let steps = 600;
    let (_, act, pol) = lockstep_params(steps);
    let graphs: Vec<(u64, Graph)> = [("/a", 7u64), ("/b", 8u64)]
        .into_iter()
        .map(|(ns, seed)| {
            let mut g = Graph::new(magscan_ros::test_domains::E2E_TWO_NAMESPACES).in_namespace(ns);
            let sim: Vec<String> = vec!["mode:=lockstep".into(), format!("steps:={steps}"), format!("seed:={seed}"), "coverage_map_period_s:=0.0".into(), "publish_mesh:=false".into()];
            g.start(NodeKind::Sim, &sim);
            g.start(NodeKind::Actuator, &act);
            g.start(NodeKind::Policy, &pol);
            (seed, g)
        })
        .collect();
    for (seed, g) in graphs {
        let results = g.finish(Duration::from_secs(120));
        let dds = sim_summaries(&results);
        assert_eq!(dds.len(), 1, "namespace of seed {seed}");
        let reference = in_process_rollout(&WorldConfig::default(), seed, steps, POLICY);
        assert_same_trace(&dds[0].coverage_trace, &reference.coverage_trace);
    }
}

fn assert_same_trace(dds: &[f64], reference: &[f64]) {
    for (k, (a, b)) in dds.iter().zip(reference).enumerate() {
        assert_eq!(a.to_bits(), b.to_bits(), "coverage differs at step {k}: DDS {a} vs in-process {b}");
    }
    assert_eq!(dds.len(), reference.len(), "the DDS episode and the in-process one end at different steps");
}

#[test]
fn lockstep_with_a_sampling_checkpoint_equals_the_in_process_sampled_rollout() {
    // `magscan eval --action-mode sample:5 --seed 7`: the policy is reseeded from (5, episode seed 7).
    let (ckpt, mode, steps) = (shipped_policy("ppo"), "sample:5", 300);
    let (sim, act, _) = lockstep_params(steps);
    let mut g = Graph::new(magscan_ros::test_domains::E2E_SAMPLING_CHECKPOINT);
    g.start(NodeKind::Policy, &["mode:=lockstep".into(), format!("policy:={ckpt}"), format!("action_mode:={mode}")]);
    g.start(NodeKind::Actuator, &act);
    g.start(NodeKind::Sim, &sim);
    let results = g.finish(Duration::from_secs(120));
    let dds = &sim_summaries(&results)[0];
    let reference = in_process_rollout_with(EnvConfig::default(), 7, steps, policy_with_mode(&ckpt, mode));
    assert_same_trace(&dds.coverage_trace, &reference.coverage_trace);
    assert_eq!(dds.reason, reference.reason.unwrap_or(EndReason::TimeLimit));
    // Sampling is not the mean: the deterministic policy's episode differs.
    let mean = in_process_rollout_with(EnvConfig::default(), 7, steps, policy_with_mode(&ckpt, "mean"));
    assert_ne!(mean.coverage_trace, reference.coverage_trace);
}

#[test]
fn lockstep_with_an_extended_observation_checkpoint_equals_the_in_process_rollout() {
    // The extended observation: paper + episode time + coverage + the 32-region map (/coverage/regions).
    let (ckpt, steps) = (shipped_policy("ppo_extended"), 400);
    let (sim, act, _) = lockstep_params(steps);
    let mut g = Graph::new(magscan_ros::test_domains::E2E_EXTENDED_OBSERVATION);
    g.start(NodeKind::Sim, &sim);
    g.start(NodeKind::Policy, &["mode:=lockstep".into(), format!("policy:={ckpt}")]);
    g.start(NodeKind::Actuator, &act);
    let results = g.finish(Duration::from_secs(120));
    let dds = &sim_summaries(&results)[0];
    let config = EnvConfig { observation: ObsSet::Extended, ..EnvConfig::default() };
    let reference = in_process_rollout_with(config, 7, steps, policy_with_mode(&ckpt, "mean"));
    assert!(reference.coverage_trace.len() > 100, "{} steps", reference.coverage_trace.len());
    assert_same_trace(&dds.coverage_trace, &reference.coverage_trace);
}

#[test]
fn lockstep_with_the_generalist_in_its_own_world_equals_the_in_process_rollout() {
    // The relative observation (policy_node builds the stomach's extent and wall distances from its own copy
    // of the mesh) in the world the policy trained in (its world.yaml), given to all three nodes as parameters.
    let (ckpt, steps) = (shipped_policy(GENERALIST), 400);
    let world_yaml = std::path::Path::new(&ckpt).with_file_name("world.yaml");
    let text = std::fs::read_to_string(&world_yaml).unwrap_or_else(|e| panic!("{}: {e}", world_yaml.display()));
    let world: WorldConfig = serde_norway::from_str(&text).unwrap();
    assert_eq!(world, WorldConfig { actuator: world.actuator.clone(), ..WorldConfig::default() }, "only the actuator differs from the default world");
    assert_ne!(world.actuator, WorldConfig::default().actuator, "{} is the default world", world_yaml.display());
    let actuator_params = |prefix: &str| -> Vec<String> {
        let fields = serde_json::to_value(&world.actuator).unwrap();
        fields.as_object().unwrap().iter().map(|(k, v)| format!("{prefix}{k}:={v}")).collect()
    };
    let (mut sim, mut act, _) = lockstep_params(steps);
    sim.extend(actuator_params("world.actuator."));
    act.extend(actuator_params("actuator."));
    let mut pol = vec!["mode:=lockstep".into(), format!("policy:={ckpt}")];
    pol.extend(actuator_params("world.actuator."));
    let mut g = Graph::new(magscan_ros::test_domains::E2E_RELATIVE_OBSERVATION);
    g.start(NodeKind::Sim, &sim);
    g.start(NodeKind::Policy, &pol);
    g.start(NodeKind::Actuator, &act);
    let results = g.finish(Duration::from_secs(120));
    let dds = &sim_summaries(&results)[0];
    let config = EnvConfig { world, observation: ObsSet::Relative, ..EnvConfig::default() };
    let reference = in_process_rollout_with(config, 7, steps, policy_with_mode(&ckpt, "mean"));
    assert!(reference.coverage_trace.len() > 100, "{} steps", reference.coverage_trace.len());
    assert_same_trace(&dds.coverage_trace, &reference.coverage_trace);
}

/// The policy answers every state, an episode's last one too (it cannot know it is the last), and a
/// Twist carries no step. That last command could reach the actuator after the next episode had
/// started there and be paired with the next episode's first state, shifting every later step.
#[test]
fn regression_lockstep_episodes_after_the_first_equal_their_in_process_rollouts() {
    let (ckpt, mode, steps, episodes) = (shipped_policy("ppo"), "sample:5", 40, 5);
    let (mut sim, act, _) = lockstep_params(steps);
    sim.push(format!("episodes:={episodes}"));
    let mut g = Graph::new(magscan_ros::test_domains::E2E_EPISODES_AFTER_THE_FIRST);
    g.start(NodeKind::Actuator, &act);
    g.start(NodeKind::Policy, &["mode:=lockstep".into(), format!("policy:={ckpt}"), format!("action_mode:={mode}")]);
    g.start(NodeKind::Sim, &sim);
    let results = g.finish(Duration::from_secs(120));
    let dds = sim_summaries(&results);
    assert_eq!(dds.len(), episodes);
    for (i, episode) in dds.iter().enumerate() {
        let seed = 7 + i as u64;
        assert_eq!(episode.seed, seed);
        let reference = in_process_rollout_with(EnvConfig::default(), seed, steps, policy_with_mode(&ckpt, mode));
        assert_same_trace(&episode.coverage_trace, &reference.coverage_trace);
    }
}

#[test]
fn the_sim_ends_the_episode_on_the_environments_bounds_and_says_why_on_episode() {
    // Full speed in +x: the magnet leaves ±0.15 m of the stomach's centre within two seconds.
    let policy = "constant:1,0";
    let (sim, act, _) = lockstep_params(300);
    let mut g = Graph::new(magscan_ros::test_domains::E2E_BOUNDS_END);
    let probe = episode_probe(g.net, Duration::from_secs(60));
    g.start(NodeKind::Actuator, &act);
    g.start(NodeKind::Policy, &["mode:=lockstep".into(), format!("policy:={policy}")]);
    g.start(NodeKind::Sim, &sim);
    let results = g.finish(Duration::from_secs(60));
    let episodes = probe.join().unwrap();
    let dds = &sim_summaries(&results)[0];
    let reference = in_process_rollout(&WorldConfig::default(), 7, 300, policy);
    assert_eq!(reference.reason, Some(EndReason::MagnetBounds));
    assert!(reference.coverage_trace.len() < 40, "{} steps", reference.coverage_trace.len());
    assert_eq!(dds.reason, EndReason::MagnetBounds);
    assert_same_trace(&dds.coverage_trace, &reference.coverage_trace);
    let end = episodes.iter().find(|e| !e.reason.is_empty()).expect("an /episode end message");
    assert_eq!(end.reason, EndReason::MagnetBounds.as_str());
    assert_eq!(end.seed, 7);
    assert_eq!(magscan_ros::convert::time_step(&end.end) as usize, reference.coverage_trace.len() - 1);
}

#[test]
fn every_start_order_reaches_a_running_loop() {
    use NodeKind::*;
    let orders = [[Sim, Actuator, Policy], [Sim, Policy, Actuator], [Actuator, Sim, Policy], [Actuator, Policy, Sim], [Policy, Sim, Actuator], [Policy, Actuator, Sim]];
    let (sim, act, pol) = lockstep_params(20);
    for (i, order) in orders.iter().enumerate() {
        let mut g = Graph::new(magscan_ros::test_domains::E2E_START_ORDERS.id(i as u16));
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
