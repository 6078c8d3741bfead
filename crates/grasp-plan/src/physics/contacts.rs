//! The contacts of the physics check: the planned ones it is given ([`PhysicsContact`]) and
//! the ones rapier's solver reports between the object and the fingertips
//! ([`SimContact`]).

use grasp_core::StableGrasp;
use nalgebra::{Point3, Vector3};
use rapier3d_f64::prelude::*;

use super::world::from_rapier;

/// One planned contact as the physics check needs it (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhysicsContact {
    /// Contact point on the object (m).
    pub point: Point3<f64>,
    /// Outward unit normal of the contacted face.
    pub normal: Vector3<f64>,
    /// Unit direction of the finger's force on the object (toward the focus).
    pub force_direction: Vector3<f64>,
    /// Planned equilibrium magnitude (the three sum to 1; only ratios matter).
    pub force_magnitude: f64,
}

impl PhysicsContact {
    /// The three contacts of a stable grasp.
    pub fn from_grasp(grasp: &StableGrasp) -> [PhysicsContact; 3] {
        grasp.contacts.each_ref().map(|c| PhysicsContact {
            point: c.point,
            normal: c.normal,
            force_direction: c.force_direction,
            force_magnitude: c.force_magnitude,
        })
    }
}

/// One fingertip–object contact point as rapier's solver saw it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimContact {
    /// Fingertip index (0–2).
    pub tip: usize,
    /// Contact point on the object's surface (world, m).
    pub point: Point3<f64>,
    /// Outward unit normal of the object at the contact (world).
    pub normal: Vector3<f64>,
    /// Force of the fingertip on the object (N): the normal impulse over the step, plus the
    /// friction impulse (rapier stores the last substep's friction in world space; it is
    /// scaled by the ratio of the step's normal impulse to the last substep's).
    pub force: Vector3<f64>,
    /// Signed distance between the surfaces (m; negative = penetration).
    pub distance_m: f64,
}

/// The solver's contacts between the object and each fingertip (see [`SimContact`]).
pub(super) fn collect_contacts(
    world: &PhysicsWorld,
    object: ColliderHandle,
    tips: &[ColliderHandle; 3],
    dt: f64,
    out: &mut Vec<SimContact>,
) {
    out.clear();
    for (i, tip) in tips.iter().enumerate() {
        let Some(pair) = world.narrow_phase.contact_pair(object, *tip) else {
            continue;
        };
        let PairContacts::Rigid(rigid) = &pair.contacts else {
            continue;
        };
        // `normal` points out of collider1; impulses act on collider1's body.
        let object_first = pair.collider1 == object;
        let Some(c1) = world.colliders.get(pair.collider1) else {
            continue;
        };
        let Some(c2) = world.colliders.get(pair.collider2) else {
            continue;
        };
        for m in rigid.solver_manifolds() {
            if m.data.solver_contacts.is_empty() {
                continue;
            }
            let n1 = from_rapier(m.data.normal);
            for p in &m.points {
                let (on_object, normal) = if object_first {
                    (c1.position().transform_point(p.local_p1), n1)
                } else {
                    (c2.position().transform_point(p.local_p2), -n1)
                };
                let ratio = if p.data.warmstart_impulse.abs() > 1e-15 {
                    p.data.impulse / p.data.warmstart_impulse
                } else {
                    0.0
                };
                let on_first =
                    -p.data.impulse * n1 + ratio * from_rapier(p.data.warmstart_tangent_world);
                let force = if object_first { on_first } else { -on_first } / dt;
                out.push(SimContact {
                    tip: i,
                    point: Point3::from(from_rapier(on_object)),
                    normal,
                    force,
                    distance_m: p.dist,
                });
            }
        }
    }
}
