//! Criterion benchmarks of the learning arithmetic (burn flex): one SAC update (actor + twin critics + α,
//! batch 512, 2×128) and one PPO minibatch (batch 512, 2×128), for ReLU and Swish hidden units, each on a
//! rayon pool of one and of two compute threads (`magscan train --compute-threads`), and the SAC update in
//! ML-Agents' order (`concurrent_actor_update`), whose critic and actor steps run side by side.
//! `cargo bench --workspace --bench updates`; criterion prints medians.

use criterion::{criterion_group, criterion_main, Criterion};
use magscan_policy::config::{parse_config, Trainer};
use magscan_policy::sac::Sac;

fn benches(c: &mut Criterion) {
    for threads in [1, 2] {
        let pool = magscan_policy::compute_pool(threads);
        for act in ["relu", "swish"] {
            let text = format!("behaviors:\n  b:\n    trainer_type: sac\n    network_settings: {{activation: {act}}}\n");
            let b = parse_config(&text, "bench").unwrap();
            let Trainer::Sac(h) = &b.trainer else { unreachable!() };
            let mut sac = Sac::new(&b, h, 13, 2, 0);
            sac.fill_random(4096);
            c.bench_function(&format!("sac_update_batch512_{act}_threads{threads}"), |bench| {
                bench.iter(|| pool.install(|| sac.update_once(0)))
            });
            // ML-Agents' order: the critic and actor steps of an update run side by side.
            let text = format!("behaviors:\n  b:\n    trainer_type: sac\n    hyperparameters: {{concurrent_actor_update: true}}\n    network_settings: {{activation: {act}}}\n");
            let b = parse_config(&text, "bench").unwrap();
            let Trainer::Sac(h) = &b.trainer else { unreachable!() };
            let mut sac = Sac::new(&b, h, 13, 2, 0);
            sac.fill_random(4096);
            c.bench_function(&format!("sac_update_batch512_{act}_concurrent_threads{threads}"), |bench| {
                bench.iter(|| pool.install(|| sac.update_once(0)))
            });
            c.bench_function(&format!("ppo_minibatch_batch512_{act}_threads{threads}"), |bench| {
                bench.iter_custom(|iters| {
                    let per = pool.install(|| magscan_policy::ppo::bench_minibatch(13, 2, iters.max(1) as usize, act));
                    std::time::Duration::from_secs_f64(per * 1e-3 * iters as f64)
                })
            });
        }
    }
}

criterion_group! {
    name = learning;
    config = Criterion::default().sample_size(20);
    targets = benches
}
criterion_main!(learning);
