//! Behaviour tests of the learning math, configs, checkpoints and a smoke training run.

use std::path::{Path, PathBuf};

use magscan_policy::checkpoint::{Checkpoint, CheckpointMeta};
use magscan_policy::config::{parse_config, Activation, Schedule, Trainer};
use magscan_policy::networks::{plain_device, seeded_init, squashed_log_prob, tensor2, to_vec, Mlp};
use magscan_policy::pendulum::Pendulum;
use magscan_policy::ppo::gae;
use magscan_policy::sac::Sac;
use magscan_policy::trainer::{self, TrainOptions};
use magscan_policy::{load_policy, ActionMode, Algorithm};
use sim_core::baselines::Policy;

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn gae_matches_a_hand_computed_three_step_trajectory() {
    // γ = 0.9, λ = 0.8, so γλ = 0.72.
    let rewards = [1.0, 0.0, 2.0];
    let values = [0.5, 0.4, 0.3];
    let next_values = [0.4, 0.3, 0.6]; // the last is V(final obs) of a time-limit truncation
    // δ0 = 1 + 0.9·0.4 − 0.5 = 0.86; δ1 = 0.9·0.3 − 0.4 = −0.13; δ2 = 2 + 0.9·0.6 − 0.3 = 2.24
    // A2 = 2.24; A1 = −0.13 + 0.72·2.24 = 1.4828; A0 = 0.86 + 0.72·1.4828 = 1.927616
    let (adv, ret) = gae(&rewards, &values, &next_values, &[false; 3], &[false, false, true], 0.9, 0.8);
    let expected = [1.927616, 1.4828, 2.24];
    for t in 0..3 {
        assert!((adv[t] - expected[t]).abs() < 1e-5, "A{t} = {}", adv[t]);
        assert!((ret[t] - (expected[t] + values[t])).abs() < 1e-5);
    }
    // Termination at t = 1: no bootstrap there and nothing flows back across it.
    // δ1 = 0 − 0.4 = −0.4, A1 = −0.4, A0 = 0.86 + 0.72·(−0.4) = 0.572, A2 = 2.24.
    let (adv, _) = gae(&rewards, &values, &next_values, &[false, true, false], &[false, true, true], 0.9, 0.8);
    for (a, e) in adv.iter().zip([0.572, -0.4, 2.24]) {
        assert!((a - e).abs() < 1e-5, "{adv:?}");
    }
}

#[test]
fn tanh_squashed_log_prob_matches_the_numerical_density() {
    // a = tanh(u), u ~ N(μ, σ): P(A ≤ a) = Φ((atanh a − μ)/σ); density by central differences.
    let (mu, log_std) = (0.3f64, -0.5f64);
    let sigma = log_std.exp();
    let cdf = |a: f64| 0.5 * (1.0 + erf((a.atanh() - mu) / (sigma * std::f64::consts::SQRT_2)));
    let d = plain_device();
    for a in [-0.9f64, -0.3, 0.0, 0.4, 0.8, 0.97] {
        let h = 1e-5;
        let numeric = (cdf(a + h) - cdf(a - h)) / (2.0 * h);
        let u = a.atanh();
        let lp = squashed_log_prob(
            tensor2(vec![u as f32], 1, 1, &d),
            tensor2(vec![mu as f32], 1, 1, &d),
            tensor2(vec![log_std as f32], 1, 1, &d),
        );
        let analytic = f64::from(to_vec(lp)[0]).exp();
        assert!((analytic - numeric).abs() / numeric < 1e-3, "a = {a}: {analytic} vs {numeric}");
    }
}

/// Abramowitz-Stegun 7.1.26 is too coarse here; use a series/continued-fraction-free high-precision
/// erf via the complementary error function's Chebyshev fit (Numerical Recipes erfc, |ε| < 1.2e-7).
fn erf(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let r = t * (-z * z - 1.26551223
        + t * (1.00002368
            + t * (0.37409196
                + t * (0.09678418
                    + t * (-0.18628806
                        + t * (0.27886807 + t * (-1.13520398 + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277)))))))))
        .exp();
    if x >= 0.0 { 1.0 - r } else { r - 1.0 }
}

#[test]
fn soft_target_update_is_polyak_averaging() {
    let d = plain_device();
    let (online, mut target) = seeded_init(&d, 3, || (Mlp::new(3, 4, 1, 2, Activation::Relu, &d), Mlp::new(3, 4, 1, 2, Activation::Relu, &d)));
    let (o0, t0) = (online.export(), target.export());
    target.soft_update_from(&online, 0.25);
    let t1 = target.export();
    for ((o, t), n) in o0.iter().zip(&t0).zip(&t1) {
        for k in 0..o.weight.len() {
            assert!((n.weight[k] - (0.25 * o.weight[k] + 0.75 * t.weight[k])).abs() < 1e-6);
        }
        for k in 0..o.bias.len() {
            assert!((n.bias[k] - (0.25 * o.bias[k] + 0.75 * t.bias[k])).abs() < 1e-6);
        }
    }
    // τ = 1 copies.
    target.soft_update_from(&online, 1.0);
    assert_eq!(target.export(), online.export());
}

#[test]
fn linear_schedule_decays_to_its_floor_at_max_steps() {
    let s = Schedule::Linear;
    assert!((s.value(1e-3, 1e-10, 0, 1000) - 1e-3).abs() < 1e-15);
    assert!((s.value(1e-3, 1e-10, 500, 1000) - (0.5 * (1e-3 - 1e-10) + 1e-10)).abs() < 1e-15);
    assert_eq!(s.value(1e-3, 1e-10, 1000, 1000), 1e-10);
    assert_eq!(s.value(1e-3, 1e-10, 5000, 1000), 1e-10);
    assert_eq!(Schedule::Constant.value(1e-3, 1e-10, 900, 1000), 1e-3);
}

#[test]
fn config_errors_name_the_bad_key() {
    let bad_hyper = "behaviors:\n  b:\n    trainer_type: ppo\n    hyperparameters:\n      batch_size: 64\n      lerning_rate: 0.1\n";
    let e = parse_config(bad_hyper, "x.yaml").unwrap_err().to_string();
    assert!(e.contains("lerning_rate") && e.contains("behaviors.b.hyperparameters"), "{e}");
    assert!(!e.contains('\n'), "one line: {e}");

    let bad_top = "behaviors:\n  b:\n    trainer_type: sac\n    max_step: 10\n";
    let e = parse_config(bad_top, "x.yaml").unwrap_err().to_string();
    assert!(e.contains("max_step"), "{e}");

    let ppo_key_in_sac = "behaviors:\n  b:\n    trainer_type: sac\n    hyperparameters: {lambd: 0.9}\n";
    let e = parse_config(ppo_key_in_sac, "x.yaml").unwrap_err().to_string();
    assert!(e.contains("lambd"), "{e}");

    let net = "behaviors:\n  b:\n    trainer_type: sac\n    network_settings: {hiden_units: 3}\n";
    assert!(parse_config(net, "x.yaml").unwrap_err().to_string().contains("hiden_units"));

    let algo = "behaviors:\n  b:\n    trainer_type: dqn\n";
    assert!(parse_config(algo, "x.yaml").unwrap_err().to_string().contains("dqn"));

    // A reward value that is not a number would train on NaN rewards without a word.
    let nan_reward = "behaviors:\n  b:\n    trainer_type: ppo\nenv_settings:\n  reward: {frontier_shaping: .nan}\n";
    let e = parse_config(nan_reward, "x.yaml").unwrap_err().to_string();
    assert!(e.contains("env_settings.reward.frontier_shaping") && !e.contains('\n'), "{e}");
}

/// `env_settings.stomachs` is cycled over the environments (`stomachs[i % len]`): 3 shapes for 8
/// environments gave the first two shapes 3 environments each and the last 2, silently.
#[test]
fn regression_a_stomach_list_that_does_not_divide_the_environments_is_refused() {
    let config = |envs: usize, stomachs: &str| format!("behaviors:\n  b:\n    trainer_type: ppo\nenv_settings:\n  num_envs: {envs}\n  stomachs: {stomachs}\n");
    let e = parse_config(&config(8, "[builtin, \"family:*\", \"freeform:*\"]"), "x.yaml").unwrap_err().to_string();
    assert!(e.contains("env_settings.stomachs") && e.contains("3 shapes") && e.contains("num_envs 8") && !e.contains('\n'), "{e}");
    assert!(parse_config(&config(6, "[builtin, \"family:*\", \"freeform:*\"]"), "x.yaml").is_ok());
    assert!(parse_config(&config(8, "[builtin, builtin, builtin, \"family:*\"]"), "x.yaml").is_ok(), "repeated entries weight shapes");
    let e = parse_config(&config(2, "[builtin, builtin, builtin]"), "x.yaml").unwrap_err().to_string();
    assert!(e.contains("every shape needs an environment"), "{e}");
}

#[test]
fn shipped_configs_parse_with_table_one_values() {
    let root = repo_root().join("configs");
    let ppo = magscan_policy::config::load_config(&root.join("ppo.yaml")).unwrap();
    let Trainer::Ppo(h) = &ppo.trainer else { panic!("ppo.yaml is PPO") };
    assert_eq!((h.batch_size, h.buffer_size, h.num_epoch), (512, 4096, 5));
    assert_eq!((h.learning_rate, h.lambd, h.epsilon, h.beta), (1e-3, 0.95, 0.2, 5e-3));
    assert_eq!((ppo.time_horizon, ppo.network_settings.hidden_units, ppo.network_settings.num_layers), (1024, 128, 2));
    assert_eq!(ppo.reward_signals.extrinsic.gamma, 0.99);
    let sac = magscan_policy::config::load_config(&root.join("sac.yaml")).unwrap();
    let Trainer::Sac(h) = &sac.trainer else { panic!("sac.yaml is SAC") };
    assert_eq!((h.batch_size, h.buffer_size, h.learning_rate, h.tau), (512, 512_000, 5e-4, 0.005));
    // Every trainer config in configs/ (the world configs, world*.yaml, are another shape), so a new one is
    // checked without being listed here.
    let mut trainer_configs = 0;
    for entry in std::fs::read_dir(&root).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        if name.ends_with(".yaml") && !name.starts_with("world") {
            magscan_policy::config::load_config(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
            trainer_configs += 1;
        }
    }
    assert!(trainer_configs >= 25, "{trainer_configs} trainer configs in {}", root.display());
}

fn small_sac() -> (magscan_policy::config::Behavior, Sac) {
    let text = "behaviors:\n  p:\n    trainer_type: sac\n    hyperparameters: {batch_size: 64, buffer_size: 10000, learning_rate: 1.0e-3, buffer_init_steps: 200}\n    network_settings: {hidden_units: 32, num_layers: 2, activation: relu}\n    max_steps: 3000\n";
    let b = parse_config(text, "test").unwrap();
    let Trainer::Sac(h) = &b.trainer else { unreachable!() };
    let sac = Sac::new(&b, h, 3, 1, 7);
    (b, sac)
}

fn meta(b: &magscan_policy::config::Behavior) -> CheckpointMeta {
    CheckpointMeta { algo: String::new(), env_kind: "pendulum".into(), obs_set: "pendulum".into(), obs_dim: 3, action_dim: 1, step: 42, behavior: b.clone() }
}

/// A small SAC after one update, saved as `dir/p.safetensors`.
fn saved_small_sac(dir: &Path) -> (magscan_policy::config::Behavior, Sac, PathBuf) {
    let (b, mut sac) = small_sac();
    sac.fill_random(256);
    sac.update_once(0);
    let path = dir.join("p.safetensors");
    sac.checkpoint(meta(&b)).save(&path).unwrap();
    (b, sac, path)
}

/// The bytes of a small SAC's networks (actor, critics, α; the policy file's tensors) after five updates on a
/// pool of `threads` compute threads.
fn small_sac_bytes_after_updates(concurrent: bool, threads: usize, dir: &Path) -> Vec<u8> {
    let text = format!("behaviors:\n  p:\n    trainer_type: sac\n    hyperparameters: {{batch_size: 64, buffer_size: 10000, learning_rate: 1.0e-3, buffer_init_steps: 200, concurrent_actor_update: {concurrent}}}\n    network_settings: {{hidden_units: 32, num_layers: 2, activation: relu}}\n    max_steps: 3000\n");
    let b = parse_config(&text, "test").unwrap();
    let Trainer::Sac(h) = &b.trainer else { unreachable!() };
    let path = dir.join(format!("sac_{concurrent}_{threads}.safetensors"));
    magscan_policy::compute_pool(threads).install(|| {
        let mut sac = Sac::new(&b, h, 3, 1, 7);
        sac.fill_random(256);
        for _ in 0..5 {
            sac.update_once(0);
        }
        sac.checkpoint(meta(&b)).policy_only().save(&path).unwrap();
    });
    std::fs::read(&path).unwrap()
}

#[test]
fn concurrent_sac_updates_give_the_same_bits_on_one_compute_thread_or_two() {
    let dir = tempfile::tempdir().unwrap();
    let concurrent = small_sac_bytes_after_updates(true, 1, dir.path());
    // (assert! rather than assert_eq!: a failure would print the files.)
    assert!(concurrent == small_sac_bytes_after_updates(true, 2, dir.path()), "ML-Agents' order, 1 vs 2 threads");
    let sequential = small_sac_bytes_after_updates(false, 1, dir.path());
    assert!(sequential == small_sac_bytes_after_updates(false, 2, dir.path()), "SB3's order, 1 vs 2 threads");
    // The two orders are two algorithms: the actor steps against other critics.
    assert!(concurrent != sequential);
}

#[test]
fn checkpoint_round_trip_and_load_errors() {
    let dir = tempfile::tempdir().unwrap();
    let (b, mut sac, path) = saved_small_sac(dir.path());

    let policy = load_policy(&path).unwrap();
    assert_eq!((policy.env_kind(), policy.obs_set(), policy.algo()), ("pendulum", "pendulum", "sac"));
    let obs = vec![vec![0.3f32, -0.7, 1.5], vec![-1.0, 0.1, -4.0]];
    let expected = sac.deterministic(&obs);
    for (o, e) in obs.iter().zip(&expected) {
        let a = policy.action(o);
        assert!((a[0] - e[0]).abs() < 1e-5, "{a:?} vs {e:?}");
    }
    // Resume restores the same actor.
    let ck = Checkpoint::load(&path).unwrap();
    assert_eq!(ck.meta.step, 42);
    assert_eq!(ck.meta.behavior, b);
    let Trainer::Sac(h) = &b.trainer else { unreachable!() };
    let mut resumed = Sac::from_checkpoint(&ck, &b, h, 7).unwrap();
    assert_eq!(resumed.deterministic(&obs), expected);

    // Saving the same checkpoint again gives the same bytes (the metadata used to come out in a
    // different order every time).
    let again = dir.path().join("again.safetensors");
    ck.save(&again).unwrap();
    assert_eq!(std::fs::read(&again).unwrap(), std::fs::read(&path).unwrap());

    // Missing, corrupt, truncated and wrong-shape files give one-line errors naming the problem.
    let e = load_policy(dir.path().join("nope.safetensors")).unwrap_err().to_string();
    assert!(e.contains("cannot read checkpoint") && !e.contains('\n'), "{e}");
    let corrupt = dir.path().join("corrupt.safetensors");
    std::fs::write(&corrupt, b"this is not a checkpoint").unwrap();
    let e = load_policy(&corrupt).unwrap_err().to_string();
    assert!(e.contains("not a valid safetensors") && !e.contains('\n'), "{e}");
    let bytes = std::fs::read(&path).unwrap();
    let truncated = dir.path().join("truncated.safetensors");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    assert!(load_policy(&truncated).unwrap_err().to_string().contains("not a valid safetensors"));
    let mut bad = Checkpoint::load(&path).unwrap();
    bad.put("actor.layers.1.weight", vec![5, 7], vec![0.0; 35]);
    let wrong = dir.path().join("wrong.safetensors");
    bad.save(&wrong).unwrap();
    let e = load_policy(&wrong).unwrap_err().to_string();
    assert!(e.contains("actor.layers.1.weight") && e.contains("shape"), "{e}");
    assert!(policy.check_dims(5, 1).is_err());
}

/// CI failed the Pendulum smoke test once (return -1117 → -1033) while it passed here: burn draws initial
/// weights lazily from one process-wide RNG, so trainers built by tests running in parallel got weights
/// that depended on thread timing.
#[test]
fn regression_trainers_built_concurrently_get_the_weights_of_their_seed() {
    let obs = vec![vec![0.3f32, -0.7, 1.5], vec![-1.0, 0.1, -4.0]];
    let alone = small_sac().1.deterministic(&obs);
    for _round in 0..3 {
        let outputs: Vec<(bool, Vec<Vec<f32>>)> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..6)
                .map(|i| {
                    let obs = obs.clone();
                    scope.spawn(move || {
                        let (b, _) = small_sac();
                        let Trainer::Sac(h) = &b.trainer else { unreachable!() };
                        // Threads with another seed draw from the same RNG in between.
                        let seed = if i % 2 == 0 { 7 } else { 100 + i };
                        let mut sac = Sac::new(&b, h, 3, 1, seed);
                        (seed == 7, sac.deterministic(&obs))
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for (is_seed_7, out) in outputs {
            if is_seed_7 {
                assert_eq!(out, alone, "a seed-7 trainer built alongside others got other weights");
            }
        }
    }
}

/// Seeds of the smoke training (`env_settings.seed`: network initialisation, episodes, sampling).
const SMOKE_SEEDS: [u64; 6] = [0, 1, 2, 3, 4, 5];
/// Steps of each smoke run: at 3000 the return had barely moved; at 8000 most seeds solve Pendulum.
const SMOKE_STEPS: u64 = 8000;

/// Mean return over 5 evaluation episodes (seeds 500..504) of the untrained actor the trainer starts
/// from and of the actor it trained, for one seed; `out` receives the run.
fn smoke_run(seed: u64, out: &Path) -> (f64, f64) {
    let (mut b, _) = small_sac();
    b.max_steps = SMOKE_STEPS;
    b.env_settings.seed = seed;
    let Trainer::Sac(h) = &b.trainer else { unreachable!() };
    // The trainer seeds its networks with env_settings.seed: this is the actor it starts from.
    let fresh = Sac::new(&b, h, 3, 1, seed);
    let mut untrained = magscan_policy::LoadedPolicy::from_checkpoint(&fresh.checkpoint(meta(&b))).unwrap();
    let before = trainer::evaluate(&mut Pendulum::new(), &mut untrained, 5, 500).iter().sum::<f64>() / 5.0;
    let opts = TrainOptions { out_dir: out.to_path_buf(), resume: None, init_from: None, env_kind: "pendulum".into(), obs_set: "pendulum".into(), progress: false, track_coverage: false };
    let summary = trainer::train(vec![Pendulum::new()], &b, &opts).unwrap();
    assert_eq!(summary.steps, SMOKE_STEPS);
    let mut trained = load_policy(&summary.policy_path).unwrap();
    let after = trainer::evaluate(&mut Pendulum::new(), &mut trained, 5, 500).iter().sum::<f64>() / 5.0;
    (before, after)
}

/// CI failed the one-seed version of this test on CPUs without AVX-512 ("return before -1353, after
/// -1254"; here too: seed 0 trains to -1254 on the AVX2 path): gemm's AVX2 and AVX-512 kernels round
/// differently, so one seed's outcome is a draw of the float path. It now asserts what any correct SAC
/// does on any CPU: the mean gain over six seeds. Measured on the AVX2 path over 16 seeds
/// (`measure_smoke_training_spread`, table in the policy README): gains -102 … 1255, mean 852, sd 411, so a
/// six-seed mean has sd ≈ 168 and the bound of 300 sits more than 3 sd below the mean.
#[test]
fn smoke_training_on_pendulum_improves_the_mean_return_over_seeds() {
    let dir = tempfile::tempdir().unwrap();
    let runs: Vec<(f64, f64)> = SMOKE_SEEDS.iter().map(|&s| smoke_run(s, &dir.path().join(format!("seed{s}")))).collect();
    let gain = runs.iter().map(|(b, a)| a - b).sum::<f64>() / runs.len() as f64;
    let solved = runs.iter().filter(|(_, a)| *a > -400.0).count();
    // Untrained Pendulum policies score about -1200; a solved one about -100 (10 of 16 measured seeds).
    assert!(gain > 300.0 && solved >= 1, "mean gain {gain:.0} (runs before → after: {runs:.0?}), {solved} of 6 above -400");

    let out = dir.path().join("seed0");
    let csv = std::fs::read_to_string(out.join("progress.csv")).unwrap();
    assert!(csv.starts_with(&trainer::CSV_COLUMNS.join(",")));
    assert!(out.join("curves/cumulative_reward.png").exists());
    let log = std::fs::read_to_string(out.join(trainer::TRAINING_LOG_FILE)).unwrap();
    assert!(log.contains("8000 steps") && log.contains("gemm path: "), "{log}");
    // A second run into the same directory is refused rather than overwriting it.
    let (mut b, _) = small_sac();
    b.max_steps = SMOKE_STEPS;
    let opts = TrainOptions { out_dir: out, resume: None, init_from: None, env_kind: "pendulum".into(), obs_set: "pendulum".into(), progress: false, track_coverage: false };
    assert!(trainer::train(vec![Pendulum::new()], &b, &opts).unwrap_err().to_string().contains("already holds a run"));
}

/// Re-measures the margin of the smoke test: `cargo test --release -p magscan_policy --test learning
/// measure_smoke -- --ignored --nocapture` (add `--no-default-features` for the AVX2 path on an
/// AVX-512 machine).
#[test]
#[ignore]
fn measure_smoke_training_spread() {
    let dir = tempfile::tempdir().unwrap();
    println!("{}", magscan_policy::cpu::describe());
    for seed in 0..16u64 {
        let (before, after) = smoke_run(seed, &dir.path().join(format!("seed{seed}")));
        println!("seed {seed:2}: before {before:8.1} after {after:8.1} gain {:8.1}", after - before);
    }
}

#[test]
fn sampled_actions_follow_the_policy_distribution_and_replay_per_episode() {
    assert_eq!("mean".parse::<ActionMode>(), Ok(ActionMode::Mean));
    assert_eq!("sample".parse::<ActionMode>(), Ok(ActionMode::Sample(0)));
    assert_eq!("sample:42".parse::<ActionMode>(), Ok(ActionMode::Sample(42)));
    for bad in ["sample:-1", "noisy", "mean:3"] {
        let e = bad.parse::<ActionMode>().unwrap_err().to_string();
        assert!(e.contains(bad) && !e.contains('\n'), "{e}");
    }

    let dir = tempfile::tempdir().unwrap();
    let (_, _, path) = saved_small_sac(dir.path());
    let obs = [0.3f32, -0.7, 1.5];

    let mut mean_policy = load_policy(&path).unwrap();
    assert_eq!(mean_policy.act(&obs), mean_policy.action(&obs), "mean mode is the deterministic action");

    // SAC samples tanh(u), u ~ N(mean, σ): atanh(a) standardised has mean 0 and variance 1.
    let mut p = load_policy(&path).unwrap().with_mode(ActionMode::Sample(3));
    let (mean, log_std) = p.distribution(&obs);
    let n = 4000;
    let z: Vec<f64> = (0..n)
        .map(|_| {
            let a = f64::from(p.act(&obs)[0]).clamp(-1.0 + 1e-7, 1.0 - 1e-7);
            (a.atanh() - f64::from(mean[0])) / f64::from(log_std[0]).exp()
        })
        .collect();
    let m = z.iter().sum::<f64>() / n as f64;
    let var = z.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / n as f64;
    assert!(m.abs() < 0.08 && (var - 1.0).abs() < 0.1, "standardised samples: mean {m}, variance {var}");

    // Reset with the same episode seed replays the same actions; another episode seed gives others.
    p.reset(11);
    let first: Vec<Vec<f32>> = (0..5).map(|_| p.act(&obs)).collect();
    p.reset(12);
    let other: Vec<Vec<f32>> = (0..5).map(|_| p.act(&obs)).collect();
    p.reset(11);
    let again: Vec<Vec<f32>> = (0..5).map(|_| p.act(&obs)).collect();
    assert_eq!(first, again);
    assert_ne!(first, other);
}

/// `sample:SEED:SCALE` draws the same noise as `sample:SEED`, times SCALE; a scale of 1 is `sample:SEED`.
#[test]
fn a_scaled_sample_moves_the_same_noise_scale_times_as_far_from_the_mean() {
    assert_eq!("sample:4:2.5".parse::<ActionMode>(), Ok(ActionMode::ScaledSample { seed: 4, scale: 2.5 }));
    assert_eq!("sample:4:1".parse::<ActionMode>(), Ok(ActionMode::Sample(4)));
    assert_eq!(ActionMode::ScaledSample { seed: 4, scale: 0.5 }.to_string().parse::<ActionMode>(), Ok(ActionMode::ScaledSample { seed: 4, scale: 0.5 }));
    for bad in ["sample:4:0", "sample:4:-1", "sample:4:nan", "sample:4:inf", "sample:4:x", "sample:x:2"] {
        let e = bad.parse::<ActionMode>().unwrap_err().to_string();
        assert!(e.contains(bad) && !e.contains('\n'), "{e}");
    }

    let dir = tempfile::tempdir().unwrap();
    let (_, _, path) = saved_small_sac(dir.path());
    let obs = [0.3f32, -0.7, 1.5];
    let mut plain = load_policy(&path).unwrap().with_mode(ActionMode::Sample(3));
    let mut scaled = load_policy(&path).unwrap().with_mode(ActionMode::ScaledSample { seed: 3, scale: 0.5 });
    let (mean, _) = plain.distribution(&obs);
    plain.reset(11);
    scaled.reset(11);
    for _ in 0..200 {
        let (a, b) = (plain.act(&obs), scaled.act(&obs));
        for i in 0..a.len() {
            // SAC acts tanh(u): compare the deviations of u from the mean.
            let (da, db) = (f64::from(a[i]).clamp(-1.0 + 1e-7, 1.0 - 1e-7).atanh() - f64::from(mean[i]), f64::from(b[i]).atanh() - f64::from(mean[i]));
            if a[i].abs() < 0.999 {
                assert!((db - 0.5 * da).abs() < 1e-3 * (1.0 + da.abs()), "deviation {db} is not half of {da}");
            }
        }
    }
    assert_eq!(scaled.name(), "sac-sample-x0.5");
}

#[test]
fn sac_target_entropy_defaults_to_minus_the_action_dimension_and_is_checked() {
    let with = parse_config("behaviors:\n  b:\n    trainer_type: sac\n    hyperparameters: {target_entropy: 1.0}\n", "x.yaml").unwrap();
    let Trainer::Sac(h) = &with.trainer else { unreachable!() };
    assert_eq!(h.target_entropy, Some(1.0));
    let without = parse_config("behaviors:\n  b:\n    trainer_type: sac\n", "x.yaml").unwrap();
    let Trainer::Sac(h) = &without.trainer else { unreachable!() };
    assert_eq!(h.target_entropy, None, "SB3's auto target, -action_dim");
    // Checkpoints of configs without the key keep their bytes: the key is not written.
    assert!(!serde_json::to_string(&without).unwrap().contains("target_entropy"));
    let bad = magscan_policy::sac::SacHyperparameters { target_entropy: Some(f64::NAN), ..Default::default() };
    assert!(bad.validate().unwrap_err().to_string().contains("target_entropy"));
}

#[test]
fn env_settings_reward_overrides_the_paper_constants_and_names_bad_keys() {
    let text = "behaviors:\n  b:\n    trainer_type: ppo\nenv_settings:\n  reward: {out_of_bounds_penalty: -2.0}\n";
    let b = parse_config(text, "x.yaml").unwrap();
    let reward = b.env_settings.reward.expect("reward section read");
    assert_eq!(reward.out_of_bounds_penalty, -2.0);
    assert_eq!(reward.idle_penalty, sim_core::env::RewardConfig::default().idle_penalty, "other constants stay the paper's");
    let bad = "behaviors:\n  b:\n    trainer_type: ppo\nenv_settings:\n  reward: {out_of_bound_penalty: -2.0}\n";
    let e = parse_config(bad, "x.yaml").unwrap_err().to_string();
    assert!(e.contains("out_of_bound_penalty") && !e.contains('\n'), "{e}");
}

#[test]
fn env_settings_stomachs_give_each_environment_its_shape_and_bad_lists_are_errors() {
    let config = |settings: &str| format!("behaviors:\n  b:\n    trainer_type: ppo\nenv_settings: {settings}\n");
    let b = parse_config(&config("{num_envs: 4, stomachs: [builtin, \"builtin:101\"]}"), "x.yaml").unwrap();
    let envs = magscan_policy::commands::capsule_envs(&sim_core::env::EnvConfig::default(), &b.env_settings).unwrap();
    let shapes: Vec<_> = envs.iter().map(|e| e.world().mesh().vertices.clone()).collect();
    assert_eq!(shapes[0], shapes[2], "environment 2 cycles back to the first shape");
    assert_ne!(shapes[0], shapes[1]);

    let e = parse_config(&config("{num_envs: 1, stomachs: [builtin, builtin]}"), "x.yaml").unwrap_err().to_string();
    assert!(e.contains("stomachs") && e.contains("num_envs"), "{e}");
    let b = parse_config(&config("{num_envs: 1, stomachs: [missing.obj]}"), "x.yaml").unwrap();
    let Err(e) = magscan_policy::commands::capsule_envs(&sim_core::env::EnvConfig::default(), &b.env_settings) else { panic!("a missing mesh file") };
    let e = format!("{e:#}");
    assert!(e.contains("missing.obj") && !e.contains('\n'), "{e}");
}

// ---------------------------------------------------------------------------------------------------------
// Exact resume: a run killed with SIGKILL and resumed from its checkpoint ends with the same bytes.
// The killed run is this test binary itself, started again as a child (`child_training_run`).
// ---------------------------------------------------------------------------------------------------------

/// Env var that makes `child_training_run` train: `ALGO:OUT_DIR`.
const CHILD_RUN_VAR: &str = "MAGSCAN_TEST_CHILD_RUN";

/// Small Pendulum configs whose checkpoints fall mid-rollout (PPO) and mid-episode (both).
fn resume_config(algo: &str) -> magscan_policy::config::Behavior {
    let text = match algo {
        "sac" => "behaviors:\n  p:\n    trainer_type: sac\n    hyperparameters: {batch_size: 64, buffer_size: 10000, learning_rate: 1.0e-3, buffer_init_steps: 200}\n    network_settings: {hidden_units: 32, num_layers: 2, activation: relu, normalize: true}\n    max_steps: 5000\n    summary_freq: 500\n    checkpoint_interval: 1100\nenv_settings: {num_envs: 2, seed: 3}\n",
        // ML-Agents' order, the updates made while the environments step (a checkpoint can fall between).
        "sac_overlap" => "behaviors:\n  p:\n    trainer_type: sac\n    hyperparameters: {batch_size: 64, buffer_size: 10000, learning_rate: 1.0e-3, buffer_init_steps: 200, concurrent_actor_update: true, overlap_env_steps: true}\n    network_settings: {hidden_units: 32, num_layers: 2, activation: relu, normalize: true}\n    max_steps: 5000\n    summary_freq: 500\n    checkpoint_interval: 1100\nenv_settings: {num_envs: 2, seed: 3}\n",
        // The hand-fused SAC learner (magscan_policy::fused_sac) in ML-Agents' order, overlapping the env steps.
        "sac_fused" => "behaviors:\n  p:\n    trainer_type: sac\n    hyperparameters: {batch_size: 64, buffer_size: 10000, learning_rate: 1.0e-3, buffer_init_steps: 200, concurrent_actor_update: true, overlap_env_steps: true, fused_learner: true}\n    network_settings: {hidden_units: 32, num_layers: 2, activation: relu, normalize: true}\n    max_steps: 5000\n    summary_freq: 500\n    checkpoint_interval: 1100\nenv_settings: {num_envs: 2, seed: 3}\n",
        // The capsule task with 400-step episodes, so episodes end and restart on reused worlds.
        "ppo_capsule" => "behaviors:\n  p:\n    trainer_type: ppo\n    hyperparameters: {batch_size: 64, buffer_size: 512, learning_rate: 1.0e-3, num_epoch: 2}\n    network_settings: {hidden_units: 32, num_layers: 2, normalize: true}\n    max_steps: 4000\n    time_horizon: 64\n    summary_freq: 500\n    checkpoint_interval: 1700\nenv_settings: {num_envs: 2, seed: 5}\n",
        // The hand-fused learner (magscan_policy::fused), with SB3's tanh and gradient clipping.
        "ppo_fused" => "behaviors:\n  p:\n    trainer_type: ppo\n    hyperparameters: {batch_size: 64, buffer_size: 512, learning_rate: 1.0e-3, num_epoch: 3, max_grad_norm: 0.5, fused_learner: true}\n    network_settings: {hidden_units: 32, num_layers: 2, normalize: true, activation: tanh}\n    max_steps: 40000\n    time_horizon: 64\n    summary_freq: 2000\n    checkpoint_interval: 3300\nenv_settings: {num_envs: 2, seed: 3}\n",
        _ => "behaviors:\n  p:\n    trainer_type: ppo\n    hyperparameters: {batch_size: 64, buffer_size: 512, learning_rate: 1.0e-3, num_epoch: 3}\n    network_settings: {hidden_units: 32, num_layers: 2, normalize: true}\n    max_steps: 40000\n    time_horizon: 64\n    summary_freq: 2000\n    checkpoint_interval: 3300\nenv_settings: {num_envs: 2, seed: 3}\n",
    };
    parse_config(text, "test").unwrap()
}

fn train_pendulum(algo: &str, out: &Path, resume: Option<PathBuf>) -> trainer::TrainSummary {
    let b = resume_config(algo);
    if algo == "ppo_capsule" {
        let config = sim_core::env::EnvConfig { max_steps: 400, observation: sim_core::env::ObsSet::Extended, ..Default::default() };
        let envs = magscan_policy::commands::capsule_envs(&config, &b.env_settings).unwrap();
        let opts = TrainOptions { out_dir: out.to_path_buf(), resume, init_from: None, env_kind: "capsule".into(), obs_set: "extended".into(), progress: false, track_coverage: true };
        return trainer::train(envs, &b, &opts).unwrap();
    }
    let opts = TrainOptions { out_dir: out.to_path_buf(), resume, init_from: None, env_kind: "pendulum".into(), obs_set: "pendulum".into(), progress: false, track_coverage: false };
    trainer::train(vec![Pendulum::new(); b.env_settings.num_envs], &b, &opts).unwrap()
}

/// Not a test on its own: the child process of the resume tests (skips unless `CHILD_RUN_VAR` is set).
#[test]
#[ignore]
fn child_training_run() {
    let Ok(spec) = std::env::var(CHILD_RUN_VAR) else { return };
    let (algo, out) = spec.split_once(':').unwrap();
    train_pendulum(algo, Path::new(out), None);
}

/// Trains `algo` in a child process, SIGKILLs it once a checkpoint exists (at a random moment after
/// that), resumes in-process, and compares the result with an uninterrupted run.
fn killed_and_resumed_equals_uninterrupted(algo: &str) {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    let whole_summary = train_pendulum(algo, &whole, None);

    let split = dir.path().join("split");
    let ckpt = split.join(trainer::CHECKPOINT_FILE);
    // Kills the child `delay_ms` after its first checkpoint; whether it was still running then.
    let kill_after = |delay_ms: u64| -> bool {
        let _ = std::fs::remove_dir_all(&split);
        let mut child = std::process::Command::new(std::env::current_exe().unwrap())
            .args(["--exact", "child_training_run", "--ignored", "--nocapture", "--test-threads", "1"])
            .env(CHILD_RUN_VAR, format!("{algo}:{}", split.display()))
            .stdout(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let t0 = std::time::Instant::now();
        while !ckpt.exists() {
            assert!(t0.elapsed() < std::time::Duration::from_secs(120), "the child never wrote a checkpoint");
            assert!(child.try_wait().unwrap().is_none(), "the child ended before its first checkpoint");
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        !split.join(trainer::POLICY_FILE).exists()
    };
    // A random moment after the first checkpoint; on a machine fast enough to finish the run within it
    // (the fused PPO learner on an AVX-512 Zen 5 did, stop 29), again right after the checkpoint.
    let killed = kill_after(u64::from(std::process::id() % 7) * 30) || kill_after(0);
    assert!(killed, "the child finished before it was killed; the test proves nothing");
    let at = Checkpoint::load(&ckpt).unwrap();
    assert!(at.has_train_state() && at.meta.step > 0 && at.meta.step < whole_summary.steps, "killed at step {}", at.meta.step);
    // Control: the same checkpoint without its training state (the pre-exact-resume behaviour) gives
    // another policy, so the comparison below can fail.
    let control = dir.path().join("control");
    std::fs::create_dir_all(&control).unwrap();
    at.policy_only().save(&control.join("from.safetensors")).unwrap();
    train_pendulum(algo, &control, Some(control.join("from.safetensors")));
    assert!(std::fs::read(control.join(trainer::POLICY_FILE)).unwrap() != std::fs::read(whole.join(trainer::POLICY_FILE)).unwrap());

    let resumed = train_pendulum(algo, &split, Some(ckpt));
    assert_eq!(resumed.steps, whole_summary.steps);
    let a = std::fs::read(whole.join(trainer::POLICY_FILE)).unwrap();
    let b = std::fs::read(split.join(trainer::POLICY_FILE)).unwrap();
    assert!(a == b, "{algo}: the run resumed from step {} differs from the uninterrupted one", at.meta.step);
    // The progress CSV too: rows written after the checkpoint by the killed run are replaced.
    let csv = |d: &Path| std::fs::read_to_string(d.join(trainer::CSV_FILE)).unwrap();
    assert_eq!(csv(&whole), csv(&split), "{algo}: progress.csv differs");
}

#[test]
fn exact_resume_sac_after_sigkill_equals_the_uninterrupted_run() {
    killed_and_resumed_equals_uninterrupted("sac");
}

#[test]
fn exact_resume_sac_with_updates_overlapping_the_env_steps_equals_the_uninterrupted_run() {
    killed_and_resumed_equals_uninterrupted("sac_overlap");
}

#[test]
fn exact_resume_fused_sac_after_sigkill_equals_the_uninterrupted_run() {
    killed_and_resumed_equals_uninterrupted("sac_fused");
}

#[test]
fn exact_resume_ppo_after_sigkill_equals_the_uninterrupted_run() {
    killed_and_resumed_equals_uninterrupted("ppo");
}

#[test]
fn exact_resume_fused_ppo_after_sigkill_equals_the_uninterrupted_run() {
    killed_and_resumed_equals_uninterrupted("ppo_fused");
}

/// The capsule world is rebuilt by resetting with the episode's seed and replaying its actions; this
/// holds only if a reused world (after earlier episodes) steps exactly like a fresh one.
#[test]
fn exact_resume_on_the_capsule_task_rebuilds_the_episodes_in_progress() {
    killed_and_resumed_equals_uninterrupted("ppo_capsule");
}

/// Env var that makes `child_saving_loop` save a checkpoint over and over to this path.
const CHILD_SAVE_VAR: &str = "MAGSCAN_TEST_CHILD_SAVE";

/// A SAC checkpoint with a full 1M-transition replay buffer (≈ 36 MB, so a save takes long enough to be
/// killed in the middle).
fn big_checkpoint() -> Checkpoint {
    let text = "behaviors:\n  p:\n    trainer_type: sac\n    hyperparameters: {batch_size: 64, buffer_size: 1000000}\n    network_settings: {hidden_units: 32, num_layers: 2}\n";
    let b = parse_config(text, "test").unwrap();
    let Trainer::Sac(h) = &b.trainer else { unreachable!() };
    let mut sac = Sac::new(&b, h, 3, 1, 7);
    sac.fill_random(1_000_000);
    sac.checkpoint(meta(&b))
}

/// Not a test on its own: saves a big checkpoint in a loop until killed.
#[test]
#[ignore]
fn child_saving_loop() {
    let Ok(path) = std::env::var(CHILD_SAVE_VAR) else { return };
    let ck = big_checkpoint();
    loop {
        ck.save(Path::new(&path)).unwrap();
    }
}

#[test]
fn a_sigkill_during_a_checkpoint_save_leaves_the_previous_checkpoint_intact() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("checkpoint.safetensors");
    let expected = big_checkpoint();
    let tmp = dir.path().join("checkpoint.safetensors.tmp");
    let mut killed_mid_save = 0;
    // Kill moments sweep 0-200 ms after a completed save until two kills have landed inside a write.
    for round in 0..40u64 {
        if killed_mid_save >= 2 {
            break;
        }
        let _ = std::fs::remove_file(&tmp);
        let mut child = std::process::Command::new(std::env::current_exe().unwrap())
            .args(["--exact", "child_saving_loop", "--ignored", "--test-threads", "1"])
            .env(CHILD_SAVE_VAR, &path)
            .stdout(std::process::Stdio::null())
            .spawn()
            .unwrap();
        // Wait for a save of this round to have completed (the file's mtime moves), then kill at a
        // moment that varies per round, inside the next save's serialisation or its write.
        let before = std::fs::metadata(&path).and_then(|m| m.modified()).ok();
        let t0 = std::time::Instant::now();
        while std::fs::metadata(&path).and_then(|m| m.modified()).ok() == before {
            assert!(t0.elapsed() < std::time::Duration::from_secs(60), "the child never saved");
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        std::thread::sleep(std::time::Duration::from_millis((5 + 37 * round) % 200));
        child.kill().unwrap();
        child.wait().unwrap();
        killed_mid_save += usize::from(tmp.exists());
        let loaded = Checkpoint::load(&path).unwrap_or_else(|e| panic!("round {round}: {e:#}"));
        assert!(loaded.tensors == expected.tensors, "round {round}: tensors differ");
        // (Parameter ids are drawn per process, so the state JSON is compared by its presence.)
        assert!(loaded.has_train_state() && loaded.blobs.keys().eq(expected.blobs.keys()), "round {round}");
    }
    assert!(killed_mid_save > 0, "no kill landed during a save (a temporary file left behind); the test proves nothing");
}

#[test]
fn run_wall_time_sums_the_segments_of_training_txt_and_curves_draw_by_steps_and_wall() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    std::fs::create_dir_all(&run).unwrap();
    std::fs::write(
        run.join(trainer::TRAINING_LOG_FILE),
        "1000 steps (1000 this run) in 10.0 s, 100 env-steps/s; interrupted; checkpoint checkpoint.safetensors\ncpu: x\n3000 steps (2000 this run) in 30.5 s, 66 env-steps/s; done; policy policy.safetensors\n",
    )
    .unwrap();
    assert_eq!(magscan_policy::plots::run_wall_time(&run).unwrap(), (40.5, 3000.0));
    std::fs::write(run.join(trainer::CSV_FILE), format!("{}\n1000,-5,,,,,,,,1.0,,,\n3000,-2,,,,,,,,3.0,,,\n", trainer::CSV_COLUMNS.join(","))).unwrap();
    let out = dir.path().join("curves");
    magscan_policy::plots::plot_runs_by_steps_and_wall(&[("a".into(), run.clone())], &["cumulative_reward", "coverage_150"], &out).unwrap();
    for f in ["cumulative_reward_by_steps.png", "cumulative_reward_by_wall.png", "coverage_150_by_wall.png"] {
        assert!(out.join(f).exists(), "{f}");
    }
    std::fs::write(run.join(trainer::TRAINING_LOG_FILE), "nothing useful\n").unwrap();
    assert!(magscan_policy::plots::run_wall_time(&run).unwrap_err().to_string().contains("this run"));
}

#[test]
fn learner_flop_counts_match_a_hand_count() {
    // Table I networks, paper observation (13) and 2 actions, batch 512: actor 13·128 + 128·128 + 128·4 =
    // 18,560 weights, a critic 15·128 + 128·128 + 128 = 18,432. SAC: 4 actor passes (target forward,
    // actor step forward + backward) and 12 critic passes (2 target, 6 critic step, 4 actor step: forward
    // and the input gradients, the critics' weights being frozen there).
    let (a, c) = (2.0 * 512.0 * 18_560.0, 2.0 * 512.0 * 18_432.0);
    assert_eq!(magscan_policy::commands::sac_update_flops(512, 13, 2, 128, 2), 4.0 * a + 12.0 * c);
    assert_eq!(4.0 * a + 12.0 * c, 302_514_176.0);
    // PPO: actor (13 → 2) and critic (13 → 1) forward + backward.
    let (pa, pc) = (2.0 * 512.0 * 18_304.0, 2.0 * 512.0 * 18_176.0);
    assert_eq!(magscan_policy::commands::ppo_minibatch_flops(512, 13, 2, 128, 2), 3.0 * (pa + pc));
}

#[test]
fn a_capsule_run_writes_the_world_it_trained_in_and_it_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let world = sim_core::world::WorldConfig {
        stomach: "family:*".into(),
        actuator: sim_core::actuator::ActuatorConfig { lift_gain_s: 4.0, ..sim_core::world::default_actuator() },
        ..Default::default()
    };
    magscan_policy::commands::write_world(dir.path(), false, &world).unwrap();
    let text = std::fs::read_to_string(dir.path().join("world.yaml")).unwrap();
    assert!(text.starts_with("# The world this run trained in"), "{text}");
    let back: sim_core::world::WorldConfig = serde_norway::from_str(&text).unwrap();
    assert_eq!(back, world);
    magscan_policy::commands::write_world(dir.path(), true, &world).unwrap();
    assert!(dir.path().join("world.resumed.yaml").exists() && dir.path().join("world.yaml").exists());
}

/// DAgger with the planner as the teacher (`magscan imitate`): round 0 is the planner's own episode, the
/// policy file loads as a PPO policy on the run's observation set and acts within [-1, 1], and the same
/// run gives the same bytes (the planner's parallel candidates are deterministic).
#[test]
fn imitation_is_deterministic_and_writes_a_ppo_policy_on_its_observation_set() {
    use magscan_policy::imitation::{imitate, policy_path, ImitationOptions, StudentHead, Teacher};
    use sim_core::env::{EnvConfig, ObsSet};
    let text = "behaviors:\n  capsule:\n    trainer_type: ppo\n    network_settings: {hidden_units: 16, num_layers: 2, normalize: true, activation: swish}\nenv_settings:\n  num_envs: 2\n  seed: 3\n  stomachs: [builtin, \"family:*\"]\n";
    let behavior = parse_config(text, "test").unwrap();
    let env = EnvConfig { observation: ObsSet::Relative, max_steps: 20, ..EnvConfig::default() };
    let run = |name: &str| {
        let out = std::env::temp_dir().join(format!("magscan_imitation_{}_{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let rounds = imitate(&env, &behavior, &ImitationOptions { rounds: 2, episodes_per_round: 2, out: out.clone(), head: StudentHead::Regression, teacher: Teacher::Planner }).unwrap();
        let bytes = std::fs::read(policy_path(&out)).unwrap();
        (out, rounds, bytes)
    };
    let (out, rounds, bytes) = run("a");
    assert_eq!(rounds.len(), 2);
    assert_eq!((rounds[0].driver, rounds[1].driver), ("planner", "student"));
    assert_eq!((rounds[0].pairs, rounds[1].pairs), (40, 80), "one pair per control step");
    assert!(rounds[0].coverage_60 > 0.0 && rounds.iter().all(|r| r.loss.is_finite()));
    let csv = std::fs::read_to_string(out.join("progress.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    let mut policy = load_policy(policy_path(&out)).unwrap();
    assert_eq!((policy.obs_set(), policy.algo()), ("relative", "ppo"));
    let mut capsule = sim_core::env::CapsuleEnv::new(env.clone()).unwrap();
    let obs = sim_core::env::Environment::reset(&mut capsule, 9);
    let action = policy.act(&obs);
    assert!(action.len() == 2 && action.iter().all(|a| (-1.0..=1.0).contains(a)), "{action:?}");
    assert_eq!(run("b").2, bytes, "the same run gives the same policy bytes");
    let refused = imitate(&env, &behavior, &ImitationOptions { rounds: 0, episodes_per_round: 2, out: out.clone(), head: StudentHead::Regression, teacher: Teacher::Planner }).unwrap_err().to_string();
    assert!(refused.contains("--rounds") && !refused.contains('\n'), "{refused}");
    let mut waypoints = behavior.clone();
    waypoints.env_settings.waypoint_hold_steps = 5;
    let refused = imitate(&env, &waypoints, &ImitationOptions { rounds: 1, episodes_per_round: 1, out: out.clone(), head: StudentHead::Regression, teacher: Teacher::Planner }).unwrap_err().to_string();
    assert!(refused.contains("waypoint_hold_steps") && !refused.contains('\n'), "{refused}");
}

/// The classifier student (`magscan imitate --student classes`): the planner's actions fall into 16 headings
/// (its actions at rest into none), the policy file is a `dagger_classes` policy whose mean action is one of
/// its classes, sampling draws classes, each decision is held for the planner's replanning interval, no action
/// takes the magnet farther out of the planner's workspace, the same run gives the same bytes, and an unknown
/// student or an observation without the stomach's frame is refused in one line.
#[test]
fn imitation_with_a_classifier_student_acts_on_one_of_its_classes() {
    use magscan_policy::imitation::{class_actions, class_of, heading_allowed, imitate, policy_path, within_workspace, ImitationOptions, StudentHead, Teacher, CLASSES_ALGO, CLASS_DIRECTIONS};
    use sim_core::env::{EnvConfig, ObsSet};
    let classes = class_actions();
    assert_eq!(classes.len(), CLASS_DIRECTIONS);
    assert_eq!((class_of(&[1.0, 0.0]), class_of(&[0.0, 1.0]), class_of(&[-1.0, -0.01]), class_of(&[0.0, -1.0])), (Some(0), Some(4), Some(8), Some(12)));
    assert_eq!((class_of(&[0.3, 0.3]), class_of(&[0.0, 0.0])), (None, None), "an action at rest is no heading");
    assert_eq!(class_of(&[0.99, -0.05]), Some(0), "headings wrap around");
    let text = "behaviors:\n  capsule:\n    trainer_type: ppo\n    network_settings: {hidden_units: 16, num_layers: 2, normalize: true, activation: swish}\nenv_settings:\n  num_envs: 2\n  seed: 3\n  stomachs: [builtin, \"family:*\"]\n";
    let behavior = parse_config(text, "test").unwrap();
    let env = EnvConfig { observation: ObsSet::Frontier, max_steps: 20, ..EnvConfig::default() };
    let run = |name: &str| {
        let out = std::env::temp_dir().join(format!("magscan_imitation_classes_{}_{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let rounds = imitate(&env, &behavior, &ImitationOptions { rounds: 2, episodes_per_round: 2, out: out.clone(), head: StudentHead::Classes, teacher: Teacher::Planner }).unwrap();
        (out.clone(), rounds, std::fs::read(policy_path(&out)).unwrap())
    };
    let (out, rounds, bytes) = run("a");
    assert!(rounds[1].pairs <= 80, "at most one pair per control step");
    assert!(rounds.iter().all(|r| r.loss.is_finite() && r.accuracy.is_some_and(|a| (0.0..=1.0).contains(&a))), "{rounds:?}");
    let policy = load_policy(policy_path(&out)).unwrap();
    assert_eq!((policy.obs_set(), policy.algo()), ("frontier", CLASSES_ALGO));
    let mut capsule = sim_core::env::CapsuleEnv::new(env.clone()).unwrap();
    let obs = sim_core::env::Environment::reset(&mut capsule, 9);
    let p = policy.class_probabilities(&obs).unwrap();
    assert!(p.len() == classes.len() && (p.iter().sum::<f32>() - 1.0).abs() < 1e-5, "{p:?}");
    let best = p.iter().enumerate().fold(0, |b, (i, &q)| if q > p[b] { i } else { b });
    let mut mean = policy.clone();
    assert_eq!(mean.act(&obs), classes[best].to_vec(), "the mean action is the most likely class");
    let mut sampled = policy.with_mode(ActionMode::Sample(4));
    let later = sim_core::env::Environment::step(&mut capsule, &[1.0, 0.0]).obs;
    for _ in 0..4 {
        sampled.reset(7);
        let first = sampled.act(&obs);
        assert!(classes.iter().any(|c| c.as_slice() == first.as_slice()), "{first:?} is a class");
        for _ in 1..sim_core::planner::DEFAULT_REPLAN_STEPS {
            assert_eq!(sampled.act(&later), first, "a decision is held as long as the planner holds its plans");
        }
    }
    // Beyond the workspace's +x edge (the footprint grown by the sweep margin), no action moves the magnet
    // farther along +x, held or new (the headings across x have a rounding residue of ~1e-17 along it).
    use sim_core::env::layout;
    let mut outside = obs.clone();
    outside[layout::MAGNET_IN_STOMACH.start] = outside[layout::EXTENT.start] + sim_core::baselines::SWEEP_MARGIN_M as f32 + 0.01;
    assert!(!heading_allowed(&outside, &[1.0, 0.0]) && heading_allowed(&outside, &[-1.0, 0.0]) && heading_allowed(&outside, &[0.0, 1.0]));
    assert_eq!(within_workspace(&outside, &[0.6, -0.8]), vec![0.0, -0.8]);
    for seed in 0..8 {
        sampled.reset(seed);
        let a = sampled.act(&outside);
        assert!(a[0] < 1.0e-6, "a new decision: {a:?}");
        sampled.reset(seed);
        sampled.act(&obs);
        assert!(sampled.act(&outside)[0] < 1.0e-6, "a held decision");
    }
    assert_eq!(run("b").2, bytes, "the same run gives the same policy bytes");
    let refused = "tree".parse::<StudentHead>().unwrap_err().to_string();
    assert!(refused.contains("tree") && !refused.contains('\n'), "{refused}");
    let extended = EnvConfig { observation: ObsSet::Extended, ..env.clone() };
    let refused = imitate(&extended, &behavior, &ImitationOptions { rounds: 1, episodes_per_round: 1, out: out.clone(), head: StudentHead::Classes, teacher: Teacher::Planner }).unwrap_err().to_string();
    assert!(refused.contains("stomach-frame") && !refused.contains('\n'), "{refused}");
}

/// Expert iteration (`magscan imitate --teacher search --from POLICY`): the search on the student's own samples
/// drives every round, and round 0's episodes are exactly the search on the starting policy's samples run
/// directly; every control step is taught; the student keeps the starting policy's log σ and normaliser while
/// its network moves; the same run gives the same bytes; a starting policy of another observation set, no
/// samples or the classifier head are refused in one line.
#[test]
fn expert_iteration_fits_the_search_on_the_students_own_samples() {
    use magscan_policy::imitation::{imitate, policy_path, ImitationOptions, StudentHead, Teacher};
    use sim_core::env::{EnvConfig, ObsSet};
    use sim_core::planner::{PlannerConfig, PolicySearch};
    let text = "behaviors:\n  capsule:\n    trainer_type: ppo\n    network_settings: {hidden_units: 16, num_layers: 2, normalize: true, activation: swish}\nenv_settings:\n  num_envs: 2\n  seed: 3\n  stomachs: [builtin, \"family:*\"]\n";
    let behavior = parse_config(text, "test").unwrap();
    let env = EnvConfig { observation: ObsSet::Relative, max_steps: 20, ..EnvConfig::default() };
    let dir = |name: &str| {
        let out = std::env::temp_dir().join(format!("magscan_expert_iteration_{}_{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        out
    };
    // A PPO policy on the relative observation to start from (one round of DAgger on the planner).
    let start_dir = dir("start");
    imitate(&env, &behavior, &ImitationOptions { rounds: 1, episodes_per_round: 1, out: start_dir.clone(), head: StudentHead::Regression, teacher: Teacher::Planner }).unwrap();
    let from = policy_path(&start_dir);
    let search = |proposals| Teacher::Search { from: from.clone(), proposals };
    let run = |name: &str| {
        let out = dir(name);
        let rounds = imitate(&env, &behavior, &ImitationOptions { rounds: 2, episodes_per_round: 2, out: out.clone(), head: StudentHead::Regression, teacher: search(3) }).unwrap();
        let bytes = std::fs::read(policy_path(&out)).unwrap();
        (out, rounds, bytes)
    };
    let (out, rounds, bytes) = run("a");
    assert_eq!((rounds[0].driver, rounds[1].driver), ("search", "search"));
    assert_eq!((rounds[0].pairs, rounds[1].pairs), (40, 80), "every control step is taught");
    // Round 0 is the search on the starting policy's samples 0..3, episode g on training environment g from seed g.
    let start = load_policy(&from).unwrap();
    let mut direct = 0.0;
    for g in 0..2 {
        let mut world = magscan_policy::commands::capsule_envs_range(&env, &behavior.env_settings, g..g + 1).unwrap().remove(0);
        let samples = (0..3).map(|k| Box::new(start.clone().with_mode(ActionMode::Sample(k))) as Box<dyn Policy>).collect();
        let mut s = PolicySearch::new(PlannerConfig::default(), samples).unwrap();
        direct += sim_core::rollout::run_search_episode(&mut world, &mut s, g as u64, |_| {}).final_coverage / 2.0;
    }
    assert!((rounds[0].coverage_150 - direct).abs() < 1e-9, "round 0 {} against the search run directly {direct}", rounds[0].coverage_150);
    let (before, after) = (Checkpoint::load(&from).unwrap(), Checkpoint::load(&policy_path(&out)).unwrap());
    assert_eq!(after.norm, before.norm, "the normaliser is the starting policy's");
    assert_eq!(after.get("actor.log_std", &[2]).unwrap(), before.get("actor.log_std", &[2]).unwrap());
    let moved = squared_distance(&network_tensors(&from), &network_tensors(&policy_path(&out)));
    assert!(moved > 0.0, "the student was fitted");
    assert_eq!(load_policy(policy_path(&out)).unwrap().algo(), "ppo");
    assert_eq!(run("b").2, bytes, "the same run gives the same policy bytes");
    let one_line = |opts: ImitationOptions, env: &EnvConfig, needle: &str| {
        let refused = imitate(env, &behavior, &opts).unwrap_err().to_string();
        assert!(refused.contains(needle) && !refused.contains('\n'), "{refused}");
    };
    let opts = |teacher, head| ImitationOptions { rounds: 1, episodes_per_round: 1, out: dir("refused"), head, teacher };
    one_line(opts(search(0), StudentHead::Regression), &env, "--proposal-count");
    one_line(opts(search(2), StudentHead::Classes), &env, "--student mse");
    one_line(opts(search(2), StudentHead::Regression), &EnvConfig { observation: ObsSet::Extended, ..env.clone() }, "observes `relative`");
    let missing = Teacher::Search { from: start_dir.join("none.safetensors"), proposals: 2 };
    one_line(opts(missing, StudentHead::Regression), &env, "--from");
    assert!(!std::env::temp_dir().join(format!("magscan_expert_iteration_{}_refused", std::process::id())).exists(), "a refused run writes nothing");
    for name in ["start", "a", "b"] {
        dir(name); // removes it
    }
}

/// The actor's and critic's tensors of a policy file, by name.
fn network_tensors(policy: &Path) -> Vec<(String, Vec<f32>)> {
    let ck = Checkpoint::load(policy).unwrap();
    ck.tensors.iter().filter(|(k, _)| k.starts_with("actor") || k.starts_with("critic")).map(|(k, (_, v))| (k.clone(), v.clone())).collect()
}

fn squared_distance(a: &[(String, Vec<f32>)], b: &[(String, Vec<f32>)]) -> f64 {
    a.iter().zip(b).flat_map(|((ka, va), (kb, vb))| {
        assert_eq!(ka, kb);
        va.iter().zip(vb).map(|(x, y)| (f64::from(*x) - f64::from(*y)).powi(2))
    }).sum()
}

/// `magscan train --init-from POLICY`: a new run (step 0, its own CSV) that starts from the policy's
/// networks and trains them further; refused with a one-line error beside `--resume`, or for a policy
/// of another task or network shape.
#[test]
fn init_from_starts_a_new_run_from_the_policys_networks() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = resume_config("ppo");
    b.max_steps = 2048;
    let opts = |out: &str, init: Option<PathBuf>| TrainOptions {
        out_dir: dir.path().join(out),
        resume: None,
        init_from: init,
        env_kind: "pendulum".into(),
        obs_set: "pendulum".into(),
        progress: false,
        track_coverage: false,
    };
    let envs = || vec![Pendulum::new(); 2];
    let source = trainer::train(envs(), &b, &opts("source", None)).unwrap().policy_path;
    let start = network_tensors(&source);

    // Fewer steps than one rollout (256 per environment): no update, so the networks are the policy's.
    let mut idle = b.clone();
    idle.max_steps = 100;
    let s = trainer::train(envs(), &idle, &opts("idle", Some(source.clone()))).unwrap();
    assert_eq!(s.steps, 100, "a new run counts its steps from 0");
    assert_eq!(network_tensors(&s.policy_path), start);
    let fresh = trainer::train(envs(), &idle, &opts("idle_fresh", None)).unwrap();
    assert_ne!(network_tensors(&fresh.policy_path), start, "the fresh networks are the seed's, not the policy's");

    // Another seed's run, four updates long: fine-tuned, its networks have moved from the policy's but
    // stay far nearer them than the networks that seed trains from its own initialisation.
    let mut short = b.clone();
    short.env_settings.seed = 9;
    let tuned = network_tensors(&trainer::train(envs(), &short, &opts("tuned", Some(source.clone()))).unwrap().policy_path);
    let scratch = network_tensors(&trainer::train(envs(), &short, &opts("scratch", None)).unwrap().policy_path);
    let (moved, apart) = (squared_distance(&tuned, &start), squared_distance(&scratch, &start));
    assert!(moved > 0.0 && moved < apart / 10.0, "fine-tuned moved {moved:.3e}, trained from scratch {apart:.3e}");
    let csv = std::fs::read_to_string(dir.path().join("tuned/progress.csv")).unwrap();
    let first_row_step: u64 = csv.lines().nth(1).and_then(|row| row.split(',').next()).and_then(|v| v.parse().ok()).unwrap();
    assert!(first_row_step <= 2048, "the CSV is the new run's, from step 0: {csv}");

    // Refusals, each naming the problem.
    let mut both = opts("both", Some(source.clone()));
    both.resume = Some(source.clone());
    let e = trainer::train(envs(), &b, &both).unwrap_err().to_string();
    assert!(e.contains("--init-from") && e.contains("--resume") && !e.contains('\n'), "{e}");
    let mut other_task = opts("other_task", Some(source.clone()));
    other_task.obs_set = "extended".into();
    let e = trainer::train(envs(), &b, &other_task).unwrap_err().to_string();
    assert!(e.contains("observation set") && e.contains("policy.safetensors"), "{e}");
    let mut wider = b.clone();
    wider.network_settings.hidden_units = 64;
    let e = trainer::train(envs(), &wider, &opts("wider", Some(source.clone()))).unwrap_err().to_string();
    assert!(e.contains("network_settings") && !e.contains('\n'), "{e}");
    let sac = small_sac().0;
    let e = trainer::train(vec![Pendulum::new(); sac.env_settings.num_envs], &sac, &opts("sac", Some(source))).unwrap_err().to_string();
    assert!(e.contains("trained with ppo") && e.contains("sac"), "{e}");
}

/// Every file under `dir` with its bytes, in path order.
fn files_and_bytes(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files: Vec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).filter(|p| p.is_file()).map(|p| {
        let bytes = std::fs::read(&p).unwrap();
        (p, bytes)
    }).collect();
    files.sort();
    files
}

/// Regression: `magscan train` refused for its `--resume` or `--init-from` checkpoint wrote the config and
/// the command line into `--out` before the refusal, so a resumed run's `command.txt` named a command that
/// never ran and a refused new run left a directory behind.
#[test]
fn a_refused_start_leaves_the_run_directory_as_it_was() {
    use magscan_policy::commands::{train_env, EnvSpec};
    let dir = tempfile::tempdir().unwrap();
    let mut b = resume_config("ppo");
    b.max_steps = 100;
    let run = dir.path().join("run");
    let source = train_env(&EnvSpec::Pendulum, &b, &run, None, None, false, Some(("# the config", "magscan train ..."))).unwrap().policy_path;
    let before = files_and_bytes(&run);
    assert!(before.iter().any(|(p, _)| p.ends_with("command.txt")) && run.join("checkpoint.safetensors").is_file());

    let sac = small_sac().0;
    let checkpoint = run.join("checkpoint.safetensors");
    let e = train_env(&EnvSpec::Pendulum, &sac, &run, Some(&checkpoint), None, false, Some(("# sac", "magscan train --resume ..."))).unwrap_err();
    assert!(e.to_string().contains("trained with ppo"), "{e}");
    assert_eq!(files_and_bytes(&run), before, "a refused --resume changed the run's files");

    let mut wider = b.clone();
    wider.network_settings.hidden_units = 64;
    let fresh = dir.path().join("fresh");
    let e = train_env(&EnvSpec::Pendulum, &wider, &fresh, None, Some(&source), false, Some(("# wider", "magscan train --init-from ..."))).unwrap_err();
    assert!(e.to_string().contains("network_settings"), "{e}");
    assert!(!fresh.exists(), "a refused --init-from left {} behind", fresh.display());
}

/// `FILE.ensemble`: its members' average Gaussian; one member acts exactly as its checkpoint; bad files are
/// one-line errors naming the file, the line and the problem.
#[test]
fn an_ensemble_acts_on_its_members_average_gaussian() {
    let dir = tempfile::tempdir().unwrap();
    let (_, _, a) = saved_small_sac(dir.path());
    // A second member: the first with its output layer's biases moved (mean and log σ both change).
    let mut ck = Checkpoint::load(&a).unwrap();
    let last = (0..).take_while(|i| ck.tensors.contains_key(&format!("actor.layers.{i}.bias"))).last().unwrap();
    let name = format!("actor.layers.{last}.bias");
    let (shape, bias) = ck.tensors[&name].clone();
    ck.put(&name, shape, bias.iter().enumerate().map(|(i, v)| v + 0.3 + 0.1 * i as f32).collect());
    ck.save(&dir.path().join("b.safetensors")).unwrap();
    let write = |file: &str, text: &str| {
        let p = dir.path().join(file);
        std::fs::write(&p, text).unwrap();
        p
    };
    let obs = [0.3f32, -0.7, 1.5];

    let pair = load_policy(write("pair.ensemble", "# two members\np.safetensors\n\nb.safetensors  # moved biases\n")).unwrap();
    let (pa, pb) = (load_policy(&a).unwrap(), load_policy(dir.path().join("b.safetensors")).unwrap());
    let ((ma, la), (mb, lb)) = (pa.distribution(&obs), pb.distribution(&obs));
    let (m, l) = pair.distribution(&obs);
    for i in 0..m.len() {
        assert!((m[i] - (ma[i] + mb[i]) / 2.0).abs() < 1e-6, "mean {i}: {m:?} from {ma:?} and {mb:?}");
        assert!((l[i].exp() - (la[i].exp() + lb[i].exp()) / 2.0).abs() < 1e-5, "σ {i}: {l:?} from {la:?} and {lb:?}");
        assert!(ma[i] != mb[i], "the members differ");
    }
    assert_eq!(pair.action(&obs), m.iter().map(|v| v.tanh()).collect::<Vec<_>>(), "SAC squashes the average mean");
    assert_eq!((pair.members(), pair.name().as_str()), (2, "sac-ensemble2"));

    // An ensemble of one is its checkpoint, bit for bit, in both modes.
    let one = load_policy(write("one.ensemble", "p.safetensors\n")).unwrap();
    assert_eq!((one.members(), one.name()), (1, pa.name()));
    assert_eq!(one.distribution(&obs), pa.distribution(&obs));
    let (mut x, mut y) = (one.with_mode(ActionMode::Sample(3)), pa.clone().with_mode(ActionMode::Sample(3)));
    x.reset(11);
    y.reset(11);
    assert!((0..50).all(|_| x.act(&obs) == y.act(&obs)));

    let capsule = Path::new(env!("CARGO_MANIFEST_DIR")).join("trained/ppo/policy.safetensors");
    for (file, text, expect) in [
        ("empty.ensemble", "# nothing\n\n", vec!["empty.ensemble", "names no checkpoint"]),
        ("missing.ensemble", "p.safetensors\nnope.safetensors\n", vec!["missing.ensemble", "line 2", "nope.safetensors"]),
        ("mixed.ensemble", &format!("p.safetensors\n{}\n", capsule.display()), vec!["mixed.ensemble", "line 2", "ppo on capsule", "sac on pendulum"]),
        ("nested.ensemble", "p.safetensors\none.ensemble\n", vec!["nested.ensemble", "line 2", "members are checkpoints"]),
    ] {
        let e = load_policy(write(file, text)).unwrap_err().to_string();
        assert!(expect.iter().all(|w| e.contains(w)) && !e.contains('\n'), "{file}: {e}");
    }
    let e = load_policy(dir.path().join("absent.ensemble")).unwrap_err().to_string();
    assert!(e.contains("absent.ensemble") && e.contains("cannot read") && !e.contains('\n'), "{e}");
}

/// Waypoint actions (`env_settings.waypoint_hold_steps`): a policy trained on them, loaded by the one
/// factory and asked every control step (as `magscan eval` and policy_node ask), drives the velocity
/// environment through exactly the states its training environment stepped through, decision by decision;
/// and a set without the stomach's frame is refused with one line.
#[test]
fn a_waypoint_policy_acts_per_control_step_exactly_as_its_training_environment_stepped() {
    use magscan_policy::factory::PolicySpec;
    use sim_core::env::{CapsuleEnv, EnvConfig, Environment, ObsSet};
    let dir = tempfile::tempdir().unwrap();
    let text = "behaviors:\n  capsule:\n    trainer_type: ppo\n    network_settings: {hidden_units: 16, num_layers: 2, normalize: true, activation: swish}\n    max_steps: 40\nenv_settings:\n  num_envs: 1\n  seed: 5\n  waypoint_hold_steps: 5\n";
    let behavior = parse_config(text, "test").unwrap();
    let env = EnvConfig { observation: ObsSet::Relative, max_steps: 60, ..EnvConfig::default() };
    let envs = magscan_policy::commands::capsule_envs(&env, &behavior.env_settings).unwrap();
    let opts = TrainOptions {
        out_dir: dir.path().join("run"),
        resume: None,
        init_from: None,
        env_kind: "capsule".into(),
        obs_set: "relative".into(),
        progress: false,
        track_coverage: false,
    };
    let policy_file = trainer::train(envs, &behavior, &opts).unwrap().policy_path;
    let mode = ActionMode::Sample(3);

    // As trained: one environment step per decision.
    let mut decisions = magscan_policy::commands::capsule_envs(&env, &behavior.env_settings).unwrap().remove(0);
    let mut actor = load_policy(&policy_file).unwrap().with_mode(mode);
    actor.reset(11);
    let mut obs = decisions.reset(11);
    let mut trained = Vec::new();
    loop {
        let step = decisions.step(&actor.act(&obs));
        trained.push((decisions.world().magnet_position(), decisions.world().capsule_state().position, step.info.coverage_pct));
        obs = step.obs;
        if step.truncated || step.terminated {
            break;
        }
    }
    assert_eq!(trained.len(), 12, "60 control steps are 12 decisions of 5");

    // As acted: the velocity environment, asked every control step.
    let spec = PolicySpec::parse(policy_file.to_str().unwrap(), mode).unwrap();
    let mut control = CapsuleEnv::new(env.clone()).unwrap();
    let mut policy = spec.build(ObsSet::Relative, mode, control.world().mesh(), control.config().world.actuator.max_speed_mps).unwrap();
    assert!(policy.name().ends_with("-waypoint5"), "{}", policy.name());
    policy.reset(11);
    let mut obs = control.reset(11);
    let mut acted = Vec::new();
    for t in 1..=60 {
        let step = control.step(&policy.act(&obs));
        if t % 5 == 0 {
            acted.push((control.world().magnet_position(), control.world().capsule_state().position, step.info.coverage_pct));
        }
        obs = step.obs;
    }
    assert_eq!(acted, trained, "the same states, bit for bit");
    let moved = (trained[11].0 - trained[0].0).norm();
    assert!(moved > 0.005, "the magnet drove to its waypoints: {moved} m");

    let paper = EnvConfig { waypoint_hold_steps: 5, ..EnvConfig::default() };
    let e = format!("{:#}", CapsuleEnv::new(paper).err().expect("the paper observation has no stomach frame"));
    assert!(e.contains("waypoint") && e.contains("paper") && !e.contains('\n'), "{e}");
}
