//! The error type of `grasp-core`: input that is wrong. Outcomes such as "no stable grasp
//! for this triple" are results, never errors.

use std::path::PathBuf;

/// Everything that can be wrong with the input to `grasp-core`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A coordinate or parameter is NaN or infinite.
    #[error("{what} is not finite")]
    NotFinite {
        /// Which value (e.g. `vertex 3`, `mu`).
        what: String,
    },
    /// A parameter or setting is outside its valid range (quality module).
    #[error("{name}: {reason}")]
    InvalidParameter {
        /// Which parameter or setting field (e.g. `mu`, `QualitySettings::cone_edges`,
        /// `contacts[2].normal`).
        name: String,
        /// Why it is invalid.
        reason: String,
    },
    /// A polyhedron needs at least 4 (referenced) vertices.
    #[error("a polyhedron needs at least 4 vertices, got {count}")]
    TooFewVertices {
        /// Number of vertices given (after dropping unreferenced ones).
        count: usize,
    },
    /// A closed polyhedron with planar faces has at least 4 faces.
    #[error("a closed polyhedron needs at least 4 planar faces, got {count}")]
    TooFewFaces {
        /// Number of faces after merging.
        count: usize,
    },
    /// A face (or triangle) refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {index}, but there are only {vertex_count} vertices")]
    VertexIndexOutOfRange {
        /// Face (or input triangle) index.
        face: usize,
        /// The offending vertex index.
        index: usize,
        /// Number of vertices.
        vertex_count: usize,
    },
    /// A face has fewer than 3 distinct vertices or repeats a vertex.
    #[error("face {face} is not a simple polygon: {reason}")]
    BadFaceLoop {
        /// Face (or input triangle) index.
        face: usize,
        /// What is wrong with its vertex loop.
        reason: String,
    },
    /// A face (or input triangle) has zero area.
    #[error("face {face} has zero area ({area:e})")]
    ZeroAreaFace {
        /// Face (or input triangle) index.
        face: usize,
        /// Its area.
        area: f64,
    },
    /// A face's vertices do not lie in one plane.
    #[error("face {face} is not planar: a vertex is {deviation:e} from its plane")]
    NonPlanarFace {
        /// Face index.
        face: usize,
        /// Largest distance of a vertex from the face's best plane.
        deviation: f64,
    },
    /// A directed edge has no opposite edge: the mesh is not closed.
    #[error("the mesh is open: edge ({}, {}) of face {face} has no neighbouring face", edge.0, edge.1)]
    OpenMesh {
        /// The edge as (from, to) vertex indices.
        edge: (usize, usize),
        /// The face that has it.
        face: usize,
    },
    /// Two faces traverse a shared edge in the same direction.
    #[error(
        "inconsistent orientation: faces {} and {} both traverse edge ({}, {}) in the same direction",
        faces.0, faces.1, edge.0, edge.1
    )]
    InconsistentOrientation {
        /// The edge as (from, to) vertex indices.
        edge: (usize, usize),
        /// The two faces.
        faces: (usize, usize),
    },
    /// An edge is shared by more than two faces.
    #[error("non-manifold edge ({}, {}): shared by more than two faces", edge.0, edge.1)]
    NonManifoldEdge {
        /// The edge as vertex indices.
        edge: (usize, usize),
    },
    /// A merged face has a hole or touches itself (not a simple polygon).
    #[error("merged face {face} is not a simple polygon (hole or pinched boundary)")]
    FaceWithHole {
        /// Merged face index.
        face: usize,
    },
    /// The enclosed volume is (numerically) zero.
    #[error("the polyhedron encloses no volume ({volume:e})")]
    ZeroVolume {
        /// The signed volume.
        volume: f64,
    },
    /// The points span less than three dimensions: no 3-D convex hull.
    #[error("convex hull: the {count} points are coplanar, collinear or coincident")]
    DegenerateHull {
        /// Number of points given.
        count: usize,
    },
    /// A mesh file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A mesh file could not be parsed.
    #[error("cannot parse {}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// What the parser said.
        message: String,
    },
    /// The mesh file extension is not `.obj` or `.stl`.
    #[error("unsupported mesh format {} (expected .obj or .stl)", path.display())]
    UnsupportedFormat {
        /// The file.
        path: PathBuf,
    },
    /// A face index of a grasp is out of range or repeated.
    #[error("face index {face} is invalid: {reason}")]
    InvalidFace {
        /// The offending index.
        face: usize,
        /// Why (out of range, repeated).
        reason: String,
    },
    /// The object has more faces than triple ranking accepts (its cost is cubic in the
    /// face count).
    #[error(
        "the object has {faces} faces, more than the {limit} that triple ranking accepts \
         (StabilitySettings::max_rank_faces); name the face triple or simplify the mesh"
    )]
    TooManyFaces {
        /// Faces of the object (after merging coplanar triangles).
        faces: usize,
        /// The limit in force.
        limit: usize,
    },
    /// A setting is outside its valid range.
    #[error("invalid setting {field}: {reason}")]
    InvalidSetting {
        /// Struct and field, e.g. `StabilitySettings::rank_tolerance`.
        field: String,
        /// Why it is invalid.
        reason: String,
    },
}
