//! The resolved scene as a report records it: enough to rebuild the scene without its
//! file ([`Scene::from_report`](super::Scene::from_report)).

use serde::{Deserialize, Serialize};

use super::format::{ObjectSpec, ObstacleSpec, RobotSpec, SceneFile};
use crate::files::FileHash;
use crate::settings::PlannerSettings;
use crate::true_shape::CollisionModel;

/// The resolved scene, as planned: complete enough to rebuild it without the scene file
/// ([`crate::Scene::from_report`]). `robot`, `object`, `obstacles` and `settings` together
/// are a valid scene file (every path absolute or `builtin:…`, every file's SHA-256 given).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneReport {
    /// Where the scene was read from (for people; never read again).
    pub file: String,
    /// The robot: URDF path and SHA-256, base pose, fingertip links, tip radius.
    pub robot: RobotSpec,
    /// The collision meshes the URDF loaded, with their SHA-256.
    pub robot_files: Vec<FileHash>,
    /// The object: `box` or `mesh` (absolute path, `sha256`, `scale`), pose, μ, face triple.
    pub object: ObjectSpec,
    /// Faces of the object as planned (face indices in the report refer to these).
    pub object_face_count: usize,
    /// What mesh intake repaired on the object (welded vertices, dropped triangles, flipped
    /// windings, split faces, the closed stand-in used); omitted when nothing was.
    #[serde(default, skip_serializing_if = "grasp_core::MeshRepair::is_clean")]
    pub object_repair: grasp_core::MeshRepair,
    /// The planar approximation of a curved object (deviation bound, measured plane
    /// distance, facet count, true-surface triangles); omitted when its faces are exact.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub object_approximation: Option<grasp_core::Approximation>,
    /// Obstacles with absolute mesh paths and their SHA-256.
    pub obstacles: Vec<ObstacleSpec>,
    /// Every planner setting of the run.
    pub settings: PlannerSettings,
    /// How the object collided: `hull` (an open mesh), or `decomposition` (pieces,
    /// settings, deviation). Absent in reports older than the true-shape models.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub object_collision: Option<CollisionModel>,
    /// How each obstacle collided (scene order): `primitive`, `hull`, `decomposition` or
    /// `trimesh`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacle_collision: Vec<CollisionModel>,
}

impl SceneReport {
    /// The recorded scene as a scene file.
    pub fn scene_file(&self) -> SceneFile {
        SceneFile {
            robot: self.robot.clone(),
            object: self.object.clone(),
            obstacles: self.obstacles.clone(),
            settings: self.settings.clone(),
        }
    }
}
