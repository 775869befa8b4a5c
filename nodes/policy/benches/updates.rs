//! Criterion benchmarks of the learning arithmetic (burn flex): one SAC update (actor + twin critics + α,
//! batch 512, 2×128) and one PPO minibatch (batch 512, 2×128), for ReLU and Swish hidden units, each on a
//! rayon pool of one and of two compute threads (`magscan train --compute-threads`), and the SAC update in
//! ML-Agents' order (`concurrent_actor_update`), whose critic and actor steps run side by side; and the PPO
//! minibatch and the SAC update of the hand-fused learners (`fused_learner`).
//! `cargo bench --workspace --bench updates`; criterion prints medians.

use criterion::{criterion_group, criterion_main, Criterion};

fn benches(c: &mut Criterion) {
    for threads in [1, 2] {
        let pool = magscan_policy::compute_pool(threads);
        for act in ["relu", "swish"] {
            // SB3's order (the default), then ML-Agents' (the critic and actor steps side by side).
            for (order, concurrent) in [("", false), ("_concurrent", true)] {
                let (_, mut sac) = magscan_policy::commands::bench_sac(13, 2, act, concurrent, false);
                c.bench_function(&format!("sac_update_batch512_{act}{order}_threads{threads}"), |bench| {
                    bench.iter(|| pool.install(|| sac.update_once(0)))
                });
                // The fused learner (magscan_policy::fused_sac): SB3's order on one thread, ML-Agents' on two.
                if (threads == 2) == concurrent {
                    let (_, mut fused) = magscan_policy::commands::bench_sac(13, 2, act, concurrent, true);
                    c.bench_function(&format!("sac_update_batch512_{act}{order}_fused_threads{threads}"), |bench| {
                        bench.iter(|| pool.install(|| fused.update_once(0)))
                    });
                }
            }
            c.bench_function(&format!("ppo_minibatch_batch512_{act}_threads{threads}"), |bench| {
                bench.iter_custom(|iters| {
                    let per = pool.install(|| magscan_policy::ppo::bench_minibatch(13, 2, iters.max(1) as usize, act));
                    std::time::Duration::from_secs_f64(per * 1e-3 * iters as f64)
                })
            });
            if threads == 1 {
                // The fused learner (magscan_policy::fused) runs on the calling thread only.
                c.bench_function(&format!("ppo_minibatch_batch512_{act}_fused"), |bench| {
                    bench.iter_custom(|iters| {
                        let per = magscan_policy::ppo::bench_minibatch_fused(13, 2, iters.max(1) as usize, act, 512, 128);
                        std::time::Duration::from_secs_f64(per * 1e-3 * iters as f64)
                    })
                });
            }
        }
    }
}

criterion_group! {
    name = learning;
    config = Criterion::default().sample_size(20);
    targets = benches
}
criterion_main!(learning);
