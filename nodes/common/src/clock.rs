//! Injected clocks. Nodes never read the wall clock directly: they get a [`Clock`] so tests can
//! drive time by hand and the sim can run in real time × a factor or in lock-step.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A source of (simulated) time in seconds.
pub trait Clock: Send + Sync {
    /// Current time, s.
    fn now_s(&self) -> f64;
    /// Blocks until `now_s() >= t_s` where the clock is paced by the wall (real time × factor); a
    /// clock that is driven externally (lock-step, test) returns at once.
    fn wait_until(&self, t_s: f64);
}

/// Real time × `factor` since creation (factor 2 = twice as fast as the wall clock).
#[derive(Debug)]
pub struct ScaledWallClock {
    start: Instant,
    factor: f64,
}

impl ScaledWallClock {
    /// Starts at 0 now.
    pub fn new(factor: f64) -> Self {
        ScaledWallClock { start: Instant::now(), factor }
    }
}

impl Clock for ScaledWallClock {
    fn now_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64() * self.factor
    }
    fn wait_until(&self, t_s: f64) {
        let now = self.now_s();
        if t_s > now {
            std::thread::sleep(Duration::from_secs_f64((t_s - now) / self.factor));
        }
    }
}

/// Time set from outside: by the sim's step counter (lock-step), from `/clock` messages, or by a test.
/// Cloning shares the same time.
#[derive(Clone, Debug, Default)]
pub struct SetClock {
    bits: Arc<AtomicU64>,
}

impl SetClock {
    /// At `t_s`.
    pub fn at(t_s: f64) -> Self {
        let c = SetClock::default();
        c.set(t_s);
        c
    }
    /// Sets the time (s).
    pub fn set(&self, t_s: f64) {
        self.bits.store(t_s.to_bits(), Ordering::SeqCst);
    }
    /// Advances by `dt_s`.
    pub fn advance(&self, dt_s: f64) {
        self.set(self.now_s() + dt_s);
    }
}

impl Clock for SetClock {
    fn now_s(&self) -> f64 {
        f64::from_bits(self.bits.load(Ordering::SeqCst))
    }
    fn wait_until(&self, _t_s: f64) {}
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_clock_is_shared_and_never_blocks() {
        let a = SetClock::at(1.0);
        let b = a.clone();
        b.advance(0.5);
        assert_eq!(a.now_s(), 1.5);
        a.wait_until(100.0);
        assert_eq!(a.now_s(), 1.5);
    }

    #[test]
    fn scaled_clock_runs_faster() {
        let c = ScaledWallClock::new(50.0);
        c.wait_until(0.5); // 10 ms of wall time
        assert!(c.now_s() >= 0.5);
    }
}

/// How the node graph advances simulated time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ClockMode {
    /// The sim steps at wall time × a factor and uses the latest magnet pose it has.
    Realtime,
    /// The sim advances one control step only when the magnet pose for that step has arrived.
    Lockstep,
}
