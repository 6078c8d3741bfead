//! The independent re-check of a feasible plan against the generated true triangles (not
//! the planner's convex pieces or hull): fingertip spheres outside the solid and no deeper
//! into it than the contact allows, and a fresh collision query of the final configuration
//! against the true triangles as a surface, with no link origin inside the solid.

use grasp_rs::grasp_plan::Scene;
use grasp_rs::grasp_robot::collision::{CollisionChecker, CollisionSettings, TipContact};
use grasp_rs::grasp_robot::{RobotData, RobotModel, World, forward_kinematics};
use nalgebra::{Isometry3, Point3, Vector3};
use serde_json::Value;

use super::{point3, vec3};

/// Distance from `p` to triangle abc: the foot of the perpendicular when it falls inside
/// (barycentric test), else the nearest edge point.
pub fn triangle_distance(p: &Point3<f64>, t: [Point3<f64>; 3]) -> f64 {
    let [a, b, c] = t;
    let n = (b - a).cross(&(c - a)).normalize();
    let h = n.dot(&(p - a));
    let foot = p - n * h;
    let inside = [(a, b), (b, c), (c, a)]
        .iter()
        .all(|(u, v)| (v - u).cross(&(foot - u)).dot(&n) >= 0.0);
    if inside {
        return h.abs();
    }
    let seg = |u: Point3<f64>, v: Point3<f64>| {
        let s = ((p - u).dot(&(v - u)) / (v - u).norm_squared()).clamp(0.0, 1.0);
        (p - (u + (v - u) * s)).norm()
    };
    seg(a, b).min(seg(b, c)).min(seg(c, a))
}

/// Whether `p` lies inside the closed mesh: the parity of the crossings of a ray from `p`
/// along a fixed skew direction (Möller–Trumbore).
pub fn inside_solid(p: &Point3<f64>, verts: &[Point3<f64>], tris: &[[usize; 3]]) -> bool {
    let d = Vector3::new(0.5377, 0.2131, 0.8157).normalize();
    let mut crossings = 0;
    for t in tris {
        let [a, b, c] = t.map(|i| verts[i]);
        let (e1, e2) = (b - a, c - a);
        let h = d.cross(&e2);
        let det = e1.dot(&h);
        if det.abs() < 1e-15 {
            continue;
        }
        let s = p - a;
        let u = s.dot(&h) / det;
        let q = s.cross(&e1);
        let v = d.dot(&q) / det;
        let along = e2.dot(&q) / det;
        if u >= 0.0 && v >= 0.0 && u + v <= 1.0 && along > 0.0 {
            crossings += 1;
        }
    }
    crossings % 2 == 1
}

/// The re-check; `verts` are the generated mesh's vertices in the world frame. `closed`:
/// whether the mesh bounds a solid (inside tests apply).
pub fn recheck_on_true_triangles(
    name: &str,
    scene: &Scene,
    report: &Value,
    verts: &[Point3<f64>],
    tris: &[[usize; 3]],
    closed: bool,
) {
    let r = scene.tip_radius();
    let bound = report["surface_check"]["deviation_bound"]
        .as_f64()
        .unwrap_or(0.0);
    let contacts = report["stability"]["contacts"].as_array().unwrap();
    for (k, c) in contacts.iter().enumerate() {
        let centre = point3(&c["point"]) + vec3(&c["normal"]) * r;
        let gap = tris
            .iter()
            .map(|t| triangle_distance(&centre, t.map(|i| verts[i])))
            .fold(f64::INFINITY, f64::min);
        // The contact is within the bound of the true surface; STL rounding adds < 1 µm.
        assert!(
            gap >= r - bound - 1e-4,
            "{name}: fingertip {k} goes {:.2} mm into the object",
            (r - gap) * 1e3
        );
        assert!(
            !(closed && inside_solid(&centre, verts, tris)),
            "{name}: fingertip {k}'s centre is inside the object"
        );
    }
    let model = RobotModel::from_urdf_str(&scene.urdf_text).unwrap();
    let q = super::joint_values(report);
    let mut data = RobotData::new(&model);
    data.set_base_pose(scene.base_pose);
    forward_kinematics(&model, &mut data, &q).unwrap();
    let triangles: Vec<[u32; 3]> = tris.iter().map(|t| t.map(|i| i as u32)).collect();
    let mut world = World::new();
    world
        .set_target_trimesh("true triangles", verts, &triangles, Isometry3::identity())
        .unwrap();
    let rules: Vec<TipContact> = contacts
        .iter()
        .enumerate()
        .map(|(k, c)| TipContact {
            link: model
                .link_index(report["fingertip_links"][k].as_str().unwrap())
                .unwrap(),
            point: point3(&c["point"]),
            tolerance: 0.003,
        })
        .collect();
    let mut checker = CollisionChecker::new(&model, &CollisionSettings::default()).unwrap();
    checker.set_tip_contacts(&model, &rules).unwrap();
    let mut found = Vec::new();
    checker
        .query(&model, &mut data, &world, &mut found)
        .unwrap();
    let hits: Vec<String> = found
        .iter()
        .filter(|p| p.is_collision())
        .map(|p| format!("{} {:.2} mm", model.links()[p.link].name, p.depth() * 1e3))
        .collect();
    assert!(
        hits.is_empty(),
        "{name}: links cross the true surface: {hits:?}"
    );
    if closed {
        for (i, link) in model.links().iter().enumerate() {
            let origin = Point3::from(data.link_pose(i).translation.vector);
            assert!(
                !inside_solid(&origin, verts, tris),
                "{name}: link {} has its origin inside the object",
                link.name
            );
        }
    }
}
