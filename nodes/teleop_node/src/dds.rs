//! The teleop node's transport: `/magnet/cmd_vel` out, `/clock` in (script timing), and the
//! terminal in raw mode (crossterm) for interactive use.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use crossterm::event::{self, Event, KeyCode, KeyEvent as CtKey, KeyEventKind, KeyModifiers};
use magscan_msgs::geometry_msgs::{Twist, Vector3};
use magscan_msgs::rosgraph_msgs::Clock;
use magscan_ros::{drain, params, qos, RosNode, SetClock, Waiter};
use ros2_client::{log::LogLevel, Publisher, Subscription};

use crate::{run, run_script, KeyEvent, TeleopConfig, TeleopIo, TwistCmd, NODE_NAME};

/// DDS + terminal.
pub struct DdsIo {
    node: RosNode,
    cmd: Publisher<Twist>,
    clock_sub: Subscription<Clock>,
    waiter: Waiter,
    clock: SetClock,
    terminal: bool,
    stop: Arc<AtomicBool>,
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
    }
}

impl TeleopIo for DdsIo {
    fn next_key(&mut self, timeout: Duration) -> Option<KeyEvent> {
        if self.stop.load(Ordering::SeqCst) {
            return Some(KeyEvent::Quit);
        }
        if !self.terminal {
            self.pump_clock(timeout);
            return None;
        }
        self.pump_clock(Duration::from_millis(1));
        if event::poll(timeout).ok()? {
            if let Ok(Event::Key(CtKey { code, modifiers, kind: KeyEventKind::Press, .. })) = event::read() {
                return match code {
                    KeyCode::Char('c') if modifiers.contains(KeyModifiers::CONTROL) => Some(KeyEvent::Quit),
                    KeyCode::Char(c) => Some(KeyEvent::Key(c)),
                    _ => Some(KeyEvent::Key('k')),
                };
            }
        }
        None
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
        // Raw mode needs explicit carriage returns.
        eprint!("{}\r\n", line.replace('\n', "\r\n"));
    }
}

/// `teleop_node [--keys FILE] [--ros-args -p speed:=0.05 ...]`.
pub fn main(argv: Vec<String>) -> Result<(), String> {
    let s = magscan_ros::startup(NODE_NAME, argv, TeleopConfig::default())?;
    let script = match s.args.user_args.as_slice() {
        [] => None,
        [flag, file] if flag == "--keys" => {
            let text = std::fs::read_to_string(file).map_err(|e| format!("--keys {file}: {e}"))?;
            Some(crate::parse_script(&text)?)
        }
        other => return Err(format!("unexpected arguments {other:?} (usage: teleop_node [--keys FILE] [--ros-args ...])")),
    };
    let mut node = RosNode::new(NODE_NAME, &s.args, &s.net, params::to_ros_parameters(&s.config))?;
    let cmd = node.publisher::<Twist>("/magnet/cmd_vel", qos::CMD_VEL)?;
    let mut clock_sub = node.subscription::<Clock>("/clock", qos::CLOCK)?;
    let mut waiter = Waiter::new()?;
    waiter.register(&mut clock_sub)?;
    let stop = magscan_ros::stop_on_signal();
    let mut io = DdsIo { node, cmd, clock_sub, waiter, clock: SetClock::at(0.0), terminal: script.is_none(), stop };
    match script {
        Some(keys) => {
            run_script(&s.config, &keys, &mut io);
        }
        None => {
            crossterm::terminal::enable_raw_mode().map_err(|e| format!("terminal: {e} (use --keys FILE without a terminal)"))?;
            run(&s.config, &mut io);
            let _ = crossterm::terminal::disable_raw_mode();
        }
    }
    std::thread::sleep(Duration::from_millis(200));
    Ok(())
}
