//! Replay for `magscan play`, without DDS: which messages go out on which topics ([`Replay`]) and
//! when (message i goes out (log_time_i − log_time_0) / rate after the start, in recorded order).
//! The clock and the publisher are injected ([`PlayClock`], [`Publish`]), so the schedule is
//! tested without DDS or real sleeping; `recorder_node::dds::play_bag` is the DDS publisher.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crate::raw::RawCdr;
use crate::{BagError, BagMessage, BagReader};

/// The wall clock of a replay.
pub trait PlayClock {
    /// Time since the replay started.
    fn elapsed(&mut self) -> Duration;
    /// Sleep until `elapsed()` reaches `t` (return at once if it already has).
    fn sleep_until(&mut self, t: Duration);
}

/// The real clock.
pub struct WallClock(std::time::Instant);

impl WallClock {
    /// Starts now.
    pub fn start() -> WallClock {
        WallClock(std::time::Instant::now())
    }
}

impl PlayClock for WallClock {
    fn elapsed(&mut self) -> Duration {
        self.0.elapsed()
    }
    fn sleep_until(&mut self, t: Duration) {
        let now = self.0.elapsed();
        if t > now {
            std::thread::sleep(t - now);
        }
    }
}

/// Check a `--rate`.
pub fn check_rate(rate: f64) -> Result<f64, PlayError> {
    if rate.is_finite() && rate > 0.0 {
        Ok(rate)
    } else {
        Err(PlayError::Rate(rate))
    }
}

/// When each message is due, relative to the start of the replay.
pub fn schedule(log_times_ns: &[u64], rate: f64) -> Vec<Duration> {
    let Some(&first) = log_times_ns.first() else { return Vec::new() };
    log_times_ns
        .iter()
        .map(|&t| Duration::from_secs_f64(t.saturating_sub(first) as f64 * 1e-9 / rate))
        .collect()
}

/// How a replay went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlayStats {
    /// Messages published.
    pub published: usize,
    /// Largest lateness of a message against its schedule.
    pub max_late: Duration,
}

/// Publish `messages` at their recorded timing × 1/`rate`; stops at the first publish error.
pub fn play<E>(
    messages: &[BagMessage],
    rate: f64,
    clock: &mut dyn PlayClock,
    mut publish: impl FnMut(&BagMessage) -> Result<(), E>,
) -> Result<PlayStats, E> {
    let log_times: Vec<u64> = messages.iter().map(|m| m.log_time).collect();
    let mut stats = PlayStats { published: 0, max_late: Duration::ZERO };
    for (message, due) in messages.iter().zip(schedule(&log_times, rate)) {
        clock.sleep_until(due);
        stats.max_late = stats.max_late.max(clock.elapsed().saturating_sub(due));
        publish(message)?;
        stats.published += 1;
    }
    Ok(stats)
}

/// How long [`Replay::run`] keeps the publishers after the last message, so that reliable
/// subscribers can repair the last samples.
pub const LINGER: Duration = Duration::from_millis(500);

/// Where a replay sends its messages: one publisher per topic of [`Replay::topics`], made by the
/// transport before [`Replay::run`].
pub trait Publish {
    /// Publish one message's CDR payload (without its encapsulation header) on `topic`; the error
    /// is one line ([`PlayError::Publish`]).
    fn publish(&mut self, topic: &str, payload: RawCdr) -> Result<(), PlayError>;
}

/// A bag opened for replay: every message in recorded order, and the replay speed.
#[derive(Debug, Clone)]
pub struct Replay {
    name: String,
    messages: Vec<BagMessage>,
    rate: f64,
    linger: Duration,
}

/// Why a replay ended early: stopped from outside, or a message that could not go out.
enum Halt {
    Stopped,
    Failed(PlayError),
}

impl From<BagError> for PlayError {
    fn from(e: BagError) -> Self {
        PlayError::Bag(e)
    }
}

/// Why a replay could not open or run (one line).
#[derive(Debug, thiserror::Error)]
pub enum PlayError {
    /// A `--rate` that is not a finite factor > 0.
    #[error("--rate {0}: must be a finite factor > 0")]
    Rate(f64),
    /// The bag could not be read. (Not `#[from]`: the bag error's own source would then be printed
    /// twice by `{:#}`; its message already includes it.)
    #[error("{0}")]
    Bag(BagError),
    /// A message whose payload is not little-endian CDR.
    #[error("{topic}: a {type_name} message is not little-endian CDR")]
    NotCdr {
        /// Topic.
        topic: String,
        /// Its type.
        type_name: String,
    },
    /// The transport could not publish a message.
    #[error("cannot publish {topic}: {message}")]
    Publish {
        /// Topic.
        topic: String,
        /// The transport's error.
        message: String,
    },
}

impl Replay {
    /// Reads the bag (directory or `.mcap`) at `path` for a replay at `rate` × the recorded speed;
    /// a bad rate or an unreadable bag is a one-line error.
    pub fn open(path: &Path, rate: f64) -> Result<Replay, PlayError> {
        let rate = check_rate(rate)?;
        let reader = BagReader::open(path)?;
        let messages = reader.messages(None)?;
        Ok(Replay { name: reader.name(), messages, rate, linger: LINGER })
    }

    /// Keep the publishers this long after the last message instead of [`LINGER`].
    pub fn linger(mut self, linger: Duration) -> Replay {
        self.linger = linger;
        self
    }

    /// The bag's name (for error messages).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The messages, in recorded order.
    pub fn messages(&self) -> &[BagMessage] {
        &self.messages
    }

    /// Every topic with messages, as `(topic, type name of its first message)`, in the order of
    /// their first messages (the order publishers are made in).
    pub fn topics(&self) -> Vec<(&str, &str)> {
        let mut topics: Vec<(&str, &str)> = Vec::new();
        for m in &self.messages {
            if !topics.iter().any(|(t, _)| *t == m.topic) {
                topics.push((&m.topic, &m.type_name));
            }
        }
        topics
    }

    /// Waits `delay` (time for subscribers to match, as `ros2 bag play --delay`), publishes every
    /// message on `out` at its recorded timing × 1/rate, then keeps the publishers a moment ([`LINGER`]). Once
    /// `stop` is set, the replay ends at the next message and reports nothing published.
    pub fn run(&self, out: &mut dyn Publish, delay: Duration, stop: &AtomicBool) -> Result<PlayStats, PlayError> {
        let pause = |d: Duration| {
            let start = Instant::now();
            while start.elapsed() < d && !stop.load(Ordering::SeqCst) {
                std::thread::sleep(d.saturating_sub(start.elapsed()).min(Duration::from_millis(50)));
            }
        };
        pause(delay);
        let mut clock = WallClock::start();
        let result = play(&self.messages, self.rate, &mut clock, |m| {
            if stop.load(Ordering::SeqCst) {
                return Err(Halt::Stopped);
            }
            let raw = RawCdr::from_bag_bytes(&m.data).ok_or_else(|| Halt::Failed(PlayError::NotCdr { topic: m.topic.clone(), type_name: m.type_name.clone() }))?;
            out.publish(&m.topic, raw).map_err(Halt::Failed)
        });
        let stats = match result {
            Ok(stats) => stats,
            Err(Halt::Stopped) => PlayStats { published: 0, max_late: Duration::ZERO },
            Err(Halt::Failed(e)) => return Err(e),
        };
        pause(self.linger);
        Ok(stats)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A clock that jumps to whatever it is asked to sleep until, and records the sleeps.
    struct FakeClock {
        now: Duration,
        sleeps: Vec<Duration>,
    }

    impl PlayClock for FakeClock {
        fn elapsed(&mut self) -> Duration {
            self.now
        }
        fn sleep_until(&mut self, t: Duration) {
            self.sleeps.push(t);
            self.now = self.now.max(t);
        }
    }

    fn message(log_time: u64) -> BagMessage {
        BagMessage { topic: "/t".into(), type_name: "x/msg/Y".into(), log_time, publish_time: 0, data: vec![] }
    }

    #[test]
    fn recorded_gaps_scale_with_the_rate() {
        let t0 = 1_700_000_000_000_000_000;
        let times = [t0, t0 + 100_000_000, t0 + 100_000_000, t0 + 1_000_000_000];
        assert_eq!(schedule(&times, 1.0), [0, 100, 100, 1000].map(Duration::from_millis));
        assert_eq!(schedule(&times, 2.0), [0, 50, 50, 500].map(Duration::from_millis));
        assert_eq!(schedule(&times, 0.5), [0, 200, 200, 2000].map(Duration::from_millis));
        assert!(schedule(&[], 1.0).is_empty());
    }

    #[test]
    fn play_publishes_in_order_at_the_schedule() {
        let messages: Vec<BagMessage> = [5_000_000_000u64, 5_100_000_000, 5_300_000_000].map(message).to_vec();
        let mut clock = FakeClock { now: Duration::ZERO, sleeps: vec![] };
        let mut published = Vec::new();
        let stats = play(&messages, 4.0, &mut clock, |m| {
            published.push(m.log_time);
            Ok::<(), std::convert::Infallible>(())
        })
        .unwrap();
        assert_eq!(published, [5_000_000_000, 5_100_000_000, 5_300_000_000]);
        assert_eq!(clock.sleeps, [0, 25, 75].map(Duration::from_millis));
        assert_eq!(stats, PlayStats { published: 3, max_late: Duration::ZERO });
    }

    #[test]
    fn a_publish_error_stops_the_replay() {
        let messages: Vec<BagMessage> = [1u64, 2, 3].map(message).to_vec();
        let mut clock = FakeClock { now: Duration::ZERO, sleeps: vec![] };
        let mut count = 0;
        let result = play(&messages, 1.0, &mut clock, |_| {
            count += 1;
            if count == 2 { Err("down") } else { Ok(()) }
        });
        assert_eq!(result, Err("down"));
        assert_eq!(count, 2);
    }

    /// Records what a replay publishes.
    #[derive(Default)]
    struct Recording(Vec<(String, Vec<u8>)>);

    impl Publish for Recording {
        fn publish(&mut self, topic: &str, payload: RawCdr) -> Result<(), PlayError> {
            self.0.push((topic.to_string(), payload.0));
            Ok(())
        }
    }

    #[test]
    fn a_replay_publishes_every_payload_on_its_topic_in_recorded_order() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("replay");
        let coverage = magscan_msgs::samples::of_type("magscan_msgs/msg/Coverage");
        let twist = magscan_msgs::samples::of_type("geometry_msgs/msg/Twist");
        let mut bag = crate::BagWriter::create(&dir, crate::BagOptions::default()).unwrap();
        bag.add_topic("/b", twist.type_name, twist.definition, &[]).unwrap();
        bag.add_topic("/a", coverage.type_name, coverage.definition, &[]).unwrap();
        for (i, (topic, cdr)) in [("/b", &twist.cdr), ("/a", &coverage.cdr), ("/b", &twist.cdr)].into_iter().enumerate() {
            bag.write(topic, 1_000_000 * i as u64, 0, cdr).unwrap();
        }
        bag.close().unwrap();

        let replay = Replay::open(&dir, 1.0).unwrap().linger(Duration::ZERO);
        assert_eq!(replay.name(), "replay");
        assert_eq!(replay.topics(), [("/b", twist.type_name), ("/a", coverage.type_name)]);
        let mut out = Recording::default();
        let stats = replay.run(&mut out, Duration::ZERO, &AtomicBool::new(false)).unwrap();
        assert_eq!(stats.published, 3);
        let topics: Vec<&str> = out.0.iter().map(|(t, _)| t.as_str()).collect();
        assert_eq!(topics, ["/b", "/a", "/b"]);
        assert_eq!(RawCdr(out.0[1].1.clone()).to_bag_bytes(), coverage.cdr, "the bytes of the bag, untouched");

        let stopped = replay.run(&mut Recording::default(), Duration::ZERO, &AtomicBool::new(true)).unwrap();
        assert_eq!(stopped.published, 0, "a stopped replay reports nothing published");
        assert!(Replay::open(&dir, 0.0).unwrap_err().to_string().contains("--rate"));
    }

    #[test]
    fn bad_rates_are_rejected() {
        assert!(check_rate(0.0).is_err());
        assert!(check_rate(-1.0).is_err());
        assert!(check_rate(f64::NAN).is_err());
        assert_eq!(check_rate(2.5).ok(), Some(2.5));
    }
}
