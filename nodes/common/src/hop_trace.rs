//! Wall-clock marks of the lock-step loop's legs, so `magscan_dds_bench` can say where a step's time
//! goes hop by hop (issue 11). Off unless [`start`] turned it on; a node then pays one relaxed atomic
//! load per mark. The marks are process-wide, so they time a graph whose nodes are threads of one
//! process (the bench's `Graph`), all on one [`Instant`] timeline.
//!
//! One step `k` of the loop, in order: the sim publishes state `k` ([`Mark::SimOut`]), the policy
//! takes its odometry ([`Mark::PolicyIn`]) and publishes a command ([`Mark::PolicyOut`]), the actuator
//! takes it ([`Mark::ActuatorIn`]) and publishes pose `k + 1` ([`Mark::ActuatorOut`]), the sim takes
//! that pose ([`Mark::SimIn`]). Each mark carries the step its message belongs to: `k` for the first
//! three, `k + 1` for the last three.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// A point in one step of the lock-step loop (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Mark {
    /// sim_node starts publishing state `k` (odometry first).
    SimOut,
    /// policy_node has taken the odometry of step `k` from DDS.
    PolicyIn,
    /// policy_node publishes its command on the state of step `k`.
    PolicyOut,
    /// magnet_actuator_node has taken the command that moves the magnet to step `k + 1`.
    ActuatorIn,
    /// magnet_actuator_node publishes the pose of step `k + 1`.
    ActuatorOut,
    /// sim_node has the pose of step `k + 1`.
    SimIn,
}

static ON: AtomicBool = AtomicBool::new(false);
static MARKS: Mutex<Vec<(Mark, u64, Instant)>> = Mutex::new(Vec::new());

/// Starts recording (dropping what an earlier run left).
pub fn start() {
    MARKS.lock().unwrap_or_else(|e| e.into_inner()).clear();
    ON.store(true, Ordering::SeqCst);
}

/// Stops recording and returns the marks: `(mark, step of its message, when)`.
pub fn stop() -> Vec<(Mark, u64, Instant)> {
    ON.store(false, Ordering::SeqCst);
    std::mem::take(&mut *MARKS.lock().unwrap_or_else(|e| e.into_inner()))
}

/// Records `mark` for the message of `step` now, if recording.
pub fn mark(mark: Mark, step: u64) {
    if recording() {
        mark_at(mark, step, Instant::now());
    }
}

/// Records `mark` for the message of `step` at `at`, if recording.
pub fn mark_at(mark: Mark, step: u64, at: Instant) {
    if ON.load(Ordering::Relaxed) {
        MARKS.lock().unwrap_or_else(|e| e.into_inner()).push((mark, step, at));
    }
}

/// Whether marks are being recorded (a node can skip reading the clock when not).
pub fn recording() -> bool {
    ON.load(Ordering::Relaxed)
}

/// The five legs of a step, s: sim → policy (the odometry hop), the policy (waiting for the rest of
/// its observation, then inference), policy → actuator (the command hop), the actuator, actuator →
/// sim (the pose hop).
pub const LEGS: [(&str, Mark, Mark); 5] = [
    ("sim → policy (/odom hop)", Mark::SimOut, Mark::PolicyIn),
    ("policy (rest of its observation + inference)", Mark::PolicyIn, Mark::PolicyOut),
    ("policy → actuator (/magnet/cmd_vel hop)", Mark::PolicyOut, Mark::ActuatorIn),
    ("actuator (step + publish)", Mark::ActuatorIn, Mark::ActuatorOut),
    ("actuator → sim (/magnet/pose hop)", Mark::ActuatorOut, Mark::SimIn),
];

/// Each leg's durations over the steps that have both of its marks, s (the first mark of a kind per
/// step counts: a republished state or a repeated command is not a new step). The legs that start
/// at step `k` and end at `k + 1` pair the end mark of step `k + 1` with the start mark of step `k`.
pub fn leg_durations(marks: &[(Mark, u64, Instant)]) -> [Vec<f64>; 5] {
    use std::collections::HashMap;
    let mut first: HashMap<(Mark, u64), Instant> = HashMap::new();
    for &(m, k, t) in marks {
        first.entry((m, k)).or_insert(t);
    }
    // The step a mark's message belongs to, counted from the step the loop's leg starts at.
    let offset = |m: Mark| match m {
        Mark::SimOut | Mark::PolicyIn | Mark::PolicyOut => 0,
        Mark::ActuatorIn | Mark::ActuatorOut | Mark::SimIn => 1,
    };
    let mut steps: Vec<u64> = first.keys().filter(|(m, _)| *m == Mark::SimOut).map(|(_, k)| *k).collect();
    steps.sort_unstable();
    LEGS.map(|(_, from, to)| {
        steps
            .iter()
            .filter_map(|&k| {
                let a = first.get(&(from, k + offset(from)))?;
                let b = first.get(&(to, k + offset(to)))?;
                (b >= a).then(|| (*b - *a).as_secs_f64())
            })
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn legs_pair_each_steps_marks_and_ignore_repeats() {
        let t0 = Instant::now();
        let at = |us: u64| t0 + Duration::from_micros(us);
        let mut marks = Vec::new();
        for k in 0..3u64 {
            let base = 1000 * k;
            marks.push((Mark::SimOut, k, at(base)));
            marks.push((Mark::SimOut, k, at(base + 5))); // a republish: not a new step
            marks.push((Mark::PolicyIn, k, at(base + 10)));
            marks.push((Mark::PolicyOut, k, at(base + 30)));
            marks.push((Mark::ActuatorIn, k + 1, at(base + 60)));
            marks.push((Mark::ActuatorOut, k + 1, at(base + 100)));
            marks.push((Mark::SimIn, k + 1, at(base + 150)));
        }
        // A step whose pose never came: its last leg has no end.
        marks.push((Mark::SimOut, 3, at(3000)));
        let legs = leg_durations(&marks);
        let us = |v: &Vec<f64>| v.iter().map(|s| (s * 1e6).round() as u64).collect::<Vec<_>>();
        assert_eq!(us(&legs[0]), vec![10, 10, 10]);
        assert_eq!(us(&legs[1]), vec![20, 20, 20]);
        assert_eq!(us(&legs[2]), vec![30, 30, 30]);
        assert_eq!(us(&legs[3]), vec![40, 40, 40]);
        assert_eq!(us(&legs[4]), vec![50, 50, 50]);
    }
}
