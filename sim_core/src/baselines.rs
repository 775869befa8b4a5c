//! Controllers that map an observation to an action: the trait every policy implements (scripted
//! baselines here, trained checkpoints in `magscan_policy`), plus the random and lawnmower baselines.

/// A controller: observation in, action (each component in [-1, 1]) out.
pub trait Policy: Send {
    /// Called at the start of every episode.
    fn reset(&mut self, _seed: u64) {}
    /// The action for this observation.
    fn act(&mut self, obs: &[f32]) -> Vec<f32>;
    /// A short name for logs and JSON ("random", "lawnmower", "ppo", ...).
    fn name(&self) -> String;
}

use rand::{Rng, SeedableRng};

/// `constant:AX,AY`: the same action every step (for demos and tests).
#[derive(Clone, Debug, PartialEq)]
pub struct ConstantPolicy(pub Vec<f32>);

impl ConstantPolicy {
    /// Parses `constant:AX,AY`.
    pub fn parse(spec: &str) -> Result<ConstantPolicy, crate::error::ParseError> {
        let body = spec.strip_prefix("constant:").unwrap_or(spec);
        let a: Result<Vec<f32>, _> = body.split(',').map(|v| v.trim().parse::<f32>()).collect();
        match a {
            Ok(a) if a.len() == 2 => Ok(ConstantPolicy(a)),
            _ => Err(crate::error::ParseError::ConstantPolicy(spec.to_string())),
        }
    }
}

impl Policy for ConstantPolicy {
    fn act(&mut self, _obs: &[f32]) -> Vec<f32> {
        self.0.clone()
    }
    fn name(&self) -> String {
        "constant".to_string()
    }
}

/// Uniformly random actions in [-1, 1]², a fresh seeded stream per episode.
pub struct RandomPolicy {
    rng: rand_chacha::ChaCha8Rng,
    dim: usize,
}

impl RandomPolicy {
    /// A random policy for `dim`-dimensional actions.
    pub fn new(dim: usize) -> Self {
        RandomPolicy { rng: rand_chacha::ChaCha8Rng::seed_from_u64(0), dim }
    }
}

impl Policy for RandomPolicy {
    fn reset(&mut self, seed: u64) {
        // Distinct from the environment's stream for the same seed.
        self.rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_0f_4a4d_0001);
    }
    fn act(&mut self, _obs: &[f32]) -> Vec<f32> {
        (0..self.dim).map(|_| self.rng.random_range(-1.0f32..=1.0)).collect()
    }
    fn name(&self) -> String {
        "random".into()
    }
}

/// Settings of the scripted sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct LawnmowerConfig {
    /// Horizontal footprint of the stomach to sweep: (x_min, y_min, x_max, y_max), m.
    pub footprint: [f64; 4],
    /// Distance between sweep lines, m.
    pub line_spacing_m: f64,
    /// Distance kept inside the footprint's edge, m (negative: the sweep runs beyond the edge).
    pub inset_m: f64,
    /// Waypoint reached when the magnet is this close, m.
    pub tolerance_m: f64,
    /// Largest magnet speed (the action ±1 maps to it), m/s.
    pub max_speed_mps: f64,
}

/// A scripted boustrophedon sweep of the magnet over the stomach's footprint: lines along y, then lines
/// along x, repeated, each pass offset by half a line spacing. Reads the magnet position from the
/// observation (`env::layout::MAGNET`).
pub struct Lawnmower {
    waypoints: Vec<[f64; 2]>,
    next: usize,
    config: LawnmowerConfig,
}

impl Lawnmower {
    /// The sweep for `config`.
    pub fn new(config: LawnmowerConfig) -> Self {
        let [x0, y0, x1, y1] = config.footprint;
        let (x0, y0, x1, y1) = (x0 + config.inset_m, y0 + config.inset_m, x1 - config.inset_m, y1 - config.inset_m);
        let mut waypoints = Vec::new();
        for pass in 0..4 {
            let offset = if pass >= 2 { config.line_spacing_m / 2.0 } else { 0.0 };
            let along_y = pass % 2 == 0;
            let (a0, a1, b0, b1) = if along_y { (x0, x1, y0, y1) } else { (y0, y1, x0, x1) };
            let mut a = a0 + offset;
            let mut forward = true;
            while a <= a1 + 1e-9 {
                let (s, e) = if forward { (b0, b1) } else { (b1, b0) };
                for b in [s, e] {
                    waypoints.push(if along_y { [a, b] } else { [b, a] });
                }
                forward = !forward;
                a += config.line_spacing_m;
            }
        }
        Lawnmower { waypoints, next: 0, config }
    }
}

impl Policy for Lawnmower {
    fn reset(&mut self, _seed: u64) {
        self.next = 0;
    }
    fn act(&mut self, obs: &[f32]) -> Vec<f32> {
        let m = crate::env::layout::MAGNET.start;
        let (mx, my) = (obs[m] as f64, obs[m + 1] as f64);
        loop {
            let w = self.waypoints[self.next % self.waypoints.len()];
            let (dx, dy) = (w[0] - mx, w[1] - my);
            let d = (dx * dx + dy * dy).sqrt();
            if d <= self.config.tolerance_m {
                self.next += 1;
                continue;
            }
            return action_towards(dx, dy, d, self.config.max_speed_mps).to_vec();
        }
    }
    fn name(&self) -> String {
        "lawnmower".into()
    }
}

/// The action that drives the magnet by (`dx`, `dy`) (length `d` > 0, m): full speed towards it, slowing
/// within one control step of it, so it stops there. Each component is in [-1, 1].
pub fn action_towards(dx: f64, dy: f64, d: f64, max_speed_mps: f64) -> [f32; 2] {
    let speed = (d / crate::world::CONTROL_DT).min(max_speed_mps);
    [(dx / d * speed / max_speed_mps) as f32, (dy / d * speed / max_speed_mps) as f32]
}

/// How far beyond the stomach's horizontal footprint the lawnmower (and the planner's waypoints) may
/// take the magnet, m: it pulls the capsule against the side walls and tilts it, which is what shows
/// the walls.
pub const SWEEP_MARGIN_M: f64 = 0.03;

/// The lawnmower with default settings for an environment's stomach and actuator.
pub fn lawnmower_for(env: &crate::env::CapsuleEnv) -> Lawnmower {
    lawnmower_for_stomach(env.world().mesh(), env.config().world.actuator.max_speed_mps)
}

/// The lawnmower with default settings over `stomach`'s footprint, at most `max_speed_mps`.
pub fn lawnmower_for_stomach(stomach: &crate::mesh::TriMesh, max_speed_mps: f64) -> Lawnmower {
    let (lo, hi) = stomach.bounds();
    Lawnmower::new(LawnmowerConfig {
        footprint: [lo.x, lo.y, hi.x, hi.y],
        // Chosen by `cargo run --release -p sim_core --example lawnmower_scan` (seeds 0-4): lines 8 mm apart,
        // running SWEEP_MARGIN_M beyond the stomach's footprint.
        line_spacing_m: 0.008,
        inset_m: -SWEEP_MARGIN_M,
        tolerance_m: 0.001,
        max_speed_mps,
    })
}
