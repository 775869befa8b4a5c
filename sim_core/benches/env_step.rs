//! One control step of the capsule environment (physics substeps + exact coverage on 24,822 vertices),
//! with the lawnmower driving, on one core: in the default world and with each wall-contact routine
//! (`physics.wall_contacts`); and the world a `family:*` environment builds at each episode's start.

use criterion::{criterion_group, criterion_main, Criterion};
use sim_core::baselines::{lawnmower_for, Policy};
use sim_core::env::{CapsuleEnv, EnvConfig, Environment};

fn env_step(c: &mut Criterion) {
    use sim_core::physics::WallContacts;
    for (name, contacts) in [
        ("capsule_env_step_lawnmower", WallContacts::default()),
        ("capsule_env_step_lawnmower_closest_points", WallContacts::InReachClosestPoints),
    ] {
        let mut config = EnvConfig::default();
        config.world.physics.wall_contacts = contacts;
        bench_steps(c, name, config);
    }
    let mut world = sim_core::world::World::new(&Default::default()).unwrap();
    c.bench_function("world_reset", |b| b.iter(|| world.reset(3)));
    // What a `family:*` environment pays at every episode's start: a new stomach and its world. Seeds
    // cycle through 12 shapes of all three forms.
    let mut seed = 0u64;
    c.bench_function("family_world_build", |b| {
        b.iter(|| {
            seed = (seed + 1) % 12;
            let config = sim_core::world::WorldConfig { stomach: format!("family:{seed}"), ..Default::default() };
            sim_core::world::World::new(&config).unwrap()
        })
    });
}

fn bench_steps(c: &mut Criterion, name: &str, config: EnvConfig) {
    let mut env = CapsuleEnv::new(config).unwrap();
    let mut policy = lawnmower_for(&env);
    let mut obs = env.reset(0);
    policy.reset(0);
    c.bench_function(name, |b| {
        b.iter(|| {
            let a = policy.act(&obs);
            let s = env.step(&a);
            obs = if s.terminated || s.truncated {
                policy.reset(1);
                env.reset(1)
            } else {
                s.obs
            };
        })
    });
}

criterion_group!(benches, env_step);
criterion_main!(benches);
