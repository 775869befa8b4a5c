//! World and environment behaviour: physics against analytic results, containment, following, determinism,
//! reward rules, and coverage against an independent brute-force ray caster.

use sim_core::baselines::{lawnmower_for, Policy};
use sim_core::env::{BatchedStep, CapsuleEnv, EndReason, EnvConfig, Environment, VecEnv};
use sim_core::mesh::TriMesh;
use sim_core::rollout::run_episode;
use sim_core::world::{World, WorldConfig};
use sim_core::{UnitQuaternion, Vec3};
use std::sync::Arc;

/// A closed box from `lo` to `hi`, subdivided so each face has (n+1)² vertices.
fn box_mesh(lo: Vec3, hi: Vec3, n: usize) -> TriMesh {
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    let mut index = std::collections::HashMap::new();
    let mut vid = |p: [i64; 3], vertices: &mut Vec<Vec3>| -> u32 {
        *index.entry(p).or_insert_with(|| {
            let f = |a: usize| lo[a] + (hi[a] - lo[a]) * p[a] as f64 / n as f64;
            vertices.push(Vec3::new(f(0), f(1), f(2)));
            (vertices.len() - 1) as u32
        })
    };
    let n_i = n as i64;
    for axis in 0..3 {
        for side in [0i64, n_i] {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            for i in 0..n_i {
                for j in 0..n_i {
                    let corner = |di: i64, dj: i64| {
                        let mut p = [0i64; 3];
                        p[axis] = side;
                        p[u] = i + di;
                        p[v] = j + dj;
                        p
                    };
                    let a = vid(corner(0, 0), &mut vertices);
                    let b = vid(corner(1, 0), &mut vertices);
                    let c = vid(corner(1, 1), &mut vertices);
                    let d = vid(corner(0, 1), &mut vertices);
                    if side == 0 {
                        triangles.push([a, c, b]);
                        triangles.push([a, d, c]);
                    } else {
                        triangles.push([a, b, c]);
                        triangles.push([a, c, d]);
                    }
                }
            }
        }
    }
    TriMesh { vertices, triangles }.validated().unwrap()
}

fn world_in_box(config: &WorldConfig, half: f64) -> World {
    let m = Arc::new(box_mesh(Vec3::repeat(-half), Vec3::repeat(half), 4));
    World::with_meshes(config, m.clone(), m).unwrap()
}

#[test]
fn sinking_capsule_follows_gravity_buoyancy_and_drag_ode() {
    // No magnet (zero moment), a 1 m box of fluid: the capsule sinks from rest. Compare its velocity after
    // 0.5 s with the ODE m dv/dt = (m − ρV) g − c_lin v − c_quad v² integrated by RK4.
    let mut config = WorldConfig::default();
    config.physics.epm_moment_am2 = [0.0; 3];
    config.actuator.height_mode = sim_core::actuator::HeightMode::Fixed;
    config.actuator.workspace_max[2] = 0.6;
    config.actuator.fixed_z_m = 0.6;
    let mut w = world_in_box(&config, 0.5);
    let p = &config.physics;
    let m = p.capsule_mass_kg;
    let rho = p.fluid_density_kg_m3;
    let vol = p.capsule_volume();
    let r = p.radius();
    let r_eq = (3.0 * vol / (4.0 * std::f64::consts::PI)).cbrt();
    let c_lin = 6.0 * std::f64::consts::PI * p.fluid_viscosity_pa_s * r_eq;
    let c_quad = 0.5 * rho * p.drag_coefficient * std::f64::consts::PI * r * r;
    let weight = (m - rho * vol) * 9.81;
    // World::reset puts the capsule at rest at the deepest interior point (the box's centre).
    w.reset(0);
    let z0 = w.capsule_state().position.z;
    let magnet = w.magnet_position();
    for _ in 0..5 {
        w.step_with_magnet(magnet);
    }
    let physics_world = w;
    let v_sim = -physics_world.capsule_state().linvel.z;
    let f = |v: f64| (weight - c_lin * v - c_quad * v * v) / m;
    let (mut v, dt) = (0.0, 1e-4);
    for _ in 0..5000 {
        let k1 = f(v);
        let k2 = f(v + 0.5 * dt * k1);
        let k3 = f(v + 0.5 * dt * k2);
        let k4 = f(v + dt * k3);
        v += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    assert!(physics_world.capsule_state().position.z < z0);
    // Fluid added mass is not modelled, so the ODE above has none either.
    assert!((v_sim - v).abs() < 0.02 * v, "sim {v_sim} m/s vs ODE {v} m/s");
}

#[test]
fn magnetic_torque_aligns_the_capsule_with_the_field() {
    let config = WorldConfig::default();
    let mut w = world_in_box(&config, 0.05);
    // reset aligns the capsule; the field direction there must match the capsule moment.
    w.reset(0);
    for _ in 0..30 {
        let m = w.magnet_position();
        w.step_with_magnet(m);
    }
    let s = w.capsule_state();
    let b = sim_core::magnetics::field(&Vec3::from(config.physics.epm_moment_am2), &(s.position - w.magnet_position()));
    let moment = w.physics().capsule_moment(&s.orientation);
    assert!(moment.angle(&b).to_degrees() < 5.0, "moment {moment:?} vs B {b:?}");
}

#[test]
fn capsule_ends_up_under_the_magnet_after_it_moves_5_cm_and_stops() {
    let mut w = World::new(&WorldConfig::default()).unwrap();
    w.reset(3);
    let start = w.capsule_state().position;
    let gap = w.config().actuator.gap_m;
    let mut magnet = w.magnet_position();
    // 5 cm along +y (towards the fundus) at 1 cm/s, then 10 s still.
    for k in 0..150 {
        if k < 50 {
            magnet.y += 0.001;
        }
        magnet.z = w.capsule_state().position.z + gap;
        w.step_with_magnet(magnet);
    }
    let end = w.capsule_state().position;
    let horizontal = ((end.x - magnet.x).powi(2) + (end.y - magnet.y).powi(2)).sqrt();
    assert!(end.y - start.y > 0.03, "capsule moved {} m", end.y - start.y);
    assert!(horizontal < 0.01, "capsule is {horizontal} m from under the magnet");
}

#[test]
fn capsule_never_tunnels_out_under_hard_pushes() {
    let mut w = World::new(&WorldConfig::default()).unwrap();
    let mut k = 0u64;
    for seed in 0..6u64 {
        w.reset(seed);
        let m = w.magnet_position();
        for _ in 0..40 {
            k += 1;
            let a = (k as f64 * 2.399_963) % std::f64::consts::TAU;
            let b = ((k * 7919 % 1000) as f64 / 1000.0) * 2.0 - 1.0;
            let dir = Vec3::new(a.cos() * (1.0 - b * b).sqrt(), a.sin() * (1.0 - b * b).sqrt(), b);
            // 10 N is ~270 times the capsule's weight.
            w.step_with_push(m, dir * 10.0);
            let p = w.capsule_state().position;
            assert!(w.contains(&p), "capsule left the stomach at {p:?} (seed {seed})");
        }
    }
}

/// Stop 41: a capsule pulled into the thin rim of the stomach (a crease lower than the capsule is thick)
/// ended every later substep with its centre across the wall; each was undone to the same pose, so it
/// stayed there, frozen, for the rest of the episode (the shipped generalist's 27.9 % episode on builtin:1,
/// frozen from 8.4 s to 150 s). Here a push down and sideways wedges it there; once the push stops it must
/// move on, pushed out of the wall, and stay inside.
#[test]
fn a_capsule_wedged_into_the_rim_is_pushed_out_not_frozen() {
    let mut w = World::new(&WorldConfig { stomach: "builtin:1".into(), ..WorldConfig::default() }).unwrap();
    w.reset(0);
    let m = w.magnet_position();
    // 0.2 N (about 5 times the capsule's weight) along +x and down.
    let push = Vec3::new(1.0, 0.0, -0.4).normalize() * 0.2;
    for _ in 0..30 {
        w.step_with_push(m, push);
    }
    assert!(w.wall_recoveries() > 0, "the push did not wedge the capsule: the test no longer reaches the bug");
    let wedged = w.capsule_state().position;
    let (recoveries, pushes) = (w.wall_recoveries(), w.wall_pushes());
    let mut frozen_steps = 0;
    for _ in 0..30 {
        let before = w.capsule_state().position;
        let substeps_undone = w.wall_recoveries();
        w.step_with_magnet(m);
        let p = w.capsule_state().position;
        assert!(w.contains(&p), "capsule left the stomach at {p:?}");
        if w.wall_recoveries() - substeps_undone == w.config().physics.substeps as u64 && p == before {
            frozen_steps += 1;
        }
    }
    let released = w.capsule_state().position;
    assert!(frozen_steps < 3, "capsule frozen for {frozen_steps} of 30 steps after the push stopped");
    assert!((released - wedged).norm() > 0.005, "capsule moved only {} m after the push stopped", (released - wedged).norm());
    let radius = w.config().physics.radius();
    assert!(w.surface().distance_to_wall(&released) > 0.9 * radius, "capsule still overlaps the wall: centre {} m from it", w.surface().distance_to_wall(&released));
    assert!(w.wall_pushes() > pushes || w.wall_recoveries() == recoveries, "undone substeps without a push out");
}

fn trace(env: &mut CapsuleEnv, seed: u64) -> Vec<String> {
    let mut policy = lawnmower_for(env);
    let mut rows = Vec::new();
    run_episode(env, &mut policy, seed, |r| rows.push(r.csv()));
    rows
}

#[test]
fn same_seed_gives_a_bit_identical_trajectory() {
    let config = EnvConfig { max_steps: 200, ..EnvConfig::default() };
    let mut a = CapsuleEnv::new(config.clone()).unwrap();
    let mut b = CapsuleEnv::new(config).unwrap();
    let ta = trace(&mut a, 11);
    let tb = trace(&mut b, 11);
    assert_eq!(ta, tb);
    // Re-running on the same env after other episodes gives the same again.
    trace(&mut a, 12);
    assert_eq!(trace(&mut a, 11), ta);
    assert_ne!(trace(&mut b, 12)[5], ta[5]);
}

#[test]
fn batched_environments_match_sequential_ones() {
    let config = EnvConfig { max_steps: 30, ..EnvConfig::default() };
    let envs = CapsuleEnv::many(config.clone(), 2).unwrap();
    let mut vec_env = VecEnv::new(envs, 100, 2);
    let obs = vec_env.reset_all();
    let mut solo = CapsuleEnv::new(config).unwrap();
    assert_eq!(obs[1], solo.reset(101));
    let actions = vec![vec![0.3f32, -0.2], vec![-0.5f32, 0.7]];
    for _ in 0..30 {
        let last: Vec<BatchedStep> = vec_env.step(&actions);
        let s = solo.step(&actions[1]);
        let done = s.terminated || s.truncated;
        assert_eq!(last[1].final_obs.is_some(), done);
        if done {
            assert_eq!(last[1].final_obs.as_ref().unwrap(), &s.obs);
            assert_eq!((last[1].step.reward, last[1].step.terminated), (s.reward, s.terminated));
            // The batch auto-resets with the next seed of this env's stream.
            assert_eq!(last[1].step.obs, solo.reset(101 + 2));
        } else {
            assert_eq!(last[1].step, s);
        }
    }
}

#[test]
fn reward_follows_algorithm_2_and_bounds_end_the_episode() {
    let mut env = CapsuleEnv::new(EnvConfig::default()).unwrap();
    env.reset(0);
    let r = env.config().reward.clone();
    let mut saw_gain = false;
    let mut saw_idle = false;
    for k in 0..2000 {
        let before = env.world().coverage().percent();
        // Hold still first (coverage saturates: idle steps), then drive out of the magnet bounds.
        let s = env.step(if k < 50 { &[0.0, 0.0] } else { &[1.0, 0.0] });
        let gain = s.info.coverage_pct - before;
        if s.terminated {
            assert_eq!(s.reward, r.out_of_bounds_penalty as f32);
            assert_eq!(s.info.reason, Some(EndReason::MagnetBounds));
            assert!(saw_idle);
            let _ = saw_gain;
            return;
        }
        if gain > r.gain_threshold_pct {
            saw_gain = true;
            assert!((s.reward as f64 - r.gain_scale * gain).abs() < 1e-6);
        } else {
            saw_idle = true;
            assert_eq!(s.reward, r.idle_penalty as f32);
        }
    }
    panic!("driving the magnet along +x at full speed must leave the magnet bounds");
}

/// `frontier_shaping` adds k · (Φ(s') − Φ(s)) to every step's reward, Φ = −|nearest unseen region| in
/// half-extents, read here from the frontier observation the policy sees; so an episode's shaping sums to
/// Φ(end) − Φ(start), and with k = 0 the reward is the paper's, bit for bit.
#[test]
fn frontier_shaping_pays_the_decrease_of_the_distance_to_the_nearest_unseen_region() {
    use sim_core::env::{layout, ObsSet, RewardConfig};
    let k = 2.0;
    let config = |shaping: f64| EnvConfig {
        observation: ObsSet::Frontier,
        reward: RewardConfig { frontier_shaping: shaping, ..RewardConfig::default() },
        ..EnvConfig::default()
    };
    let (mut shaped, mut plain) = (CapsuleEnv::new(config(k)).unwrap(), CapsuleEnv::new(config(0.0)).unwrap());
    let potential_of = |obs: &[f32]| -obs[layout::NEAREST_UNSEEN].iter().map(|&x| x as f64 * x as f64).sum::<f64>().sqrt();
    let first = shaped.reset(3);
    assert_eq!(first, plain.reset(3));
    let (start, mut previous) = (potential_of(&first), potential_of(&first));
    assert!(start < 0.0 && (shaped.frontier_potential() - start).abs() < 1e-6, "Φ(start) = {start}");
    assert_eq!(plain.frontier_potential(), 0.0, "no shaping, no potential");
    let (mut total, mut moved) = (0.0, 0.0);
    for t in 0..300 {
        let action = [(t as f32 * 0.05).cos(), (t as f32 * 0.031).sin()];
        let (a, b) = (shaped.step(&action), plain.step(&action));
        assert_eq!(a.obs, b.obs, "the shaping changes the reward only");
        let potential = potential_of(&a.obs);
        let shaping = a.reward as f64 - b.reward as f64;
        assert!((shaping - k * (potential - previous)).abs() < 1e-5, "step {t}: {shaping} against {}", k * (potential - previous));
        total += shaping;
        moved += shaping.abs();
        previous = potential;
        if a.terminated || a.truncated {
            break;
        }
    }
    assert!(moved > 0.1, "the capsule moved relative to the frontier: {moved}");
    assert!((total - k * (previous - start)).abs() < 1e-3, "the shaping sums to k · (Φ(end) − Φ(start))");
}

#[test]
fn nan_actions_keep_the_world_finite() {
    let mut env = CapsuleEnv::new(EnvConfig::default()).unwrap();
    env.reset(0);
    let s = env.step(&[f32::NAN, f32::INFINITY]);
    assert!(s.obs.iter().all(|x| x.is_finite()));
}

/// Möller–Trumbore in f64: distance along the ray to the triangle, if hit.
fn ray_triangle(o: &Vec3, d: &Vec3, a: &Vec3, b: &Vec3, c: &Vec3) -> Option<f64> {
    let e1 = b - a;
    let e2 = c - a;
    let p = d.cross(&e2);
    let det = e1.dot(&p);
    if det.abs() < 1e-18 {
        return None;
    }
    let inv = 1.0 / det;
    let t = o - a;
    let u = t.dot(&p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = t.cross(&e1);
    let v = d.dot(&q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    Some(e2.dot(&q) * inv)
}

#[test]
fn coverage_matches_an_independent_brute_force_ray_caster() {
    // Run a short lawnmower episode, then recompute the seen set from the exported mesh and the traced
    // camera poses with a brute-force caster (every triangle, f64) and compare.
    let config = EnvConfig { max_steps: 60, ..EnvConfig::default() };
    let mut env = CapsuleEnv::new(config).unwrap();
    let mut rows = Vec::new();
    let mut policy = lawnmower_for(&env);
    let _ = policy.name();
    run_episode(&mut env, &mut policy, 5, |r| rows.push(r.clone()));
    let mut obj = Vec::new();
    env.world().mesh().write_obj(&mut obj).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("stomach.obj");
    std::fs::write(&path, obj).unwrap();
    let mesh = TriMesh::load(&path, 1.0).unwrap();
    let cam = env.world().camera();
    let cos_half = (cam.fov_rad / 2.0).cos();
    let mut seen = vec![false; mesh.vertices.len()];
    // Include the pose at reset (the world observes there too).
    let mut poses: Vec<(Vec3, Vec3)> = Vec::new();
    env.reset(5);
    let (c0, q0) = env.world().camera_pose();
    poses.push((c0, q0 * Vec3::z()));
    for r in &rows {
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(r.cam_q[3], r.cam_q[0], r.cam_q[1], r.cam_q[2]));
        poses.push((Vec3::from(r.cam), q * Vec3::z()));
    }
    for (c, axis) in &poses {
        for (vi, v) in mesh.vertices.iter().enumerate() {
            if seen[vi] {
                continue;
            }
            let d = v - c;
            let len = d.norm();
            if len > cam.range_m || d.dot(axis) < len * cos_half {
                continue;
            }
            let dir = d / len;
            let blocked = mesh.triangles.iter().any(|t| {
                if t.contains(&(vi as u32)) {
                    return false;
                }
                let [a, b, cc] = t.map(|i| mesh.vertices[i as usize]);
                matches!(ray_triangle(c, &dir, &a, &b, &cc), Some(s) if s >= 0.0 && s <= len)
            });
            if !blocked {
                seen[vi] = true;
            }
        }
    }
    let brute = seen.iter().filter(|s| **s).count();
    let ours = (rows.last().unwrap().coverage / 100.0 * mesh.vertices.len() as f64).round() as usize;
    // f32 ray casting vs f64 can disagree on grazing rays only.
    let tolerance = (brute / 200).max(3);
    assert!(brute > 0, "the camera saw something");
    assert!(ours.abs_diff(brute) <= tolerance, "ours {ours} vs brute force {brute}");
}

/// `magscan eval --stomach missing.obj` printed "stomach: cannot read …: cannot read …": the mesh error was
/// both the message and the source of the world error, and anyhow's `{:#}` prints the chain.
#[test]
fn regression_a_missing_stomach_file_is_named_once_in_the_error_chain() {
    let config = WorldConfig { stomach: "/nonexistent/stomach.obj".into(), ..WorldConfig::default() };
    let Err(e) = World::new(&config) else { panic!("a missing mesh builds no world") };
    let mut chain = e.to_string();
    let mut source = std::error::Error::source(&e);
    while let Some(s) = source {
        chain.push_str(&format!(": {s}"));
        source = s.source();
    }
    assert_eq!(chain.matches("cannot read").count(), 1, "{chain}");
}

/// On a tall (80 mm) stomach made outside the project, every lawnmower episode ended within 2-22 s on the
/// capsule-speed bound: the capsule lifted off, the shrinking gap pulled harder, and it ran away towards
/// the magnet. The actuator's lift-off damping with a faster vertical axis (configs/world_tall_stomach.yaml)
/// keeps it in hand.
#[test]
fn regression_a_capsule_in_a_tall_stomach_does_not_run_away_with_lift_off_damping() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mesh = root.join("tests/data/bean_900ml.obj");
    let text = std::fs::read_to_string(root.join("configs/world_tall_stomach.yaml")).unwrap();
    let yaml_actuator = |key: &str| -> f64 {
        text.lines().find_map(|l| l.trim().strip_prefix(key)?.trim().strip_prefix(':')?.trim().parse().ok()).unwrap()
    };
    let run = |damped: bool| {
        let mut world = WorldConfig { stomach: mesh.display().to_string(), stomach_scale: 0.001, ..WorldConfig::default() };
        if damped {
            world.actuator.lift_gain_s = yaml_actuator("lift_gain_s");
            world.actuator.lift_deadband_mps = yaml_actuator("lift_deadband_mps");
            world.actuator.max_vertical_speed_mps = yaml_actuator("max_vertical_speed_mps");
        }
        let mut env = CapsuleEnv::new(EnvConfig { world, ..EnvConfig::default() }).unwrap();
        let mut policy = lawnmower_for(&env);
        run_episode(&mut env, &mut policy, 0, |_| {})
    };
    let plain = run(false);
    assert_eq!(plain.reason, EndReason::CapsuleSpeed, "the undamped run shows the runaway");
    let damped = run(true);
    assert_eq!((damped.reason, damped.steps), (EndReason::TimeLimit, 1500));
}

/// An undocumented `NOCCD` environment variable switched the capsule's CCD off.
#[test]
fn regression_no_environment_variable_changes_the_physics() {
    std::env::set_var("NOCCD", "1");
    let world = World::new(&WorldConfig::default()).unwrap();
    assert!(world.physics().ccd_enabled());
}

/// The capsule lying along the fall line of a flat wall tilted by `tilt_deg`, released at rest with no
/// magnet, with the wall-contact routine `contacts`; returns its downhill travel (m) after each control step for `steps` steps.
fn downhill_travel_on_a_tilted_wall(tilt_deg: f64, steps: usize, contacts: sim_core::physics::WallContacts) -> Vec<f64> {
    use sim_core::physics::{CapsulePhysics, CapsuleState, PhysicsConfig};
    let mut config = PhysicsConfig { wall_contacts: contacts, ..PhysicsConfig::default() };
    config.epm_moment_am2 = [0.0; 3];
    let t = tilt_deg.to_radians();
    let uphill = Vec3::new(0.0, t.cos(), t.sin());
    let normal = Vec3::new(0.0, -t.sin(), t.cos());
    // One square, 1 m across, through the origin; its triangles face away from the capsule (outwards, as
    // a stomach's do).
    let corner = |i: f64, j: f64| Vec3::new(i * 0.5, 0.0, 0.0) + uphill * (j * 0.5);
    let plane = TriMesh {
        vertices: vec![corner(-1.0, -1.0), corner(1.0, -1.0), corner(1.0, 1.0), corner(-1.0, 1.0)],
        triangles: vec![[0, 2, 1], [0, 3, 2]],
    };
    let start = CapsuleState {
        // 20 cm beside the square's diagonal edge, so the capsule lies on one triangle's face.
        position: Vec3::new(0.2, 0.0, 0.0) + normal * config.radius(),
        orientation: UnitQuaternion::rotation_between(&Vec3::z(), &uphill).unwrap(),
        linvel: Vec3::zeros(),
        angvel: Vec3::zeros(),
    };
    let mut physics = CapsulePhysics::new(config, &plane, &start).unwrap();
    let far = Vec3::new(0.0, 0.0, 1.0);
    (0..steps)
        .map(|_| {
            physics.step(&far, &far, &Vec3::zeros(), &|_| true);
            -(physics.state().position - start.position).dot(&uphill)
        })
        .collect()
}

#[test]
fn capsule_on_a_wall_tilted_below_the_friction_angle_stays_and_above_it_slides() {
    let mu = sim_core::physics::PhysicsConfig::default().wall_friction;
    let friction_angle = mu.atan().to_degrees(); // 16.7° for μ = 0.3
    // 4° below the friction angle: after settling into contact in the first substeps (0.1-0.15 mm down
    // the slope), no creep over 3 s.
    use sim_core::physics::WallContacts;
    for contacts in [WallContacts::InReach, WallContacts::InReachClosestPoints] {
        let below = downhill_travel_on_a_tilted_wall(friction_angle - 4.0, 30, contacts);
        let creep = below[29] - below[1];
        assert!(below[1] < 3e-4 && creep.abs() < 1e-5, "{contacts:?}: settled {:.3} mm, then crept {:.4} mm", below[1] * 1e3, creep * 1e3);
    }
    // 4° above it: sliding, with Coulomb friction, buoyancy and fluid drag (the ODE of the sinking test
    // with the net weight's downhill part less μ times its normal part).
    let tilt = (friction_angle + 4.0).to_radians();
    let p = sim_core::physics::PhysicsConfig::default();
    let vol = p.capsule_volume();
    let r_eq = (3.0 * vol / (4.0 * std::f64::consts::PI)).cbrt();
    let c_lin = 6.0 * std::f64::consts::PI * p.fluid_viscosity_pa_s * r_eq;
    let c_quad = 0.5 * p.fluid_density_kg_m3 * p.drag_coefficient * std::f64::consts::PI * p.radius() * p.radius();
    let net_weight = (p.capsule_mass_kg - p.fluid_density_kg_m3 * vol) * 9.81;
    let drive = net_weight * (tilt.sin() - mu * tilt.cos());
    let f = |v: f64| (drive - c_lin * v - c_quad * v * v) / p.capsule_mass_kg;
    let (mut v, mut x, dt) = (0.0, 0.0, 1e-4);
    for _ in 0..5000 {
        let k1 = f(v);
        let k2 = f(v + 0.5 * dt * k1);
        let k3 = f(v + 0.5 * dt * k2);
        let k4 = f(v + dt * k3);
        x += dt * v;
        v += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    // Measured: 35.1 mm against the ODE's 33.3 mm (+5 %), with the closest-points manifolds too; parry's
    // default trimesh contacts (`wall_contacts: rapier_default`) slide 38.6 mm (+16 %).
    for contacts in [WallContacts::InReach, WallContacts::InReachClosestPoints] {
        let above = downhill_travel_on_a_tilted_wall(friction_angle + 4.0, 5, contacts);
        assert!((above[4] - x).abs() < 0.1 * x, "{contacts:?}: slid {:.1} mm in 0.5 s, Coulomb + drag ODE says {:.1} mm", above[4] * 1e3, x * 1e3);
    }
}

#[test]
fn incremental_region_counts_give_the_full_recount_of_the_coarse_map() {
    // The extended observation's map is kept from each step's newly seen vertices; it must equal
    // `coarse_map` over every vertex, bit for bit, at every step and after auto-resets.
    let config = EnvConfig { observation: sim_core::env::ObsSet::Extended, max_steps: 300, ..EnvConfig::default() };
    let mut env = CapsuleEnv::new(config).unwrap();
    let regions = sim_core::env::coarse_regions(env.world().mesh());
    let mut policy = lawnmower_for(&env);
    let n = sim_core::env::COARSE_MAP_CELLS;
    for seed in [3u64, 4] {
        let mut obs = env.reset(seed);
        policy.reset(seed);
        for _ in 0..300 {
            let full = sim_core::env::coarse_map(&regions, env.world().coverage().seen());
            let got: Vec<u32> = obs[obs.len() - n..].iter().map(|x| x.to_bits()).collect();
            assert_eq!(got, full.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
            let s = env.step(&policy.act(&obs));
            obs = s.obs;
            if s.terminated || s.truncated {
                break;
            }
        }
    }
}

/// The action mapping the environment and policy_node share: each axis is clamped to ±1 and scaled by
/// the top speed; a non-finite or missing component commands no motion on that axis (the policy_node
/// test this replaces restated the formula instead of calling it).
#[test]
fn action_to_velocity_scales_clamps_and_zeroes_non_finite_components() {
    use sim_core::env::action_to_velocity;
    assert_eq!(action_to_velocity(&[0.5, -0.25], 0.1), [0.05, -0.025]);
    assert_eq!(action_to_velocity(&[3.0, -7.0], 0.1), [0.1, -0.1]);
    assert_eq!(action_to_velocity(&[f32::NAN, f32::INFINITY], 0.1), [0.0, 0.0]);
    assert_eq!(action_to_velocity(&[f32::NEG_INFINITY, 1.0], 0.1), [0.0, 0.1]);
    assert_eq!(action_to_velocity(&[0.2], 0.1), [0.2f32 as f64 * 0.1, 0.0]);
    assert_eq!(action_to_velocity(&[], 0.1), [0.0, 0.0]);
}

#[test]
fn relative_observation_reads_the_extent_and_the_wall_distances_of_a_box() {
    use sim_core::env::{layout, observe, ObsInputs, ObsSet, StomachFrame, RANGE_MAX_M, RANGE_RAY_ANGLE_RAD};
    use sim_core::physics::CapsuleState;
    // A 10 × 10 × 10 cm box centred on the origin; the capsule 2.5 cm along +x from its centre, camera up (+z).
    let half = 0.05;
    let frame = StomachFrame::of_mesh(&box_mesh(Vec3::repeat(-half), Vec3::repeat(half), 4));
    let capsule = CapsuleState { position: Vec3::new(0.025, 0.0, 0.0), orientation: UnitQuaternion::identity(), linvel: Vec3::zeros(), angvel: Vec3::zeros() };
    let magnet = Vec3::new(0.03, -0.01, 0.12);
    let map = vec![0.0; sim_core::env::COARSE_MAP_CELLS];
    let inputs = ObsInputs { capsule, magnet, time_s: 15.0, episode_s: 150.0, coverage_pct: 40.0, coarse_map: &map, stomach: Some(&frame) };
    let obs = observe(&inputs, ObsSet::Relative);
    assert_eq!(obs.len(), ObsSet::Relative.dim());
    let close = |got: f32, want: f64, what: &str| assert!((got as f64 - want).abs() < 1e-5, "{what}: {got} against {want}");
    for (a, want) in [0.5, 0.0, 0.0].iter().enumerate() {
        close(obs[layout::POSITION][a], *want, "position in the extent");
    }
    for (a, want) in [0.005, -0.01, 0.12].iter().enumerate() {
        close(obs[layout::MAGNET][a], *want, "magnet relative to the capsule");
    }
    for a in 0..3 {
        close(obs[layout::EXTENT][a], half, "half-extent");
        close(obs[layout::MAGNET_IN_STOMACH][a], magnet[a], "magnet relative to the stomach's centre");
    }
    close(obs[layout::TIME_FRACTION], 0.1, "time fraction");
    // The optical centre is 13 mm above the capsule's centre: 37 mm below the lid along the axis, 37 / cos 30° mm
    // along the six rays around it, none of which reaches a side wall first (the nearest, +x, is 25 mm away
    // horizontally; a ray travels 37 tan 30° = 21.4 mm sideways).
    let up = half - sim_core::camera::OPTICAL_CENTRE_OFFSET_M;
    let ranges = &obs[layout::RANGES];
    close(ranges[0], up / RANGE_MAX_M, "range along the axis");
    for (k, r) in ranges[1..].iter().enumerate() {
        close(*r, up / RANGE_RAY_ANGLE_RAD.cos() / RANGE_MAX_M, &format!("range of ray {}", k + 1));
    }
    // Looking along +x instead, at the wall 25 mm − 13 mm away; a far reading saturates at RANGE_MAX_M.
    let sideways = CapsuleState { orientation: UnitQuaternion::rotation_between(&Vec3::z(), &Vec3::x()).unwrap(), ..capsule };
    let obs = observe(&ObsInputs { capsule: sideways, ..inputs.clone() }, ObsSet::Relative);
    close(obs[layout::RANGES][0], (half - 0.025 - sim_core::camera::OPTICAL_CENTRE_OFFSET_M) / RANGE_MAX_M, "range towards +x");
    let big = StomachFrame::of_mesh(&box_mesh(Vec3::repeat(-0.5), Vec3::repeat(0.5), 2));
    let obs = observe(&ObsInputs { stomach: Some(&big), ..inputs }, ObsSet::Relative);
    assert!(obs[layout::RANGES].iter().all(|&r| r == 1.0), "beyond the range: {:?}", &obs[layout::RANGES]);
}

/// The frontier observation on a hand-built box: with one coarse region left unseen, both the unseen
/// centroid and the nearest unseen region are the mean of that region's vertices, relative to the capsule in
/// units of the half-extent; with everything seen both are 0; a region with fewer unseen vertices than
/// `FRONTIER_MIN_UNSEEN_SHARE` of the wall counts in the centroid but is not the nearest.
#[test]
fn frontier_observation_points_at_the_unseen_region_of_a_box() {
    use sim_core::env::{layout, observe, ObsInputs, ObsSet, StomachFrame, COARSE_MAP_CELLS, FRONTIER_MIN_UNSEEN_SHARE};
    use sim_core::physics::CapsuleState;
    let half = 0.05;
    let mesh = box_mesh(Vec3::repeat(-half), Vec3::repeat(half), 9); // no vertex on a cell boundary
    let frame = StomachFrame::of_mesh(&mesh);
    let capsule = CapsuleState { position: Vec3::new(0.025, 0.0, 0.0), orientation: UnitQuaternion::identity(), linvel: Vec3::zeros(), angvel: Vec3::zeros() };
    let observe_map = |map: &[f32]| {
        let inputs = ObsInputs { capsule, magnet: Vec3::new(0.0, 0.0, 0.1), time_s: 1.0, episode_s: 150.0, coverage_pct: 50.0, coarse_map: map, stomach: Some(&frame) };
        let obs = observe(&inputs, ObsSet::Frontier);
        assert_eq!(obs.len(), ObsSet::Frontier.dim());
        assert_eq!(obs[..ObsSet::Relative.dim()], observe(&inputs, ObsSet::Relative)[..], "the relative set first");
        (obs[layout::UNSEEN_CENTROID].to_vec(), obs[layout::NEAREST_UNSEEN].to_vec())
    };
    // Region 0 is the cell at the box's low x, low y, low z corner (4 × 4 × 2 cells): x, y < −2.5 cm, z < 0.
    let in_region_0: Vec<&Vec3> = mesh.vertices.iter().filter(|v| v.x < -0.025 && v.y < -0.025 && v.z < 0.0).collect();
    let mean = in_region_0.iter().fold(Vec3::zeros(), |a, v| a + **v) / in_region_0.len() as f64;
    let want: Vec<f64> = (0..3).map(|a| (mean[a] - capsule.position[a]) / half).collect();
    assert!(want.iter().all(|&w| w < 0.0), "region 0 is below, behind and left of the capsule: {want:?}");
    let close = |got: &[f32], want: &[f64], what: &str| {
        assert!(got.iter().zip(want).all(|(g, w)| (*g as f64 - w).abs() < 1e-6), "{what}: {got:?} against {want:?}")
    };
    let mut map = vec![1.0f32; COARSE_MAP_CELLS];
    map[0] = 0.0;
    let (centroid, nearest) = observe_map(&map);
    close(&centroid, &want, "unseen centroid");
    close(&nearest, &want, "nearest unseen region");
    let (centroid, nearest) = observe_map(&[1.0; COARSE_MAP_CELLS]);
    close(&centroid, &[0.0; 3], "centroid with everything seen");
    close(&nearest, &[0.0; 3], "nearest with everything seen");
    // A few unseen vertices in the capsule's own region (ix 2, iy 2, iz 1: x in 0..2.5 cm, y in 0..2.5 cm,
    // z > 0), below the share: they pull the centroid towards the capsule but do not become the nearest.
    let own = (2 * 4 + 2) * 2 + 1;
    let own_vertices = mesh.vertices.iter().filter(|v| (0.0..0.025).contains(&v.x) && (0.0..0.025).contains(&v.y) && v.z >= 0.0).count();
    let few = (FRONTIER_MIN_UNSEEN_SHARE * mesh.vertices.len() as f64 * 0.5).max(1.0);
    assert!(few < own_vertices as f64, "the box is fine enough for the test");
    map[own] = 1.0 - (few / own_vertices as f64) as f32;
    let (centroid, nearest) = observe_map(&map);
    close(&nearest, &want, "nearest ignores a region below the share");
    assert!(centroid.iter().zip(&want).all(|(c, w)| (*c as f64) > *w), "centroid moves towards the capsule: {centroid:?}");
}

#[test]
fn a_stomach_drawn_per_episode_is_the_family_shape_of_the_episode_seed() {
    use sim_core::env::{per_episode_stomach, ObsSet};
    assert_eq!(per_episode_stomach("family:*"), Some("family:"));
    assert_eq!(per_episode_stomach("family:bean:*"), Some("family:bean:"));
    assert_eq!(per_episode_stomach("family:7"), None);
    assert_eq!(per_episode_stomach("builtin:*"), None);
    let config = |stomach: &str| EnvConfig {
        world: WorldConfig { stomach: stomach.into(), ..WorldConfig::default() },
        observation: ObsSet::Relative,
        max_steps: 40,
        ..EnvConfig::default()
    };
    let run = |env: &mut CapsuleEnv, seed: u64| -> Vec<u32> {
        let mut obs = env.reset(seed);
        for k in 0..20 {
            obs = env.step(&[(k as f32 * 0.3).sin(), 0.5]).obs;
        }
        obs.iter().map(|v| v.to_bits()).collect()
    };
    let mut drawn = CapsuleEnv::new(config("family:*")).unwrap();
    let first = run(&mut drawn, 7);
    assert_eq!(drawn.stomach(), "family:7");
    assert_eq!(first, run(&mut CapsuleEnv::new(config("family:7")).unwrap(), 7), "seed 7 is the stomach family:7");
    let other = run(&mut drawn, 8);
    assert_eq!(drawn.stomach(), "family:8");
    assert_ne!(first, other);
    assert_eq!(run(&mut drawn, 7), first, "drawing seed 7 again gives the same episode");
    // The free-form distribution is drawn the same way.
    assert_eq!(per_episode_stomach("freeform:*"), Some("freeform:"));
    assert_eq!(per_episode_stomach("freeform:j:*"), None);
    let mut free = CapsuleEnv::new(config("freeform:*")).unwrap();
    let first = run(&mut free, 5);
    assert_eq!(free.stomach(), "freeform:5");
    assert_eq!(first, run(&mut CapsuleEnv::new(config("freeform:5")).unwrap(), 5), "seed 5 is the stomach freeform:5");
}

/// Every stomach set the project ships (`configs/stomachs_*.txt`: the held-out, validation and unseen family
/// sets) loads, and each of its stomachs builds a world whose episode starts inside the stomach; the
/// validation set shares no stomach with the held-out set.
#[test]
fn every_shipped_stomach_set_builds_and_validation_is_not_held_out() {
    use sim_core::stomach::StomachSet;
    let configs = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
    let mut sets = std::collections::BTreeMap::new();
    for entry in std::fs::read_dir(&configs).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        if name.starts_with("stomachs_") && name.ends_with(".txt") {
            let set = StomachSet::load(&path).unwrap_or_else(|e| panic!("{e}"));
            for s in &set.entries {
                let world = WorldConfig { stomach: s.source.to_string(), stomach_scale: s.scale, ..WorldConfig::default() };
                let mut w = World::new(&world).unwrap_or_else(|e| panic!("{name}: `{}`: {e}", s.label));
                w.reset(1);
                assert!(w.contains(&w.capsule_state().position), "{name}: `{}` starts outside its stomach", s.label);
            }
            sets.insert(name, set);
        }
    }
    assert!(sets.len() >= 3, "{:?}", sets.keys());
    let sources = |n: &str| sets[n].entries.iter().map(|e| e.source.to_string()).collect::<std::collections::BTreeSet<_>>();
    let (validation, held_out) = (sources("stomachs_validation.txt"), sources("stomachs_heldout.txt"));
    assert!(validation.is_disjoint(&held_out), "{:?}", validation.intersection(&held_out).collect::<Vec<_>>());
}

/// `CapsuleEnv::many` (what a training run without `env_settings.stomachs` builds) skipped `CapsuleEnv::new`'s
/// check, so waypoint actions on the paper observation panicked at the first step instead of being refused.
#[test]
fn regression_waypoint_actions_without_the_stomach_frame_are_refused_by_many_as_by_new() {
    let config = EnvConfig { waypoint_hold_steps: 5, max_steps: 20, ..EnvConfig::default() };
    for e in [CapsuleEnv::new(config.clone()).err(), CapsuleEnv::many(config, 2).err()] {
        let e = e.expect("refused").to_string();
        assert!(e.contains("waypoint") && e.contains("`paper`") && !e.contains('\n'), "{e}");
    }
    // With the stomach frame, the environments step whole decisions from their first observation on.
    let relative = EnvConfig { waypoint_hold_steps: 5, max_steps: 20, observation: sim_core::env::ObsSet::Relative, ..EnvConfig::default() };
    let mut env = CapsuleEnv::many(relative, 2).unwrap().remove(1);
    let steps = (0..4).map(|_| env.step(&[1.0, 0.0])).collect::<Vec<_>>();
    assert!(steps[3].truncated && steps.iter().take(3).all(|s| !s.truncated), "20 control steps are 4 decisions of 5");
    assert!((steps[3].info.time_s - 2.0).abs() < 1e-9, "{}", steps[3].info.time_s);
}
