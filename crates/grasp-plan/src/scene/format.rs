//! The scene file as written: the `[robot]`, `[object]`, `[[obstacles]]` and `[settings]`
//! tables, their parsing (TOML or JSON) and the TOML error messages naming the field.

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::paths::{DEFAULT_SCENE_NAME, DEFAULT_SCENE_TOML, read_text};
use crate::error::PlanError;
use crate::settings::PlannerSettings;

/// A rigid pose as written in a scene file.
///
/// Orientation is either `rpy` (roll, pitch, yaw about the fixed x, y, z axes, i.e.
/// R = Rz(yaw)·Ry(pitch)·Rx(roll), the URDF convention) or `quaternion` `[x, y, z, w]`
/// (normalised on load); neither means identity.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    /// Position (m).
    #[serde(default)]
    pub position: [f64; 3],
    /// Roll, pitch, yaw (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rpy: Option<[f64; 3]>,
    /// Unit quaternion `[x, y, z, w]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quaternion: Option<[f64; 4]>,
}

impl PoseSpec {
    /// The pose of an isometry, written as position + quaternion.
    pub fn from_isometry(iso: &Isometry3<f64>) -> Self {
        let q = iso.rotation.quaternion();
        Self {
            position: iso.translation.vector.into(),
            rpy: None,
            quaternion: Some([q.i, q.j, q.k, q.w]),
        }
    }

    /// Checks the numbers and builds the isometry; `field` names the pose in errors.
    pub fn to_isometry(&self, field: &str) -> Result<Isometry3<f64>, PlanError> {
        let invalid = |reason: String| PlanError::InvalidScene {
            field: field.to_owned(),
            reason,
        };
        if self.position.iter().any(|v| !v.is_finite()) {
            return Err(invalid(format!(
                "position {:?} is not finite",
                self.position
            )));
        }
        let rotation = match (self.rpy, self.quaternion) {
            (Some(_), Some(_)) => {
                return Err(invalid("give either rpy or quaternion, not both".into()));
            }
            (Some(rpy), None) => {
                if rpy.iter().any(|v| !v.is_finite()) {
                    return Err(invalid(format!("rpy {rpy:?} is not finite")));
                }
                UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2])
            }
            (None, Some(q)) => {
                let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
                if !norm.is_finite() || norm < 1e-9 {
                    return Err(invalid(format!(
                        "quaternion {q:?} is not a finite non-zero quaternion"
                    )));
                }
                UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2]))
            }
            (None, None) => UnitQuaternion::identity(),
        };
        Ok(Isometry3::from_parts(
            Translation3::from(Vector3::from(self.position)),
            rotation,
        ))
    }
}

/// `[robot]`: the arm-and-hand model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// URDF file of the whole robot (arm + hand).
    pub urdf: PathBuf,
    /// Pose of the URDF root link in the world.
    #[serde(default)]
    pub base: PoseSpec,
    /// The robot description (`grasp_robot::description`: arm joints, wrist and palm links,
    /// fingers, tip radius, IK kind). Default: `<urdf stem>.robot.toml` beside the URDF.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<PathBuf>,
    /// SHA-256 the description must have; checked on load when given, always reported.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description_sha256: Option<String>,
    /// The three fingertip links, in finger order (the third opposes the other two).
    /// Default: the description's `fingers[i].tip_link`; when given, replaces them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fingertip_links: Option<[String; 3]>,
    /// Radius of the fingertip spheres (m); the sphere centre sits this far off the face.
    /// Default: the description's `tip_radius`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip_radius: Option<f64>,
    /// SHA-256 the URDF must have (64 hex digits); checked on load when given. Reports
    /// always record it, so a re-check refuses a URDF that changed since planning.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub urdf_sha256: Option<String>,
}

/// `[object]`: the target polyhedron.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// Mesh file (OBJ or STL) in the object's own frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<PathBuf>,
    /// A box primitive: full side lengths (m), centred on the object frame.
    #[serde(default, rename = "box", skip_serializing_if = "Option::is_none")]
    pub cuboid: Option<[f64; 3]>,
    /// Pose of the object frame in the world.
    #[serde(default)]
    pub pose: PoseSpec,
    /// Coulomb friction coefficient μ (> 0), the same on every face.
    pub mu: f64,
    /// Face triple to grasp (indices as printed by `grasp faces`); searched when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub faces: Option<[usize; 3]>,
    /// With `mesh`: uniform scale applied to the mesh's vertices (default 1; e.g. 0.001 for
    /// a mesh in millimetres). Must be finite and > 0.
    #[serde(default = "default_scale")]
    pub scale: f64,
    /// With `mesh`: SHA-256 the mesh file must have (64 hex digits); checked on load when
    /// given. Reports always record it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sha256: Option<String>,
}

fn default_scale() -> f64 {
    1.0
}

/// A cylinder primitive: axis along the local z, centred on its frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderSpec {
    /// Radius (m).
    pub radius: f64,
    /// Full height (m).
    pub height: f64,
}

/// `[[obstacles]]`: one fixed obstacle; give exactly one of `box`, `sphere`, `cylinder`, `mesh`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// Name used in reports.
    pub name: String,
    /// Box: full side lengths (m), centred on the pose.
    #[serde(default, rename = "box", skip_serializing_if = "Option::is_none")]
    pub cuboid: Option<[f64; 3]>,
    /// Sphere radius (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sphere: Option<f64>,
    /// Cylinder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cylinder: Option<CylinderSpec>,
    /// Triangle mesh file (OBJ or STL).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<PathBuf>,
    /// With `mesh`: collide with its convex hull instead of the triangles (default false).
    #[serde(default)]
    pub convex: bool,
    /// With `mesh`: SHA-256 the mesh file must have (64 hex digits); checked on load when
    /// given. Reports always record it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sha256: Option<String>,
    /// Pose in the world.
    #[serde(default)]
    pub pose: PoseSpec,
}

/// A scene file as written (paths not yet resolved).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// The robot.
    pub robot: RobotSpec,
    /// The target object.
    pub object: ObjectSpec,
    /// Fixed obstacles.
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
    /// Planner settings; every field has a documented default.
    #[serde(default)]
    pub settings: PlannerSettings,
}

impl SceneFile {
    /// Parses scene text: JSON when `json` is true, TOML otherwise. `name` is used in errors.
    pub fn parse(text: &str, json: bool, name: &str) -> Result<Self, PlanError> {
        if json {
            serde_json::from_str(text).map_err(|e| PlanError::SceneParse {
                file: name.to_owned(),
                // serde_json's message names the field and gives "line L column C".
                message: e.to_string(),
            })
        } else {
            toml::from_str(text).map_err(|e| PlanError::SceneParse {
                file: name.to_owned(),
                message: toml_message(text, &e),
            })
        }
    }

    /// Reads and parses a scene file (JSON when the extension is `.json`).
    pub fn read(path: &Path) -> Result<Self, PlanError> {
        let text = read_text(path)?;
        let json = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"));
        Self::parse(&text, json, &path.display().to_string())
    }

    /// The compiled-in default scene.
    pub fn builtin_default() -> Self {
        Self::parse(DEFAULT_SCENE_TOML, false, DEFAULT_SCENE_NAME)
            .expect("the built-in scene is valid (tested)")
    }
}

/// One line for a TOML error: "line L, column C: message".
fn toml_message(text: &str, err: &toml::de::Error) -> String {
    let msg = err.message().trim().to_owned();
    match err.span() {
        Some(span) => {
            let start = span.start.min(text.len());
            let before = text.get(..start).unwrap_or("");
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            match toml_field_at(text, line) {
                Some(field) => format!("field `{field}`, line {line}, column {column}: {msg}"),
                None => format!("line {line}, column {column}: {msg}"),
            }
        }
        None => msg,
    }
}

/// The dotted field name of a `key = value` on `line` (1-based) of TOML text: the nearest
/// table header above it, then the key (e.g. `object.mu`); `None` if the line has no
/// simple key. Only for error messages.
fn toml_field_at(text: &str, line: usize) -> Option<String> {
    let lines: Vec<&str> = text.lines().collect();
    let here = lines.get(line.checked_sub(1)?)?.trim();
    let key = here.split_once('=')?.0.trim();
    let simple = |k: &str| {
        !k.is_empty()
            && k.chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
    };
    if !simple(key) {
        return None;
    }
    let table = lines[..line - 1].iter().rev().find_map(|l| {
        let t = l.trim();
        t.starts_with('[')
            .then(|| t.trim_matches(|c| c == '[' || c == ']').trim())
    });
    Some(match table {
        Some(t) if simple(t) => format!("{t}.{key}"),
        _ => key.to_owned(),
    })
}
