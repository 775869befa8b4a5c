//! Bag writer/reader round trips (external readers: tests/python/test_bags_readers.py).

use magscan_msgs::samples;
use magscan_bag::qos::{design_qos, parse_offered_qos_profiles, QosProfile};
use magscan_bag::{BagError, BagOptions, BagReader, BagWriter};

#[test]
fn every_sample_round_trips_through_a_bag() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run1");
    let mut bag = BagWriter::create(&dir, BagOptions::default()).unwrap();
    let all = samples::all();
    for (i, s) in all.iter().enumerate() {
        bag.add_topic(&format!("/t{i}"), s.type_name, s.definition, &[design_qos("/coverage")]).unwrap();
        bag.write(&format!("/t{i}"), 1_000 + i as u64, 500 + i as u64, &s.cdr).unwrap();
    }
    let summary = bag.close().unwrap();
    assert_eq!(summary.message_count, all.len() as u64);
    assert_eq!((summary.start_ns, summary.end_ns), (Some(1_000), Some(1_000 + all.len() as u64 - 1)));

    let reader = BagReader::open(&dir).unwrap();
    assert_eq!(reader.name(), "run1");
    let info = &reader.metadata().unwrap().rosbag2_bagfile_information;
    assert_eq!(info.message_count, all.len() as u64);
    assert_eq!(info.relative_file_paths, ["run1_0.mcap"]);
    let messages = reader.messages(None).unwrap();
    assert_eq!(messages.len(), all.len());
    for (i, (m, s)) in messages.iter().zip(&all).enumerate() {
        assert_eq!((m.topic.as_str(), m.type_name.as_str()), (format!("/t{i}").as_str(), s.type_name));
        assert_eq!((m.log_time, m.publish_time), (1_000 + i as u64, 500 + i as u64));
        assert_eq!(m.data, s.cdr);
    }
    let topics = reader.topics().unwrap();
    assert_eq!(topics["/t0"].definition, all[0].definition);
    assert_eq!(parse_offered_qos_profiles(&topics["/t0"].offered_qos_profiles).unwrap(), vec![QosProfile::reliable(10)]);
    // The same file read directly.
    assert_eq!(BagReader::open(&dir.join("run1_0.mcap")).unwrap().messages(None).unwrap().len(), all.len());
}

#[test]
fn a_bag_is_readable_after_every_flush_before_close() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("open");
    let mut bag = BagWriter::create(&dir, BagOptions { flush_interval: std::time::Duration::from_secs(3600), ..Default::default() }).unwrap();
    let s = &samples::of_type("magscan_msgs/msg/Coverage");
    bag.add_topic("/coverage", s.type_name, s.definition, &[]).unwrap();
    for n in 0..5u64 {
        bag.write("/coverage", n, n, &s.cdr).unwrap();
    }
    // Not flushed yet: the file on disk is the (readable, empty) state of the first flush.
    assert_eq!(BagReader::open(&dir).unwrap().messages(None).unwrap().len(), 0);
    bag.flush().unwrap();
    assert_eq!(BagReader::open(&dir).unwrap().messages(None).unwrap().len(), 5);
    bag.write("/coverage", 9, 9, &s.cdr).unwrap();
    bag.flush().unwrap();
    assert_eq!(BagReader::open(&dir).unwrap().messages(None).unwrap().len(), 6);
    bag.close().unwrap();
    assert_eq!(BagReader::open(&dir).unwrap().messages(None).unwrap().len(), 6);
}

#[test]
fn existing_bags_are_never_overwritten() {
    let tmp = tempfile::tempdir().unwrap();
    let err = BagWriter::create(tmp.path(), BagOptions::default()).err().unwrap();
    assert!(matches!(err, BagError::Exists(_)), "{err}");
}

#[test]
fn topic_errors_name_the_topic() {
    let tmp = tempfile::tempdir().unwrap();
    let mut bag = BagWriter::create(&tmp.path().join("b"), BagOptions::default()).unwrap();
    let err = bag.write("/nope", 0, 0, &[]).unwrap_err();
    assert_eq!(err.to_string(), "topic /nope was not added to the bag");
    let s = samples::all();
    bag.add_topic("/x", s[0].type_name, s[0].definition, &[]).unwrap();
    let err = bag.add_topic("/x", s[1].type_name, s[1].definition, &[]).unwrap_err();
    assert!(err.to_string().contains("/x has type builtin_interfaces/msg/Time"), "{err}");
}

#[test]
fn broken_bags_are_one_line_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("junk.mcap");
    std::fs::write(&file, b"not an mcap file at all").unwrap();
    let err = BagReader::open(&file).unwrap().messages(None).unwrap_err();
    assert!(err.to_string().starts_with(&file.display().to_string()), "{err}");
    assert!(!err.to_string().contains('\n'));
    let dir = tmp.path().join("bag");
    std::fs::create_dir(&dir).unwrap();
    std::fs::write(dir.join("metadata.yaml"), "rosbag2_bagfile_information: 3\n").unwrap();
    let err = BagReader::open(&dir).err().unwrap();
    assert!(err.to_string().contains("metadata.yaml: not rosbag2 metadata"), "{err}");
    assert!(BagReader::open(&tmp.path().join("missing")).is_err());
}
