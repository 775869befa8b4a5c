//! `teleop_node`: drives `/magnet/cmd_vel` from the keyboard with teleop_twist_keyboard's keys and
//! speed steps, or replays a timed key script (`--keys FILE`). [`run`] is the node behind a
//! [`TeleopIo`]; [`dds`] wires it to ROS 2 and the terminal.
#![warn(missing_docs)]

pub mod dds;
pub mod keys;

use std::time::Duration;

use serde::{Deserialize, Serialize};

pub use keys::{parse_script, ScriptError, Teleop, TimedKey, TwistCmd};

/// The node's name.
pub const NODE_NAME: &str = "teleop_node";

/// The magnet's top speed with the default actuator limits (`sim_core::world::default_actuator`'s
/// `max_speed_mps`), m/s: teleop's initial speed, so a held key drives the magnet as fast as it goes
/// and the speed keys (z/x: −10 %) slow it from there.
pub const MAGNET_TOP_SPEED_MPS: f64 = 0.1;

/// Parameters (`--ros-args -p speed:=0.05 ...`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TeleopConfig {
    /// Initial linear speed, m/s (teleop_twist_keyboard's `speed`). Its 0.5 m/s default is clamped
    /// to the magnet's 0.1 m/s by the actuator, so the first 16 presses of z (−10 % each) would change
    /// nothing; ours starts at the magnet's top speed instead ([`MAGNET_TOP_SPEED_MPS`]).
    #[schemars(range(min = 0.0))]
    pub speed: f64,
    /// Initial angular speed, rad/s (published as angular.z; the magnet ignores it).
    #[schemars(range(min = 0.0))]
    pub turn: f64,
    /// Republish the current command at this rate, Hz (teleop_twist_keyboard's `repeat_rate`;
    /// non-zero by default so the actuator's 200 ms watchdog does not stop a held direction).
    #[schemars(range(min = 0.0))]
    pub repeat_rate_hz: f64,
    /// Stop after this long without a key, s (teleop_twist_keyboard's `key_timeout`; 0 = never).
    #[schemars(range(min = 0.0))]
    pub key_timeout_s: f64,
}

impl Default for TeleopConfig {
    fn default() -> Self {
        TeleopConfig { speed: MAGNET_TOP_SPEED_MPS, turn: 1.0, repeat_rate_hz: 10.0, key_timeout_s: 0.0 }
    }
}

/// A keyboard event.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KeyEvent {
    /// A key press.
    Key(char),
    /// Ctrl-C / end of input.
    Quit,
}

/// The sim's latest `/coverage`: what the teleop screen shows as it changes.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Progress {
    /// Simulation time of the sample, s since the sim started.
    pub time_s: f64,
    /// Coverage, % of the stomach's vertices seen.
    pub coverage_pct: f64,
}

/// The one progress line: time and coverage (rewritten in place on the terminal).
pub fn progress_line(p: &Progress) -> String {
    format!("t = {:6.1} s   coverage {:6.2} %", p.time_s, p.coverage_pct)
}

/// The end-of-run summary teleop prints when the sim's episode ends.
pub fn summary_line(p: &Progress, reason: &str) -> String {
    format!("episode ended ({reason}) at {:.1} s: coverage {:.2} % (the sim's summary follows)", p.time_s, p.coverage_pct)
}

/// The transport and the terminal.
pub trait TeleopIo {
    /// The next key within `timeout`, if any.
    fn next_key(&mut self, timeout: Duration) -> Option<KeyEvent>;
    /// The node's clock, s (sim time from /clock over DDS).
    fn now_s(&self) -> f64;
    /// Publishes a command.
    fn publish(&mut self, cmd: &TwistCmd);
    /// Shows a status line.
    fn status(&mut self, line: &str);
    /// The newest `/coverage` sample since the last call, if one arrived.
    fn progress(&mut self) -> Option<Progress>;
    /// Rewrites the progress line in place.
    fn show_progress(&mut self, line: &str);
    /// The end reason once `/episode` says the sim's episode ended (then the run is over).
    fn episode_end(&mut self) -> Option<String>;
    /// A new linear speed (`ros2 param set /teleop_node speed V`, already checked) since the last call.
    fn new_speed(&mut self) -> Option<f64> {
        None
    }
}

/// The parameters `ros2 param set` changes while the node runs.
pub const LIVE_PARAMETERS: &[&str] = &["speed"];

/// A parameter out of its limits (one line).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{name} must be a finite number >= 0, got {value}")]
pub struct TeleopConfigError {
    /// The parameter.
    pub name: &'static str,
    /// Its value.
    pub value: f64,
}

/// The config's limits: speeds and rates are finite and not negative.
pub fn check(c: &TeleopConfig) -> Result<(), TeleopConfigError> {
    for (name, value) in [("speed", c.speed), ("turn", c.turn), ("repeat_rate_hz", c.repeat_rate_hz), ("key_timeout_s", c.key_timeout_s)] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(TeleopConfigError { name, value });
        }
    }
    Ok(())
}

/// The status line after a speed change (teleop_twist_keyboard's).
fn speed_line(teleop: &Teleop) -> String {
    format!("currently:\tspeed {:.5}\tturn {:.3}", teleop.speed, teleop.turn)
}

/// Takes a live speed change: the next command (a held key's repeat included) goes at the new speed.
fn follow_speed(teleop: &mut Teleop, io: &mut impl TeleopIo) {
    if let Some(speed) = io.new_speed() {
        teleop.speed = speed;
        io.status(&speed_line(teleop));
    }
}

/// Interactive: keys from the terminal until Ctrl-C or the end of the sim's episode, with the time
/// and coverage shown as they change and a summary line at the episode's end. Returns the number of
/// commands published.
pub fn run(config: &TeleopConfig, io: &mut impl TeleopIo) -> u64 {
    let mut teleop = Teleop::new(config.speed, config.turn);
    let period = if config.repeat_rate_hz > 0.0 { 1.0 / config.repeat_rate_hz } else { f64::INFINITY };
    let mut published = 0u64;
    let mut last_pub = io.now_s();
    let mut last_key = io.now_s();
    let mut latest = Progress::default();
    io.status(keys::HELP);
    loop {
        if let Some(p) = io.progress() {
            latest = p;
            io.show_progress(&progress_line(&p));
        }
        if let Some(reason) = io.episode_end() {
            if let Some(p) = io.progress() {
                latest = p;
            }
            io.status(&summary_line(&latest, &reason));
            break;
        }
        follow_speed(&mut teleop, io);
        let wait = Duration::from_secs_f64(period.min(0.1));
        match io.next_key(wait) {
            Some(KeyEvent::Quit) => break,
            Some(KeyEvent::Key(c)) => {
                let cmd = teleop.key(c);
                last_key = io.now_s();
                if keys::speed_binding(c).is_some() {
                    io.status(&speed_line(&teleop));
                }
                io.publish(&cmd);
                published += 1;
                last_pub = io.now_s();
            }
            None => {}
        }
        let now = io.now_s();
        if config.key_timeout_s > 0.0 && now - last_key > config.key_timeout_s && teleop.twist() != TwistCmd::default() {
            teleop.key('k');
            io.publish(&teleop.twist());
            published += 1;
            last_pub = now;
        }
        if now - last_pub >= period {
            io.publish(&teleop.twist());
            published += 1;
            last_pub = now;
        }
    }
    io.publish(&TwistCmd::default());
    published + 1
}

/// Replays `script` against the node's clock (key at `t_s` fires once `now_s() >= t_s`),
/// republishing at the repeat rate in between; stops the magnet and returns after the last key.
pub fn run_script(config: &TeleopConfig, script: &[TimedKey], io: &mut impl TeleopIo) -> u64 {
    let mut teleop = Teleop::new(config.speed, config.turn);
    let period = if config.repeat_rate_hz > 0.0 { 1.0 / config.repeat_rate_hz } else { f64::INFINITY };
    let mut published = 0u64;
    let mut next = 0usize;
    let mut last_pub = f64::NEG_INFINITY;
    while next < script.len() {
        if let Some(KeyEvent::Quit) = io.next_key(Duration::from_millis(2)) {
            break;
        }
        follow_speed(&mut teleop, io);
        let now = io.now_s();
        let mut fired = false;
        while next < script.len() && script[next].t_s <= now {
            teleop.key(script[next].key);
            next += 1;
            fired = true;
        }
        if fired || (now - last_pub >= period && last_pub.is_finite()) {
            io.publish(&teleop.twist());
            published += 1;
            last_pub = now;
        }
    }
    io.publish(&TwistCmd::default());
    published + 1
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    /// Time advances 10 ms per `next_key` call; keys are queued by test time.
    struct FakeIo {
        t: Cell<f64>,
        keys: Vec<(f64, KeyEvent)>,
        sent: Vec<(f64, TwistCmd)>,
        screen: Vec<String>,
        coverage: Vec<Progress>,
        end: Option<(f64, &'static str)>,
    }

    impl TeleopIo for FakeIo {
        fn next_key(&mut self, _timeout: Duration) -> Option<KeyEvent> {
            self.t.set(self.t.get() + 0.01);
            if let Some(&(at, k)) = self.keys.first() {
                if at <= self.t.get() {
                    self.keys.remove(0);
                    return Some(k);
                }
            }
            None
        }
        fn now_s(&self) -> f64 {
            self.t.get()
        }
        fn publish(&mut self, cmd: &TwistCmd) {
            self.sent.push((self.t.get(), *cmd));
        }
        fn status(&mut self, line: &str) {
            self.screen.push(line.to_string());
        }
        fn progress(&mut self) -> Option<Progress> {
            let t = self.t.get();
            let due = self.coverage.iter().take_while(|p| p.time_s <= t).count();
            self.coverage.drain(..due).last()
        }
        fn show_progress(&mut self, line: &str) {
            self.screen.push(line.to_string());
        }
        fn episode_end(&mut self) -> Option<String> {
            self.end.filter(|&(at, _)| at <= self.t.get()).map(|(_, reason)| reason.to_string())
        }
    }

    fn fake(keys: Vec<(f64, KeyEvent)>) -> FakeIo {
        FakeIo { t: Cell::new(0.0), keys, sent: vec![], screen: vec![], coverage: vec![], end: None }
    }

    /// The screen shows time and coverage as /coverage arrives, and when /episode says the episode
    /// ended, a summary line, and the node ends by itself (stopping the magnet) without waiting for Ctrl-C.
    #[test]
    fn interactive_shows_coverage_as_it_changes_and_ends_with_the_episode() {
        let mut io = fake(vec![(0.1, KeyEvent::Key('I'))]);
        io.coverage = (1..=5).map(|k| Progress { time_s: 0.1 * k as f64, coverage_pct: 10.0 * k as f64 }).collect();
        io.end = Some((0.55, "time_limit"));
        run(&TeleopConfig::default(), &mut io);
        let shown: Vec<&String> = io.screen.iter().filter(|l| l.starts_with("t =")).collect();
        assert_eq!(shown.len(), 5, "{:?}", io.screen);
        assert_eq!(shown[2], &progress_line(&Progress { time_s: 0.3, coverage_pct: 30.0 }));
        let last = io.screen.last().unwrap();
        assert_eq!(last, &summary_line(&Progress { time_s: 0.5, coverage_pct: 50.0 }, "time_limit"));
        assert!(last.contains("time_limit") && last.contains("50.00 %"), "{last}");
        assert!(io.t.get() < 0.6, "ended at {} s, not at the episode's end", io.t.get());
        assert_eq!(io.sent.last().unwrap().1, TwistCmd::default());
    }

    #[test]
    fn interactive_publishes_on_keys_and_repeats_until_quit() {
        let mut io = fake(vec![(0.1, KeyEvent::Key('I')), (0.6, KeyEvent::Key('k')), (1.0, KeyEvent::Quit)]);
        run(&TeleopConfig::default(), &mut io);
        let moving: Vec<_> = io.sent.iter().filter(|(_, c)| c.linear[0] > 0.0).collect();
        // Key at 0.1 s, repeats every 0.1 s until the stop key at 0.6 s.
        assert!(moving.len() >= 5 && moving.len() <= 6, "{}", moving.len());
        assert_eq!(io.sent.last().unwrap().1, TwistCmd::default());
        assert!(io.sent.iter().filter(|(t, _)| *t > 0.61).all(|(_, c)| *c == TwistCmd::default()));
    }

    #[test]
    fn script_replays_at_its_times_and_stops_at_the_end() {
        let script = parse_script("0.2 I\n0.5 J\n0.8 k\n").unwrap();
        let mut io = fake(vec![]);
        run_script(&TeleopConfig::default(), &script, &mut io);
        let first_x = io.sent.iter().find(|(_, c)| c.linear[0] > 0.0).unwrap().0;
        let first_y = io.sent.iter().find(|(_, c)| c.linear[1] > 0.0).unwrap().0;
        assert!((first_x - 0.2).abs() < 0.011 && (first_y - 0.5).abs() < 0.011, "{first_x} {first_y}");
        assert!(io.sent.iter().filter(|(t, _)| *t > 0.55 && *t < 0.79).all(|(_, c)| c.linear == [0.0, MAGNET_TOP_SPEED_MPS, 0.0]));
        assert_eq!(io.sent.last().unwrap().1, TwistCmd::default());
    }

    /// Regression (the shipped manual bag reached 4 % coverage): teleop started at 0.01 m/s, a tenth
    /// of the magnet's top speed, so a key held for 1.2 s moved the magnet 12 mm in a 140 mm stomach.
    /// A held key must command the magnet's top speed, in every strafe direction, until the next key.
    #[test]
    fn regression_held_key_commands_the_magnets_top_speed_not_a_tenth_of_it() {
        // Against the world's actuator limit itself (comparing with MAGNET_TOP_SPEED_MPS, the constant the
        // default is built from, could not fail).
        assert_eq!(TeleopConfig::default().speed, sim_core::world::default_actuator().max_speed_mps, "teleop starts at the magnet's top speed");
        let script = parse_script("0.1 J\n1.3 <\n2.5 k\n").unwrap();
        let mut io = fake(vec![]);
        run_script(&TeleopConfig::default(), &script, &mut io);
        // Distance the commands ask for (velocity × time until the next command).
        let mut travel = [0.0f64; 2];
        for w in io.sent.windows(2) {
            let dt = w[1].0 - w[0].0;
            travel[0] += w[0].1.linear[0] * dt;
            travel[1] += w[0].1.linear[1] * dt;
        }
        assert!((travel[1] - 0.12).abs() < 0.002 && (travel[0] + 0.12).abs() < 0.002, "{travel:?}");
        // Republished often enough for the actuator's 200 ms watchdog.
        assert!(io.sent.windows(2).all(|w| w[1].0 - w[0].0 < 0.2 - 0.05));
    }
}
