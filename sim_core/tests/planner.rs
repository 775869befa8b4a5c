//! The cloneable environment (a copy steps bit-identically and leaves the original alone) and the
//! model-based planner (`sim_core::planner`): better than random, at least the lawnmower on a short
//! episode, inside the action bounds, deterministic.

use sim_core::baselines::{lawnmower_for, Policy, RandomPolicy};
use sim_core::env::{CapsuleEnv, EnvConfig, Environment, Step};
use sim_core::planner::{Planner, PlannerConfig};
use sim_core::rollout::{run_episode, run_planned_episode};

fn env(max_steps: u64) -> CapsuleEnv {
    CapsuleEnv::new(EnvConfig { max_steps, ..EnvConfig::default() }).unwrap()
}

/// Everything a step shows of the state, bit for bit: the observation, the reward, the end, the coverage
/// (count and which vertices), the capsule's full state and the magnet.
fn fingerprint(e: &CapsuleEnv, step: &Step) -> (Vec<u32>, u32, Option<sim_core::env::EndReason>, Vec<bool>, [u64; 16]) {
    let w = e.world();
    let s = w.capsule_state();
    let q = s.orientation.quaternion();
    let m = w.magnet_position();
    let state = [s.position.x, s.position.y, s.position.z, q.i, q.j, q.k, q.w, s.linvel.x, s.linvel.y, s.linvel.z, s.angvel.x, s.angvel.y, s.angvel.z, m.x, m.y, m.z]
        .map(f64::to_bits);
    (step.obs.iter().map(|x| x.to_bits()).collect(), step.reward.to_bits(), step.info.reason, w.coverage().seen().to_vec(), state)
}

#[test]
fn a_cloned_environment_steps_bit_identically_and_stepping_it_leaves_the_original_alone() {
    let seed = 1_000_003;
    // The reference: 400 lawnmower steps, never cloned.
    let mut reference = env(1500);
    let mut lawn = lawnmower_for(&reference);
    let mut obs = reference.reset(seed);
    lawn.reset(seed);
    let mut ref_steps = Vec::new();
    let mut actions = Vec::new();
    for _ in 0..400 {
        let a = lawn.act(&obs);
        let step = reference.step(&a);
        ref_steps.push(fingerprint(&reference, &step));
        obs = step.obs;
        actions.push(a);
    }
    // The same episode, cloned mid-way (in contact with the wall by then): the copy first runs other
    // actions for a while (a random walk), then a second copy follows the reference's actions.
    let mut original = env(1500);
    original.reset(seed);
    for a in &actions[..150] {
        original.step(a);
    }
    let mut detour = original.clone();
    let mut random = RandomPolicy::new(2);
    random.reset(7);
    for _ in 0..100 {
        detour.step(&random.act(&[]));
    }
    let mut copy = original.clone();
    for (k, a) in actions.iter().enumerate().skip(150) {
        let s_orig = original.step(a);
        let s_copy = copy.step(a);
        assert_eq!(fingerprint(&original, &s_orig), ref_steps[k], "original diverged from the reference at step {k}");
        assert_eq!(fingerprint(&copy, &s_copy), ref_steps[k], "copy diverged from the reference at step {k}");
    }
    assert_eq!(original.world().steps(), 400);
    assert_eq!(detour.world().steps(), 250);
}

#[test]
fn the_planner_beats_random_and_at_least_matches_the_lawnmower_on_a_short_episode_within_the_action_bounds() {
    let seed = 1_000_000;
    let steps = 300;
    let mut e = env(steps);
    let mut random = RandomPolicy::new(2);
    let r_random = run_episode(&mut e, &mut random, seed, |_| {});
    let mut lawn = lawnmower_for(&e);
    let r_lawn = run_episode(&mut e, &mut lawn, seed, |_| {});
    let mut planner = Planner::new(PlannerConfig::default()).unwrap();
    // Every commanded action stays within [-1, 1]² (the policies' action space): record them.
    let mut e2 = e.clone();
    let obs = e2.reset(seed);
    drop(obs);
    planner.reset();
    let mut max_abs = 0.0f32;
    loop {
        let a = planner.act(&e2);
        assert_eq!(a.len(), 2);
        assert!(a.iter().all(|x| x.is_finite()));
        max_abs = a.iter().fold(max_abs, |m, x| m.max(x.abs()));
        let s = e2.step(&a);
        if s.terminated || s.truncated {
            assert!(!s.terminated, "the planner left a bound: {:?}", s.info.reason);
            break;
        }
    }
    assert!(max_abs <= 1.0);
    let planned = e2.world().coverage().percent();
    // The rollout helper gives the same episode (it is the same loop).
    let mut p2 = Planner::new(PlannerConfig::default()).unwrap();
    let r_plan = run_planned_episode(&mut e, &mut p2, seed, |_| {});
    assert_eq!(r_plan.final_coverage, planned);
    assert_eq!(r_plan.steps, steps);
    assert!(r_plan.final_coverage > r_random.final_coverage, "planner {} vs random {}", r_plan.final_coverage, r_random.final_coverage);
    assert!(r_plan.final_coverage >= r_lawn.final_coverage, "planner {} vs lawnmower {}", r_plan.final_coverage, r_lawn.final_coverage);
    let st = p2.stats();
    assert_eq!(st.control_steps, steps);
    assert_eq!(st.replans, steps.div_ceil(PlannerConfig::default().replan_steps as u64));
}

#[test]
fn the_planner_is_deterministic() {
    let cfg = PlannerConfig { directions: 6, rings: 1, horizon_steps: 10, replan_steps: 5, ..PlannerConfig::default() };
    let run = || {
        let mut e = env(120);
        let mut p = Planner::new(cfg).unwrap();
        let mut rows = Vec::new();
        let r = run_planned_episode(&mut e, &mut p, 1_000_001, |row| rows.push(row.csv()));
        (r, rows)
    };
    assert_eq!(run(), run());
}

#[test]
fn a_planner_with_a_miscalibrated_magnet_model_steps_only_its_copies_differently() {
    // The model's magnet: a copy scaled by 1.1 reads 1.1 times the moment and steps otherwise.
    let mut e = env(1500);
    e.reset(1_000_004);
    let mut model = e.clone();
    model.scale_epm_moment(1.1);
    let m = |e: &CapsuleEnv| e.world().config().physics.epm_moment_am2;
    assert_eq!(m(&model), m(&e).map(|x| x * 1.1));
    let (mut a, mut b) = (e.clone(), model);
    let mut differs = false;
    for _ in 0..30 {
        let sa = a.step(&[0.5, 0.0]);
        let sb = b.step(&[0.5, 0.0]);
        differs |= sa.obs != sb.obs;
    }
    assert!(differs, "a stronger model magnet moved the capsule the same way");
    // The planner with such a model acts on the true environment, whose magnet stays as it was.
    let cfg = PlannerConfig { directions: 6, rings: 1, horizon_steps: 10, replan_steps: 5, model_epm_scale: 1.1 };
    let mut e = env(60);
    let mut p = Planner::new(cfg).unwrap();
    let mut rows = Vec::new();
    let r = run_planned_episode(&mut e, &mut p, 1_000_004, |row| rows.push(row.magnet));
    assert_eq!(r.steps, 60);
    assert_eq!(m(&e), sim_core::physics::PhysicsConfig::default().epm_moment_am2);
    let mut exact = Vec::new();
    run_planned_episode(&mut env(60), &mut Planner::new(PlannerConfig { model_epm_scale: 1.0, ..cfg }).unwrap(), 1_000_004, |row| exact.push(row.magnet));
    assert_ne!(rows, exact, "the model's error changed none of the planner's choices");
    // A scale that is not a finite positive number is refused, naming the field.
    let bad = Planner::new(PlannerConfig { model_epm_scale: 0.0, ..cfg }).err().unwrap();
    assert!(bad.to_string().contains("model_epm_scale"), "{bad}");
}

#[test]
fn a_search_on_proposals_takes_the_first_actions_of_the_one_that_gains_most() {
    use sim_core::baselines::ConstantPolicy;
    use sim_core::planner::PolicySearch;
    let cfg = PlannerConfig { horizon_steps: 10, replan_steps: 5, ..PlannerConfig::default() };
    let actions = [[1.0f32, 0.0], [-1.0, 0.0], [0.0, 1.0]];
    let proposals = || actions.iter().map(|a| Box::new(ConstantPolicy(a.to_vec())) as Box<dyn Policy>).collect::<Vec<_>>();
    let mut e = env(1500);
    e.reset(1_000_005);
    for _ in 0..40 {
        e.step(&[0.3, 0.2]);
    }
    // By hand: each proposal up to 10 steps on a copy (one that ends the episode on a bound is out); the
    // largest coverage gain.
    let before = e.world().coverage().percent();
    let (mut gains, mut world_steps) = (Vec::new(), 0);
    for a in &actions {
        let mut copy = e.clone();
        let mut gain = None;
        for k in 0..10 {
            world_steps += 1;
            if copy.step(a).terminated {
                break;
            }
            if k == 9 {
                gain = Some(copy.world().coverage().percent() - before);
            }
        }
        gains.push(gain);
    }
    let best = (0..actions.len()).filter(|&i| gains[i].is_some()).reduce(|b, c| if gains[c] > gains[b] { c } else { b }).unwrap();
    let mut search = PolicySearch::new(cfg, proposals()).unwrap();
    search.reset(0);
    for k in 0..5 {
        assert_eq!(search.act(&e), actions[best].to_vec(), "step {k} of the plan (gains {gains:?})");
    }
    assert_eq!(search.stats().replans, 1);
    assert_eq!(search.stats().world_steps, world_steps);
    // Deterministic over a whole short episode; no proposal is refused, naming what is missing.
    let run = || {
        let mut s = PolicySearch::new(cfg, proposals()).unwrap();
        let mut rows = Vec::new();
        let r = sim_core::rollout::run_search_episode(&mut env(60), &mut s, 1_000_006, |row| rows.push(row.csv()));
        (r, rows)
    };
    assert_eq!(run(), run());
    let none = PolicySearch::new(cfg, Vec::new()).err().unwrap();
    assert!(none.to_string().contains("proposals"), "{none}");
}
