//! Over DDS (loopback only): the recorder keeps every sample of a burst, and closes the bag on
//! the stop signal with 100 % of what it received. Prints the sustained rate (a figure for the
//! issue note, not a timing assertion).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use magscan_msgs::builtin_interfaces::Time;
use magscan_msgs::std_msgs::Header;
use magscan_msgs::{Coverage, RosMessage};
use magscan_ros::{NetworkConfig, RosArgs, RosNode};
use magscan_bag::BagReader;

const BURST: u32 = 5000;
const CHUNK: u32 = 250;

#[test]
fn a_burst_is_recorded_without_loss() {
    let tmp = tempfile::tempdir().unwrap();
    let bag = tmp.path().join("burst");
    let net = NetworkConfig::loopback(magscan_ros::test_domains::RECORDER_DDS_BURST);
    let stop = Arc::new(AtomicBool::new(false));
    let argv = vec!["--ros-args".into(), "-p".into(), format!("bag:={}", bag.display()), "-p".into(), "topics:=/coverage".into()];
    let recorder = {
        let (net, stop) = (net.clone(), stop.clone());
        std::thread::spawn(move || recorder_node::dds::run_node(argv, net, stop))
    };

    let mut node = RosNode::new("burst_publisher", &RosArgs::parse(Vec::<String>::new()).unwrap(), &net, Vec::new()).unwrap();
    // The publisher keeps the whole burst (a KeepLast-10 writer would itself overwrite unacked
    // samples at this rate): any loss would be the recorder's.
    let publisher = node.publisher::<Coverage>("/coverage", magscan_ros::qos::reliable(BURST as usize)).unwrap();
    std::thread::sleep(Duration::from_secs(3)); // discovery and matching
    let start = Instant::now();
    for n in 0..BURST {
        let msg = Coverage { header: Header::new(Time::from_nanos(n as i64 * 100_000_000), "world"), ratio: n as f64 / BURST as f64, seen: n, total: BURST, step_gain: 0.0 };
        publisher.publish(msg).unwrap();
        if n % CHUNK == CHUNK - 1 {
            std::thread::sleep(Duration::from_millis(5)); // bursts of CHUNK messages
        }
    }
    let publish_s = start.elapsed().as_secs_f64();
    std::thread::sleep(Duration::from_secs(2));
    stop.store(true, Ordering::SeqCst);
    let (summary, stats, close_time) = recorder.join().unwrap().unwrap();
    eprintln!(
        "burst: {BURST} messages published in {publish_s:.3} s ({:.0} msg/s); recorded {}; bag closed in {:.1} ms; {} bytes",
        BURST as f64 / publish_s,
        summary.message_count,
        close_time.as_secs_f64() * 1e3,
        summary.file_bytes
    );
    assert_eq!(stats.messages, BURST as u64);
    let seen: Vec<u32> = BagReader::open(&bag)
        .unwrap()
        .messages(Some(&["/coverage"]))
        .unwrap()
        .iter()
        .map(|m| Coverage::from_cdr(&m.data).unwrap().seen)
        .collect();
    assert_eq!(seen, (0..BURST).collect::<Vec<_>>());
}
