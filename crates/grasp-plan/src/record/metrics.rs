//! The `/metrics` message: one JSON object per iteration for Foxglove's Plot and Table
//! panels (e.g. wrist x/y/z against iteration, the paper's Figure 8).

use serde::{Deserialize, Serialize};

use super::input::FrameRecord;

/// Schema name of the `/metrics` channel.
pub const METRICS_SCHEMA_NAME: &str = "grasp_rs.Metrics";

/// One iteration's figures, as written on `/metrics` (JSON, schema [`METRICS_JSON_SCHEMA`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Global iteration: index of the frame in the recording (0-based).
    pub iteration: u64,
    /// Grasp round (0 = first plane).
    pub round: u64,
    /// Iteration within the round.
    pub iteration_in_round: u64,
    /// Wrist position x (m, world).
    pub wrist_x: f64,
    /// Wrist position y (m, world).
    pub wrist_y: f64,
    /// Wrist position z (m, world).
    pub wrist_z: f64,
    /// Wrist roll (rad): with `R = Rz(yaw) · Ry(pitch) · Rx(roll)` (nalgebra's
    /// `euler_angles`, extrinsic x-y-z).
    pub roll: f64,
    /// Wrist pitch (rad), see `roll`.
    pub pitch: f64,
    /// Wrist yaw (rad), see `roll`.
    pub yaw: f64,
    /// Number of collision witnesses at this iteration.
    pub collisions: u64,
    /// Largest penetration depth (m).
    pub max_penetration: f64,
    /// Largest fingertip distance from its target (m).
    pub fingertip_error: f64,
    /// |τ| of eq. (3) (N·m).
    pub torque_norm: f64,
}

impl Metrics {
    /// The metrics of frame `index`.
    pub fn of_frame(index: usize, frame: &FrameRecord) -> Self {
        let t = &frame.wrist.translation.vector;
        let (roll, pitch, yaw) = frame.wrist.rotation.euler_angles();
        Self {
            iteration: index as u64,
            round: frame.round as u64,
            iteration_in_round: frame.iteration as u64,
            wrist_x: t.x,
            wrist_y: t.y,
            wrist_z: t.z,
            roll,
            pitch,
            yaw,
            collisions: frame.collisions.len() as u64,
            max_penetration: frame.max_penetration,
            fingertip_error: frame.fingertip_error,
            torque_norm: frame.torque_norm,
        }
    }
}

/// JSON Schema (draft 2020-12) of [`Metrics`], stored with the `/metrics` channel so that
/// Foxglove offers the fields in its message-path editor.
pub const METRICS_JSON_SCHEMA: &str = r#"{
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "grasp_rs.Metrics",
  "description": "Per-iteration figures of a grasp-rs planning run (SI units, world frame)",
  "type": "object",
  "properties": {
    "iteration": { "type": "integer", "description": "global iteration (frame index)" },
    "round": { "type": "integer", "description": "grasp round, 0 = first plane" },
    "iteration_in_round": { "type": "integer", "description": "iteration within the round" },
    "wrist_x": { "type": "number", "description": "wrist x (m)" },
    "wrist_y": { "type": "number", "description": "wrist y (m)" },
    "wrist_z": { "type": "number", "description": "wrist z (m)" },
    "roll": { "type": "number", "description": "wrist roll (rad), R = Rz(yaw) Ry(pitch) Rx(roll)" },
    "pitch": { "type": "number", "description": "wrist pitch (rad)" },
    "yaw": { "type": "number", "description": "wrist yaw (rad)" },
    "collisions": { "type": "integer", "description": "number of collision witnesses" },
    "max_penetration": { "type": "number", "description": "largest penetration depth (m)" },
    "fingertip_error": { "type": "number", "description": "largest fingertip error (m)" },
    "torque_norm": { "type": "number", "description": "|tau| of eq. (3) (N m)" }
  },
  "required": ["iteration", "round", "iteration_in_round", "wrist_x", "wrist_y", "wrist_z",
               "roll", "pitch", "yaw", "collisions", "max_penetration", "fingertip_error",
               "torque_norm"]
}"#;
