//! Replay timing for `magscan play`: message i goes out (log_time_i − log_time_0) / rate after
//! the start, in recorded order. The clock and the publisher are injected, so the schedule is
//! tested without DDS or real sleeping.

use std::time::Duration;

use crate::BagMessage;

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
pub fn check_rate(rate: f64) -> Result<f64, String> {
    if rate.is_finite() && rate > 0.0 {
        Ok(rate)
    } else {
        Err(format!("--rate {rate}: must be a finite factor > 0"))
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
            Ok::<(), ()>(())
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

    #[test]
    fn bad_rates_are_rejected() {
        assert!(check_rate(0.0).is_err());
        assert!(check_rate(-1.0).is_err());
        assert!(check_rate(f64::NAN).is_err());
        assert_eq!(check_rate(2.5), Ok(2.5));
    }
}
