//! The physics check's settings and their documented ranges.

use serde::{Deserialize, Serialize};

use crate::PlanError;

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
