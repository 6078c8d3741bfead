//! The scene's bodies as they collide: the object and the mesh obstacles get the model of
//! their true shape ([`crate::true_shape`]), recorded per body as a [`CollisionModel`].

use std::sync::Arc;

use grasp_core::Polyhedron;
use grasp_robot::World;
use nalgebra::Isometry3;

use crate::error::PlanError;
use crate::mesh::triangulate;
use crate::true_shape::{
    CollisionModel, Decomposition, DecompositionSettings, TriangleMesh, decompose,
};

/// The closed true mesh of a polyhedron (its frame): the true surface of an approximated
/// mesh, else its faces triangulated. `None` when the polyhedron is the hull stand-in of an
/// open mesh (there is no inside to model).
pub(crate) fn closed_mesh(poly: &Polyhedron) -> Option<TriangleMesh> {
    if poly.repair().stand_in.is_some() {
        return None;
    }
    Some(match poly.surface() {
        Some(s) => (
            s.vertices.clone(),
            s.triangles.iter().map(|t| t.map(|i| i as u32)).collect(),
        ),
        None => triangulate(poly),
    })
}

/// The object's collision model, from its polyhedron in its own frame: the decomposition of
/// its closed true mesh, or the stand-in hull of an open mesh.
pub(super) fn object_model(
    local: &Polyhedron,
    settings: &DecompositionSettings,
) -> Result<(CollisionModel, Option<Arc<Decomposition>>), PlanError> {
    let Some((vertices, triangles)) = closed_mesh(local) else {
        let reason = "open mesh: the repair could not close it, so it collides as its hull \
                      (concavities are filled)"
            .to_owned();
        return Ok((CollisionModel::Hull { reason }, None));
    };
    let d = decompose("object", &vertices, &triangles, settings)?;
    Ok((CollisionModel::of_decomposition(&d, settings), Some(d)))
}

/// Puts the object into `world` as the target: a convex object (one piece) as the hull of
/// its world-frame points, exactly as for the paper's convex objects; a non-convex one as
/// its pieces at `pose`.
pub(super) fn set_target(
    world: &mut World,
    world_object: &Polyhedron,
    pose: &Isometry3<f64>,
    decomposition: Option<&Decomposition>,
) -> Result<(), PlanError> {
    let invalid = |e: grasp_robot::Error| PlanError::InvalidScene {
        field: "object".into(),
        reason: e.to_string(),
    };
    match decomposition {
        Some(d) if !d.convex => world
            .set_target_convex_pieces("object", &d.pieces, *pose)
            .map_err(invalid),
        _ => {
            // Parry's hull: O(n log n) in the vertices, also for 10⁵-triangle scans.
            let points = world_object
                .surface()
                .map_or(world_object.vertices(), |s| s.vertices.as_slice());
            world
                .set_target_convex_hull("object", points, Isometry3::identity())
                .map_err(invalid)
        }
    }
}

/// Adds mesh obstacle `name` (`poly` in its own frame, at `pose`) to `world`: its hull when
/// the scene asks for `convex`, its pieces when its true mesh is closed, else its bare
/// triangles. Returns the model used.
pub(super) fn add_mesh_obstacle(
    world: &mut World,
    field: &str,
    name: &str,
    poly: &Polyhedron,
    pose: Isometry3<f64>,
    convex: bool,
    settings: &DecompositionSettings,
) -> Result<CollisionModel, PlanError> {
    let invalid = |e: grasp_robot::Error| PlanError::InvalidScene {
        field: field.to_owned(),
        reason: e.to_string(),
    };
    if convex {
        world
            .add_convex_hull(name, poly.vertices(), pose)
            .map_err(invalid)?;
        return Ok(CollisionModel::Hull {
            reason: "the scene asks for it (`convex = true`)".into(),
        });
    }
    if let Some((vertices, triangles)) = closed_mesh(poly) {
        let d = decompose(field, &vertices, &triangles, settings)?;
        world
            .add_convex_pieces(name, &d.pieces, pose)
            .map_err(invalid)?;
        return Ok(CollisionModel::of_decomposition(&d, settings));
    }
    // An open mesh: its true surface (a curved obstacle's triangles, not its facets).
    let (vertices, triangles) = match poly.surface() {
        Some(s) => (
            s.vertices.clone(),
            s.triangles.iter().map(|t| t.map(|i| i as u32)).collect(),
        ),
        None => triangulate(poly),
    };
    world
        .add_trimesh(name, &vertices, &triangles, pose)
        .map_err(invalid)?;
    Ok(CollisionModel::Trimesh {
        reason: "open mesh: no inside, so a link wholly inside it is not seen".into(),
    })
}
