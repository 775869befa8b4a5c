//! The distributed training loops (`magscan_policy::distributed`) over in-memory channels: synchronous
//! PPO with workers equals in-process PPO byte for byte; SAC runs asynchronously; a worker that dies
//! is dropped and the run goes on. The same loops over DDS, in several processes and network
//! namespaces, are tested in `nodes/train_nodes/tests`.

use std::path::Path;
use std::sync::mpsc;
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use magscan_msgs::{PolicyWeights, RolloutBatch};
use magscan_policy::config::{load_config, parse_config, Behavior};
use magscan_policy::distributed::{run_learner, run_worker, LearnerIo, LearnerOptions, Recv, Share, WorkerIo, WorkerOptions, EXTRA_COLUMNS};
use magscan_policy::pendulum::Pendulum;
use magscan_policy::trainer::{self, TrainOptions, CSV_COLUMNS};
use sim_core::env::Environment;

/// The learner's weights as a transient-local, depth-1 topic: every reader sees the newest.
#[derive(Default)]
struct WeightsBus {
    latest: Mutex<(u64, Option<PolicyWeights>)>,
    changed: Condvar,
}

struct ChannelWorker {
    bus: Arc<WeightsBus>,
    seen: u64,
    tx: mpsc::Sender<RolloutBatch>,
    /// Dies (stops answering) after this many batches.
    dies_after: Option<u64>,
    sent: u64,
}

impl WorkerIo for ChannelWorker {
    fn weights(&mut self, timeout: Duration) -> Recv<PolicyWeights> {
        if self.dies_after.is_some_and(|n| self.sent >= n) {
            return Recv::Stopped;
        }
        let guard = self.bus.latest.lock().unwrap();
        let (guard, _) = self.bus.changed.wait_timeout_while(guard, timeout, |(seq, _)| *seq == self.seen).unwrap();
        if guard.0 == self.seen {
            return Recv::Timeout;
        }
        self.seen = guard.0;
        Recv::Got(guard.1.clone().expect("a sequence number comes with weights"))
    }

    fn publish(&mut self, batch: &RolloutBatch) -> magscan_policy::Result<()> {
        self.sent += 1;
        let _ = self.tx.send(batch.clone()); // the learner may be gone at the end
        Ok(())
    }
}

struct ChannelLearner {
    bus: Arc<WeightsBus>,
    rx: mpsc::Receiver<RolloutBatch>,
    log: Arc<Mutex<Vec<String>>>,
}

impl LearnerIo for ChannelLearner {
    fn batch(&mut self, timeout: Duration) -> Recv<RolloutBatch> {
        match self.rx.recv_timeout(timeout) {
            Ok(b) => Recv::Got(b),
            Err(_) => Recv::Timeout,
        }
    }

    fn publish(&mut self, weights: &PolicyWeights) -> magscan_policy::Result<()> {
        let mut g = self.bus.latest.lock().unwrap();
        *g = (g.0 + 1, Some(weights.clone()));
        self.bus.changed.notify_all();
        Ok(())
    }

    fn log(&mut self, line: &str) {
        self.log.lock().unwrap().push(line.to_string());
    }
}

fn options(out: &Path, kind: &str) -> TrainOptions {
    let capsule = kind == "capsule";
    TrainOptions {
        out_dir: out.to_path_buf(),
        resume: None,
        init_from: None,
        env_kind: kind.into(),
        obs_set: if capsule { "extended".into() } else { "pendulum".into() },
        progress: false,
        track_coverage: capsule,
    }
}

/// Trains with `workers` channel workers (the `k`-th dying after `dies[k]` batches); returns the
/// learner's log.
fn train_distributed<E: Environment + 'static>(
    behavior: &Behavior,
    opts: &TrainOptions,
    make_envs: impl Fn(Share) -> Vec<E>,
    workers: usize,
    dies: &[Option<u64>],
    worker_timeout: Duration,
) -> Vec<String> {
    let bus = Arc::new(WeightsBus::default());
    let (tx, rx) = mpsc::channel();
    let n = behavior.env_settings.num_envs;
    let handles: Vec<_> = (0..workers)
        .map(|k| {
            let share = Share::of(k, workers, n).unwrap();
            let envs = make_envs(share);
            let mut io = ChannelWorker { bus: bus.clone(), seen: 0, tx: tx.clone(), dies_after: dies.get(k).copied().flatten(), sent: 0 };
            let b = behavior.clone();
            let o = WorkerOptions { name: format!("w{k}"), share, steps_per_batch: 8, max_batches_ahead: 4, noise_seed: 100 + k as u64 };
            std::thread::spawn(move || run_worker(envs, &b, &o, &mut io).unwrap())
        })
        .collect();
    drop(tx);
    let (od, ad) = {
        let e = make_envs(Share::of(0, workers, n).unwrap());
        (e[0].obs_dim(), e[0].action_dim())
    };
    let log = Arc::new(Mutex::new(Vec::new()));
    let mut io = ChannelLearner { bus, rx, log: log.clone() };
    let lo = LearnerOptions { workers, start_timeout: Duration::from_secs(30), worker_timeout, publish_every: 4 };
    run_learner(behavior, opts, &lo, od, ad, &mut io).unwrap();
    for h in handles {
        h.join().unwrap();
    }
    let lines = log.lock().unwrap().clone();
    lines
}

/// Rows of the fixed CSV columns (the distributed run has two more).
fn fixed_columns(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join(trainer::CSV_FILE)).unwrap();
    text.lines().map(|l| l.split(',').take(CSV_COLUMNS.len()).collect::<Vec<_>>().join(",")).collect()
}

fn assert_same_run(whole: &Path, split: &Path, what: &str) {
    let a = std::fs::read(whole.join(trainer::POLICY_FILE)).unwrap();
    let b = std::fs::read(split.join(trainer::POLICY_FILE)).unwrap();
    assert!(a == b, "{what}: the distributed policy differs from the in-process one");
    assert_eq!(fixed_columns(whole), fixed_columns(split), "{what}: progress.csv differs");
}

fn pendulum_ppo(max_steps: u64) -> Behavior {
    let mut b = load_config(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/pendulum_ppo.yaml")).unwrap();
    b.max_steps = max_steps;
    b
}

#[test]
fn synchronous_ppo_with_two_workers_equals_in_process_training_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    // 10,000 steps: two updates of 4,096 and a partial rollout at the end, as in process.
    let b = pendulum_ppo(10_000);
    let whole = dir.path().join("whole");
    trainer::train(vec![Pendulum::new(); 4], &b, &options(&whole, "pendulum")).unwrap();
    for workers in [2, 3] {
        let split = dir.path().join(format!("split{workers}"));
        train_distributed(&b, &options(&split, "pendulum"), |s| vec![Pendulum::new(); s.count], workers, &[], Duration::from_secs(30));
        assert_same_run(&whole, &split, &format!("{workers} workers"));
        let header = std::fs::read_to_string(split.join(trainer::CSV_FILE)).unwrap().lines().next().unwrap().to_string();
        assert!(header.ends_with(&EXTRA_COLUMNS.join(",")), "{header}");
    }
    // Control: another seed gives another policy, so the comparison can fail.
    let mut other = b.clone();
    other.env_settings.seed = 1;
    let control = dir.path().join("control");
    train_distributed(&other, &options(&control, "pendulum"), |s| vec![Pendulum::new(); s.count], 2, &[], Duration::from_secs(30));
    assert!(std::fs::read(control.join(trainer::POLICY_FILE)).unwrap() != std::fs::read(whole.join(trainer::POLICY_FILE)).unwrap());
}

/// `learner_node -p init_from:=POLICY` fine-tunes as `magscan train --init-from` does: the same policy bytes.
#[test]
fn synchronous_ppo_from_a_policy_equals_in_process_fine_tuning_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let b = pendulum_ppo(4_500);
    let source = trainer::train(vec![Pendulum::new(); 4], &b, &options(&dir.path().join("source"), "pendulum")).unwrap().policy_path;
    let mut tuning = b.clone();
    tuning.env_settings.seed = 1;
    let tuned = |out: &str| TrainOptions { init_from: Some(source.clone()), ..options(&dir.path().join(out), "pendulum") };
    let whole = tuned("whole");
    trainer::train(vec![Pendulum::new(); 4], &tuning, &whole).unwrap();
    let split = tuned("split");
    train_distributed(&tuning, &split, |s| vec![Pendulum::new(); s.count], 2, &[], Duration::from_secs(30));
    assert_same_run(&whole.out_dir, &split.out_dir, "fine-tuned with 2 workers");
    // Control: the same seed from its own initialisation gives another policy.
    let fresh = dir.path().join("fresh");
    trainer::train(vec![Pendulum::new(); 4], &tuning, &options(&fresh, "pendulum")).unwrap();
    assert!(std::fs::read(fresh.join(trainer::POLICY_FILE)).unwrap() != std::fs::read(whole.out_dir.join(trainer::POLICY_FILE)).unwrap());
}

#[test]
fn synchronous_fused_ppo_with_two_workers_equals_in_process_training_byte_for_byte() {
    // The fused learner acts with its own networks; the workers get them through the weights they are sent.
    let dir = tempfile::tempdir().unwrap();
    let mut b = load_config(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/pendulum_ppo_fused.yaml")).unwrap();
    b.max_steps = 10_000;
    let whole = dir.path().join("whole");
    trainer::train(vec![Pendulum::new(); 4], &b, &options(&whole, "pendulum")).unwrap();
    let split = dir.path().join("split");
    train_distributed(&b, &options(&split, "pendulum"), |s| vec![Pendulum::new(); s.count], 2, &[], Duration::from_secs(30));
    assert_same_run(&whole, &split, "fused, 2 workers");
    // Control: the burn learner on the same config gives another policy.
    let burn = dir.path().join("burn");
    trainer::train(vec![Pendulum::new(); 4], &pendulum_ppo(10_000), &options(&burn, "pendulum")).unwrap();
    assert!(std::fs::read(burn.join(trainer::POLICY_FILE)).unwrap() != std::fs::read(whole.join(trainer::POLICY_FILE)).unwrap());
}

#[test]
fn synchronous_ppo_on_the_capsule_task_equals_in_process_training() {
    // 200-step episodes end and restart inside rollouts, so auto-reset seeds of a worker's share and
    // the coverage bookkeeping are exercised.
    let text = "behaviors:\n  p:\n    trainer_type: ppo\n    hyperparameters: {batch_size: 64, buffer_size: 256, num_epoch: 2}\n    network_settings: {hidden_units: 32, num_layers: 2, normalize: false}\n    max_steps: 768\n    time_horizon: 64\n    summary_freq: 256\nenv_settings: {num_envs: 2, seed: 5}\n";
    let b = parse_config(text, "test").unwrap();
    let config = sim_core::env::EnvConfig { max_steps: 200, observation: sim_core::env::ObsSet::Extended, ..Default::default() };
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    trainer::train(magscan_policy::commands::capsule_envs(&config, &b.env_settings).unwrap(), &b, &options(&whole, "capsule")).unwrap();
    let split = dir.path().join("split");
    let envs = |s: Share| magscan_policy::commands::capsule_envs_range(&config, &b.env_settings, s.first..s.first + s.count).unwrap();
    train_distributed(&b, &options(&split, "capsule"), envs, 2, &[], Duration::from_secs(30));
    assert_same_run(&whole, &split, "capsule");
}

#[test]
fn a_dead_ppo_worker_is_dropped_and_training_goes_on_with_the_rest() {
    let dir = tempfile::tempdir().unwrap();
    let b = pendulum_ppo(5 * 4096);
    let out = dir.path().join("run");
    let t0 = Instant::now();
    // The live worker must answer within the timeout even on a loaded machine: with 500 ms this test failed
    // once beside a clean-clone build on both cores. The dead one is dropped after the timeout either way.
    let log = train_distributed(&b, &options(&out, "pendulum"), |s| vec![Pendulum::new(); s.count], 2, &[None, Some(2)], Duration::from_secs(3));
    assert!(log.iter().any(|l| l.contains("dropped")), "{log:?}");
    assert!(out.join(trainer::POLICY_FILE).exists());
    let text = std::fs::read_to_string(out.join(trainer::CSV_FILE)).unwrap();
    let last: Vec<&str> = text.lines().last().unwrap().split(',').collect();
    assert_eq!(&last[last.len() - 2..], ["1", "1"], "one worker left, one dropped: {text}");
    // With half the environments after the drop, the budget takes more rounds, not more steps.
    let step: u64 = last[0].parse().unwrap();
    assert!(step >= b.max_steps && step < b.max_steps + 4096, "ended at {step}");
    assert!(t0.elapsed() < Duration::from_secs(120));
}

#[test]
fn asynchronous_sac_learns_from_streamed_transitions() {
    let text = "behaviors:\n  p:\n    trainer_type: sac\n    hyperparameters: {batch_size: 64, buffer_size: 10000, learning_rate: 1.0e-3, buffer_init_steps: 200}\n    network_settings: {hidden_units: 32, num_layers: 2}\n    max_steps: 3000\n    summary_freq: 500\n    checkpoint_interval: 1000\nenv_settings: {num_envs: 2, seed: 3}\n";
    let b = parse_config(text, "test").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let log = train_distributed(&b, &options(&out, "pendulum"), |s| vec![Pendulum::new(); s.count], 2, &[], Duration::from_secs(30));
    assert!(log.iter().filter(|l| l.contains("joined")).count() == 2, "{log:?}");
    let ck = magscan_policy::checkpoint::Checkpoint::load(&out.join(trainer::CHECKPOINT_FILE)).unwrap();
    assert!(ck.meta.step >= 3000);
    // Updates were made from the streamed data (one per environment step after the first 200).
    let text = std::fs::read_to_string(out.join(trainer::CSV_FILE)).unwrap();
    let rows: Vec<Vec<&str>> = text.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert!(rows.len() >= 5 && rows.iter().skip(1).all(|r| !r[3].is_empty()), "{text}");
    assert!(out.join(trainer::POLICY_FILE).exists());
}
