//! Writes /coverage messages as fast as a recorder would under a burst (one every `PERIOD_US`
//! µs of wall time, `seen` = message number) into BAG_DIR, flushing every FLUSH_MS, and prints
//! "flushed N" after every flush, forever: the crash test SIGKILLs it and checks that the bag
//! opens and holds at least the first N messages in order.
//! Usage: crash_writer BAG_DIR [PERIOD_US] [FLUSH_MS]

use std::time::{Duration, SystemTime, UNIX_EPOCH};

use magscan_msgs::{builtin_interfaces::Time, std_msgs::Header, Coverage, RosMessage};
use magscan_bag::qos::design_qos;
use magscan_bag::{BagOptions, BagWriter};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let dir = args.next().ok_or("usage: crash_writer BAG_DIR [PERIOD_US] [FLUSH_MS]")?;
    let period = Duration::from_micros(args.next().map_or(Ok(1000), |a| a.parse())?);
    let flush = Duration::from_millis(args.next().map_or(Ok(200), |a| a.parse())?);
    let mut bag = BagWriter::create(std::path::Path::new(&dir), BagOptions { flush_interval: flush, ..Default::default() })?;
    bag.add_topic("/coverage", Coverage::TYPE_NAME, Coverage::DEFINITION, &[design_qos("/coverage")])?;
    let mut last_flushed_report = 0;
    for n in 0u32.. {
        let now = SystemTime::now().duration_since(UNIX_EPOCH)?.as_nanos() as u64;
        let msg = Coverage {
            header: Header::new(Time::from_nanos(n as i64 * 100_000_000), "world"),
            ratio: n as f64 / 1e6,
            seen: n,
            total: 1_000_000,
            step_gain: 1e-6,
        };
        bag.write("/coverage", now, msg.header.stamp.to_nanos() as u64, &msg.to_cdr())?;
        if bag.flushed_messages() != last_flushed_report {
            last_flushed_report = bag.flushed_messages();
            println!("flushed {last_flushed_report}");
        }
        std::thread::sleep(period);
    }
    Ok(())
}
