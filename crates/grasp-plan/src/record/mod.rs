//! MCAP recordings of planning runs, for replay in Foxglove (`docs/design.md` §5).
//!
//! The recorder takes a self-contained [`RecordInput`] — link shapes, per-iteration link
//! poses, joint values, the object, obstacles, grasp rounds, collisions — and writes it with
//! the `foxglove` SDK (`foxglove.*` protobuf schemas, zstd chunks) through a private
//! [`foxglove::Context`], so recordings never share channels with each other or with a
//! process-wide context. It needs neither the robot model nor the URDF: the link geometry
//! is in the file (`/robot`), frame-locked to the link frames published on `/tf`.
//!
//! | topic | schema | when |
//! |---|---|---|
//! | [`TOPIC_TF`] `/tf` | `foxglove.FrameTransforms` | every frame |
//! | [`TOPIC_ROBOT`] `/robot` | `foxglove.SceneUpdate` | once |
//! | [`TOPIC_SCENE`] `/scene` | `foxglove.SceneUpdate` | once, per round, per frame with collisions |
//! | [`TOPIC_JOINT_STATES`] `/joint_states` | `foxglove.JointStates` | every frame |
//! | [`TOPIC_METRICS`] `/metrics` | `grasp_rs.Metrics` (JSON) | every frame |
//!
//! Time: frame `i` is logged at `1 s + i · step_seconds` (see [`frame_log_time`]), so a
//! player animates the iterations at a fixed rate. The layout
//! `assets/foxglove/grasp-rs-layout.json` opens a 3-D panel following `world`, a plot of
//! the wrist position against iteration (the paper's Figure 8) and a table of `/metrics`.
//!
//! [`read_summary`] reads any MCAP back (channels, schema names, counts, attachments,
//! metadata, the last metrics) — what `grasp replay-summary` prints.

mod convert;
mod input;
mod metrics;
mod physics;
mod summary;
mod write;

pub use convert::entity_id;
pub use input::{
    CollisionArrow, FrameRecord, GraspVisual, LinkVisual, RecordInput, RecordStyle, ShapeGeometry,
    ShapeVisual, WORLD_FRAME, WRIST_FRAME,
};
pub use metrics::{METRICS_JSON_SCHEMA, METRICS_SCHEMA_NAME, Metrics};
pub use physics::{
    PHYSICS_OBJECT_FRAME, PHYSICS_RESULT_SCHEMA_NAME, SimulationStats, TOPIC_PHYSICS_RESULT,
    TOPIC_PHYSICS_SCENE, TOPIC_PHYSICS_TF, append_simulation, physics_tip_frame,
};
pub use summary::{AttachmentSummary, ChannelSummary, McapSummary, read_summary};
pub use write::{McapStats, frame_log_time, write_mcap, write_mcap_to};

/// Link and wrist transforms, `foxglove.FrameTransforms`.
pub const TOPIC_TF: &str = "/tf";
/// Link geometry, `foxglove.SceneUpdate`, frame-locked to the link frames.
pub const TOPIC_ROBOT: &str = "/robot";
/// Object, obstacles, grasp and collision markers, `foxglove.SceneUpdate`, world frame.
pub const TOPIC_SCENE: &str = "/scene";
/// Joint values, `foxglove.JointStates`.
pub const TOPIC_JOINT_STATES: &str = "/joint_states";
/// Per-iteration figures, JSON [`Metrics`].
pub const TOPIC_METRICS: &str = "/metrics";
/// Log time of the first frame (ns): 1 s after the Unix epoch (a fixed epoch keeps the
/// output deterministic; Foxglove shows it as 1970-01-01T00:00:01Z).
pub const T0_NS: u64 = 1_000_000_000;
