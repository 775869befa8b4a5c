//! Capsule dynamics: a rapier3d dynamic body inside the fixed stomach trimesh, driven by gravity,
//! buoyancy, fluid drag and the EPM's magnetic force and torque.
//!
//! This module is the one boundary between our f64 nalgebra math and rapier/parry's f32 glam math.
//!
//! Fluid drag (documented model): force F_d = −(c_lin + c_quad |v|) v with
//! c_lin = 6π μ r_eq (Stokes drag of the volume-equivalent sphere, radius r_eq = (3V/4π)^{1/3}) and
//! c_quad = ½ ρ C_d A (A = π r², frontal area across the capsule, C_d = [`PhysicsConfig::drag_coefficient`]);
//! torque τ_d = −(8π μ r_eq³ + c_rot_quad |ω|) ω, rotational Stokes drag plus a quadratic term from the
//! capsule's ends sweeping the fluid (c_rot_quad = ½ ρ C_d · 2 · (2r)(L/2)⁴/4, a plate of the capsule's
//! half-length rotating about its centre). User forces are reset every physics substep.

use crate::camera::OPTICAL_CENTRE_OFFSET_M;
use crate::contact::WallContactDispatcher;
use crate::error::ConfigError;
use crate::constants::{GRAVITY, WATER_DENSITY_37C, WATER_VISCOSITY_37C};
use crate::magnetics;
use crate::mesh::TriMesh;
use crate::Vec3;
use nalgebra::{Quaternion, UnitQuaternion};
use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};

/// Physical parameters of the capsule, fluid, wall and EPM (SI).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PhysicsConfig {
    /// Capsule length, m (PillCam SB: 26 mm).
    pub capsule_length_m: f64,
    /// Capsule diameter, m (PillCam SB: 11 mm).
    pub capsule_diameter_m: f64,
    /// Capsule mass, kg (PillCam SB 3: 3.0 g; a magnetised capsule with an internal NdFeB magnet ≈ 3.5-4 g).
    pub capsule_mass_kg: f64,
    /// Capsule magnetic moment along its +z (camera) axis, A·m². Negative: the moment points away from the
    /// camera, so the camera looks along −B. A 6 mm × 6 mm N45 cylinder (Br ≈ 1.33 T, M = Br/μ0 ≈ 1.06e6 A/m,
    /// V = 1.7e-7 m³) carries ≈ 0.18 A·m²; the default 0.3 A·m² is a slightly larger magnet.
    pub capsule_moment_am2: f64,
    /// EPM dipole moment, A·m² (world frame). A 50 mm N52 cube (M ≈ 1.15e6 A/m, V = 1.25e-4 m³) is ≈ 144 A·m²;
    /// the default 2 A·m² (pointing down) is a 12 mm N52 cube held 7 cm above the capsule, chosen so the
    /// capsule is nearly weightless on the stomach floor and tilts by tens of degrees when the magnet is a few
    /// centimetres off-axis (a large EPM far away holds the capsule upright; see docs/ARCHITECTURE.md, "Physics defaults and why").
    pub epm_moment_am2: [f64; 3],
    /// Fluid density, kg/m³ (default: water at 37 °C).
    pub fluid_density_kg_m3: f64,
    /// Fluid dynamic viscosity, Pa·s (default: water at 37 °C).
    pub fluid_viscosity_pa_s: f64,
    /// Quadratic drag coefficient C_d (a cylinder across the flow at Re ~ 10²-10³: ≈ 1.0, Hoerner 1965).
    pub drag_coefficient: f64,
    /// Coulomb friction coefficient capsule-mucosa (wet mucosa measurements lie in 0.1-0.5).
    pub wall_friction: f64,
    /// Restitution of the wall contact (soft tissue barely bounces).
    pub wall_restitution: f64,
    /// Physics substeps per control step.
    pub substeps: usize,
    /// How capsule-wall contacts are found (`contact.rs`).
    #[serde(default)]
    pub wall_contacts: WallContacts,
}

/// How the physics finds the capsule's contacts with the stomach wall.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum WallContacts {
    /// parry's capsule-triangle manifolds for the triangles within rapier's prediction distance of the
    /// capsule only (exact distance; [`crate::contact::WallContactDispatcher`]): about twice as fast.
    #[default]
    InReach,
    /// As `in_reach`, with each manifold built from the exact closest points the reach test found instead
    /// of parry's GJK (then parry's own feature clipping; [`crate::contact::WallContactDispatcher`]).
    InReachClosestPoints,
    /// parry's default trimesh routine, a manifold for every triangle in a loosened box around the
    /// capsule: the world before issue 11, for comparison.
    RapierDefault,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        PhysicsConfig {
            capsule_length_m: 0.026,
            capsule_diameter_m: 0.011,
            capsule_mass_kg: 0.0037,
            capsule_moment_am2: -0.3,
            epm_moment_am2: [0.0, 0.0, -2.0],
            fluid_density_kg_m3: WATER_DENSITY_37C,
            fluid_viscosity_pa_s: WATER_VISCOSITY_37C,
            drag_coefficient: 1.0,
            wall_friction: 0.3,
            wall_restitution: 0.0,
            substeps: 10,
            wall_contacts: WallContacts::InReach,
        }
    }
}

impl PhysicsConfig {
    /// Capsule radius, m.
    pub fn radius(&self) -> f64 {
        self.capsule_diameter_m / 2.0
    }
    /// Half-length of the capsule's cylindrical part, m.
    pub fn cylinder_half_height(&self) -> f64 {
        (self.capsule_length_m - self.capsule_diameter_m) / 2.0
    }
    /// Capsule volume (cylinder + two hemispheres), m³.
    pub fn capsule_volume(&self) -> f64 {
        let r = self.radius();
        std::f64::consts::PI * r * r * 2.0 * self.cylinder_half_height() + 4.0 / 3.0 * std::f64::consts::PI * r.powi(3)
    }
    /// Checks every value is finite and in range; names the first bad one.
    pub fn check(&self) -> Result<(), ConfigError> {
        let positive = [
            ("capsule_length_m", self.capsule_length_m),
            ("capsule_diameter_m", self.capsule_diameter_m),
            ("capsule_mass_kg", self.capsule_mass_kg),
            ("fluid_viscosity_pa_s", self.fluid_viscosity_pa_s),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(ConfigError::NotPositive { section: "physics", name, value: v });
            }
        }
        let non_negative = [
            ("fluid_density_kg_m3", self.fluid_density_kg_m3),
            ("drag_coefficient", self.drag_coefficient),
            ("wall_friction", self.wall_friction),
            ("wall_restitution", self.wall_restitution),
        ];
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ConfigError::Negative { section: "physics", name, value: v });
            }
        }
        if !self.capsule_moment_am2.is_finite() || self.epm_moment_am2.iter().any(|c| !c.is_finite()) {
            return Err(ConfigError::MomentNotFinite);
        }
        if self.capsule_length_m < self.capsule_diameter_m {
            return Err(ConfigError::CapsuleTooShort);
        }
        if self.substeps == 0 || self.substeps > 10_000 {
            return Err(ConfigError::Substeps(self.substeps));
        }
        Ok(())
    }
}

/// The capsule's kinematic state, world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CapsuleState {
    /// Centre of mass, m.
    pub position: Vec3,
    /// Orientation (capsule frame → world).
    pub orientation: UnitQuaternion<f64>,
    /// Linear velocity, m/s.
    pub linvel: Vec3,
    /// Angular velocity, rad/s.
    pub angvel: Vec3,
}

impl CapsuleState {
    /// Optical centre (m) and the optical frame's orientation (= the capsule's; +z = optical axis).
    pub fn camera_pose(&self) -> (Vec3, UnitQuaternion<f64>) {
        (self.position + self.orientation * Vec3::new(0.0, 0.0, OPTICAL_CENTRE_OFFSET_M), self.orientation)
    }
    /// Unit optical axis, world frame.
    pub fn camera_axis(&self) -> Vec3 {
        self.orientation * Vec3::z()
    }
}

/// The rapier world holding the stomach and the capsule. Cloneable ([`Clone`] below): every piece of
/// simulation state is copied; rapier's pipelines, which hold only per-step workspaces, are made afresh.
pub struct CapsulePhysics {
    config: PhysicsConfig,
    world: PhysicsWorld,
    capsule: RigidBodyHandle,
    /// Stokes + quadratic drag coefficients (see module docs).
    c_lin: f64,
    c_quad: f64,
    c_rot: f64,
    c_rot_quad: f64,
    buoyancy: f64,
}

impl Clone for CapsulePhysics {
    /// A copy of the simulation that steps bit-identically to the original (tested in
    /// `sim_core/tests/planner.rs`): bodies, colliders, broad and narrow phase (contact manifolds with their
    /// warm-start impulses and the wall dispatcher's workspaces), islands and the CCD solver are cloned;
    /// `PhysicsPipeline` and `CollisionPipeline` are not `Clone` in rapier and carry only workspaces
    /// (buffers refilled every step), so the copy gets new ones.
    fn clone(&self) -> CapsulePhysics {
        let w = &self.world;
        let world = PhysicsWorld {
            gravity: w.gravity,
            integration_parameters: w.integration_parameters,
            physics_pipeline: PhysicsPipeline::new(),
            collision_pipeline: CollisionPipeline::new(),
            islands: w.islands.clone(),
            broad_phase: w.broad_phase.clone(),
            narrow_phase: w.narrow_phase.clone(),
            bodies: w.bodies.clone(),
            colliders: w.colliders.clone(),
            impulse_joints: w.impulse_joints.clone(),
            multibody_joints: w.multibody_joints.clone(),
            soft_bodies: w.soft_bodies.clone(),
            ccd_solver: w.ccd_solver.clone(),
        };
        CapsulePhysics {
            config: self.config.clone(),
            world,
            capsule: self.capsule,
            c_lin: self.c_lin,
            c_quad: self.c_quad,
            c_rot: self.c_rot,
            c_rot_quad: self.c_rot_quad,
            buoyancy: self.buoyancy,
        }
    }
}

fn to_glam(v: &Vec3) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

fn from_glam(v: Vector) -> Vec3 {
    Vec3::new(v.x as f64, v.y as f64, v.z as f64)
}

impl CapsulePhysics {
    /// Builds the world: the stomach as a fixed trimesh collider, the capsule as a dynamic body at `start`.
    pub fn new(config: PhysicsConfig, stomach: &TriMesh, start: &CapsuleState) -> Result<CapsulePhysics, ConfigError> {
        config.check()?;
        let mut world = PhysicsWorld::new();
        match config.wall_contacts {
            WallContacts::InReach => world.narrow_phase = NarrowPhase::with_query_dispatcher(WallContactDispatcher { closest_points: false }),
            WallContacts::InReachClosestPoints => {
                world.narrow_phase = NarrowPhase::with_query_dispatcher(WallContactDispatcher { closest_points: true })
            }
            WallContacts::RapierDefault => {}
        }
        world.gravity = Vector::new(0.0, 0.0, -GRAVITY as f32);
        let p = &mut world.integration_parameters;
        p.dt = (crate::world::CONTROL_DT / config.substeps as f64) as f32;
        // Objects are ~1 cm: rapier's tolerances scale with this.
        p.length_unit = 0.01;
        // We substep ourselves (the magnetic force depends on the pose), so one solver pass per substep.
        p.num_solver_iterations = 1;
        let verts: Vec<Vector> = stomach.vertices.iter().map(to_glam).collect();
        // The capsule lives inside the mesh: rapier's oriented-trimesh contacts treat the side the normals
        // point to as free space, so the collider gets the triangles reversed (normals pointing inwards).
        let inward: Vec<[u32; 3]> = stomach.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect();
        let wall = ColliderBuilder::trimesh_with_flags(verts, inward, TriMeshFlags::FIX_INTERNAL_EDGES)
            .map_err(ConfigError::PhysicsMesh)?
            .friction(config.wall_friction as f32)
            .restitution(config.wall_restitution as f32)
            .build();
        world.colliders.insert(wall);
        // CCD stays on: a pushed capsule can move more than its radius in a substep. (It used to be
        // switchable by an undocumented NOCCD environment variable; nothing in the physics reads the
        // environment now.)
        let body = RigidBodyBuilder::dynamic().ccd_enabled(true).can_sleep(false).build();
        let capsule = world.bodies.insert(body);
        let shape = ColliderBuilder::capsule_z(config.cylinder_half_height() as f32, config.radius() as f32)
            .mass(config.capsule_mass_kg as f32)
            .friction(config.wall_friction as f32)
            .restitution(config.wall_restitution as f32)
            .build();
        let PhysicsWorld { colliders, bodies, .. } = &mut world;
        colliders.insert_with_parent(shape, capsule, bodies);
        let r = config.radius();
        let mu = config.fluid_viscosity_pa_s;
        let rho = config.fluid_density_kg_m3;
        let r_eq = (3.0 * config.capsule_volume() / (4.0 * std::f64::consts::PI)).cbrt();
        let half_len = config.capsule_length_m / 2.0;
        let mut physics = CapsulePhysics {
            c_lin: 6.0 * std::f64::consts::PI * mu * r_eq,
            c_quad: 0.5 * rho * config.drag_coefficient * std::f64::consts::PI * r * r,
            c_rot: 8.0 * std::f64::consts::PI * mu * r_eq.powi(3),
            c_rot_quad: 0.5 * rho * config.drag_coefficient * 2.0 * (2.0 * r) * half_len.powi(4) / 4.0,
            buoyancy: rho * config.capsule_volume() * GRAVITY,
            config,
            world,
            capsule,
        };
        physics.set_state(start);
        Ok(physics)
    }

    /// Teleports the capsule to `state`.
    pub fn set_state(&mut self, state: &CapsuleState) {
        let body = &mut self.world.bodies[self.capsule];
        let q = state.orientation.quaternion();
        let rot = Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize();
        body.set_position(Pose::from_parts(to_glam(&state.position), rot), true);
        body.set_linvel(to_glam(&state.linvel), true);
        body.set_angvel(to_glam(&state.angvel), true);
        body.reset_forces(true);
        body.reset_torques(true);
    }

    /// The capsule's state.
    pub fn state(&self) -> CapsuleState {
        let body = &self.world.bodies[self.capsule];
        let pose = body.position();
        let r = pose.rotation;
        CapsuleState {
            position: from_glam(pose.translation),
            orientation: UnitQuaternion::new_normalize(Quaternion::new(r.w as f64, r.x as f64, r.y as f64, r.z as f64)),
            linvel: from_glam(body.linvel()),
            angvel: from_glam(body.angvel()),
        }
    }

    /// Whether the capsule body has continuous collision detection (always true).
    pub fn ccd_enabled(&self) -> bool {
        self.world.bodies[self.capsule].is_ccd_enabled()
    }

    /// The configuration.
    pub fn config(&self) -> &PhysicsConfig {
        &self.config
    }

    /// Scales the EPM's moment by `factor` from the next step on (a model of the world whose magnet is
    /// miscalibrated: the planner's model-error study, [`crate::planner::PlannerConfig::model_epm_scale`]).
    pub fn scale_epm_moment(&mut self, factor: f64) {
        self.config.epm_moment_am2 = self.config.epm_moment_am2.map(|m| m * factor);
    }

    /// The capsule magnet's moment in the world frame for orientation `q`.
    pub fn capsule_moment(&self, q: &UnitQuaternion<f64>) -> Vec3 {
        q * Vec3::new(0.0, 0.0, self.config.capsule_moment_am2)
    }

    /// All non-contact forces and torques on the capsule (magnetic, buoyancy, drag; gravity is rapier's).
    pub fn external_wrench(&self, state: &CapsuleState, magnet: &Vec3) -> (Vec3, Vec3) {
        let m_epm = Vec3::from(self.config.epm_moment_am2);
        let mc = self.capsule_moment(&state.orientation);
        let mag = magnetics::interaction(&m_epm, magnet, &mc, &state.position);
        let v = state.linvel;
        let w = state.angvel;
        let drag = -(self.c_lin + self.c_quad * v.norm()) * v;
        let drag_torque = -(self.c_rot + self.c_rot_quad * w.norm()) * w;
        let buoyancy = Vec3::new(0.0, 0.0, self.buoyancy);
        (mag.force + drag + buoyancy, mag.torque + drag_torque)
    }

    /// Advances one control step (0.1 s) in `substeps` substeps while the magnet moves linearly from
    /// `magnet_from` to `magnet_to`, with an extra constant `push` force (N) for tests.
    ///
    /// `inside` tells whether a point is inside the stomach. A zero-thickness wall can be crossed by the
    /// contact solver when the capsule is wedged into a crease narrower than itself (real tissue would
    /// deform); when a substep ends with the capsule's centre outside, the substep is undone and the
    /// capsule stopped, so it can never leave the stomach. Returns how many substeps were undone.
    pub fn step(&mut self, magnet_from: &Vec3, magnet_to: &Vec3, push: &Vec3, inside: &dyn Fn(&Vec3) -> bool) -> usize {
        let n = self.config.substeps;
        let mut undone = 0;
        for i in 0..n {
            let before = self.state();
            let f = (i as f64 + 0.5) / n as f64;
            let magnet = magnet_from + (magnet_to - magnet_from) * f;
            let state = self.state();
            let (force, torque) = self.external_wrench(&state, &magnet);
            let body = &mut self.world.bodies[self.capsule];
            body.reset_forces(false);
            body.reset_torques(false);
            body.add_force(to_glam(&(force + push)), true);
            body.add_torque(to_glam(&torque), true);
            self.world.step();
            if !inside(&self.state().position) {
                self.set_state(&CapsuleState { linvel: Vec3::zeros(), angvel: Vec3::zeros(), ..before });
                undone += 1;
            }
        }
        undone
    }
}
