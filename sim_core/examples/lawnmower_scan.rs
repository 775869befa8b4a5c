//! Scans the lawnmower's line spacing and inset on the default world (5 seeds each).
use sim_core::baselines::{Lawnmower, LawnmowerConfig};
use sim_core::env::{CapsuleEnv, EnvConfig};
use sim_core::rollout::{mean_coverage_at, run_episode};
fn main() {
    let mut env = CapsuleEnv::new(EnvConfig::default()).unwrap();
    let (lo, hi) = env.world().mesh().bounds();
    for spacing in [0.006, 0.008, 0.010] {
        for inset in [-0.015, -0.02, -0.03, -0.04] {
            let cfg = LawnmowerConfig { footprint: [lo.x, lo.y, hi.x, hi.y], line_spacing_m: spacing, inset_m: inset, tolerance_m: 0.001, max_speed_mps: env.config().world.actuator.max_speed_mps };
            let mut p = Lawnmower::new(cfg);
            let eps: Vec<_> = (0..5).map(|s| run_episode(&mut env, &mut p, s, |_| {})).collect();
            let m = mean_coverage_at(&eps);
            println!("spacing {spacing} inset {inset}: {:.1} {:.1} {:.1}", m["60"], m["120"], m["150"]);
        }
    }
}
