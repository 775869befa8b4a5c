//! teleop_twist_keyboard's key map and speed steps, verbatim
//! (<https://github.com/ros2/teleop_twist_keyboard/blob/dashing/teleop_twist_keyboard.py>), and
//! the timed key scripts that replay a manual session.

/// Help text shown in the terminal (teleop_twist_keyboard's, plus the magnet's meaning).
pub const HELP: &str = "\
Reading from the keyboard and publishing to /magnet/cmd_vel (the magnet moves in x/y only)
---------------------------
Moving around:
   u    i    o
   j    k    l
   m    ,    .

For Holonomic mode (strafing), hold down the shift key:
---------------------------
   U    I    O
   J    K    L
   M    <    >

t : up (+z)
b : down (-z)

anything else : stop

q/z : increase/decrease max speeds by 10%
w/x : increase/decrease only linear speed by 10%
e/c : increase/decrease only angular speed by 10%

CTRL-C to quit";

/// (x, y, z, th) direction of a movement key.
pub fn move_binding(key: char) -> Option<(f64, f64, f64, f64)> {
    Some(match key {
        'i' => (1.0, 0.0, 0.0, 0.0),
        'o' => (1.0, 0.0, 0.0, -1.0),
        'j' => (0.0, 0.0, 0.0, 1.0),
        'l' => (0.0, 0.0, 0.0, -1.0),
        'u' => (1.0, 0.0, 0.0, 1.0),
        ',' => (-1.0, 0.0, 0.0, 0.0),
        '.' => (-1.0, 0.0, 0.0, 1.0),
        'm' => (-1.0, 0.0, 0.0, -1.0),
        'O' => (1.0, -1.0, 0.0, 0.0),
        'I' => (1.0, 0.0, 0.0, 0.0),
        'J' => (0.0, 1.0, 0.0, 0.0),
        'L' => (0.0, -1.0, 0.0, 0.0),
        'U' => (1.0, 1.0, 0.0, 0.0),
        '<' => (-1.0, 0.0, 0.0, 0.0),
        '>' => (-1.0, -1.0, 0.0, 0.0),
        'M' => (-1.0, 1.0, 0.0, 0.0),
        't' => (0.0, 0.0, 1.0, 0.0),
        'b' => (0.0, 0.0, -1.0, 0.0),
        _ => return None,
    })
}

/// (speed factor, turn factor) of a speed key.
pub fn speed_binding(key: char) -> Option<(f64, f64)> {
    Some(match key {
        'q' => (1.1, 1.1),
        'z' => (0.9, 0.9),
        'w' => (1.1, 1.0),
        'x' => (0.9, 1.0),
        'e' => (1.0, 1.1),
        'c' => (1.0, 0.9),
        _ => return None,
    })
}

/// A twist as teleop_twist_keyboard builds it: linear (x, y, z) m/s and angular z rad/s.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TwistCmd {
    /// linear.x, linear.y, linear.z, m/s.
    pub linear: [f64; 3],
    /// angular.z, rad/s.
    pub angular_z: f64,
}

/// The keyboard state: current direction and speeds.
#[derive(Clone, Debug, PartialEq)]
pub struct Teleop {
    /// Linear speed, m/s.
    pub speed: f64,
    /// Angular speed, rad/s.
    pub turn: f64,
    dir: (f64, f64, f64, f64),
}

impl Teleop {
    /// Starts at rest with these speeds.
    pub fn new(speed: f64, turn: f64) -> Self {
        Teleop { speed, turn, dir: (0.0, 0.0, 0.0, 0.0) }
    }

    /// Applies a key (teleop_twist_keyboard's semantics: movement keys set the direction, speed keys
    /// scale the speeds, anything else stops) and returns the twist to publish.
    pub fn key(&mut self, key: char) -> TwistCmd {
        if let Some(d) = move_binding(key) {
            self.dir = d;
        } else if let Some((s, t)) = speed_binding(key) {
            self.speed *= s;
            self.turn *= t;
        } else {
            self.dir = (0.0, 0.0, 0.0, 0.0);
        }
        self.twist()
    }

    /// The current twist.
    pub fn twist(&self) -> TwistCmd {
        let (x, y, z, th) = self.dir;
        TwistCmd { linear: [x * self.speed, y * self.speed, z * self.speed], angular_z: th * self.turn }
    }
}

/// One timed keystroke of a script.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimedKey {
    /// Sim time of the keystroke (the /clock the sim publishes; an episode starts at 0), s.
    pub t_s: f64,
    /// The key.
    pub key: char,
}

/// Why a key script was refused (one line, naming the line).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScriptError {
    /// Not two fields.
    #[error("key script line {line}: expected `TIME_S KEY`, got `{raw}`")]
    Fields {
        /// 1-based line number.
        line: usize,
        /// The line as written.
        raw: String,
    },
    /// The time is not a non-negative number of seconds.
    #[error("key script line {line}: `{time}` is not a time in seconds")]
    Time {
        /// 1-based line number.
        line: usize,
        /// The field as written.
        time: String,
    },
    /// More than one character (and not `space`).
    #[error("key script line {line}: `{key}` is not a single key")]
    Key {
        /// 1-based line number.
        line: usize,
        /// The field as written.
        key: String,
    },
    /// Earlier than the line before.
    #[error("key script line {line}: time {time_s} goes backwards")]
    Backwards {
        /// 1-based line number.
        line: usize,
        /// The time, s.
        time_s: f64,
    },
}

/// Parses a key script: one `TIME_S KEY` per line (KEY a single character or `space`), `#`
/// comments and blank lines ignored, times non-decreasing. Errors name the line.
pub fn parse_script(text: &str) -> Result<Vec<TimedKey>, ScriptError> {
    let mut out: Vec<TimedKey> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let mut parts = line.split_whitespace();
        let (Some(t), Some(k), None) = (parts.next(), parts.next(), parts.next()) else {
            return Err(ScriptError::Fields { line: i + 1, raw: raw.to_string() });
        };
        let t_s: f64 = t
            .parse()
            .ok()
            .filter(|t: &f64| t.is_finite() && *t >= 0.0)
            .ok_or_else(|| ScriptError::Time { line: i + 1, time: t.to_string() })?;
        let key = match k {
            "space" => ' ',
            s if s.chars().count() == 1 => s.chars().next().unwrap_or(' '),
            s => return Err(ScriptError::Key { line: i + 1, key: s.to_string() }),
        };
        if out.last().is_some_and(|p| p.t_s > t_s) {
            return Err(ScriptError::Backwards { line: i + 1, time_s: t_s });
        }
        out.push(TimedKey { t_s, key });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_and_speed_steps_match_teleop_twist_keyboard() {
        let mut t = Teleop::new(0.01, 1.0);
        assert_eq!(t.key('i').linear, [0.01, 0.0, 0.0]);
        assert_eq!(t.key('J').linear, [0.0, 0.01, 0.0]);
        assert_eq!(t.key('>').linear, [-0.01, -0.01, 0.0]);
        let tw = t.key('u');
        assert_eq!((tw.linear, tw.angular_z), ([0.01, 0.0, 0.0], 1.0));
        let tw = t.key('q'); // speeds ×1.1, direction kept
        assert!((tw.linear[0] - 0.011).abs() < 1e-15 && (tw.angular_z - 1.1).abs() < 1e-15);
        t.key('x');
        assert!((t.speed - 0.011 * 0.9).abs() < 1e-15 && (t.turn - 1.1).abs() < 1e-15);
        assert_eq!(t.key('k'), TwistCmd::default());
        t.key('I');
        assert_eq!(t.key('?'), TwistCmd::default());
    }

    #[test]
    fn scripts_parse_and_reject_bad_lines() {
        let s = parse_script("# demo\n0.0 I\n1.5 J  # strafe\n3 space\n").unwrap();
        assert_eq!(s, vec![TimedKey { t_s: 0.0, key: 'I' }, TimedKey { t_s: 1.5, key: 'J' }, TimedKey { t_s: 3.0, key: ' ' }]);
        assert!(parse_script("1.0\n").unwrap_err().to_string().contains("line 1"));
        assert!(parse_script("x i\n").unwrap_err().to_string().contains("not a time"));
        assert!(parse_script("1 i\n0.5 k\n").unwrap_err().to_string().contains("backwards"));
        assert!(parse_script("1 ij\n").unwrap_err().to_string().contains("single key"));
    }
}
