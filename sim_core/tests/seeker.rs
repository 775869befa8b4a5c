//! The frontier seeker (`sim_core::seeker`): alone it drives towards the nearest unseen wall; as a stall
//! fallback it leaves the policy alone while coverage grows and takes over when it stops; deterministic;
//! bad settings are refused.

use sim_core::baselines::{ConstantPolicy, Policy};
use sim_core::env::{CapsuleEnv, EnvConfig, Environment};
use sim_core::rollout::run_seeker_episode;
use sim_core::seeker::{Seeker, StallConfig};

fn env(max_steps: u64) -> CapsuleEnv {
    CapsuleEnv::new(EnvConfig { max_steps, ..EnvConfig::default() }).unwrap()
}

#[test]
fn the_seeker_alone_heads_for_the_unseen_vertex_nearest_the_capsule() {
    let mut e = env(200);
    let obs = e.reset(1_000_000);
    let mut seeker = Seeker::alone();
    seeker.reset(1_000_000);
    let a = seeker.act(&e, &obs);
    // The target: the unseen vertex nearest to the capsule, computed here by hand.
    let w = e.world();
    let capsule = w.capsule_state().position;
    let seen = w.coverage().seen();
    let v = (0..w.mesh().vertices.len())
        .filter(|&i| !seen[i])
        .map(|i| w.mesh().vertices[i])
        .min_by(|p, q| (p - capsule).norm_squared().total_cmp(&(q - capsule).norm_squared()))
        .unwrap();
    let m = w.magnet_position();
    let (dx, dy) = (v.x - m.x, v.y - m.y);
    let d = dx.hypot(dy);
    let along = (a[0] as f64 * dx + a[1] as f64 * dy) / d / (a[0] as f64).hypot(a[1] as f64);
    assert!(along > 0.999, "the first action points {along} along the direction to the frontier");
    let r = run_seeker_episode(&mut e, &mut seeker, 1_000_000, |_| {});
    assert_eq!(r.steps, 200);
    let st = seeker.stats();
    assert_eq!((st.seeker_steps, st.takeovers), (st.control_steps, 0), "alone, it drives every step");
    assert!(r.final_coverage > 0.0);
}

#[test]
fn a_stalled_policy_is_relieved_by_the_seeker_and_a_growing_one_is_left_alone() {
    let stall = StallConfig { window_steps: 10, stall_gain_pct: 0.1, resume_gain_pct: 0.5 };
    // A policy that never moves the magnet stalls once the capsule has settled.
    let still: Box<dyn Policy> = Box::new(ConstantPolicy(vec![0.0, 0.0]));
    let mut e = env(300);
    let mut obs = e.reset(1_000_001);
    let mut seeker = Seeker::fallback_for(still, stall).unwrap();
    seeker.reset(1_000_001);
    let mut first_move = None;
    for k in 0..300 {
        let a = seeker.act(&e, &obs);
        if first_move.is_none() && a.iter().any(|x| *x != 0.0) {
            first_move = Some(k);
        }
        let s = e.step(&a);
        obs = s.obs;
        if s.terminated || s.truncated {
            break;
        }
    }
    let k = first_move.expect("the seeker never took over from a policy that does not move");
    assert!(k >= stall.window_steps, "the seeker took over at step {k}, before a whole window had passed");
    assert!(seeker.stats().takeovers >= 1);
    // The lawnmower gains coverage all the time at first: over its first 100 steps nothing takes over.
    let mut e = env(100);
    let lawn: Box<dyn Policy> = Box::new(sim_core::baselines::lawnmower_for(&e));
    let mut seeker = Seeker::fallback_for(lawn, StallConfig { window_steps: 30, stall_gain_pct: 0.01, resume_gain_pct: 0.5 }).unwrap();
    let r = run_seeker_episode(&mut e, &mut seeker, 1_000_002, |_| {});
    let mut alone = sim_core::baselines::lawnmower_for(&e);
    let r_alone = sim_core::rollout::run_episode(&mut e, &mut alone, 1_000_002, |_| {});
    assert_eq!(seeker.stats().takeovers, 0);
    assert_eq!(r.final_coverage, r_alone.final_coverage, "left alone, the policy's episode is its own");
}

#[test]
fn the_seeker_is_deterministic_and_bad_stall_settings_are_refused() {
    let run = || {
        let mut e = env(150);
        let mut s = Seeker::fallback_for(Box::new(ConstantPolicy(vec![0.3, -0.2])), StallConfig { window_steps: 20, ..StallConfig::default() }).unwrap();
        let mut rows = Vec::new();
        let r = run_seeker_episode(&mut e, &mut s, 1_000_003, |row| rows.push(row.csv()));
        (r, rows, *s.stats())
    };
    assert_eq!(run(), run());
    let policy = || -> Box<dyn Policy> { Box::new(ConstantPolicy(vec![0.0, 0.0])) };
    let zero = Seeker::fallback_for(policy(), StallConfig { window_steps: 0, ..StallConfig::default() }).err().unwrap();
    assert!(zero.to_string().contains("window_steps"), "{zero}");
    let nan = Seeker::fallback_for(policy(), StallConfig { resume_gain_pct: f64::NAN, ..StallConfig::default() }).err().unwrap();
    assert!(nan.to_string().contains("resume_gain_pct"), "{nan}");
}
