//! The error type of `grasp-robot`: input that is wrong (a bad URDF, a `q` of the wrong
//! length, an unknown link name). Outcomes such as "this pose is unreachable" or "these
//! joints are outside their limits" are results (empty solution lists, reports), never
//! errors.

/// Everything that can be wrong with the input to `grasp-robot`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The URDF could not be read or parsed (XML error, malformed number, file not found).
    #[error("cannot read URDF {source_name}: {message}")]
    Urdf {
        /// The file path, or `<string>`.
        source_name: String,
        /// The cause reported by the parser.
        message: String,
    },
    /// Two links have the same name.
    #[error("link `{link}` is declared twice")]
    DuplicateLink {
        /// The repeated name.
        link: String,
    },
    /// Two joints have the same name.
    #[error("joint `{joint}` is declared twice")]
    DuplicateJoint {
        /// The repeated name.
        joint: String,
    },
    /// A joint names a parent link that is not declared.
    #[error("joint `{joint}`: unknown parent link `{link}`")]
    UnknownParent {
        /// The joint.
        joint: String,
        /// The undeclared link name.
        link: String,
    },
    /// A joint names a child link that is not declared.
    #[error("joint `{joint}`: unknown child link `{link}`")]
    UnknownChild {
        /// The joint.
        joint: String,
        /// The undeclared link name.
        link: String,
    },
    /// A link is the child of more than one joint (not a tree).
    #[error("link `{link}` is the child of two joints, `{first}` and `{second}`")]
    SeveralParents {
        /// The link.
        link: String,
        /// The first joint naming it as child.
        first: String,
        /// The second joint naming it as child.
        second: String,
    },
    /// The joints form a cycle; `link` is on it.
    #[error("the kinematic graph has a cycle through link `{link}`")]
    Cycle {
        /// A link on the cycle.
        link: String,
    },
    /// More than one link has no parent joint.
    #[error("the URDF has several root links: {}", roots.join(", "))]
    SeveralRoots {
        /// The root links, in declaration order.
        roots: Vec<String>,
    },
    /// The URDF declares no link.
    #[error("the URDF declares no link")]
    NoLinks,
    /// A revolute or prismatic joint has no (finite) `<limit lower upper>`.
    #[error("joint `{joint}` ({kind}) has no finite lower/upper limit")]
    MissingJointLimits {
        /// The joint.
        joint: String,
        /// `revolute` or `prismatic`.
        kind: &'static str,
    },
    /// A joint's limits have `lower > upper`.
    #[error("joint `{joint}`: lower limit {lower} is above upper limit {upper}")]
    InvalidJointLimits {
        /// The joint.
        joint: String,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// A joint type grasp-robot does not model (floating, planar, spherical).
    #[error(
        "joint `{joint}` has unsupported type `{kind}` (use revolute, continuous, prismatic or fixed)"
    )]
    UnsupportedJointType {
        /// The joint.
        joint: String,
        /// The URDF type name.
        kind: String,
    },
    /// A moving joint has a zero axis.
    #[error("joint `{joint}` has a zero axis")]
    ZeroAxis {
        /// The joint.
        joint: String,
    },
    /// A mesh file named by a link's `<collision>` does not exist.
    #[error("link `{link}`: mesh file `{path}` not found")]
    MeshNotFound {
        /// The link.
        link: String,
        /// The resolved path.
        path: String,
    },
    /// A collision mesh in a format grasp-robot does not read (only `.obj` and `.stl`).
    #[error(
        "link `{link}`: collision mesh `{path}` is {format}, which grasp-robot does not read (use .stl or .obj)"
    )]
    UnsupportedMeshFormat {
        /// The link.
        link: String,
        /// The resolved path.
        path: String,
        /// The format, e.g. `COLLADA (.dae)`.
        format: String,
    },
    /// A `package://NAME/…` mesh URI whose package is in none of the searched directories.
    #[error("link `{link}`: package `{package}` of `{uri}` not found (searched: {})", searched.join(", "))]
    PackageNotFound {
        /// The link.
        link: String,
        /// The package name.
        package: String,
        /// The URI as written in the URDF.
        uri: String,
        /// The directories searched, in order.
        searched: Vec<String>,
    },
    /// A joint's `<mimic>` is invalid: unknown or fixed target, a fixed mimic joint, a
    /// non-finite multiplier/offset, or a cycle.
    #[error("joint `{joint}`: <mimic>: {reason}")]
    Mimic {
        /// The mimic joint.
        joint: String,
        /// What is wrong.
        reason: String,
    },
    /// A mesh file could not be read or gives no usable convex hull.
    #[error("link `{link}`: mesh `{path}`: {message}")]
    BadMesh {
        /// The link.
        link: String,
        /// The resolved path.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A shape has a non-positive or non-finite dimension.
    #[error("{what}: invalid shape ({message})")]
    InvalidShape {
        /// Which shape (link and index, or obstacle name).
        what: String,
        /// What is wrong.
        message: String,
    },
    /// A number is NaN or infinite.
    #[error("{what} is not finite")]
    NotFinite {
        /// Which value, e.g. `joint puma_joint2 origin` or `q[3]`.
        what: String,
    },
    /// A vector or matrix argument has the wrong size.
    #[error("{what}: expected length {expected}, got {got}")]
    WrongLength {
        /// Which argument.
        what: &'static str,
        /// Expected length (for matrices: number of columns).
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// A link name that the model does not have.
    #[error("unknown link `{name}`")]
    UnknownLink {
        /// The name asked for.
        name: String,
    },
    /// A joint name that the model does not have (or that is not actuated where an
    /// actuated joint is needed).
    #[error("unknown joint `{name}`")]
    UnknownJoint {
        /// The name asked for.
        name: String,
    },
    /// A link index out of range.
    #[error("link index {index} out of range (the model has {count} links)")]
    LinkIndex {
        /// The index given.
        index: usize,
        /// Number of links.
        count: usize,
    },
    /// `forward_kinematics` has not been run on this `RobotData` (or it failed).
    #[error("link poses are not computed: call forward_kinematics first")]
    KinematicsNotComputed,
    /// A setting is out of its valid range.
    #[error("setting `{name}`: {message}")]
    InvalidSetting {
        /// The setting.
        name: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The model lacks what an arm+hand helper needs (a named link or a joint chain).
    #[error("the model is not an arm + hand of the expected layout: {message}")]
    Layout {
        /// What is missing.
        message: String,
    },
    /// A robot description (`*.robot.toml`) is malformed or does not fit its URDF.
    #[error("robot description field `{field}`: {reason}")]
    Description {
        /// The offending field, e.g. `fingers[1].tip_link` or `mimic[0].leader`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
}

/// Checks that every value is finite; `what` names the value in the error.
pub(crate) fn check_finite(values: &[f64], what: impl FnOnce() -> String) -> Result<(), Error> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Error::NotFinite { what: what() })
    }
}
