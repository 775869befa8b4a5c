//! Writes a bag with every magscan_msgs sample, one topic per type (`/sample/<pkg>/<Type>`),
//! three messages each, log times 1 ms apart, publish time = log time − 0.5 ms.
//! Usage: write_sample_bag BAG_DIR. Read by tests/python/test_bags_readers.py.

use magscan_bag::qos::QosProfile;
use magscan_bag::{BagOptions, BagWriter};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args().nth(1).ok_or("usage: write_sample_bag BAG_DIR")?;
    let mut bag = BagWriter::create(std::path::Path::new(&dir), BagOptions::default())?;
    let samples = magscan_msgs::samples::all();
    for s in &samples {
        let topic = format!("/sample/{}", s.type_name.replace("/msg/", "/"));
        bag.add_topic(&topic, s.type_name, s.definition, &[QosProfile::reliable(10)])?;
    }
    let mut t: u64 = 1_700_000_000_000_000_000;
    for _ in 0..3 {
        for s in &samples {
            let topic = format!("/sample/{}", s.type_name.replace("/msg/", "/"));
            bag.write(&topic, t, t - 500_000, &s.cdr)?;
            t += 1_000_000;
        }
    }
    let summary = bag.close()?;
    println!("{}", summary.message_count);
    Ok(())
}
