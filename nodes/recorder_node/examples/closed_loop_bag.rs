//! Records a lock-step closed loop over DDS (loopback, its own domain): sim_node, the magnet
//! actuator and a policy run in threads with recorder_node recording every topic into BAG_DIR.
//! Prints one JSON line: {"bag": BAG_DIR, "coverage_trace": [...] (%, what the sim published,
//! index 0 = after reset), "recorded": N}. Read by tests/python/test_bags_closed_loop.py.
//! The episode runs all STEPS whatever the policy does (`end_on_bounds:=false`): a bag of known
//! length, not a test of the policy.
//! Usage: closed_loop_bag BAG_DIR [STEPS] [SEED] [POLICY (lawnmower)] [DOMAIN]

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use magscan_e2e::{sim_summaries, Graph, NodeKind};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let bag = args.next().ok_or("usage: closed_loop_bag BAG_DIR [STEPS] [SEED] [POLICY] [DOMAIN]")?;
    let steps: u64 = args.next().map_or(Ok(300), |s| s.parse())?;
    let seed: u64 = args.next().map_or(Ok(7), |s| s.parse())?;
    let policy = args.next().unwrap_or_else(|| "lawnmower".into());
    let domain: u16 = args.next().map_or(Ok(magscan_ros::test_domains::RECORDER_CLOSED_LOOP_BAG), |s| s.parse())?;

    let mut graph = Graph::new(domain);
    let stop_recorder = Arc::new(AtomicBool::new(false));
    let recorder = {
        let (net, stop) = (graph.net, stop_recorder.clone());
        let argv = vec!["--ros-args".into(), "-p".into(), format!("bag:={bag}")];
        std::thread::spawn(move || recorder_node::dds::run_node(argv, net, stop))
    };
    std::thread::sleep(Duration::from_secs(1)); // the recorder subscribes before the loop starts
    graph.start(
        NodeKind::Sim,
        &["mode:=lockstep".into(), format!("steps:={steps}"), format!("seed:={seed}"), "episodes:=1".into(), "coverage_map_period_s:=1.0".into(), "end_on_bounds:=false".into()],
    );
    graph.start(NodeKind::Actuator, &["mode:=lockstep".into()]);
    graph.start(NodeKind::Policy, &["mode:=lockstep".into(), format!("policy:={policy}")]);
    let results = graph.finish(Duration::from_secs(600));
    let summaries = sim_summaries(&results);
    std::thread::sleep(Duration::from_millis(500)); // last samples in flight
    stop_recorder.store(true, Ordering::SeqCst);
    let (summary, _stats, _close) = recorder.join().map_err(|_| "recorder thread panicked")?.map_err(|e| format!("{e:#}"))?;
    let line = serde_json::json!({
        "bag": bag,
        "coverage_trace": summaries[0].coverage_trace,
        "recorded": summary.message_count,
    });
    println!("{line}");
    Ok(())
}
