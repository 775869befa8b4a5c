//! The teleop node's transport: `/magnet/cmd_vel` out, `/clock` in (script timing), `/coverage` and
//! `/episode` in (the screen's time and coverage, the end of the run), and the terminal in raw mode
//! (crossterm) for interactive use.
//!
//! Keys are read from stdin by a thread of our own, byte by byte: crossterm's event reader spins
//! without returning on a hung-up terminal (its `try_read` loops on the tty's end of file), so a node
//! whose terminal closed ran at 45-70 % CPU and never saw SIGTERM's stop flag. A read that ends (end of
//! file) or fails now ends the node.

use std::io::{Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::Arc;
use std::time::Duration;

use anyhow::{anyhow, bail, Context};
use magscan_msgs::geometry_msgs::{Twist, Vector3};
use magscan_msgs::{Coverage, Episode};
use magscan_msgs::rosgraph_msgs::Clock;
use magscan_msgs::topics;
use magscan_ros::live_params::{LiveConfig, NodeParameters};
use magscan_ros::{drain, RosNode, SetClock, Waiter};
use ros2_client::{log::LogLevel, Publisher, Subscription};

use crate::{check, run, run_script, KeyEvent, Progress, TeleopConfig, TeleopIo, TwistCmd, LIVE_PARAMETERS, NODE_NAME};

/// DDS + terminal.
pub struct DdsIo {
    node: RosNode,
    cmd: Publisher<Twist>,
    clock_sub: Subscription<Clock>,
    coverage_sub: Subscription<Coverage>,
    episode_sub: Subscription<Episode>,
    /// The newest /coverage not yet shown.
    progress: Option<Progress>,
    /// The end reason of the sim's episode, once /episode's newest message is an end.
    ended: Option<String>,
    waiter: Waiter,
    clock: SetClock,
    /// Keys from the terminal (`None` when a key script drives the node).
    keys: Option<Receiver<KeyEvent>>,
    stop: Arc<AtomicBool>,
    /// Accepted `ros2 param set`s of the live parameters.
    live: LiveConfig<TeleopConfig>,
}

/// Starts the thread that reads the terminal: Ctrl-C (0x03 in raw mode) and the end of the terminal
/// are `Quit`, a printable character is that key, anything else (escape sequences: arrows, ...) stops.
fn spawn_key_reader() -> anyhow::Result<Receiver<KeyEvent>> {
    let (tx, rx) = mpsc::channel();
    std::thread::Builder::new()
        .name("teleop-keys".into())
        .spawn(move || {
            let mut stdin = std::io::stdin().lock();
            let mut byte = [0u8; 1];
            loop {
                let event = match stdin.read(&mut byte) {
                    Ok(1) => match byte[0] {
                        0x03 => KeyEvent::Quit,
                        c if c.is_ascii_graphic() || c == b' ' => KeyEvent::Key(c as char),
                        _ => KeyEvent::Key('k'),
                    },
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                    Ok(_) | Err(_) => KeyEvent::Quit, // the terminal is gone
                };
                let quit = event == KeyEvent::Quit;
                if tx.send(event).is_err() || quit {
                    return;
                }
            }
        })
        .context("cannot start the key reader")?;
    Ok(rx)
}

impl DdsIo {
    fn pump_clock(&mut self, timeout: Duration) {
        self.waiter.wait(timeout);
        for c in drain(&self.clock_sub) {
            let t = c.clock.to_secs_f64();
            if t > magscan_ros::Clock::now_s(&self.clock) {
                self.clock.set(t);
            }
        }
        if let Some(c) = drain(&self.coverage_sub).last() {
            self.progress = Some(Progress { time_s: c.header.stamp.to_secs_f64(), coverage_pct: 100.0 * c.ratio });
        }
        // The newest /episode decides (its latched history may hold earlier episodes' ends followed by
        // the start of the one running).
        if let Some(e) = drain(&self.episode_sub).last() {
            self.ended = (!e.reason.is_empty()).then(|| e.reason.clone());
        }
    }
}

impl TeleopIo for DdsIo {
    fn next_key(&mut self, timeout: Duration) -> Option<KeyEvent> {
        if self.stop.load(Ordering::SeqCst) {
            return Some(KeyEvent::Quit);
        }
        if self.keys.is_none() {
            self.pump_clock(timeout);
            return None;
        }
        self.pump_clock(Duration::from_millis(1));
        match self.keys.as_ref().expect("checked above").recv_timeout(timeout) {
            Ok(key) => Some(key),
            Err(RecvTimeoutError::Timeout) => None,
            Err(RecvTimeoutError::Disconnected) => Some(KeyEvent::Quit),
        }
    }
    fn now_s(&self) -> f64 {
        magscan_ros::Clock::now_s(&self.clock)
    }
    fn publish(&mut self, c: &TwistCmd) {
        let t = Twist {
            linear: Vector3 { x: c.linear[0], y: c.linear[1], z: c.linear[2] },
            angular: Vector3 { x: 0.0, y: 0.0, z: c.angular_z },
        };
        if let Err(e) = self.cmd.publish(t) {
            self.node.log(LogLevel::Warn, &format!("cannot publish /magnet/cmd_vel: {e:?}"));
        }
    }
    fn status(&mut self, line: &str) {
        // Raw mode needs explicit carriage returns; a closed terminal is not an error here (the key
        // reader ends the node).
        // "\r\x1b[2K" first: it replaces the progress line, which the next update draws again below.
        let _ = write!(std::io::stderr(), "\r\x1b[2K{}\r\n", line.replace('\n', "\r\n"));
    }
    fn progress(&mut self) -> Option<Progress> {
        self.progress.take()
    }
    fn show_progress(&mut self, line: &str) {
        let mut err = std::io::stderr();
        let _ = write!(err, "\r\x1b[2K{line}");
        let _ = err.flush();
    }
    fn episode_end(&mut self) -> Option<String> {
        self.ended.clone()
    }
    fn new_speed(&mut self) -> Option<f64> {
        self.live.poll().map(|c| c.speed)
    }
}

/// `teleop_node [--keys FILE] [--ros-args -p speed:=0.05 ...]`.
pub fn main(argv: Vec<String>) -> anyhow::Result<()> {
    let s = magscan_ros::startup(NODE_NAME, argv, TeleopConfig::default())?;
    let script = match s.args.user_args.as_slice() {
        [] => None,
        [flag, file] if flag == "--keys" => {
            let text = std::fs::read_to_string(file).with_context(|| format!("--keys {file}"))?;
            Some(crate::parse_script(&text)?)
        }
        other => bail!("unexpected arguments {other:?} (usage: teleop_node [--keys FILE] [--ros-args ...])"),
    };
    check(&s.config)?;
    let (parameters, live) = NodeParameters::live(&s.config, LIVE_PARAMETERS, check);
    let mut node = RosNode::new(NODE_NAME, &s.args, &s.net, parameters)?;
    let cmd = node.publisher_on(&topics::CMD_VEL)?;
    let mut clock_sub = node.subscription_on(&topics::CLOCK)?;
    let mut coverage_sub = node.subscription_on(&topics::COVERAGE)?;
    let mut episode_sub = node.subscription_on(&topics::EPISODE)?;
    let mut waiter = Waiter::new()?;
    waiter.register(&mut clock_sub)?;
    waiter.register(&mut coverage_sub)?;
    waiter.register(&mut episode_sub)?;
    let stop = magscan_ros::stop_on_signal();
    let keys = if script.is_none() { Some(spawn_key_reader()?) } else { None };
    let mut io = DdsIo { node, cmd, clock_sub, coverage_sub, episode_sub, progress: None, ended: None, waiter, clock: SetClock::at(0.0), keys, stop, live };
    match script {
        Some(keys) => {
            run_script(&s.config, &keys, &mut io);
        }
        None => {
            crossterm::terminal::enable_raw_mode().map_err(|e| anyhow!("terminal: {e} (use --keys FILE without a terminal)"))?;
            run(&s.config, &mut io);
            let _ = crossterm::terminal::disable_raw_mode();
        }
    }
    std::thread::sleep(Duration::from_millis(200));
    Ok(())
}
