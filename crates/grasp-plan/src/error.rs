//! The error type of `grasp-plan`: input that is wrong. A scene with no feasible grasp is a
//! result ([`crate::report::PlanStatus`]), never an error.

/// Everything that can be wrong with a scene or a planning request.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// A file could not be read (missing, a directory, unreadable, not UTF-8).
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        reason: String,
    },
    /// The scene text is not valid TOML/JSON or does not match the schema.
    #[error("{file}: {message}")]
    SceneParse {
        /// The scene file.
        file: String,
        /// Parser message with line, column and field.
        message: String,
    },
    /// A scene value is out of range or inconsistent.
    #[error("scene field `{field}`: {reason}")]
    InvalidScene {
        /// Dotted path of the field, e.g. `object.mu`.
        field: String,
        /// Why it is invalid.
        reason: String,
    },
    /// A settings value is out of range.
    #[error("setting `{field}`: {reason}")]
    InvalidSettings {
        /// Dotted path of the setting.
        field: String,
        /// Why it is invalid.
        reason: String,
    },
    /// An input of the physics check is out of range or inconsistent (its contacts, μ,
    /// fingertip radius or object; its settings are [`PlanError::InvalidSettings`]).
    #[error("physics input `{field}`: {reason}")]
    InvalidPhysics {
        /// The offending input, e.g. `contacts[1]` or `robot.tip_radius`.
        field: String,
        /// Why it is invalid.
        reason: String,
    },
    /// The object could not be built.
    #[error("object {source_name}: {source}")]
    Object {
        /// The mesh path or primitive.
        source_name: String,
        /// The polyhedron error.
        source: grasp_core::Error,
    },
    /// The robot model could not be built or used.
    #[error("robot {urdf}: {source}")]
    Robot {
        /// The URDF path.
        urdf: String,
        /// The model error.
        source: grasp_robot::Error,
    },
    /// The stability stage rejected its input.
    #[error("stability: {0}")]
    Stability(#[source] grasp_core::Error),
    /// The input of an MCAP recording is invalid (nothing is written under the final name).
    #[error("cannot record {path}: invalid recording input `{field}`: {reason}")]
    InvalidRecord {
        /// The output path.
        path: String,
        /// The offending field, e.g. `frames[15].link_poses[2]`.
        field: String,
        /// Why it is invalid.
        reason: String,
    },
    /// An error found while resolving a scene file (its robot, object, obstacles), with the
    /// scene file named (from [`crate::Scene::load`]).
    #[error("{file}: {source}")]
    InSceneFile {
        /// The scene file.
        file: String,
        /// The error.
        #[source]
        source: Box<PlanError>,
    },
    /// A file's SHA-256 differs from the one its scene or report names: it changed since
    /// planning. Accept it knowingly with `ResolveOptions::accept_changed_files`
    /// (`--accept-changed-files`, Python `accept_changed_files=True`).
    #[error(
        "{path} changed since it was planned on (SHA-256 {found}, recorded {expected}); accept changed files knowingly to re-check against it as it is now"
    )]
    FileChanged {
        /// The file.
        path: String,
        /// The recorded SHA-256.
        expected: String,
        /// The file's SHA-256 now.
        found: String,
    },
    /// A plan report cannot be read back or does not describe what was planned.
    #[error("report: {reason}")]
    InvalidReport {
        /// Why.
        reason: String,
    },
    /// A picture option of `grasp render` is out of range or unknown (view, size, panels,
    /// output format).
    #[error("render option `{option}`: {reason}")]
    InvalidRender {
        /// The option, e.g. `view` or `size`.
        option: String,
        /// Why it is invalid.
        reason: String,
    },
    /// Writing an output file failed.
    #[error("cannot write {path}: {reason}")]
    Write {
        /// The output path.
        path: String,
        /// What went wrong.
        reason: String,
    },
}

/// The error's text followed by every `source()` whose text it does not already contain,
/// joined by `": "` — one line for CLIs, logs and Python exceptions.
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut msg = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let text = c.to_string();
        if !msg.contains(&text) {
            msg.push_str(": ");
            msg.push_str(&text);
        }
        cause = c.source();
    }
    msg
}
