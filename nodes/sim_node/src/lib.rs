//! `sim_node`: steps the world (`sim_core::world::World`) with the magnet poses the actuator node
//! publishes, and publishes every sim topic of docs/ARCHITECTURE.md's node graph. [`run`] is the node behind a
//! [`SimIo`] and an injected [`Clock`]; [`dds`] is the ROS 2 transport.
//!
//! Per control step k (global index; stamps are `k · CONTROL_DT`): publish /capsule/odom, /coverage,
//! /coverage/regions (what the loop waits on), /clock, /capsule/camera/pose, /tf (and /coverage/map at a
//! low rate), then
//! obtain the magnet pose for step k+1 (lock-step: wait for it; real time: the newest when the
//! clock reaches t_{k+1}) and step the `sim_core::episode::Episode`, which owns the step's order,
//! reward, bounds and end reason, exactly as in process. The lock-step and episode protocol (start
//! handshake, republishing, dedupe by stamp, the next episode at K+2) is told once, in
//! docs/ARCHITECTURE.md, "The lock-step and episode protocol".
#![warn(missing_docs)]

pub mod dds;
pub mod msgs;

use std::io::Write;
use std::time::Duration;

use magscan_msgs::builtin_interfaces::Time;
use magscan_msgs::geometry_msgs::PoseStamped;
use magscan_msgs::{Coverage, Episode as EpisodeMsg};
use magscan_msgs::nav_msgs::Odometry;
use magscan_msgs::rosgraph_msgs::Clock as ClockMsg;
use magscan_msgs::sensor_msgs::PointCloud2;
use magscan_msgs::tf2_msgs::TFMessage;
use magscan_msgs::visualization_msgs::Marker;
use magscan_ros::{convert, Clock, ClockMode};
use serde::{Deserialize, Serialize};
use sim_core::env::RewardConfig;
use sim_core::episode::{EndReason, Episode, Outcome, REPORT_TIMES_S};
use sim_core::world::{World, WorldConfig, CONTROL_DT};
use sim_core::{UnitQuaternion, Vec3};

/// The node's name.
pub const NODE_NAME: &str = "sim_node";

/// Parameters (`--ros-args -p seed:=3 -p world.stomach:=builtin:2 ...`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SimNodeConfig {
    /// `realtime` (default) or `lockstep`.
    pub mode: ClockMode,
    /// Real-time factor (2 = twice as fast as the wall clock); real-time mode only.
    pub rate: f64,
    /// Seed of the first episode (episode i uses seed + i).
    pub seed: u64,
    /// Episodes to run before exiting (0 = forever).
    pub episodes: u32,
    /// Control steps per episode (1500 = 150 s, the paper's episode).
    pub steps: u64,
    /// Period of /coverage/map, s of sim time (0 = never).
    pub coverage_map_period_s: f64,
    /// Period of /clock in real-time mode, s of sim time.
    pub clock_period_s: f64,
    /// Lock-step: give up (error, non-zero exit) when the pose for a step has not come for this long,
    /// s of wall time, once the loop is running.
    pub lockstep_timeout_s: f64,
    /// While waiting for a pose, republish the current state this often, s of wall time.
    pub republish_period_s: f64,
    /// Publish the stomach mesh on /stomach/mesh (transient local).
    pub publish_mesh: bool,
    /// Before the first message, wait until every topic the sim publishes has a subscriber (a recorder
    /// records them all), for at most `lockstep_timeout_s`; `closed_loop.sh --bag` sets it, so the bag
    /// starts with the first sample without a fixed sleep.
    pub wait_for_subscribers: bool,
    /// Write one CSV row per control step here ("" = no trace).
    pub trace: String,
    /// End the episode when a step leaves the environment's bounds (as `CapsuleEnv` does).
    pub end_on_bounds: bool,
    /// The environment's reward/termination settings: the sim applies their bounds rules
    /// (`max_capsule_speed_mps`, `capsule_bounds_margin_m`, `magnet_bounds_m`); the reward values are
    /// not used here.
    pub reward: RewardConfig,
    /// The world.
    pub world: WorldConfig,
}

impl Default for SimNodeConfig {
    fn default() -> Self {
        SimNodeConfig {
            mode: ClockMode::Realtime,
            rate: 1.0,
            seed: 0,
            episodes: 1,
            steps: 1500,
            coverage_map_period_s: 1.0,
            clock_period_s: 0.01,
            lockstep_timeout_s: 10.0,
            republish_period_s: 0.2,
            publish_mesh: true,
            wait_for_subscribers: false,
            trace: String::new(),
            end_on_bounds: true,
            reward: RewardConfig::default(),
            world: WorldConfig::default(),
        }
    }
}

/// One published message.
#[derive(Clone, Debug)]
pub enum Published {
    /// /clock
    Clock(ClockMsg),
    /// /capsule/odom
    Odom(Odometry),
    /// /capsule/camera/pose
    CameraPose(PoseStamped),
    /// /coverage
    Coverage(Coverage),
    /// /coverage/map
    CoverageMap(PointCloud2),
    /// /coverage/regions
    CoverageRegions(PointCloud2),
    /// /stomach/mesh
    Mesh(Box<Marker>),
    /// /tf
    Tf(TFMessage),
    /// /tf_static
    TfStatic(TFMessage),
    /// /episode
    Episode(EpisodeMsg),
    /// /magnet/initial_pose
    InitialPose(PoseStamped),
}

/// Why the sim node's run ended in error (one line).
#[derive(Debug, thiserror::Error)]
pub enum SimNodeError {
    /// The trace file could not be created or written.
    #[error("trace {path}: {error}")]
    Trace {
        /// The trace path.
        path: String,
        /// Why.
        error: std::io::Error,
    },
    /// The trace could not be flushed at the end.
    #[error("trace: {0}")]
    TraceFlush(std::io::Error),
    /// Stopped during the start handshake or lock-step.
    #[error("stopped while waiting for /magnet/pose")]
    Stopped,
    /// No pose within the lock-step timeout.
    #[error("lock-step: no /magnet/pose for step {step} within {timeout_s} s (is magnet_actuator_node running, and a command source?)")]
    LockStep {
        /// The step waited for.
        step: u64,
        /// `lockstep_timeout_s`.
        timeout_s: f64,
    },
    /// The transport failed (e.g. a topic without subscribers after the timeout).
    #[error("{0}")]
    Transport(String),
}

/// The transport.
pub trait SimIo {
    /// Publishes one message.
    fn publish(&mut self, m: Published);
    /// Magnet poses `(step, position)` received within `timeout` of the node's clock (may return early,
    /// possibly empty).
    fn poll_poses(&mut self, timeout: Duration) -> Vec<(u64, Vec3)>;
    /// Logs a line (stderr and /rosout).
    fn log(&mut self, warn: bool, msg: &str);
    /// True once the node should stop (Ctrl-C).
    fn stop_requested(&self) -> bool {
        false
    }
    /// Waits until every published topic has a subscriber; an error naming the first topic without one
    /// after `timeout`. The default has no subscribers to wait for.
    fn wait_for_subscribers(&mut self, _timeout: Duration) -> Result<(), SimNodeError> {
        Ok(())
    }
    /// A new real-time factor (`ros2 param set /sim_node rate F`, already checked) since the last call.
    fn new_rate(&mut self) -> Option<f64> {
        None
    }
}

/// How an episode went.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeSummary {
    /// Seed.
    pub seed: u64,
    /// Coverage after each control step, percent (index 0 = after reset).
    pub coverage_trace: Vec<f64>,
    /// Coverage at the report times (`sim_core::episode::REPORT_TIMES_S`), percent.
    pub coverage_at: [f64; REPORT_TIMES_S.len()],
    /// Why it ended.
    pub reason: EndReason,
    /// Wall time of the stepping loop (after the start handshake), s.
    pub loop_wall_s: f64,
    /// Where the loop's wall time went, s: stepping the world, publishing the state, and waiting for the
    /// magnet pose (lock-step: the policy's and the actuator's work plus the three DDS hops; real time:
    /// the pacing).
    pub loop_split: LoopSplit,
}

/// The stepping loop's wall time by activity, s.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoopSplit {
    /// In `World::step_with_magnet`.
    pub world_s: f64,
    /// Building and publishing the state messages.
    pub publish_s: f64,
    /// Waiting for the next magnet pose.
    pub wait_s: f64,
}

impl EpisodeSummary {
    /// The JSON line the node prints at the end of an episode.
    pub fn json(&self) -> String {
        let at: Vec<String> = REPORT_TIMES_S.iter().zip(self.coverage_at).map(|(t, c)| format!("\"{t}\":{c}")).collect();
        format!(
            "{{\"seed\":{},\"coverage_at\":{{{}}},\"final_coverage\":{},\"steps\":{},\"reason\":\"{}\"}}",
            self.seed,
            at.join(","),
            self.coverage_trace.last().copied().unwrap_or(0.0),
            self.coverage_trace.len().saturating_sub(1),
            self.reason
        )
    }
}

/// Runs the configured episodes on `world`. `wall` is the node's monotonic wall clock (s): it paces
/// real time, times out lock-step waits and times the loop; tests pass a clock their transport advances
/// in `poll_poses`, so nothing waits on wall time. Coverage lines and a JSON summary per episode go to
/// `report`.
pub fn run(config: &SimNodeConfig, world: World, io: &mut impl SimIo, wall: &dyn Clock, report: &mut dyn Write) -> Result<Vec<EpisodeSummary>, SimNodeError> {
    let trace = match config.trace.as_str() {
        "" => None,
        path => {
            let mut f = std::io::BufWriter::new(std::fs::File::create(path).map_err(|error| SimNodeError::Trace { path: path.to_string(), error })?);
            writeln!(f, "{TRACE_HEADER}").map_err(|error| SimNodeError::Trace { path: path.to_string(), error })?;
            Some(f)
        }
    };
    if config.wait_for_subscribers {
        io.wait_for_subscribers(Duration::from_secs_f64(config.lockstep_timeout_s))?;
    }
    if config.publish_mesh {
        io.publish(Published::Mesh(Box::new(msgs::mesh_marker(world.mesh()))));
    }
    io.publish(Published::TfStatic(msgs::tf_static()));
    let regions = msgs::Regions::of(world.mesh());
    let episode = Episode::new(world, config.reward.clone(), config.steps).with_end_on_bounds(config.end_on_bounds);
    let mut sim = Sim { config, episode, regions, io, wall, report, trace, k: 0, last_map_t: f64::NEG_INFINITY, rate: config.rate, anchor: (0.0, 0.0) };
    let mut summaries = Vec::new();
    let mut index = 0u32;
    while config.episodes == 0 || index < config.episodes {
        let another_follows = config.episodes == 0 || index + 1 < config.episodes;
        summaries.push(sim.run_episode(config.seed + index as u64, index, another_follows)?);
        index += 1;
        if sim.io.stop_requested() {
            break;
        }
        // Step k+1 belongs to the episode that ended at k (the actuator's answer to its last command),
        // so the next episode starts at k+2 and everything stamped before that is the old episode's.
        sim.k += 2;
    }
    if let Some(t) = sim.trace.as_mut() {
        t.flush().map_err(SimNodeError::TraceFlush)?;
    }
    Ok(summaries)
}

/// Header of the per-step trace CSV (`trace` parameter). Values are printed in Rust's shortest
/// round-trip form, so two traces compare bit for bit as text.
pub const TRACE_HEADER: &str = "step,t,capsule_x,capsule_y,capsule_z,magnet_x,magnet_y,magnet_z,coverage";

/// The node between episodes and within one: the episode being run, the transport, and the global
/// step `k` (stamps are `k · CONTROL_DT`).
struct Sim<'a, Io: SimIo> {
    config: &'a SimNodeConfig,
    episode: Episode,
    regions: msgs::Regions,
    io: &'a mut Io,
    wall: &'a dyn Clock,
    report: &'a mut dyn Write,
    trace: Option<std::io::BufWriter<std::fs::File>>,
    k: u64,
    /// Sim time of the last /coverage/map, s.
    last_map_t: f64,
    /// The real-time factor (the `rate` parameter, which `ros2 param set` may change while the node runs).
    rate: f64,
    /// Real time: the sim time (s) at wall time (s) from which time runs at `rate` (moved when `rate` changes).
    anchor: (f64, f64),
}

impl<Io: SimIo> Sim<'_, Io> {
    fn run_episode(&mut self, seed: u64, index: u32, another_follows: bool) -> Result<EpisodeSummary, SimNodeError> {
        self.episode.reset(seed);
        self.regions.recount(self.episode.world().coverage().seen());
        let k0 = self.k;
        let start = convert::step_time(k0);
        self.io.publish(Published::Episode(msgs::episode(k0, index, seed, start, Time::default(), "")));
        let magnet0 = self.episode.world().magnet_position();
        self.io.publish(Published::InitialPose(convert::pose_stamped(k0, msgs::WORLD_FRAME, &magnet0, &UnitQuaternion::identity())));
        let mut coverage_trace = vec![self.episode.world().coverage().percent()];
        self.last_map_t = f64::NEG_INFINITY;
        self.publish_state(0.0);
        self.write_trace();
        // Handshake: the actuator answers the initial pose with pose_k0.
        self.wait_for_pose(k0, false)?;
        self.io.log(false, &format!("episode {index} (seed {seed}) running, {:?} mode", self.config.mode));
        let loop_start = self.wall.now_s();
        self.anchor = (k0 as f64 * CONTROL_DT, loop_start);
        let mut split = LoopSplit::default();
        let mut latest: Option<(u64, Vec3)> = None;
        let mut reason = EndReason::TimeLimit;
        for _ in 0..self.config.steps {
            if self.io.stop_requested() {
                reason = EndReason::Shutdown;
                break;
            }
            let waiting = self.wall.now_s();
            let next = match self.config.mode {
                ClockMode::Lockstep => self.wait_for_pose(self.k + 1, self.k > k0)?,
                ClockMode::Realtime => {
                    self.follow_rate_changes();
                    self.realtime_wait(&mut latest).unwrap_or_else(|| self.episode.world().magnet_position())
                }
            };
            let stepping = self.wall.now_s();
            split.wait_s += stepping - waiting;
            let before = self.episode.report_coverage().so_far();
            let out = self.episode.step_with_magnet(next);
            self.regions.add_seen(self.episode.world().coverage().newly_seen());
            self.k += 1;
            coverage_trace.push(out.report.coverage_pct);
            let publishing = self.wall.now_s();
            split.world_s += publishing - stepping;
            self.publish_state(out.report.gain_pct);
            split.publish_s += self.wall.now_s() - publishing;
            self.write_trace();
            self.report_times(&before, &out);
            if let Some(end) = out.end {
                reason = end;
                break;
            }
        }
        let loop_wall_s = self.wall.now_s() - loop_start;
        // The step after the last one still gets its state published (done above); close the episode.
        let end = convert::step_time(self.k);
        self.io.publish(Published::Episode(msgs::episode(self.k, index, seed, start, end, reason.as_str())));
        let steps = coverage_trace.len() - 1;
        self.io.log(
            false,
            &format!(
                "episode {index} (seed {seed}) ended: {reason} after {steps} steps; stepping loop {loop_wall_s:.3} s wall \
                 (world {:.3} s, publishing {:.3} s, waiting for poses {:.3} s)",
                split.world_s, split.publish_s, split.wait_s
            ),
        );
        let final_pct = coverage_trace.last().copied().unwrap_or(0.0);
        let coverage_at = self.episode.report_coverage().finished(final_pct);
        let summary = EpisodeSummary { seed, coverage_trace, coverage_at, reason, loop_wall_s, loop_split: split };
        let _ = writeln!(self.report, "{}", summary.json());
        let _ = self.report.flush();
        if self.config.mode == ClockMode::Lockstep && another_follows && !self.io.stop_requested() {
            // The policy answers the last state too (it cannot know it is the last) and a Twist carries
            // no step: wait until the actuator has used that command (its pose k+1), so it cannot be
            // paired with the next episode's first state.
            if let Err(e) = self.wait_for_pose(self.k + 1, true) {
                if !self.io.stop_requested() {
                    return Err(e);
                }
            }
        }
        Ok(summary)
    }
    /// The "coverage at T s" lines of the report times this step reached; when it left the bounds, the
    /// later times too, with the final coverage (as `magscan eval` reports them).
    fn report_times(&mut self, before: &[Option<f64>; REPORT_TIMES_S.len()], out: &Outcome) {
        let now = self.episode.report_coverage().so_far();
        for ((t, was), is) in REPORT_TIMES_S.iter().zip(before).zip(now) {
            if was.is_none() && is.is_some() {
                let _ = writeln!(self.report, "coverage at {t} s: {:.2} %", out.report.coverage_pct);
            }
        }
        if let Some(why) = out.end.filter(|e| e.is_out_of_bounds()) {
            let t_episode = out.report.time_s;
            for (t, _) in REPORT_TIMES_S.iter().zip(now).filter(|(_, is)| is.is_none()) {
                let _ = writeln!(self.report, "coverage at {t} s: {:.2} % (episode ended at {t_episode:.1} s: {why})", out.report.coverage_pct);
            }
        }
    }

    fn write_trace(&mut self) {
        let (k, world) = (self.k, self.episode.world());
        if let Some(t) = self.trace.as_mut() {
            let c = world.capsule_state().position;
            let m = world.magnet_position();
            let _ = writeln!(t, "{k},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?}", world.time_s(), c.x, c.y, c.z, m.x, m.y, m.z, world.coverage().percent());
        }
    }

    /// Publishes everything about step k.
    fn publish_state(&mut self, gain_pct: f64) {
        let (k, world) = (self.k, self.episode.world());
        let s = world.capsule_state();
        let (cam_p, cam_q) = world.camera_pose();
        let cov = world.coverage();
        // What the loop waits on first (the actuator and the policy answer odometry, coverage and regions),
        // so the next hop starts while the rest is published.
        self.io.publish(Published::Odom(msgs::odometry(k, &s)));
        self.io.publish(Published::Coverage(msgs::coverage(k, cov.seen_count(), cov.total(), gain_pct)));
        self.io.publish(Published::CoverageRegions(self.regions.cloud(k)));
        self.io.publish(Published::Clock(ClockMsg { clock: convert::step_time(k) }));
        self.io.publish(Published::CameraPose(convert::pose_stamped(k, msgs::WORLD_FRAME, &cam_p, &cam_q)));
        self.io.publish(Published::Tf(msgs::tf(k, &s)));
        let t = k as f64 * CONTROL_DT;
        if self.config.coverage_map_period_s > 0.0 && t - self.last_map_t >= self.config.coverage_map_period_s - 1e-9 {
            self.last_map_t = t;
            self.io.publish(Published::CoverageMap(msgs::coverage_map(k, world.mesh(), cov.seen())));
        }
    }

    /// Lock-step (and the start handshake): waits for the pose stamped `want`, republishing state k.
    /// `running`: the loop is under way, so a silence longer than `lockstep_timeout_s` is an error.
    fn wait_for_pose(&mut self, want: u64, running: bool) -> Result<Vec3, SimNodeError> {
        let started = self.wall.now_s();
        let mut last_pub = started;
        let mut last_warn = started;
        let republish = self.config.republish_period_s.max(0.001);
        loop {
            let until_republish = republish - (self.wall.now_s() - last_pub);
            let poses = self.io.poll_poses(Duration::from_secs_f64(until_republish.max(1e-4)));
            if let Some((_, p)) = poses.into_iter().rev().find(|(s, _)| *s == want) {
                return Ok(p);
            }
            if self.io.stop_requested() {
                return Err(SimNodeError::Stopped);
            }
            let now = self.wall.now_s();
            if now - last_pub >= republish {
                self.publish_state(0.0);
                last_pub = self.wall.now_s();
            }
            if running && now - started > self.config.lockstep_timeout_s {
                return Err(SimNodeError::LockStep { step: want, timeout_s: self.config.lockstep_timeout_s });
            }
            if now - last_warn >= 5.0 {
                last_warn = now;
                self.io.log(true, &format!("waiting for /magnet/pose stamped step {want} (magnet_actuator_node and a command source)"));
            }
        }
    }

    /// Real time: a new `rate` takes effect from now on; sim time goes on from where it is (never back).
    fn follow_rate_changes(&mut self) {
        if let Some(rate) = self.io.new_rate() {
            let now = self.wall.now_s();
            let (sim0, wall0) = self.anchor;
            let sim_now = (sim0 + (now - wall0) * self.rate).max(self.k as f64 * CONTROL_DT);
            self.anchor = (sim_now, now);
            self.rate = rate;
            self.io.log(false, &format!("rate is now {rate} (sim seconds per wall second)"));
        }
    }

    /// Real time: publishes /clock until t_{k+1}, collecting poses; returns the newest. Sim time runs
    /// at `rate` × the wall clock from `anchor` (sim s, wall s).
    fn realtime_wait(&mut self, latest: &mut Option<(u64, Vec3)>) -> Option<Vec3> {
        /// Sim time (s) within which a target time counts as reached (10 ns; far below a step).
        const REACHED_S: f64 = 1e-8;
        let rate = self.rate;
        let (base, loop_start) = self.anchor;
        let sim_now = |wall: &dyn Clock| base + (wall.now_s() - loop_start) * rate;
        let t_next = (self.k + 1) as f64 * CONTROL_DT;
        let tick = self.config.clock_period_s.max(1e-4);
        loop {
            let now = sim_now(self.wall);
            // Within REACHED_S counts as reached: waits are rounded down to whole nanoseconds, so an
            // exact target could leave a 0 ns wait to repeat forever on an injected clock.
            if now >= t_next - REACHED_S {
                break;
            }
            let mut until = ((now / tick).floor() + 1.0) * tick;
            if until - now < REACHED_S {
                until += tick; // `now` sits on a tick (up to rounding): the next one
            }
            let until = until.min(t_next);
            let wall = ((until - now) / rate).max(0.0);
            for (s, p) in self.io.poll_poses(Duration::from_secs_f64(wall)) {
                if latest.is_none_or(|(ls, _)| s >= ls) {
                    *latest = Some((s, p));
                }
            }
            let now = sim_now(self.wall);
            if now < t_next {
                self.io.publish(Published::Clock(ClockMsg { clock: Time::from_secs_f64(now) }));
            }
        }
        latest.map(|(_, p)| p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Answers every odometry of step k with the magnet pose `path(k + 1)` (the handshake gets the
    /// initial pose back), and keeps what was published.
    struct FakeIo {
        /// The node's wall clock: each poll advances it by its timeout, so no test waits.
        clock: magscan_ros::SetClock,
        path: Box<dyn Fn(u64) -> Vec3>,
        initial: Option<Vec3>,
        pending: Vec<(u64, Vec3)>,
        episodes: Vec<EpisodeMsg>,
        /// A step whose pose never comes (a stalled actuator).
        withheld: Option<u64>,
    }

    impl SimIo for FakeIo {
        fn publish(&mut self, m: Published) {
            match m {
                Published::InitialPose(p) => self.initial = Some(convert::from_point(&p.pose.position)),
                Published::Odom(o) => {
                    let k = convert::time_step(&o.header.stamp);
                    if let Some(p0) = self.initial.take() {
                        self.pending.push((k, p0));
                    }
                    if self.withheld != Some(k + 1) {
                        self.pending.push((k + 1, (self.path)(k + 1)));
                    }
                }
                Published::Episode(e) => self.episodes.push(e),
                _ => {}
            }
        }
        fn poll_poses(&mut self, timeout: Duration) -> Vec<(u64, Vec3)> {
            self.clock.advance(timeout.as_secs_f64());
            self.pending.clone() // the sim picks the step it waits for
        }
        fn log(&mut self, _warn: bool, _msg: &str) {}
    }

    /// A [`FakeIo`] that keeps every /clock stamp (s) and answers the `asked`-th rate question with
    /// `rate_change`'s rate (a `ros2 param set rate`).
    struct ClockRecorder {
        fake: FakeIo,
        clocks: Vec<f64>,
        rate_change: Option<(u32, f64)>,
        asked: u32,
    }

    impl SimIo for ClockRecorder {
        fn publish(&mut self, m: Published) {
            if let Published::Clock(c) = &m {
                self.clocks.push(c.clock.sec as f64 + c.clock.nanosec as f64 * 1e-9);
            }
            self.fake.publish(m)
        }
        fn poll_poses(&mut self, timeout: Duration) -> Vec<(u64, Vec3)> {
            self.fake.poll_poses(timeout)
        }
        fn log(&mut self, _warn: bool, _msg: &str) {}
        fn new_rate(&mut self) -> Option<f64> {
            self.asked += 1;
            self.rate_change.filter(|(at, _)| *at == self.asked).map(|(_, rate)| rate)
        }
    }

    fn run_with_magnet_path(end_on_bounds: bool, steps: u64, path: Box<dyn Fn(u64) -> Vec3>) -> (EpisodeSummary, Vec<EpisodeMsg>, String) {
        let config = SimNodeConfig { mode: ClockMode::Lockstep, steps, end_on_bounds, publish_mesh: false, ..SimNodeConfig::default() };
        let world = World::new(&config.world).unwrap();
        let clock = magscan_ros::SetClock::default();
        let mut io = FakeIo { clock: clock.clone(), path, initial: None, pending: Vec::new(), episodes: Vec::new(), withheld: None };
        let mut report = Vec::new();
        let s = run(&config, world, &mut io, &clock, &mut report).unwrap();
        (s[0].clone(), io.episodes, String::from_utf8(report).unwrap())
    }

    #[test]
    fn an_episode_ends_when_the_magnet_leaves_the_environments_bounds() {
        let world = World::new(&WorldConfig::default()).unwrap();
        let (lo, hi) = world.mesh().bounds();
        let c = (lo + hi) / 2.0;
        // 1 cm further in +x every step, high above the stomach: past 0.15 m from the centre at step 16.
        let path = move |k: u64| Vec3::new(c.x + 0.01 * k as f64, c.y, 0.3);
        let (s, episodes, report) = run_with_magnet_path(true, 100, Box::new(path));
        assert_eq!(s.reason, EndReason::MagnetBounds);
        assert_eq!(s.coverage_trace.len(), 17, "ended right after step 16");
        assert_eq!(episodes.len(), 2);
        assert_eq!(episodes[0].reason, "");
        assert_eq!(episodes[1].reason, "magnet_bounds");
        assert_eq!(convert::time_step(&episodes[1].end), 16);
        assert!(report.contains("coverage at 150 s:") && report.contains("episode ended at 1.6 s: magnet_bounds"), "{report}");
        assert!(report.contains("\"reason\":\"magnet_bounds\""), "{report}");
        // The rule switched off: the episode runs to its time limit.
        let (s, episodes, _) = run_with_magnet_path(false, 30, Box::new(path));
        assert_eq!((s.reason, s.coverage_trace.len()), (EndReason::TimeLimit, 31));
        assert_eq!(episodes[1].reason, "time_limit");
    }

    #[test]
    fn the_next_episode_starts_two_steps_on_once_the_actuator_used_the_last_command() {
        // The default 10 s lock-step timeout: the injected clock passes it without a wall-clock wait.
        let config = SimNodeConfig { mode: ClockMode::Lockstep, steps: 5, episodes: 2, publish_mesh: false, ..SimNodeConfig::default() };
        let world = || World::new(&config.world).unwrap();
        let still = world().magnet_position();
        let clock = magscan_ros::SetClock::default();
        let fake = |withheld| FakeIo { clock: clock.clone(), path: Box::new(move |_| still), initial: None, pending: Vec::new(), episodes: Vec::new(), withheld };
        let mut io = fake(None);
        let s = run(&config, world(), &mut io, &clock, &mut Vec::new()).unwrap();
        assert_eq!(s.len(), 2);
        let starts: Vec<u64> = io.episodes.iter().filter(|e| e.reason.is_empty()).map(|e| convert::time_step(&e.start)).collect();
        assert_eq!(starts, vec![0, 7], "episode 0 ends at step 5, its last command moves the magnet to step 6");
        // Without the actuator's pose 6 (its answer to the last command), the next episode does not start.
        let mut io = fake(Some(6));
        let e = run(&config, world(), &mut io, &clock, &mut Vec::new()).unwrap_err().to_string();
        assert!(e.contains("step 6"), "{e}");
        assert_eq!(io.episodes.iter().filter(|e| e.reason.is_empty()).count(), 1);
    }

    #[test]
    fn real_time_paces_the_steps_by_the_injected_clock_and_publishes_clock_between_them() {
        let config = SimNodeConfig { mode: ClockMode::Realtime, rate: 2.0, steps: 20, publish_mesh: false, ..SimNodeConfig::default() };
        let world = World::new(&config.world).unwrap();
        let still = world.magnet_position();
        let clock = magscan_ros::SetClock::default();
        let fake = FakeIo { clock: clock.clone(), path: Box::new(move |_| still), initial: None, pending: Vec::new(), episodes: Vec::new(), withheld: None };
        let mut io = ClockRecorder { fake, clocks: Vec::new(), rate_change: None, asked: 0 };
        let s = run(&config, world, &mut io, &clock, &mut Vec::new()).unwrap();
        assert_eq!((s[0].reason, s[0].coverage_trace.len()), (EndReason::TimeLimit, 21));
        // 20 steps of 0.1 s at twice the wall clock: 1 s of (injected) wall time.
        assert!((s[0].loop_wall_s - 1.0).abs() < 1e-6, "{}", s[0].loop_wall_s);
        // /clock every clock_period_s between the steps' own stamps, never going back.
        let stamps = &io.clocks;
        assert!(stamps.windows(2).all(|w| w[1] >= w[0] - 1e-9), "{stamps:?}");
        assert!(stamps.len() >= 200, "{} /clock messages for 2 s of sim time at 0.01 s", stamps.len());
    }

    #[test]
    fn a_rate_set_while_running_paces_the_rest_of_the_episode() {
        // 20 steps at rate 2, then `ros2 param set rate 4` after step 10: 0.5 s + 0.25 s of wall time.
        let config = SimNodeConfig { mode: ClockMode::Realtime, rate: 2.0, steps: 20, publish_mesh: false, ..SimNodeConfig::default() };
        let world = World::new(&config.world).unwrap();
        let still = world.magnet_position();
        let clock = magscan_ros::SetClock::default();
        let fake = FakeIo { clock: clock.clone(), path: Box::new(move |_| still), initial: None, pending: Vec::new(), episodes: Vec::new(), withheld: None };
        // Asked before each step: the 11th time is before step 11.
        let mut io = ClockRecorder { fake, clocks: Vec::new(), rate_change: Some((11, 4.0)), asked: 0 };
        let s = run(&config, world, &mut io, &clock, &mut Vec::new()).unwrap();
        assert_eq!(s[0].coverage_trace.len(), 21);
        assert!((s[0].loop_wall_s - 0.75).abs() < 1e-6, "{}", s[0].loop_wall_s);
        assert!(io.clocks.windows(2).all(|w| w[1] >= w[0] - 1e-9), "/clock never goes back");
    }

    /// The real-time wait once repeated a 0 ns wait forever on an injected clock (a tick or step time a
    /// rounding error away from `now`: the wait rounds down to 0 ns and the clock never moves). Odd rates
    /// and clock periods must finish too.
    #[test]
    fn regression_real_time_wait_never_repeats_a_zero_ns_wait() {
        for (rate, clock_period_s) in [(2.0, 0.01), (3.0, 0.03), (0.7, 0.013)] {
            let (tx, rx) = std::sync::mpsc::channel();
            std::thread::spawn(move || {
                let config = SimNodeConfig { mode: ClockMode::Realtime, rate, clock_period_s, steps: 15, publish_mesh: false, ..SimNodeConfig::default() };
                let world = World::new(&config.world).unwrap();
                let still = world.magnet_position();
                let clock = magscan_ros::SetClock::default();
                let mut io = FakeIo { clock: clock.clone(), path: Box::new(move |_| still), initial: None, pending: Vec::new(), episodes: Vec::new(), withheld: None };
                let s = run(&config, world, &mut io, &clock, &mut Vec::new()).unwrap();
                let _ = tx.send((s[0].reason, s[0].coverage_trace.len()));
            });
            // A hang guard, not a timing: the loop takes milliseconds of real time.
            let done = rx.recv_timeout(Duration::from_secs(120)).unwrap_or_else(|_| panic!("rate {rate}, /clock every {clock_period_s} s: the loop hangs"));
            assert_eq!(done, (EndReason::TimeLimit, 16));
        }
    }
}
