//! Physics check of a planned grasp in rapier3d-f64 (issue 9): does the grasp hold the
//! object in a rigid-body simulation under gravity and disturbance forces?
//!
//! Model (every constant is a field of [`PhysicsSettings`]):
//! * The object is one dynamic rigid body, collider = convex hull of its vertices (world
//!   frame), mass `ρ · V` (`density`), friction `μ_sim = friction_scale · μ`.
//! * Each fingertip is a dynamic ball of the tip radius `r`, centred at `pᵢ + r nᵢ` (touching
//!   the face at the contact), rotations locked, no gravity, joined to the fixed world by a
//!   prismatic joint whose free axis is the planned force direction `dᵢ` (toward the focus).
//!   Along that axis a spring-damper motor (stiffness `Fᵢ/δ`, target `δ` = `preload_m`
//!   beyond the contact) presses it with `Fᵢ` at the planned contact — an
//!   impedance-controlled finger; laterally the joint holds it rigidly.
//! * Both colliders of a contact have friction `μ_sim` and the combine rule `Min`, so the
//!   simulated contact friction is exactly `μ_sim`; restitution 0.
//!
//! Push forces. The minimum-grip-force SOCP ([`grasp_core::quality::min_grip_force`], exact
//! cones, planned μ) gives, for the object's real weight (and, by default, for the weight
//! plus each disturbance: `size_for_disturbances`), the normal force `fₙ,ᵢ` each contact
//! needs (largest over the load cases). A push `Fᵢ dᵢ` has normal component `Fᵢ cos θᵢ`, `cos θᵢ = dᵢ·(−nᵢ)`. The pushes keep
//! the planned equilibrium ratios `mᵢ` (`force_magnitude`, `Σ mᵢ dᵢ = 0`, §3.3), scaled by
//!
//! ```text
//! k = s · maxᵢ fₙ,ᵢ / (mᵢ cos θᵢ),   Fᵢ = k mᵢ        (s = safety_factor)
//! ```
//!
//! so every contact gets at least `s` times the normal force the SOCP asks of it, and the
//! pushes alone are balanced.
//!
//! Protocol: settle `settle_s` under gravity, then an external force of the object's weight
//! `m g` along +x, −x, +y, −y, +z, −z in turn (`disturbance_s` each, world frame, applied at
//! the centre of mass). The object's pose relative to the fingertips (centre of mass minus
//! the ball centres' mean; orientation relative to the balls, whose rotations are locked) is
//! compared with the initial one at every step; a phase passes when the centre of mass moved less than `max_displacement_m` and the
//! object turned less than `max_rotation_deg` throughout (the issue's 2 cm / 10°, stricter
//! than BODex's 5 cm / 15°: Chen et al., *BODex*, ICRA 2025). The check passes when the
//! settle phase and all six disturbances pass.
//!
//! Contact fidelity (issue 9 diagnosis): the planner's contacts often lie within 0.1–2 mm
//! of a face edge and the grip is 10–60 × a light object's weight, so the contact model
//! must not let the balls sink or the contact data go stale. Contacts are therefore
//! stiff (`contact_frequency_hz`, see there), recomputed every step (rapier's contact
//! recycling off), and use one Coulomb cone per point (no torsional "twist" friction).
//!
//! This module is the only place that talks to rapier: nalgebra ↔ glam conversion is here.

use grasp_core::Polyhedron;
use grasp_core::StableGrasp;
use grasp_core::quality::{
    GripForceStatus, QualityContact, QualitySettings, gravity_wrench, min_grip_force,
};
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::prelude::*;
use serde::{Deserialize, Serialize};

use crate::PlanError;

/// The simulation engine named in reports.
pub const ENGINE: &str = "rapier3d-f64";
/// The engine's version (the `rapier3d-f64` dependency).
pub const ENGINE_VERSION: &str = "0.36";

/// Settings of the physics check; defaults documented per field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PhysicsSettings {
    /// Object density ρ (kg/m³; default 500, about wood). Mass = ρ · volume.
    pub density: f64,
    /// Factor on the SOCP's minimum normal forces (default 2.0, ≥ 1).
    pub safety_factor: f64,
    /// Size the grip for the disturbances too (default true): the SOCP is solved for
    /// gravity and for gravity plus each disturbance, and each contact's largest normal
    /// force is used. With `false`, gravity alone (a weight-sized sideways disturbance then
    /// often exceeds what twice the gravity grip holds).
    pub size_for_disturbances: bool,
    /// Simulated friction as a multiple of the planned μ (default 1.0, ≥ 0). Values below 1
    /// test that the check fails when the planned friction is not available.
    pub friction_scale: f64,
    /// Gravitational acceleration along world −z (m/s², default 9.81, > 0).
    pub gravity: f64,
    /// Time step (s, default 1/500, in (0, 0.02]).
    pub dt: f64,
    /// Velocity solver iterations per step (default 8, ≥ 1).
    pub solver_iterations: usize,
    /// Settling time under gravity before the disturbances (s, default 0.5, ≥ 0).
    pub settle_s: f64,
    /// Duration of each disturbance (s, default 1.0, > 0).
    pub disturbance_s: f64,
    /// Disturbance force as a multiple of the object's weight (default 1.0, ≥ 0).
    pub disturbance_scale: f64,
    /// Largest allowed displacement of the centre of mass relative to the fingertips
    /// (m, default 0.02, > 0).
    pub max_displacement_m: f64,
    /// Largest allowed rotation relative to the fingertips (degrees, default 10, > 0).
    pub max_rotation_deg: f64,
    /// Preload depth δ of the finger springs (m, default 0.005, > 0; stiffer springs made
    /// the contact solver unstable at the default step): each finger is position-controlled
    /// toward a target δ beyond the contact along its force direction with stiffness
    /// `Fᵢ/δ`, so it presses with `Fᵢ` at the planned contact and stiffens against loads
    /// (an impedance-controlled fingertip).
    pub preload_m: f64,
    /// Damping ratio ζ of the finger springs (default 1.0, critical; > 0).
    pub damping_ratio: f64,
    /// Natural frequency of rapier's soft contact constraints (Hz, default 300, > 0; rapier's
    /// own default is 30). A contact acts as a spring of stiffness `m_eff (2π f)²` (`m_eff` the
    /// effective mass of the pair), so a push `F` sinks the ball `F / (m_eff (2π f)²)` into
    /// the object: at 30 Hz, 2–9 mm for the generated objects (grip forces 10–60 × their
    /// weight), enough to reach the edges of the contacted faces; at 300 Hz below 0.1 mm.
    pub contact_frequency_hz: f64,
    /// Damping ratio of the contact constraints (default 1.0, > 0; rapier's default 10).
    pub contact_damping_ratio: f64,
    /// Mass of each fingertip ball as a multiple of the object's mass (default 1.0, > 0;
    /// comparable masses keep the contact solver well conditioned).
    pub tip_mass_ratio: f64,
}

impl Default for PhysicsSettings {
    fn default() -> Self {
        Self {
            density: 500.0,
            safety_factor: 2.0,
            size_for_disturbances: true,
            friction_scale: 1.0,
            gravity: 9.81,
            dt: 1.0 / 500.0,
            solver_iterations: 8,
            settle_s: 0.5,
            disturbance_s: 1.0,
            disturbance_scale: 1.0,
            max_displacement_m: 0.02,
            max_rotation_deg: 10.0,
            preload_m: 0.005,
            damping_ratio: 1.0,
            contact_frequency_hz: 300.0,
            contact_damping_ratio: 1.0,
            tip_mass_ratio: 1.0,
        }
    }
}

impl PhysicsSettings {
    /// These settings with the simulated friction `scale · μ`.
    pub fn with_friction_scale(mut self, scale: f64) -> Self {
        self.friction_scale = scale;
        self
    }

    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), PlanError> {
        let bad = |field: &str, reason: &str| {
            Err(PlanError::InvalidSettings {
                field: format!("physics.{field}"),
                reason: reason.to_owned(),
            })
        };
        let pos = |x: f64| x.is_finite() && x > 0.0;
        let nonneg = |x: f64| x.is_finite() && x >= 0.0;
        if !pos(self.density) {
            return bad("density", "must be finite and > 0");
        }
        if !(self.safety_factor.is_finite() && self.safety_factor >= 1.0) {
            return bad("safety_factor", "must be finite and ≥ 1");
        }
        if !nonneg(self.friction_scale) {
            return bad("friction_scale", "must be finite and ≥ 0");
        }
        if !pos(self.gravity) {
            return bad("gravity", "must be finite and > 0");
        }
        if !(pos(self.dt) && self.dt <= 0.02) {
            return bad("dt", "must be in (0, 0.02]");
        }
        if self.solver_iterations == 0 {
            return bad("solver_iterations", "must be at least 1");
        }
        if !nonneg(self.settle_s) {
            return bad("settle_s", "must be finite and ≥ 0");
        }
        if !pos(self.disturbance_s) {
            return bad("disturbance_s", "must be finite and > 0");
        }
        if !nonneg(self.disturbance_scale) {
            return bad("disturbance_scale", "must be finite and ≥ 0");
        }
        if !pos(self.max_displacement_m) {
            return bad("max_displacement_m", "must be finite and > 0");
        }
        if !pos(self.max_rotation_deg) {
            return bad("max_rotation_deg", "must be finite and > 0");
        }
        if !pos(self.preload_m) {
            return bad("preload_m", "must be finite and > 0");
        }
        if !pos(self.damping_ratio) {
            return bad("damping_ratio", "must be finite and > 0");
        }
        if !pos(self.contact_frequency_hz) {
            return bad("contact_frequency_hz", "must be finite and > 0");
        }
        if !pos(self.contact_damping_ratio) {
            return bad("contact_damping_ratio", "must be finite and > 0");
        }
        if !pos(self.tip_mass_ratio) {
            return bad("tip_mass_ratio", "must be finite and > 0");
        }
        Ok(())
    }
}

/// One planned contact as the physics check needs it (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhysicsContact {
    /// Contact point on the object (m).
    pub point: Point3<f64>,
    /// Outward unit normal of the contacted face.
    pub normal: Vector3<f64>,
    /// Unit direction of the finger's force on the object (toward the focus).
    pub force_direction: Vector3<f64>,
    /// Planned equilibrium magnitude (the three sum to 1; only ratios matter).
    pub force_magnitude: f64,
}

impl PhysicsContact {
    /// The three contacts of a stable grasp.
    pub fn from_grasp(grasp: &StableGrasp) -> [PhysicsContact; 3] {
        grasp.contacts.each_ref().map(|c| PhysicsContact {
            point: c.point,
            normal: c.normal,
            force_direction: c.force_direction,
            force_magnitude: c.force_magnitude,
        })
    }
}

/// Worst relative motion in one phase.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhaseResult {
    /// Disturbance direction (world unit vector; zeros for the settle phase).
    pub direction: [f64; 3],
    /// Largest displacement of the centre of mass relative to the fingertips (m).
    pub max_displacement_m: f64,
    /// Largest rotation relative to the fingertips (degrees).
    pub max_rotation_deg: f64,
    /// Both below their limits throughout.
    pub passed: bool,
}

/// Result of [`verify_physics`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhysicsVerification {
    /// [`ENGINE`].
    pub engine: String,
    /// [`ENGINE_VERSION`].
    pub engine_version: String,
    /// Settle and every disturbance passed.
    pub passed: bool,
    /// Why nothing was simulated (the grip force could not be sized), else `None`.
    pub reason: Option<String>,
    /// Object mass (kg).
    pub mass_kg: f64,
    /// μ the grasp was planned with.
    pub mu_planned: f64,
    /// μ in the simulation.
    pub mu_simulated: f64,
    /// SOCP minimum normal force per contact for the object's weight (N).
    pub min_normal_forces_n: Vec<f64>,
    /// Push force `Fᵢ` per fingertip along its force direction (N).
    pub push_forces_n: Vec<f64>,
    /// The settle phase.
    pub settle: Option<PhaseResult>,
    /// The six disturbances, in the order +x, −x, +y, −y, +z, −z.
    pub disturbances: Vec<PhaseResult>,
    /// Simulated time (s).
    pub simulated_s: f64,
    /// Simulation steps.
    pub steps: usize,
    /// The settings used.
    pub settings: PhysicsSettings,
}

impl PhysicsVerification {
    /// One line: `passed` or which phases failed.
    pub fn summary(&self) -> String {
        if let Some(r) = &self.reason {
            return format!("not simulated: {r}");
        }
        let worst_d = self
            .disturbances
            .iter()
            .chain(&self.settle)
            .map(|p| p.max_displacement_m)
            .fold(0.0, f64::max);
        let worst_r = self
            .disturbances
            .iter()
            .chain(&self.settle)
            .map(|p| p.max_rotation_deg)
            .fold(0.0, f64::max);
        let failed: Vec<String> = self
            .settle
            .iter()
            .filter(|p| !p.passed)
            .map(|_| "settle".to_owned())
            .chain(
                self.disturbances
                    .iter()
                    .filter(|p| !p.passed)
                    .map(|p| direction_label(&p.direction)),
            )
            .collect();
        format!(
            "{} (max displacement {:.4} m, max rotation {:.2}°{}{})",
            if self.passed { "passed" } else { "FAILED" },
            worst_d,
            worst_r,
            if failed.is_empty() { "" } else { "; failed: " },
            failed.join(", ")
        )
    }
}

/// `+x`, `-y`, … for a disturbance direction (`none` for zeros).
pub fn direction_label(d: &[f64; 3]) -> String {
    let axis = ["x", "y", "z"];
    for (k, a) in axis.iter().enumerate() {
        if d[k] > 0.5 {
            return format!("+{a}");
        }
        if d[k] < -0.5 {
            return format!("-{a}");
        }
    }
    "none".into()
}

/// The six disturbance directions, in order.
pub const DISTURBANCES: [[f64; 3]; 6] = [
    [1.0, 0.0, 0.0],
    [-1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.0, 0.0, -1.0],
];

fn gv(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

fn nv(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// Simulates the grasp and reports whether it holds (module docs: model and protocol).
///
/// `object` is the polyhedron in the world frame (gravity along −z), `contacts` the three
/// planned contacts, `mu` the friction coefficient they were planned with, `tip_radius` the
/// fingertip sphere radius (m). `Err` only for invalid input; a grasp whose grip force cannot
/// be sized (SOCP infeasible) is a result with `passed = false` and a `reason`.
pub fn verify_physics(
    object: &Polyhedron,
    contacts: &[PhysicsContact],
    mu: f64,
    tip_radius: f64,
    settings: &PhysicsSettings,
) -> Result<PhysicsVerification, PlanError> {
    verify_physics_observed(object, contacts, mu, tip_radius, settings, None)
}

/// One sampled state of the simulation, handed to a [`SimObserver`] (world frame).
#[derive(Debug, Clone, PartialEq)]
pub struct SimFrame<'a> {
    /// Steps taken so far (0 = the initial state).
    pub step: usize,
    /// Simulated time (s).
    pub time_s: f64,
    /// Phase: 0 settle, 1–6 the disturbances in [`DISTURBANCES`] order.
    pub phase: usize,
    /// Object pose: maps the polyhedron's (initial world) coordinates to the current world.
    pub object: Isometry3<f64>,
    /// The three fingertip ball centres.
    pub tips: [Point3<f64>; 3],
    /// External disturbance force on the object's centre of mass (N).
    pub external_force: Vector3<f64>,
    /// The contacts between the fingertips and the object rapier's solver used this step.
    pub contacts: &'a [SimContact],
}

/// One fingertip–object contact point as rapier's solver saw it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimContact {
    /// Fingertip index (0–2).
    pub tip: usize,
    /// Contact point on the object's surface (world, m).
    pub point: Point3<f64>,
    /// Outward unit normal of the object at the contact (world).
    pub normal: Vector3<f64>,
    /// Force of the fingertip on the object (N): the normal impulse over the step, plus the
    /// friction impulse (rapier stores the last substep's friction in world space; it is
    /// scaled by the ratio of the step's normal impulse to the last substep's).
    pub force: Vector3<f64>,
    /// Signed distance between the surfaces (m; negative = penetration).
    pub distance_m: f64,
}

/// Receives sampled [`SimFrame`]s from [`verify_physics_observed`].
pub struct SimObserver<'a> {
    /// Sampling rate (Hz): a frame every `round(1 / (rate · dt))` steps (at least every
    /// step), plus the initial state and the last step of each phase.
    pub rate_hz: f64,
    /// Called with each sampled frame.
    pub on_frame: &'a mut dyn FnMut(&SimFrame<'_>),
}

/// [`verify_physics`] that also hands sampled frames (poses, contacts) to `observer`.
pub fn verify_physics_observed(
    object: &Polyhedron,
    contacts: &[PhysicsContact],
    mu: f64,
    tip_radius: f64,
    settings: &PhysicsSettings,
    mut observer: Option<SimObserver<'_>>,
) -> Result<PhysicsVerification, PlanError> {
    settings.validate()?;
    let invalid = |field: &str, reason: &str| PlanError::InvalidScene {
        field: field.to_owned(),
        reason: reason.to_owned(),
    };
    if contacts.len() != 3 {
        return Err(invalid("contacts", "exactly three contacts are needed"));
    }
    if !(mu.is_finite() && mu >= 0.0) {
        return Err(invalid("mu", "must be finite and ≥ 0"));
    }
    if !(tip_radius.is_finite() && tip_radius > 0.0) {
        return Err(invalid("robot.tip_radius", "must be finite and > 0"));
    }
    for (i, c) in contacts.iter().enumerate() {
        let finite = c
            .point
            .iter()
            .chain(c.normal.iter())
            .chain(c.force_direction.iter());
        if finite.copied().any(|x| !x.is_finite())
            || c.normal.norm() < 1e-12
            || c.force_direction.norm() < 1e-12
            || !(c.force_magnitude.is_finite() && c.force_magnitude >= 0.0)
        {
            return Err(invalid(
                &format!("contacts[{i}]"),
                "point, normal, force direction must be finite (nonzero directions) and the magnitude ≥ 0",
            ));
        }
    }
    let volume = object.volume();
    let mass = settings.density * volume;
    let g = Vector3::new(0.0, 0.0, -settings.gravity);
    let mu_sim = settings.friction_scale * mu;
    let mut out = PhysicsVerification {
        engine: ENGINE.into(),
        engine_version: ENGINE_VERSION.into(),
        passed: false,
        reason: None,
        mass_kg: mass,
        mu_planned: mu,
        mu_simulated: mu_sim,
        min_normal_forces_n: Vec::new(),
        push_forces_n: Vec::new(),
        settle: None,
        disturbances: Vec::new(),
        simulated_s: 0.0,
        steps: 0,
        settings: settings.clone(),
    };

    // Grip sizing (module docs): k = s · maxᵢ fₙ,ᵢ / (mᵢ cos θᵢ).
    let centroid = object.centroid();
    let qc: Vec<QualityContact> = contacts
        .iter()
        .map(|c| QualityContact {
            point: c.point,
            normal: c.normal,
        })
        .collect();
    // Load cases: gravity alone, and (with `size_for_disturbances`) gravity plus each
    // disturbance. fₙ,ᵢ = the largest SOCP normal force of contact i over the cases.
    let weight = mass * settings.gravity * settings.disturbance_scale;
    let mut loads = vec![g * mass];
    if settings.size_for_disturbances {
        loads.extend(
            DISTURBANCES
                .iter()
                .map(|dir| g * mass + weight * Vector3::from(*dir)),
        );
    }
    let mut fn_max = [0.0_f64; 3];
    for load in &loads {
        // gravity_wrench(1, f) = [f; 0], the pure force f at the centroid.
        let grip = min_grip_force(
            &qc,
            mu,
            &gravity_wrench(1.0, load),
            &centroid,
            &QualitySettings::default(),
        );
        if grip.status != GripForceStatus::Solved {
            out.reason = Some(format!(
                "minimum grip force for the load {:?} N: {:?}",
                load.as_slice(),
                grip.status
            ));
            return Ok(out);
        }
        for (m, f) in fn_max.iter_mut().zip(&grip.normal_forces) {
            *m = m.max(*f);
        }
    }
    out.min_normal_forces_n = fn_max.to_vec();
    let n: Vec<Vector3<f64>> = contacts.iter().map(|c| c.normal.normalize()).collect();
    let d: Vec<Vector3<f64>> = contacts
        .iter()
        .map(|c| c.force_direction.normalize())
        .collect();
    let mut k: f64 = 0.0;
    for i in 0..3 {
        let along = contacts[i].force_magnitude * d[i].dot(&-n[i]);
        if along <= 1e-12 {
            out.reason = Some(format!(
                "contact {i}: the planned force does not push into the face"
            ));
            return Ok(out);
        }
        k = k.max(settings.safety_factor * fn_max[i] / along);
    }
    out.push_forces_n = contacts.iter().map(|c| k * c.force_magnitude).collect();

    // The world.
    let mut world = PhysicsWorld::new();
    world.gravity = gv(&g);
    world.integration_parameters.dt = settings.dt;
    world.integration_parameters.num_solver_iterations = settings.solver_iterations;
    // Fresh contacts every step. Recycling keeps a pair's contact points, normal and lever
    // arms (frozen in world space) while the pair moved less than 5 cm — as large as the
    // object — so a turning object kept being pushed along its initial normals.
    world.integration_parameters.contact_recycling = false;
    // One Coulomb cone per contact point: the simplified model adds a "twist" constraint
    // (torsional friction) that a point contact of a ball does not have.
    world.integration_parameters.friction_model = FrictionModel::Coulomb;
    // Contact stiffness: rapier's contacts are springs of stiffness m_eff ω² (ω = 2π f), so
    // its default 30 Hz lets a grip of tens of times a light object's weight sink the balls
    // millimetres into it — past the face edges the planner's contacts sit near.
    world.integration_parameters.contact_softness = SpringCoefficients::new(
        settings.contact_frequency_hz,
        settings.contact_damping_ratio,
    );
    let points: Vec<Vector> = object.vertices().iter().map(|p| gv(&p.coords)).collect();
    let object_collider = ColliderBuilder::convex_hull(&points)
        .ok_or_else(|| invalid("object", "convex hull of the vertices failed"))?
        .density(settings.density)
        .friction(mu_sim)
        .friction_combine_rule(CoefficientCombineRule::Min)
        .restitution(0.0)
        .restitution_combine_rule(CoefficientCombineRule::Min);
    let body = world
        .bodies
        .insert(RigidBodyBuilder::dynamic().can_sleep(false));
    let object_handle =
        world
            .colliders
            .insert_with_parent(object_collider, body, &mut world.bodies);
    let anchor = world.bodies.insert(RigidBodyBuilder::fixed());
    let mut tips = [body; 3];
    let mut tip_colliders = [object_handle; 3];
    for i in 0..3 {
        let centre = contacts[i].point.coords + tip_radius * n[i];
        let tip = world.bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(gv(&centre))
                .gravity_scale(0.0)
                .lock_rotations()
                .additional_mass(settings.tip_mass_ratio * mass)
                .can_sleep(false),
        );
        let ball = ColliderBuilder::ball(tip_radius)
            .density(0.0)
            .friction(mu_sim)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .restitution(0.0)
            .restitution_combine_rule(CoefficientCombineRule::Min);
        tip_colliders[i] = world
            .colliders
            .insert_with_parent(ball, tip, &mut world.bodies);
        // Free axis dᵢ in the anchor's (= world) frame, joint coordinate 0 at the initial
        // centre. Spring Kᵢ = Fᵢ/δ toward the target δ inside the face: the preload Fᵢ at
        // the initial contact; damping cᵢ = 2ζ√(Kᵢ m_tip).
        let stiffness = out.push_forces_n[i] / settings.preload_m;
        let damping =
            2.0 * settings.damping_ratio * (stiffness * settings.tip_mass_ratio * mass).sqrt();
        let joint = PrismaticJointBuilder::new(gv(&d[i]))
            .local_anchor1(gv(&centre))
            .local_anchor2(Vector::ZERO)
            .motor_model(MotorModel::ForceBased)
            .motor_position(settings.preload_m, stiffness, damping);
        world.impulse_joints.insert(anchor, tip, joint, true);
        tips[i] = tip;
    }

    // Relative pose of the object in the fingertip frame.
    let relative = |world: &PhysicsWorld| -> Option<(Vector3<f64>, UnitQuaternion<f64>)> {
        let ob = world.bodies.get(body)?;
        let pose = ob.position();
        let q = pose.rotation;
        let rot = UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z));
        let com = nv(pose.transform_point(gv(&centroid.coords)));
        let mut c = [Vector3::zeros(); 3];
        for (ci, h) in c.iter_mut().zip(&tips) {
            *ci = nv(world.bodies.get(*h)?.translation());
        }
        // The balls cannot rotate (locked), so rotation relative to them is world rotation.
        let o = (c[0] + c[1] + c[2]) / 3.0;
        Some((com - o, rot))
    };
    let (p0, r0) = relative(&world).ok_or_else(|| invalid("object", "body handle lost"))?;
    let settle_steps = (settings.settle_s / settings.dt).round() as usize;
    let dist_steps = (settings.disturbance_s / settings.dt).round().max(1.0) as usize;
    let mut phases: Vec<([f64; 3], usize)> = vec![([0.0; 3], settle_steps)];
    phases.extend(DISTURBANCES.iter().map(|dir| (*dir, dist_steps)));
    let mut steps = 0;
    let every = observer
        .as_ref()
        .map(|o| ((1.0 / (o.rate_hz * settings.dt)).round().max(1.0)) as usize)
        .unwrap_or(usize::MAX);
    let mut sim_contacts = Vec::new();
    let mut emit = |world: &PhysicsWorld,
                    steps: usize,
                    phase: usize,
                    force: Vector3<f64>,
                    buf: &mut Vec<SimContact>| {
        if let Some(o) = observer.as_mut() {
            let Some(frame_tips) = tip_positions(world, &tips) else {
                return;
            };
            let Some(ob) = world.bodies.get(body) else {
                return;
            };
            collect_contacts(world, object_handle, &tip_colliders, settings.dt, buf);
            let frame = SimFrame {
                step: steps,
                time_s: steps as f64 * settings.dt,
                phase,
                object: isometry(ob.position()),
                tips: frame_tips,
                external_force: force,
                contacts: buf,
            };
            (o.on_frame)(&frame);
        }
    };
    emit(&world, 0, 0, Vector3::zeros(), &mut sim_contacts);
    for (pi, (dir, count)) in phases.iter().enumerate() {
        let force = weight * Vector3::from(*dir);
        if let Some(b) = world.bodies.get_mut(body) {
            b.reset_forces(true);
            b.add_force(gv(&force), true);
        }
        let (mut max_d, mut max_r): (f64, f64) = (0.0, 0.0);
        for k in 0..*count {
            world.step();
            steps += 1;
            if steps % every == 0 || k + 1 == *count {
                emit(&world, steps, pi, force, &mut sim_contacts);
            }
            let (p, r) = relative(&world).ok_or_else(|| invalid("object", "body handle lost"))?;
            let disp = (p - p0).norm();
            let ang = (r0.inverse() * r).angle().to_degrees();
            // A NaN pose (blown-up simulation) counts as failure.
            max_d = if disp.is_nan() {
                f64::INFINITY
            } else {
                max_d.max(disp)
            };
            max_r = if ang.is_nan() {
                f64::INFINITY
            } else {
                max_r.max(ang)
            };
        }
        let phase = PhaseResult {
            direction: *dir,
            max_displacement_m: max_d,
            max_rotation_deg: max_r,
            passed: max_d < settings.max_displacement_m && max_r < settings.max_rotation_deg,
        };
        if pi == 0 {
            out.settle = Some(phase);
        } else {
            out.disturbances.push(phase);
        }
    }
    out.steps = steps;
    out.simulated_s = steps as f64 * settings.dt;
    out.passed =
        out.settle.as_ref().is_some_and(|p| p.passed) && out.disturbances.iter().all(|p| p.passed);
    Ok(out)
}

fn isometry(p: &Pose) -> Isometry3<f64> {
    let q = p.rotation;
    Isometry3::from_parts(
        Translation3::new(p.translation.x, p.translation.y, p.translation.z),
        UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z)),
    )
}

fn tip_positions(world: &PhysicsWorld, tips: &[RigidBodyHandle; 3]) -> Option<[Point3<f64>; 3]> {
    let mut out = [Point3::origin(); 3];
    for (o, h) in out.iter_mut().zip(tips) {
        *o = Point3::from(nv(world.bodies.get(*h)?.translation()));
    }
    Some(out)
}

/// The solver's contacts between the object and each fingertip (see [`SimContact`]).
fn collect_contacts(
    world: &PhysicsWorld,
    object: ColliderHandle,
    tips: &[ColliderHandle; 3],
    dt: f64,
    out: &mut Vec<SimContact>,
) {
    out.clear();
    for (i, tip) in tips.iter().enumerate() {
        let Some(pair) = world.narrow_phase.contact_pair(object, *tip) else {
            continue;
        };
        let PairContacts::Rigid(rigid) = &pair.contacts else {
            continue;
        };
        // `normal` points out of collider1; impulses act on collider1's body.
        let object_first = pair.collider1 == object;
        let Some(c1) = world.colliders.get(pair.collider1) else {
            continue;
        };
        let Some(c2) = world.colliders.get(pair.collider2) else {
            continue;
        };
        for m in rigid.solver_manifolds() {
            if m.data.solver_contacts.is_empty() {
                continue;
            }
            let n1 = nv(m.data.normal);
            for p in &m.points {
                let (on_object, normal) = if object_first {
                    (c1.position().transform_point(p.local_p1), n1)
                } else {
                    (c2.position().transform_point(p.local_p2), -n1)
                };
                let ratio = if p.data.warmstart_impulse.abs() > 1e-15 {
                    p.data.impulse / p.data.warmstart_impulse
                } else {
                    0.0
                };
                let on_first = -p.data.impulse * n1 + ratio * nv(p.data.warmstart_tangent_world);
                let force = if object_first { on_first } else { -on_first } / dt;
                out.push(SimContact {
                    tip: i,
                    point: Point3::from(nv(on_object)),
                    normal,
                    force,
                    distance_m: p.dist,
                });
            }
        }
    }
}

/// One recorded sample of the simulation (see [`SimFrame`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SimSample {
    /// Simulated time (s).
    pub time_s: f64,
    /// Phase: 0 settle, 1–6 the disturbances.
    pub phase: usize,
    /// Object pose (maps polyhedron coordinates to the world).
    pub object: Isometry3<f64>,
    /// Fingertip ball centres.
    pub tips: [Point3<f64>; 3],
    /// External disturbance force (N).
    pub external_force: Vector3<f64>,
    /// Fingertip–object contacts.
    pub contacts: Vec<SimContact>,
}

/// The sampled simulation, for logging ([`crate::record::append_simulation`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SimRecording {
    /// Fingertip ball radius (m).
    pub tip_radius: f64,
    /// Object weight `m g` (N), the scale of the force arrows.
    pub weight_n: f64,
    /// The samples, in time order.
    pub samples: Vec<SimSample>,
}

/// [`verify_physics`] that also records the simulation at `rate_hz` (see [`SimObserver`]).
pub fn verify_physics_recorded(
    object: &Polyhedron,
    contacts: &[PhysicsContact],
    mu: f64,
    tip_radius: f64,
    settings: &PhysicsSettings,
    rate_hz: f64,
) -> Result<(PhysicsVerification, SimRecording), PlanError> {
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(PlanError::InvalidSettings {
            field: "physics.rate_hz".into(),
            reason: "must be finite and > 0".into(),
        });
    }
    let mut samples = Vec::new();
    let mut on = |f: &SimFrame<'_>| {
        samples.push(SimSample {
            time_s: f.time_s,
            phase: f.phase,
            object: f.object,
            tips: f.tips,
            external_force: f.external_force,
            contacts: f.contacts.to_vec(),
        })
    };
    let v = verify_physics_observed(
        object,
        contacts,
        mu,
        tip_radius,
        settings,
        Some(SimObserver {
            rate_hz,
            on_frame: &mut on,
        }),
    )?;
    let weight_n = v.mass_kg * settings.gravity;
    Ok((
        v,
        SimRecording {
            tip_radius,
            weight_n,
            samples,
        },
    ))
}

/// The physics check of a plan report's `stability` grasp (its contacts and μ) in
/// `scene` (object, fingertip radius): what `grasp verify`, `grasp plan --verify` and the
/// batch runner call.
pub fn verify_report_stability(
    scene: &crate::Scene,
    stability: &StableGrasp,
    settings: &PhysicsSettings,
) -> Result<PhysicsVerification, PlanError> {
    let contacts = PhysicsContact::from_grasp(stability);
    verify_physics(
        &scene.object,
        &contacts,
        stability.mu,
        scene.tip_radius(),
        settings,
    )
}
