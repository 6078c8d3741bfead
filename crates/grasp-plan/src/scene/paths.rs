//! Where a scene's paths point: the scene's source (a file, text with a base directory, a
//! report, the built-in default), `builtin:assets/…` files compiled into the library, and
//! reading text files with errors naming the path.

use std::path::{Path, PathBuf};

use crate::error::PlanError;

/// The built-in default scene (the paper's §4.4 example), compiled into the library.
pub const DEFAULT_SCENE_TOML: &str = include_str!("../../../../assets/scenes/paper_example.toml");
/// Name under which the built-in scene is reported.
pub const DEFAULT_SCENE_NAME: &str = "builtin:assets/scenes/paper_example.toml";

/// Files compiled into the library so that the default scene needs no file system:
/// `(path relative to assets/scenes/, contents)`.
const BUILTIN_FILES: &[(&str, &str)] = &[
    (
        "../robots/puma560_salisbury.urdf",
        include_str!("../../../../assets/robots/puma560_salisbury.urdf"),
    ),
    (
        "../robots/puma560_salisbury.robot.toml",
        grasp_robot::ik::puma::PUMA560_SALISBURY_DESCRIPTION,
    ),
];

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

/// `path` made absolute against the current directory (not canonicalised: symlinks stay).
pub(super) fn absolute(path: impl AsRef<Path>) -> PathBuf {
    let path = path.as_ref();
    std::path::absolute(path).unwrap_or_else(|_| path.to_owned())
}
