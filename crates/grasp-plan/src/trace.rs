//! The per-iteration trace of a planning run: what the MCAP log replays and what the
//! paper's Figure 8 plots (wrist position against iteration).

use nalgebra::{Isometry3, Point3, Vector3};
use serde::{Deserialize, Serialize};

/// What a colliding pair touches besides the robot link.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", content = "name")]
pub enum Contact {
    /// A named obstacle of the scene.
    Obstacle(String),
    /// The target object (away from the assigned fingertip contacts).
    Target,
    /// Another link of the robot (non-adjacent).
    Link(String),
}

/// One colliding pair at one iteration, world frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CollisionRecord {
    /// The robot link pushed.
    pub link: String,
    /// What it collides with.
    pub other: Contact,
    /// Witness point on the robot link (m).
    pub point: Point3<f64>,
    /// Unit direction that moves the link out of the collision.
    pub normal: Vector3<f64>,
    /// Penetration depth (m); with a clearance setting, `clearance − distance` for pairs
    /// that are near but not touching.
    pub depth: f64,
    /// The force applied at `point` (N), `collision_gain · depth · normal`.
    pub force: Vector3<f64>,
}

/// The state at the start of one iteration of collision elimination (§4.2).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IterationRecord {
    /// Round: 0 for the first loop, 1… for each grasp adjustment (§4.3).
    pub round: usize,
    /// Iteration within the round.
    pub iteration: usize,
    /// Joint angles (rad), model order.
    pub q: Vec<f64>,
    /// Pose of the wrist (the Puma's DH frame {6}) in the world.
    pub wrist: Isometry3<f64>,
    /// Pairs closer than the clearance.
    pub collisions: Vec<CollisionRecord>,
    /// Largest penetration depth (m), 0 when free.
    pub max_penetration: f64,
    /// Largest fingertip distance from its target (m).
    pub fingertip_error: f64,
    /// |τ| of eq. (3) (N·m).
    pub torque_norm: f64,
    /// Damping added to J K⁻¹ Jᵀ (0 normally).
    pub damping: f64,
}

/// Everything one grasp-plane round did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RoundRecord {
    /// Round index (0 = the first grasp plane).
    pub round: usize,
    /// The grasp-plane normal of this round (world frame).
    pub plane_normal: Vector3<f64>,
    /// Fingertip targets (sphere centres), contact order.
    pub tip_targets: [Point3<f64>; 3],
    /// Iterations run.
    pub iterations: usize,
    /// Did the round end collision-free with the tips in tolerance?
    pub feasible: bool,
    /// Why the round stopped.
    pub stop: String,
}

/// The trace of a whole run (the successful candidate's rounds).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Trace {
    /// Every iteration of every round, in order.
    pub iterations: Vec<IterationRecord>,
    /// One record per round.
    pub rounds: Vec<RoundRecord>,
}
