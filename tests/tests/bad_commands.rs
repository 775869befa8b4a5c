//! Bad and missing commands over DDS: NaN/inf commands are rejected (counted) and stop the magnet
//! without breaking the loop; a lost command stream stops the magnet after the watchdog timeout.

use std::collections::HashSet;
use std::time::{Duration, Instant};

use magscan_e2e::{actuator_stats, sim_summaries, Graph, NodeKind};
use magscan_msgs::geometry_msgs::{Twist, Vector3};
use magscan_msgs::topics;
use magscan_ros::{convert, drain, RosArgs, RosNode, Waiter};

/// Stands in for the policy: answers each new odometry step with `cmd(step)` until `until` passes.
fn drive(net: &magscan_ros::NetworkConfig, cmd: impl Fn(u64) -> Option<[f64; 2]>, until: Duration, last_step: u64) {
    let mut node = RosNode::new("probe", &RosArgs::default(), net, vec![]).unwrap();
    let mut odom = node.subscription_on(&topics::ODOM).unwrap();
    let twist = node.publisher_on(&topics::CMD_VEL).unwrap();
    let mut w = Waiter::new().unwrap();
    w.register(&mut odom).unwrap();
    let t0 = Instant::now();
    while twist.get_subscription_count(node.inner()) == 0 {
        assert!(t0.elapsed() < Duration::from_secs(20), "the actuator never subscribed");
        std::thread::sleep(Duration::from_millis(10));
    }
    let mut done = HashSet::new();
    while t0.elapsed() < until && !done.contains(&last_step) {
        w.wait(Duration::from_millis(20));
        for o in drain(&odom) {
            let k = convert::time_step(&o.header.stamp);
            if done.insert(k) {
                if let Some([x, y]) = cmd(k) {
                    twist.publish(Twist { linear: Vector3 { x, y, z: 0.0 }, angular: Vector3::default() }).unwrap();
                }
            }
        }
    }
}

fn magnet_x(trace: &std::path::Path) -> Vec<f64> {
    std::fs::read_to_string(trace).unwrap().lines().skip(1).map(|l| l.split(',').nth(5).unwrap().parse().unwrap()).collect()
}

#[test]
fn nan_and_inf_commands_are_rejected_and_stop_the_magnet_without_breaking_the_loop() {
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("trace.csv");
    let mut g = Graph::new(magscan_ros::test_domains::E2E_BAD_COMMANDS_NAN);
    g.start(NodeKind::Actuator, &["mode:=lockstep".into()]);
    let net = g.net;
    let driver = std::thread::spawn(move || {
        drive(&net, |k| Some(match k {
            0..10 => [0.05, 0.0],
            10..20 => [f64::NAN, 0.0],
            _ => [f64::INFINITY, f64::NEG_INFINITY],
        }), Duration::from_secs(30), 30)
    });
    std::thread::sleep(Duration::from_millis(300));
    g.start(
        NodeKind::Sim,
        &["mode:=lockstep".into(), "steps:=30".into(), "publish_mesh:=false".into(), format!("trace:={}", trace.display())],
    );
    let results = g.finish(Duration::from_secs(60));
    let _ = driver.join();
    assert_eq!(sim_summaries(&results)[0].coverage_trace.len(), 31, "the loop must keep running through bad commands");
    let stats = actuator_stats(&results);
    // Steps 10..=29 were answered with non-finite commands, and so was the final state 30; but the
    // harness stops every node as soon as the sim ends, so the answer to state 30 (which no step needs)
    // may not have reached the actuator: under load CI saw 30 commands, 20 rejected.
    assert!(
        (stats.commands, stats.rejected) == (31, 21) || (stats.commands, stats.rejected) == (30, 20),
        "{} commands, {} rejected",
        stats.commands,
        stats.rejected
    );
    let x = magnet_x(&trace);
    assert!(x.iter().all(|v| v.is_finite()));
    assert!(x[10] > x[0], "finite commands moved the magnet");
    // 0.05 m/s at 0.5 m/s² stops within one 0.1 s step after the first NaN; then it stays put.
    for k in 12..x.len() {
        assert_eq!(x[k], x[11], "magnet moved at step {k} while commands were non-finite");
    }
}

#[test]
fn a_lost_command_stream_stops_the_magnet_after_the_watchdog_timeout() {
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("trace.csv");
    let mut g = Graph::new(magscan_ros::test_domains::E2E_BAD_COMMANDS_WATCHDOG);
    g.start(NodeKind::Actuator, &["mode:=realtime".into()]);
    let net = g.net;
    let driver = std::thread::spawn(move || drive(&net, |k| (k < 20).then_some([0.05, 0.0]), Duration::from_secs(20), 50));
    std::thread::sleep(Duration::from_millis(300));
    g.start(
        NodeKind::Sim,
        &["mode:=realtime".into(), "rate:=4.0".into(), "steps:=50".into(), "publish_mesh:=false".into(), format!("trace:={}", trace.display())],
    );
    let results = g.finish(Duration::from_secs(60));
    let _ = driver.join();
    assert_eq!(sim_summaries(&results)[0].coverage_trace.len(), 51);
    let stats = actuator_stats(&results);
    assert!(stats.timeouts > 0, "{stats:?}");
    let x = magnet_x(&trace);
    assert!(x[20] > x[2], "the magnet moved while commands came");
    // Last command at step 19 (t = 1.9 s); watchdog 0.2 s + deceleration: at rest well before step 30.
    for k in 31..x.len() {
        assert_eq!(x[k], x[30], "magnet still moving at step {k} after the command stream stopped");
    }
}
