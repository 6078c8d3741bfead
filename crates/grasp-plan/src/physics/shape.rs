//! The object's body in the physics check: its true shape (`docs/design.md` §4.6). A
//! convex object is the convex hull of its vertices, as in the paper's examples; a
//! non-convex one is the same convex decomposition the planner collided with (a rapier
//! compound), with mass, centre of mass and inertia of the closed true mesh, not of the
//! pieces (which overlap and fill a little of the concavities).

use grasp_core::Polyhedron;
use nalgebra::Point3;

use crate::scene::{Scene, closed_mesh};
use crate::true_shape::{DecompositionSettings, TriangleMesh, decompose};

/// How the physics check models the object (world frame).
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectShape {
    /// The convex pieces (world frame); `None`: the convex hull of the vertices.
    pub pieces: Option<Vec<Vec<Point3<f64>>>>,
    /// The closed true mesh whose mass properties the body gets (with `pieces`).
    pub mass_mesh: Option<TriangleMesh>,
    /// What the report's `physics.shape` says.
    pub label: String,
}

impl ObjectShape {
    /// The convex hull of `object`'s vertices (the paper's convex objects).
    pub fn hull(reason: &str) -> Self {
        ObjectShape {
            pieces: None,
            mass_mesh: None,
            label: format!("convex hull of the vertices ({reason})"),
        }
    }

    /// The shape of the scene's object: the decomposition it collided with, placed at its
    /// pose.
    pub fn of_scene(scene: &Scene) -> Self {
        match (&scene.object_decomposition, closed_mesh(&scene.object)) {
            (Some(d), Some(mesh)) if !d.convex => {
                let pose = scene.object_pose;
                let pieces = d
                    .pieces
                    .iter()
                    .map(|p| p.iter().map(|v| pose * v).collect())
                    .collect();
                Self::decomposed(pieces, mesh)
            }
            (Some(_), _) => Self::hull("convex object"),
            (None, _) => Self::hull("open mesh: no inside"),
        }
    }

    /// The shape of `object` alone (world frame): its closed true mesh decomposed at the
    /// default settings (cached per mesh); the hull when it is convex or open, or when the
    /// decomposition fails (the label says why).
    pub fn of_polyhedron(object: &Polyhedron) -> Self {
        let Some((vertices, triangles)) = closed_mesh(object) else {
            return Self::hull("open mesh: no inside");
        };
        match decompose(
            "object",
            &vertices,
            &triangles,
            &DecompositionSettings::default(),
        ) {
            Ok(d) if d.convex => Self::hull("convex object"),
            Ok(d) => Self::decomposed(d.pieces.clone(), (vertices, triangles)),
            Err(e) => Self::hull(&format!("decomposition failed: {e}")),
        }
    }

    fn decomposed(pieces: Vec<Vec<Point3<f64>>>, mesh: TriangleMesh) -> Self {
        ObjectShape {
            label: format!(
                "convex decomposition ({} pieces); mass, centre of mass and inertia of the \
                 true mesh",
                pieces.len()
            ),
            pieces: Some(pieces),
            mass_mesh: Some(mesh),
        }
    }
}
