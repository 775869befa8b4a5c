//! learner_node and rollout_node as separate processes over DDS (loopback; one domain per test):
//! synchronous PPO equals `magscan train` byte for byte; a killed worker is dropped; a late worker
//! starts from the current weights; a killed learner resumed with `resume:=` picks its workers up and
//! ends with the uninterrupted run's policy; and the PPO run across three network namespaces joined
//! by a bridge (tests/hosts.sh). run_all.sh runs everything inside a private network namespace.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use magscan_policy::config::load_config;
use magscan_policy::pendulum::Pendulum;
use magscan_policy::trainer::{self, TrainOptions, CHECKPOINT_FILE, CSV_FILE, POLICY_FILE};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

const PENDULUM_PPO: &str = "configs/pendulum_ppo.yaml";

fn task(max_steps: u64) -> Vec<String> {
    ["task.env:=pendulum".to_string(), format!("task.config:={PENDULUM_PPO}"), format!("task.max_steps:={max_steps}")]
        .into_iter()
        .flat_map(|p| ["-p".to_string(), p])
        .collect()
}

/// Starts a node binary with `--ros-args ARGS` on `domain`, stderr into `log`.
fn spawn(exe: &str, domain: u16, args: &[String], log: &Path) -> Child {
    Command::new(exe)
        .current_dir(repo())
        .arg("--ros-args")
        .args(args)
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env_remove("ROS_AUTOMATIC_DISCOVERY_RANGE")
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(log).unwrap())
        .spawn()
        .unwrap()
}

fn worker(domain: u16, max_steps: u64, k: usize, n: usize, log: &Path) -> Child {
    let mut args = vec!["-r".to_string(), format!("__node:=rollout_{k}")];
    args.extend(task(max_steps));
    args.extend(["-p".into(), format!("worker_index:={k}"), "-p".into(), format!("workers:={n}")]);
    spawn(env!("CARGO_BIN_EXE_rollout_node"), domain, &args, log)
}

fn learner(domain: u16, max_steps: u64, out: &Path, extra: &[&str], log: &Path) -> Child {
    let mut args = task(max_steps);
    args.extend(["-p".into(), format!("out:={}", out.display())]);
    for e in extra {
        args.extend(["-p".into(), e.to_string()]);
    }
    spawn(env!("CARGO_BIN_EXE_learner_node"), domain, &args, log)
}

/// How long a worker may take to exit after its learner has: it only ends a hung worker (the clean exit is
/// still asserted). 60 s, not 20: a worker took longer than 20 s to see the learner's end in a clean-clone CI
/// run beside a policy re-evaluation.
const WORKER_EXIT: Duration = Duration::from_secs(60);
/// How long a learner may run: it only ends a hung one.
const LEARNER_EXIT: Duration = Duration::from_secs(180);
/// How long a learner may go without writing progress before the test fails (a loaded machine is slow, not stuck).
const NO_PROGRESS: Duration = Duration::from_secs(120);

/// Waits for `child` (at most `timeout`), killing it if it overruns (the panic shows its log, `log`); its
/// exit success.
fn finish(child: &mut Child, timeout: Duration, what: &str, log: &Path) -> bool {
    let t0 = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status.success();
        }
        if t0.elapsed() > timeout {
            let stacks = thread_stacks(child.id());
            let _ = child.kill();
            let _ = child.wait();
            // Every test writes its learner's log beside the workers' as l.log: what the learner said of them.
            let learner = log.with_file_name("l.log");
            let learner = if learner != log { format!("\nthe learner's log:\n{}", log_of(&learner)) } else { String::new() };
            panic!("{what} still ran after {timeout:?}; its log:\n{}\nits threads:\n{stacks}{learner}", log_of(log));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Every thread's backtrace of process `pid` (gdb, where installed): where a hung child waits. At most 60 s,
/// so a gdb that cannot attach never hangs the test.
fn thread_stacks(pid: u32) -> String {
    match Command::new("timeout").args(["60", "gdb", "-p", &pid.to_string(), "-batch", "-ex", "thread apply all bt 25"]).stdin(Stdio::null()).output() {
        Ok(o) => String::from_utf8_lossy(&o.stdout).lines().filter(|l| l.starts_with('#') || l.starts_with("Thread")).collect::<Vec<_>>().join("\n"),
        Err(e) => format!("(no gdb: {e})"),
    }
}

fn log_of(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_default()
}

/// `magscan train --env pendulum --config configs/pendulum_ppo.yaml --max-steps N`, in process.
fn in_process(max_steps: u64, out: &Path) {
    let mut b = load_config(&repo().join(PENDULUM_PPO)).unwrap();
    b.max_steps = max_steps;
    let opts = TrainOptions { out_dir: out.to_path_buf(), resume: None, init_from: None, env_kind: "pendulum".into(), obs_set: "pendulum".into(), progress: false, track_coverage: false };
    trainer::train(vec![Pendulum::new(); b.env_settings.num_envs], &b, &opts).unwrap();
}

fn same_policy(a: &Path, b: &Path) -> bool {
    std::fs::read(a.join(POLICY_FILE)).unwrap() == std::fs::read(b.join(POLICY_FILE)).unwrap()
}

/// The last CSV row's cells.
fn last_row(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join(CSV_FILE)).unwrap();
    text.lines().last().unwrap().split(',').map(str::to_string).collect()
}

#[test]
fn ppo_with_two_worker_processes_equals_magscan_train_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let steps = 10_000;
    in_process(steps, &dir.path().join("whole"));
    let out = dir.path().join("split");
    let mut ws: Vec<Child> = (0..2).map(|k| worker(magscan_ros::test_domains::TRAIN_TWO_WORKERS, steps, k, 2, &dir.path().join(format!("w{k}.log")))).collect();
    let mut l = learner(magscan_ros::test_domains::TRAIN_TWO_WORKERS, steps, &out, &["workers:=2"], &dir.path().join("l.log"));
    assert!(finish(&mut l, LEARNER_EXIT, "learner", &dir.path().join("l.log")), "{}", log_of(&dir.path().join("l.log")));
    for (k, w) in ws.iter_mut().enumerate() {
        assert!(finish(w, WORKER_EXIT, "worker", &dir.path().join(format!("w{k}.log"))), "the learner's last message ends the workers: {}", log_of(&dir.path().join(format!("w{k}.log"))));
    }
    assert!(same_policy(&dir.path().join("whole"), &out), "over DDS the policy differs from magscan train's");
    for f in ["command.txt", "config.yaml", CHECKPOINT_FILE, "training.txt", "curves/cumulative_reward.png"] {
        assert!(out.join(f).exists(), "{f} missing: the output layout is magscan train's");
    }
}

#[test]
fn a_killed_worker_is_dropped_and_the_learner_finishes_with_the_rest() {
    let dir = tempfile::tempdir().unwrap();
    let steps = 12 * 4096;
    let out = dir.path().join("run");
    let mut w0 = worker(magscan_ros::test_domains::TRAIN_KILLED_WORKER, steps, 0, 2, &dir.path().join("w0.log"));
    let mut w1 = worker(magscan_ros::test_domains::TRAIN_KILLED_WORKER, steps, 1, 2, &dir.path().join("w1.log"));
    // 5 s, not 2: with three CPU hogs beside this binary's six tests, a live worker's round took longer than 2 s
    // and it was dropped too (it joins again, but the count below is exact).
    let mut l = learner(magscan_ros::test_domains::TRAIN_KILLED_WORKER, steps, &out, &["workers:=2", "worker_timeout_s:=5.0"], &dir.path().join("l.log"));
    // Kill worker 1 once the run has made two updates.
    let t0 = Instant::now();
    while std::fs::read_to_string(out.join(CSV_FILE)).map(|t| t.lines().count()).unwrap_or(0) < 3 {
        assert!(t0.elapsed() < NO_PROGRESS, "no progress: {}", log_of(&dir.path().join("l.log")));
        std::thread::sleep(Duration::from_millis(20));
    }
    w1.kill().unwrap();
    w1.wait().unwrap();
    assert!(finish(&mut l, LEARNER_EXIT, "learner", &dir.path().join("l.log")), "{}", log_of(&dir.path().join("l.log")));
    assert!(finish(&mut w0, WORKER_EXIT, "worker 0", &dir.path().join("w0.log")));
    let log = log_of(&dir.path().join("l.log"));
    assert!(log.contains("dropped"), "the drop is logged: {log}");
    let last = last_row(&out);
    assert_eq!(&last[last.len() - 2..], ["1", "1"], "one worker left, one dropped (CSV columns workers, workers_dropped): {log}");
    assert!(out.join(POLICY_FILE).exists());
}

#[test]
fn a_worker_that_joins_late_starts_from_the_current_weights() {
    let dir = tempfile::tempdir().unwrap();
    let steps = 16 * 4096;
    let out = dir.path().join("run");
    let mut w0 = worker(magscan_ros::test_domains::TRAIN_LATE_WORKER, steps, 0, 2, &dir.path().join("w0.log"));
    let mut l = learner(magscan_ros::test_domains::TRAIN_LATE_WORKER, steps, &out, &["workers:=2", "start_timeout_s:=1.0"], &dir.path().join("l.log"));
    let t0 = Instant::now();
    while std::fs::read_to_string(out.join(CSV_FILE)).map(|t| t.lines().count()).unwrap_or(0) < 4 {
        assert!(t0.elapsed() < NO_PROGRESS, "no progress with one worker: {}", log_of(&dir.path().join("l.log")));
        std::thread::sleep(Duration::from_millis(20));
    }
    let mut w1 = worker(magscan_ros::test_domains::TRAIN_LATE_WORKER, steps, 1, 2, &dir.path().join("w1.log"));
    assert!(finish(&mut l, LEARNER_EXIT, "learner", &dir.path().join("l.log")), "{}", log_of(&dir.path().join("l.log")));
    assert!(finish(&mut w0, WORKER_EXIT, "worker 0", &dir.path().join("w0.log")));
    assert!(finish(&mut w1, WORKER_EXIT, "worker 1", &dir.path().join("w1.log")));
    let w1_log = log_of(&dir.path().join("w1.log"));
    let first: u64 = w1_log.rsplit("first policy version ").next().and_then(|s| s.trim().parse().ok()).unwrap_or_else(|| panic!("{w1_log}"));
    assert!(first >= 3, "the late worker's first policy is the learner's current one, not version 0: {first}");
    assert!(log_of(&dir.path().join("l.log")).contains("joined"));
    let last = last_row(&out);
    assert_eq!(last[last.len() - 2], "2", "both workers deliver at the end");
}

#[test]
fn a_killed_learner_resumed_picks_its_workers_up_and_ends_with_the_uninterrupted_policy() {
    let dir = tempfile::tempdir().unwrap();
    let steps = 10 * 4096;
    in_process(steps, &dir.path().join("whole"));
    let out = dir.path().join("split");
    let mut ws: Vec<Child> = (0..2).map(|k| worker(magscan_ros::test_domains::TRAIN_RESUMED_LEARNER, steps, k, 2, &dir.path().join(format!("w{k}.log")))).collect();
    let mut l = learner(magscan_ros::test_domains::TRAIN_RESUMED_LEARNER, steps, &out, &["workers:=2"], &dir.path().join("l1.log"));
    let t0 = Instant::now();
    while std::fs::read_to_string(out.join(CSV_FILE)).map(|t| t.lines().count()).unwrap_or(0) < 4 {
        assert!(t0.elapsed() < NO_PROGRESS, "no progress: {}", log_of(&dir.path().join("l1.log")));
        std::thread::sleep(Duration::from_millis(5));
    }
    l.kill().unwrap(); // SIGKILL
    l.wait().unwrap();
    assert!(!out.join(POLICY_FILE).exists(), "the learner finished before it was killed; the test proves nothing");
    let ckpt = out.join(CHECKPOINT_FILE);
    let mut l = learner(magscan_ros::test_domains::TRAIN_RESUMED_LEARNER, steps, &out, &["workers:=2", &format!("resume:={}", ckpt.display())], &dir.path().join("l2.log"));
    assert!(finish(&mut l, LEARNER_EXIT, "resumed learner", &dir.path().join("l2.log")), "{}", log_of(&dir.path().join("l2.log")));
    for (k, w) in ws.iter_mut().enumerate() {
        assert!(finish(w, WORKER_EXIT, &format!("worker {k}"), &dir.path().join(format!("w{k}.log"))));
    }
    assert!(same_policy(&dir.path().join("whole"), &out), "the resumed distributed run differs from the uninterrupted one");
}

/// Three "hosts" (learner and two workers, each its own network namespace with one veth to a bridge
/// and a 192.0.2.0/24 address, discovery opened with ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET), all
/// inside a private namespace made for the test: nothing touches the machine's interfaces.
#[test]
fn ppo_across_three_network_namespaces_equals_magscan_train() {
    let dir = tempfile::tempdir().unwrap();
    let steps = 10_000;
    in_process(steps, &dir.path().join("whole"));
    let out = dir.path().join("hosts");
    let bin = Path::new(env!("CARGO_BIN_EXE_learner_node")).parent().unwrap().to_path_buf();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/hosts.sh");
    let status = Command::new("unshare")
        .args(["-n", "bash"])
        .arg(&script)
        .arg(&bin)
        .arg(&out)
        .arg(steps.to_string())
        .arg(magscan_ros::test_domains::TRAIN_THREE_NAMESPACES.to_string())
        .current_dir(repo())
        .stdout(std::fs::File::create(dir.path().join("hosts.log")).unwrap())
        .stderr(std::fs::File::create(dir.path().join("hosts.err")).unwrap())
        .status()
        .expect("unshare (util-linux) runs the namespaces");
    assert!(status.success(), "hosts.sh failed: {}{}", log_of(&dir.path().join("hosts.log")), log_of(&dir.path().join("hosts.err")));
    assert!(same_policy(&dir.path().join("whole"), &out), "across namespaces the policy differs from magscan train's");
    let log = log_of(&dir.path().join("hosts.log"));
    assert!(log.contains("learner at 192.0.2.1"), "{log}");
}

#[test]
fn asynchronous_sac_over_dds_streams_transitions_to_the_learner() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("sac.yaml");
    std::fs::write(&config, "behaviors:\n  p:\n    trainer_type: sac\n    hyperparameters: {batch_size: 64, buffer_size: 10000, buffer_init_steps: 200}\n    network_settings: {hidden_units: 32, num_layers: 2}\n    max_steps: 4000\n    summary_freq: 1000\nenv_settings: {num_envs: 2, seed: 3}\n").unwrap();
    let task = |extra: &[String]| -> Vec<String> {
        ["task.env:=pendulum".to_string(), format!("task.config:={}", config.display())].into_iter().chain(extra.iter().cloned()).flat_map(|p| ["-p".to_string(), p]).collect()
    };
    let mut ws: Vec<Child> = (0..2)
        .map(|k| {
            let mut args = vec!["-r".to_string(), format!("__node:=rollout_{k}")];
            args.extend(task(&[format!("worker_index:={k}"), "workers:=2".into(), "steps_per_batch:=16".into()]));
            spawn(env!("CARGO_BIN_EXE_rollout_node"), magscan_ros::test_domains::TRAIN_ASYNC_SAC, &args, &dir.path().join(format!("w{k}.log")))
        })
        .collect();
    let out = dir.path().join("run");
    let mut l = spawn(env!("CARGO_BIN_EXE_learner_node"), magscan_ros::test_domains::TRAIN_ASYNC_SAC, &task(&[format!("out:={}", out.display()), "workers:=2".into(), "publish_every:=5".into()]), &dir.path().join("l.log"));
    assert!(finish(&mut l, LEARNER_EXIT, "learner", &dir.path().join("l.log")), "{}", log_of(&dir.path().join("l.log")));
    for (k, w) in ws.iter_mut().enumerate() {
        assert!(finish(w, WORKER_EXIT, &format!("worker {k}"), &dir.path().join(format!("w{k}.log"))));
    }
    let log = log_of(&dir.path().join("l.log"));
    assert_eq!(log.matches("joined").count(), 2, "{log}");
    let text = std::fs::read_to_string(out.join(CSV_FILE)).unwrap();
    assert!(text.lines().skip(2).all(|l| !l.split(',').nth(3).unwrap_or("").is_empty()), "updates in every row after the first: {text}");
    assert!(out.join(POLICY_FILE).exists());
}
