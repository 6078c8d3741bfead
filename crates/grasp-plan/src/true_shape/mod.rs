//! The true shape of the object and of mesh obstacles, for collision and physics (beyond
//! the paper, whose objects are convex; `docs/design.md` §4.6).
//!
//! A **closed** mesh collides as a convex decomposition of its true triangles
//! ([`decompose`]): each piece is convex, so a link inside the solid has a penetration depth
//! along which the spring iteration (eq. 2–5) pushes it out, and the reachable-contact clip
//! has a separating half-space per piece. A mesh whose convex hull lies within
//! [`DecompositionSettings::convex_tolerance`] of it is convex: one piece, its hull (so a
//! convex object plans exactly as before). An **open** mesh has no inside: the object
//! collides as the hull of its stand-in, an obstacle as its bare triangles, and the report
//! says so ([`CollisionModel`]).
//!
//! Why pieces and not parry's `TriMesh` with pseudo-normals: a triangle mesh answers a
//! penetration with the nearest triangle only, so a link deep inside a closed mesh, or
//! touching two walls of a groove, gets no usable push direction; convex pieces give the
//! depth and normal of each overlap directly (parry's GJK/EPA), which is what eq. 2–5 need.
//! Measured in `benches/` (`true_shape`): a query against a 20-piece decomposition costs a
//! few hull queries (AABB prefilter per piece).

mod decompose;

use serde::{Deserialize, Serialize};

pub use decompose::{Decomposition, DecompositionSettings, decompose, decompose_uncached};

/// A triangle mesh: vertices and counter-clockwise (from outside) index triples.
pub type TriangleMesh = (Vec<nalgebra::Point3<f64>>, Vec<[u32; 3]>);

/// How a body of the scene collides, as recorded in the report (`scene.object_collision`,
/// `scene.obstacle_collision[i]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum CollisionModel {
    /// A box, sphere or cylinder: exact.
    Primitive,
    /// The convex hull of the mesh, and why (an open mesh the repair could not close, or
    /// an obstacle the scene asked to be convex).
    Hull {
        /// Why the hull stands in for the true shape.
        reason: String,
    },
    /// A convex decomposition of the closed true mesh.
    Decomposition {
        /// Number of convex pieces.
        pieces: usize,
        /// The settings it was computed with (it is deterministic from these and the mesh).
        settings: DecompositionSettings,
        /// The largest distance (m) by which the pieces' surfaces leave the true solid,
        /// sampled at every piece triangle's edge midpoints and centroid: how far
        /// the pieces fill space the object does not have (0 for an exact fit).
        max_deviation_m: f64,
        /// Total volume of the pieces over the volume of the true mesh (1: exact; above 1:
        /// overlap or filled concavities; below 1: parts the pieces miss).
        volume_ratio: f64,
        /// Pieces that are the hull of their voxels because their exact hull failed (not
        /// written when 0).
        #[serde(default, skip_serializing_if = "is_zero")]
        voxel_hull_pieces: usize,
        /// V-HACD parts left out because neither hull could be built (not written when 0).
        #[serde(default, skip_serializing_if = "is_zero")]
        dropped_pieces: usize,
        /// The resolution V-HACD ran at when it failed at `settings.resolution` (it then
        /// tries one and three cells finer); not written otherwise.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        retried_resolution: Option<u32>,
    },
    /// The bare triangles of an open mesh obstacle: a surface with no inside (a link wholly
    /// inside it is not seen).
    Trimesh {
        /// Why no solid model is used.
        reason: String,
    },
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

impl CollisionModel {
    /// The model of a decomposition computed with `settings`.
    pub fn of_decomposition(d: &Decomposition, settings: &DecompositionSettings) -> Self {
        CollisionModel::Decomposition {
            pieces: d.pieces.len(),
            settings: *settings,
            max_deviation_m: d.max_deviation,
            volume_ratio: d.volume_ratio,
            voxel_hull_pieces: d.voxel_hull_pieces,
            dropped_pieces: d.dropped_pieces,
            retried_resolution: (d.resolution_used != settings.resolution)
                .then_some(d.resolution_used),
        }
    }

    /// Number of convex pieces (`None` for other models).
    pub fn piece_count(&self) -> Option<usize> {
        match self {
            CollisionModel::Decomposition { pieces, .. } => Some(*pieces),
            _ => None,
        }
    }
}
