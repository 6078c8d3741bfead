//! Scene files (`docs/design.md` §5): robot, target object, obstacles and planner settings.
//!
//! A scene is TOML (or JSON, chosen by the `.json` extension). Relative paths resolve against
//! the scene file's directory. Unknown keys are errors, so a typo never silently falls back to
//! a default. All lengths are metres, all angles radians, all poses in the world frame.
//! A path `builtin:assets/…` names a file compiled into the library. Any referenced file may
//! be pinned by its SHA-256 (`robot.urdf_sha256`, `object.sha256`, `obstacles[i].sha256`);
//! reports record every one ([`Scene::report`]), so a report rebuilds exactly its scene
//! ([`Scene::from_report`]).
//!
//! ```toml
//! [robot]
//! urdf = "../robots/puma560_salisbury.urdf"
//! # optional: the robot description (arm joints, wrist and palm links, fingers, tip radius,
//! # IK kind); default `<urdf stem>.robot.toml` beside the URDF
//! description = "../robots/puma560_salisbury.robot.toml"
//! base = { position = [0.0, 0.0, 0.0] }
//! # optional overrides of the description's fingertip links and radius
//! fingertip_links = ["finger1_tip", "finger2_tip", "thumb_tip"]
//! tip_radius = 0.010
//!
//! [object]
//! box = [0.06, 0.06, 0.06]          # or: mesh = "part.obj", scale = 0.001, sha256 = "…"
//! pose = { position = [0.0, 0.65, 0.43], rpy = [0.0, 0.0, 0.0] }
//! mu = 0.5
//! faces = [0, 1, 4]                 # optional: searched and ranked when absent
//!
//! [[obstacles]]
//! name = "table"
//! box = [1.2, 0.8, 0.40]
//! pose = { position = [0.0, 0.65, 0.20] }
//!
//! [settings.feasibility]
//! max_iterations = 400
//! ```

use std::path::{Path, PathBuf};

use crate::wrist_whole_body::HandKinematics;
use grasp_core::{MeshSettings, Polyhedron};
use grasp_robot::Geometry;
use grasp_robot::RobotDescription;
use grasp_robot::RobotModel;
use grasp_robot::World;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::PlanError;
use crate::files::{FileHash, check_digest_syntax, sha256_file, sha256_hex};
pub use crate::mesh::triangulate;
use crate::report::SceneReport;
use crate::settings::PlannerSettings;

/// The built-in default scene (the paper's §4.4 example), compiled into the library.
pub const DEFAULT_SCENE_TOML: &str = include_str!("../../../assets/scenes/paper_example.toml");
/// Name under which the built-in scene is reported.
pub const DEFAULT_SCENE_NAME: &str = "builtin:assets/scenes/paper_example.toml";

/// Files compiled into the library so that the default scene needs no file system:
/// `(path relative to assets/scenes/, contents)`.
const BUILTIN_FILES: &[(&str, &str)] = &[
    (
        "../robots/puma560_salisbury.urdf",
        include_str!("../../../assets/robots/puma560_salisbury.urdf"),
    ),
    (
        "../robots/puma560_salisbury.robot.toml",
        grasp_robot::ik::puma::PUMA560_SALISBURY_DESCRIPTION,
    ),
];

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

/// Where a scene's relative paths point.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SceneSource {
    /// A file on disk; relative paths resolve against its directory.
    File(PathBuf),
    /// Text given directly; relative paths resolve against this directory.
    Text {
        /// Directory for relative paths.
        base_dir: PathBuf,
    },
    /// The compiled-in default scene.
    Builtin,
    /// The scene recorded in a plan report (its paths are absolute or `builtin:…`; relative
    /// ones resolve against the report's directory).
    Report(PathBuf),
}

impl SceneSource {
    /// The scene's name in reports and errors.
    pub fn display_name(&self) -> String {
        match self {
            SceneSource::File(p) => p.display().to_string(),
            SceneSource::Text { .. } => "<scene text>".into(),
            SceneSource::Builtin => DEFAULT_SCENE_NAME.into(),
            SceneSource::Report(p) if p.as_os_str().is_empty() => "<scene of a report>".into(),
            SceneSource::Report(p) => format!("<scene of report {}>", p.display()),
        }
    }

    /// Resolves a path from the scene file. A path `builtin:assets/…` (as reports write the
    /// compiled-in files) names a compiled-in file from any scene.
    pub fn resolve(&self, path: &Path) -> ResolvedPath {
        if let Some(name) = path.to_str().and_then(builtin_name) {
            return ResolvedPath::Builtin(name);
        }
        match self {
            SceneSource::Builtin => ResolvedPath::Builtin(path.to_string_lossy().into_owned()),
            _ if path.is_absolute() => ResolvedPath::File(path.to_owned()),
            SceneSource::File(p) | SceneSource::Report(p) => ResolvedPath::File(
                p.parent()
                    .map(|d| d.join(path))
                    .unwrap_or_else(|| path.to_owned()),
            ),
            SceneSource::Text { base_dir } => ResolvedPath::File(base_dir.join(path)),
        }
    }
}

/// The compiled-in name (relative to `assets/scenes/`) of a `builtin:assets/…` path; the
/// inverse of [`ResolvedPath::display_name`].
fn builtin_name(path: &str) -> Option<String> {
    let rest = path.strip_prefix("builtin:assets/")?;
    Some(match rest.strip_prefix("scenes/") {
        Some(in_scenes) => in_scenes.to_owned(),
        None => format!("../{rest}"),
    })
}

/// A path of a scene after resolution.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ResolvedPath {
    /// On disk.
    File(PathBuf),
    /// Compiled into the library (name relative to `assets/scenes/`).
    Builtin(String),
}

impl ResolvedPath {
    /// The path as reported (`builtin:…` for compiled-in files).
    pub fn display_name(&self) -> String {
        match self {
            ResolvedPath::File(p) => p.display().to_string(),
            ResolvedPath::Builtin(name) => match name.strip_prefix("../") {
                Some(rest) => format!("builtin:assets/{rest}"),
                None => format!("builtin:assets/scenes/{name}"),
            },
        }
    }

    /// Reads the text of the file.
    pub fn read_to_string(&self) -> Result<String, PlanError> {
        match self {
            ResolvedPath::File(p) => read_text(p),
            ResolvedPath::Builtin(name) => BUILTIN_FILES
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, text)| (*text).to_owned())
                .ok_or_else(|| PlanError::Io {
                    path: self.display_name(),
                    reason: "no such built-in file".into(),
                }),
        }
    }

    /// The on-disk path, if any.
    pub fn as_file(&self) -> Option<&Path> {
        match self {
            ResolvedPath::File(p) => Some(p),
            ResolvedPath::Builtin(_) => None,
        }
    }
}

/// Reads a text file; a directory, a missing or unreadable file is an error naming the path.
pub(crate) fn read_text(path: &Path) -> Result<String, PlanError> {
    let io = |reason: String| PlanError::Io {
        path: path.display().to_string(),
        reason,
    };
    if path.is_dir() {
        return Err(io("is a directory, expected a file".into()));
    }
    std::fs::read_to_string(path).map_err(|e| io(e.to_string()))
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

/// Options of [`Scene::resolve_with`] and [`Scene::from_report`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ResolveOptions {
    /// A file whose SHA-256 differs from the one the scene (or report) names is an error
    /// ([`PlanError::FileChanged`]) unless this is set (default false); when set, the file is
    /// used as it is now and listed in [`Scene::changed_files`].
    pub accept_changed_files: bool,
}

/// A scene ready to plan: the robot model loaded, the object in the world frame, the
/// obstacles as collision bodies, the settings validated.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Where the scene came from.
    pub source: SceneSource,
    /// The scene as written (settings may be changed before planning; [`crate::plan()`]
    /// validates them again).
    pub file: SceneFile,
    /// The scene as resolved: every path absolute (or `builtin:…`), every file's SHA-256
    /// filled in. With the settings of the run, this is what a report records and what
    /// [`Scene::from_report`] rebuilds from.
    pub resolved: SceneFile,
    /// The collision meshes the URDF loaded, with their SHA-256.
    pub robot_files: Vec<FileHash>,
    /// Files whose SHA-256 differed from the one given and that were used anyway
    /// ([`ResolveOptions::accept_changed_files`]), as `path: expected → found`.
    pub changed_files: Vec<String>,
    /// The URDF's resolved path.
    pub urdf_path: ResolvedPath,
    /// The URDF text (attached to MCAP logs).
    pub urdf_text: String,
    /// The robot model.
    pub robot: RobotModel,
    /// Arm + hand inverse kinematics (§4.1), the path the description asks for.
    pub kinematics: HandKinematics,
    /// The robot description (scene overrides of tip links and radius applied).
    pub description: RobotDescription,
    /// Pose of the robot base in the world.
    pub base_pose: Isometry3<f64>,
    /// Fingertip link indices, finger order (finger 1, finger 2, thumb).
    pub fingertip_links: [usize; 3],
    /// The object in its own frame.
    pub object_local: Polyhedron,
    /// The object in the world frame (what the stability stage works on).
    pub object: Polyhedron,
    /// Pose of the object frame.
    pub object_pose: Isometry3<f64>,
    /// Obstacles (and, during planning, the target) as collision bodies.
    pub world: World,
}

/// Compares a file's SHA-256 with the one the scene names; records accepted differences.
struct HashCheck<'a> {
    options: &'a ResolveOptions,
    changed: Vec<String>,
}

impl HashCheck<'_> {
    fn check(
        &mut self,
        field: &str,
        path: &str,
        expected: Option<&str>,
        found: &str,
    ) -> Result<(), PlanError> {
        let Some(expected) = expected else {
            return Ok(());
        };
        check_digest_syntax(field, expected)?;
        if expected.eq_ignore_ascii_case(found) {
            return Ok(());
        }
        if self.options.accept_changed_files {
            self.changed.push(format!("{path}: {expected} → {found}"));
            Ok(())
        } else {
            Err(PlanError::FileChanged {
                path: path.to_owned(),
                expected: expected.to_owned(),
                found: found.to_owned(),
            })
        }
    }
}

/// The robot part of a resolved scene.
struct LoadedRobot {
    description: RobotDescription,
    description_path: ResolvedPath,
    description_sha256: String,
    urdf_path: ResolvedPath,
    urdf_text: String,
    urdf_sha256: String,
    robot: RobotModel,
    kinematics: HandKinematics,
    fingertip_links: [usize; 3],
    base_pose: Isometry3<f64>,
}

/// The object part of a resolved scene.
struct LoadedObject {
    local: Polyhedron,
    pose: Isometry3<f64>,
    /// Absolute mesh path and its SHA-256 (meshes only).
    mesh: Option<(PathBuf, String)>,
}

impl Scene {
    /// Loads a scene file (TOML, or JSON by extension).
    pub fn load(path: impl AsRef<Path>) -> Result<Self, PlanError> {
        let path = path.as_ref();
        let file = SceneFile::read(path)?;
        // Errors of reading and parsing name the file; those of resolving get its name.
        Self::resolve(file, SceneSource::File(path.to_owned())).map_err(|e| {
            PlanError::InSceneFile {
                file: path.display().to_string(),
                source: Box::new(e),
            }
        })
    }

    /// Parses scene text; relative paths resolve against `base_dir`.
    pub fn from_text(
        text: &str,
        json: bool,
        base_dir: impl AsRef<Path>,
    ) -> Result<Self, PlanError> {
        let file = SceneFile::parse(text, json, "<scene text>")?;
        Self::resolve(
            file,
            SceneSource::Text {
                base_dir: base_dir.as_ref().to_owned(),
            },
        )
    }

    /// The built-in default scene (the paper's §4.4 example).
    pub fn builtin_default() -> Result<Self, PlanError> {
        Self::resolve(SceneFile::builtin_default(), SceneSource::Builtin)
    }

    /// Rebuilds exactly the scene a report was planned on, from the report alone: robot,
    /// object, obstacles and settings as recorded, every file checked against its recorded
    /// SHA-256 (including the URDF's collision meshes), and the object's face count against
    /// the planned one. `report` names the report file (relative paths in a hand-edited
    /// report resolve against its directory).
    pub fn from_report(
        scene: &SceneReport,
        report: Option<&Path>,
        options: &ResolveOptions,
    ) -> Result<Self, PlanError> {
        let source = SceneSource::Report(report.map(Path::to_owned).unwrap_or_default());
        let mut rebuilt = Self::resolve_with(scene.scene_file(), source, options)?;
        let mut check = HashCheck {
            options,
            changed: std::mem::take(&mut rebuilt.changed_files),
        };
        for recorded in &scene.robot_files {
            let found = rebuilt.robot_files.iter().find(|f| f.path == recorded.path);
            let Some(found) = found else {
                return Err(PlanError::InvalidReport {
                    reason: format!(
                        "the robot {} no longer loads the collision mesh {} it was planned with",
                        rebuilt.urdf_path.display_name(),
                        recorded.path
                    ),
                });
            };
            check.check(
                "scene.robot_files",
                &recorded.path,
                Some(&recorded.sha256),
                &found.sha256,
            )?;
        }
        rebuilt.changed_files = check.changed;
        if rebuilt.object.face_count() != scene.object_face_count {
            return Err(PlanError::InvalidReport {
                reason: format!(
                    "the object {} rebuilds with {} faces, the report was planned on {} (the \
                     mesh or grasp-rs's mesh merging changed)",
                    rebuilt.object_name(),
                    rebuilt.object.face_count(),
                    scene.object_face_count
                ),
            });
        }
        Ok(rebuilt)
    }

    /// Builds the scene from a parsed file (files checked against any SHA-256 they name).
    pub fn resolve(file: SceneFile, source: SceneSource) -> Result<Self, PlanError> {
        Self::resolve_with(file, source, &ResolveOptions::default())
    }

    /// [`Scene::resolve`] with options.
    pub fn resolve_with(
        file: SceneFile,
        source: SceneSource,
        options: &ResolveOptions,
    ) -> Result<Self, PlanError> {
        file.settings.validate()?;
        let mut check = HashCheck {
            options,
            changed: Vec::new(),
        };
        let robot = load_robot(&file.robot, &source, &mut check)?;
        let object = load_object(&file.object, &source, &mut check)?;
        let world_object = object.local.transformed(&object.pose);
        let mut world = World::new();
        let mut obstacles = Vec::with_capacity(file.obstacles.len());
        for (i, ob) in file.obstacles.iter().enumerate() {
            obstacles.push(add_obstacle(&mut world, i, ob, &source, &mut check)?);
        }
        // An approximated object collides with the hull of its true surface (parry's hull:
        // O(n log n) in the vertices, also for 10⁵-triangle scans).
        let target_points = world_object
            .surface()
            .map_or(world_object.vertices(), |s| s.vertices.as_slice());
        world
            .set_target_convex_hull("object", target_points, Isometry3::identity())
            .map_err(|e| invalid("object", e.to_string()))?;
        let robot_files = robot_mesh_hashes(&robot.robot)?;
        let resolved = SceneFile {
            robot: RobotSpec {
                urdf: PathBuf::from(robot.urdf_path.display_name()),
                urdf_sha256: Some(robot.urdf_sha256),
                description: Some(PathBuf::from(robot.description_path.display_name())),
                description_sha256: Some(robot.description_sha256),
                fingertip_links: Some(robot.description.tip_links().map(str::to_owned)),
                tip_radius: Some(robot.description.tip_radius),
                ..file.robot.clone()
            },
            object: ObjectSpec {
                mesh: object.mesh.as_ref().map(|(p, _)| p.clone()),
                sha256: object.mesh.map(|(_, h)| h),
                ..file.object.clone()
            },
            obstacles,
            settings: file.settings.clone(),
        };
        Ok(Scene {
            source,
            file,
            resolved,
            robot_files,
            changed_files: check.changed,
            urdf_path: robot.urdf_path,
            urdf_text: robot.urdf_text,
            robot: robot.robot,
            kinematics: robot.kinematics,
            description: robot.description,
            base_pose: robot.base_pose,
            fingertip_links: robot.fingertip_links,
            object_local: object.local,
            object: world_object,
            object_pose: object.pose,
            world,
        })
    }

    /// The resolved scene as a report records it, with the settings of the run
    /// ([`Scene::file`]`.settings`, which may have been changed after loading).
    pub fn report(&self) -> SceneReport {
        SceneReport {
            file: self.source.display_name(),
            robot: self.resolved.robot.clone(),
            robot_files: self.robot_files.clone(),
            object: self.resolved.object.clone(),
            object_face_count: self.object.face_count(),
            object_repair: self.object.repair().clone(),
            object_approximation: self.object.approximation().cloned(),
            obstacles: self.resolved.obstacles.clone(),
            settings: self.file.settings.clone(),
        }
    }

    /// The object's name in messages: its mesh path, or `box [x, y, z]`.
    pub fn object_name(&self) -> String {
        let o = &self.resolved.object;
        match (&o.mesh, &o.cuboid) {
            (Some(m), _) => m.display().to_string(),
            (None, Some(b)) => format!("box {b:?}"),
            (None, None) => String::new(),
        }
    }

    /// Fingertip sphere radius (m).
    pub fn tip_radius(&self) -> f64 {
        self.description.tip_radius
    }

    /// Fingertip link names, finger order.
    pub fn fingertip_names(&self) -> [&str; 3] {
        self.description.tip_links()
    }

    /// Finger names, finger order.
    pub fn finger_names(&self) -> [&str; 3] {
        self.description.finger_names()
    }

    /// The description's approach reference point in the world frame (the palm approaches
    /// a grasp plane first from this point's side).
    pub fn approach_reference(&self) -> Result<nalgebra::Point3<f64>, PlanError> {
        let p = self
            .description
            .approach_reference_point(&self.robot)
            .map_err(|source| PlanError::Robot {
                urdf: self.urdf_path.display_name(),
                source,
            })?;
        Ok(self.base_pose * p)
    }

    /// Obstacle names, index = obstacle index in [`Scene::world`].
    pub fn obstacle_names(&self) -> Vec<String> {
        self.world
            .obstacles()
            .iter()
            .map(|b| b.name.clone())
            .collect()
    }

    /// Friction coefficient of the object.
    pub fn mu(&self) -> f64 {
        self.file.object.mu
    }
}

fn invalid(field: &str, reason: String) -> PlanError {
    PlanError::InvalidScene {
        field: field.to_owned(),
        reason,
    }
}

/// `[robot]`: the URDF (hash-checked), the model, the fingertip links and the base pose.
fn load_robot(
    spec: &RobotSpec,
    source: &SceneSource,
    check: &mut HashCheck,
) -> Result<LoadedRobot, PlanError> {
    let urdf_path = match source.resolve(&spec.urdf) {
        ResolvedPath::File(p) => ResolvedPath::File(absolute(p)),
        builtin => builtin,
    };
    let urdf_name = urdf_path.display_name();
    let urdf_text = urdf_path.read_to_string()?;
    let urdf_sha256 = sha256_hex(urdf_text.as_bytes());
    check.check(
        "robot.urdf_sha256",
        &urdf_name,
        spec.urdf_sha256.as_deref(),
        &urdf_sha256,
    )?;
    let robot_err = |source: grasp_robot::Error| PlanError::Robot {
        urdf: urdf_name.clone(),
        source,
    };
    let robot = match urdf_path.as_file() {
        Some(p) => RobotModel::from_urdf_str_in(&urdf_text, p.parent().unwrap_or(Path::new("."))),
        None => RobotModel::from_urdf_str(&urdf_text),
    }
    .map_err(robot_err)?;
    let (description_path, description, description_sha256) =
        load_description(spec, source, &urdf_path, check)?;
    let description_name = description_path.display_name();
    let mut description = description;
    if let Some(links) = &spec.fingertip_links {
        for (finger, name) in description.fingers.iter_mut().zip(links) {
            robot.link_index(name).map_err(|_| {
                invalid(
                    "robot.fingertip_links",
                    format!("link `{name}` does not exist in {urdf_name}"),
                )
            })?;
            finger.tip_link = name.clone();
        }
    }
    if let Some(tip_radius) = spec.tip_radius {
        if !(tip_radius.is_finite() && tip_radius >= 0.0) {
            return Err(invalid(
                "robot.tip_radius",
                format!("{tip_radius} must be finite and >= 0"),
            ));
        }
        description.tip_radius = tip_radius;
    }
    let kinematics =
        HandKinematics::from_description(&robot, &description).map_err(|e| match e {
            e @ grasp_robot::Error::Description { .. } => {
                invalid("robot.description", format!("{description_name}: {e}"))
            }
            e => robot_err(e),
        })?;
    let mut fingertip_links = [0usize; 3];
    for (slot, name) in fingertip_links.iter_mut().zip(description.tip_links()) {
        *slot = robot.link_index(name).map_err(robot_err)?;
    }
    let base_pose = spec.base.to_isometry("robot.base")?;
    Ok(LoadedRobot {
        description,
        description_path,
        description_sha256,
        urdf_path,
        urdf_text,
        urdf_sha256,
        robot,
        kinematics,
        fingertip_links,
        base_pose,
    })
}

/// The robot description: `robot.description`, else `<urdf stem>.robot.toml` beside the
/// URDF; read, hash-checked and parsed (validated against the model later).
fn load_description(
    spec: &RobotSpec,
    source: &SceneSource,
    urdf_path: &ResolvedPath,
    check: &mut HashCheck,
) -> Result<(ResolvedPath, RobotDescription, String), PlanError> {
    let path = match &spec.description {
        Some(p) => match source.resolve(p) {
            ResolvedPath::File(p) => ResolvedPath::File(absolute(p)),
            builtin => builtin,
        },
        None => {
            let beside = |name: &str| {
                let stem = name.strip_suffix(".urdf").unwrap_or(name);
                format!("{stem}.robot.toml")
            };
            match urdf_path {
                ResolvedPath::File(p) => {
                    let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
                    let d = p.with_file_name(beside(name));
                    if !d.is_file() {
                        return Err(invalid(
                            "robot.description",
                            format!(
                                "not given, and no description {} beside the URDF",
                                d.display()
                            ),
                        ));
                    }
                    ResolvedPath::File(d)
                }
                ResolvedPath::Builtin(name) => ResolvedPath::Builtin(beside(name)),
            }
        }
    };
    let name = path.display_name();
    let text = path.read_to_string()?;
    let sha256 = sha256_hex(text.as_bytes());
    check.check(
        "robot.description_sha256",
        &name,
        spec.description_sha256.as_deref(),
        &sha256,
    )?;
    let description = RobotDescription::from_toml(&text, &name)
        .map_err(|e| invalid("robot.description", e.to_string()))?;
    Ok((path, description, sha256))
}

/// `[object]`: the polyhedron in its own frame (mesh hash-checked and scaled, or a box),
/// its pose, μ and the face triple checked.
fn load_object(
    o: &ObjectSpec,
    source: &SceneSource,
    check: &mut HashCheck,
) -> Result<LoadedObject, PlanError> {
    if !(o.mu.is_finite() && o.mu > 0.0) {
        return Err(invalid(
            "object.mu",
            format!("{} must be finite and > 0", o.mu),
        ));
    }
    if !(o.scale.is_finite() && o.scale > 0.0) {
        return Err(invalid(
            "object.scale",
            format!("{} must be finite and > 0", o.scale),
        ));
    }
    let pose = o.pose.to_isometry("object.pose")?;
    let (local, mesh) = match (&o.mesh, &o.cuboid) {
        (Some(_), Some(_)) | (None, None) => {
            return Err(invalid(
                "object",
                "give exactly one of `mesh` and `box`".into(),
            ));
        }
        (Some(mesh), None) => {
            let (mut poly, file_path, sha256) =
                load_checked_mesh(source, mesh, "object", o.sha256.as_deref(), check)?;
            if o.scale != 1.0 {
                poly = poly.scaled(o.scale).map_err(|e| PlanError::Object {
                    source_name: file_path.display().to_string(),
                    source: e,
                })?;
            }
            (poly, Some((file_path, sha256)))
        }
        (None, Some(size)) => {
            let poly =
                Polyhedron::cuboid(size[0], size[1], size[2]).map_err(|e| PlanError::Object {
                    source_name: format!("box {size:?}"),
                    source: e,
                })?;
            (poly, None)
        }
    };
    if let Some(faces) = o.faces {
        for f in faces {
            if f >= local.face_count() {
                return Err(invalid(
                    "object.faces",
                    format!(
                        "face {f} does not exist (the object has {} faces)",
                        local.face_count()
                    ),
                ));
            }
        }
        if faces[0] == faces[1] || faces[1] == faces[2] || faces[0] == faces[2] {
            return Err(invalid("object.faces", format!("{faces:?} repeats a face")));
        }
    }
    Ok(LoadedObject { local, pose, mesh })
}

/// `[[obstacles]]` entry `i`: adds it to `world`; returns the entry as resolved (mesh path
/// absolute, its SHA-256 filled in).
fn add_obstacle(
    world: &mut World,
    i: usize,
    ob: &ObstacleSpec,
    source: &SceneSource,
    check: &mut HashCheck,
) -> Result<ObstacleSpec, PlanError> {
    let field = format!("obstacles[{i}] ({})", ob.name);
    let pose = ob.pose.to_isometry(&format!("{field}.pose"))?;
    let mut resolved = ob.clone();
    let given = [
        ob.cuboid.is_some(),
        ob.sphere.is_some(),
        ob.cylinder.is_some(),
        ob.mesh.is_some(),
    ]
    .iter()
    .filter(|b| **b)
    .count();
    if given != 1 {
        return Err(invalid(
            &field,
            "give exactly one of box, sphere, cylinder, mesh".into(),
        ));
    }
    let added = if let Some(s) = ob.cuboid {
        world.add_box(&ob.name, Vector3::from(s) / 2.0, pose)
    } else if let Some(r) = ob.sphere {
        world.add_sphere(&ob.name, r, pose)
    } else if let Some(c) = ob.cylinder {
        world.add_cylinder(&ob.name, c.radius, c.height, pose)
    } else {
        let mesh = ob.mesh.as_ref().expect("counted above");
        let (poly, file_path, sha256) =
            load_checked_mesh(source, mesh, &field, ob.sha256.as_deref(), check)?;
        resolved.mesh = Some(file_path);
        resolved.sha256 = Some(sha256);
        if ob.convex {
            world.add_convex_hull(&ob.name, poly.vertices(), pose)
        } else if let Some(surface) = poly.surface() {
            // A curved obstacle collides with its true surface, not with its facets.
            let triangles: Vec<[u32; 3]> = surface
                .triangles
                .iter()
                .map(|t| t.map(|i| i as u32))
                .collect();
            world.add_trimesh(&ob.name, &surface.vertices, &triangles, pose)
        } else {
            let (vertices, triangles) = triangulate(&poly);
            world.add_trimesh(&ob.name, &vertices, &triangles, pose)
        }
    };
    added.map_err(|e| invalid(&field, e.to_string()))?;
    Ok(resolved)
}

/// The mesh `mesh` of scene entry `field` (`object`, `obstacles[i] (name)`): resolved to an
/// absolute path, loaded (a missing or unreadable mesh is the mesh loader's error), hashed
/// and checked against `expected`. Returns the polyhedron, the path and its SHA-256.
fn load_checked_mesh(
    source: &SceneSource,
    mesh: &Path,
    field: &str,
    expected: Option<&str>,
    check: &mut HashCheck,
) -> Result<(Polyhedron, PathBuf, String), PlanError> {
    let file_path = absolute(source.resolve(mesh).as_file().ok_or_else(|| {
        invalid(
            &format!("{field}.mesh"),
            "built-in scenes use primitives only".into(),
        )
    })?);
    let name = file_path.display().to_string();
    let poly = Polyhedron::from_mesh_file(&file_path, &MeshSettings::default()).map_err(|e| {
        PlanError::Object {
            source_name: name.clone(),
            source: e,
        }
    })?;
    let sha256 = sha256_file(&file_path)?;
    check.check(&format!("{field}.sha256"), &name, expected, &sha256)?;
    Ok((poly, file_path, sha256))
}

/// SHA-256 of every collision mesh the robot model loaded (each file once, model order).
fn robot_mesh_hashes(robot: &RobotModel) -> Result<Vec<FileHash>, PlanError> {
    let mut files: Vec<FileHash> = Vec::new();
    for link in robot.links() {
        for shape in &link.collision {
            if let Geometry::ConvexHull { path, .. } = &shape.geometry {
                let path = absolute(path.clone());
                let name = path.display().to_string();
                if files.iter().all(|f| f.path != name) {
                    files.push(FileHash {
                        sha256: sha256_file(&path)?,
                        path: name,
                    });
                }
            }
        }
    }
    Ok(files)
}

/// `path` made absolute against the current directory (not canonicalised: symlinks stay).
fn absolute(path: impl AsRef<Path>) -> PathBuf {
    let path = path.as_ref();
    std::path::absolute(path).unwrap_or_else(|_| path.to_owned())
}
