//! The generated corpus of realistic meshes (`grasp_testkit::meshes::corpus`: tessellated
//! spheres, cylinders and capsules, superquadrics, a bottle, closed and open cups, a mug
//! with a handle, a washer, seams, slivers, a missing patch, noisy box and cylinder scans of
//! 10⁴ triangles), each written as STL and set on a table in front of the robot. Every one
//! plans to `feasible` or to one of the outcomes listed in [`EXPECTED_NOT_FEASIBLE`] with
//! its reason; every feasible report passes the independent re-check of `tests/common`
//! (from the scene rebuilt from the report) and an independent true-surface check here:
//! each contact within the deviation bound of the generated mesh (its own point–triangle
//! distance, not the planner's) and the line to the focus inside the friction cone about
//! the generated mesh's normal there.

mod common;

use grasp_rs::grasp_plan::verify::recheck_configuration;
use grasp_rs::grasp_plan::{PlanStatus, Scene, plan};
use grasp_testkit::ScratchDir;
use grasp_testkit::meshes::{TriMesh, corpus, corpus_scene_toml, write_binary_stl};
use nalgebra::{Point3, Vector3};
use serde_json::Value;

const MU: f64 = 0.6;

/// Corpus meshes that do not plan to `feasible`, with a part of the reason they give.
const EXPECTED_NOT_FEASIBLE: &[(&str, &str)] = &[];

/// Distance from `p` to triangle abc and the triangle's unit normal: the foot of the
/// perpendicular when it falls inside (barycentric test), else the nearest edge point.
fn triangle_distance(p: &Point3<f64>, t: [Point3<f64>; 3]) -> (f64, Vector3<f64>) {
    let [a, b, c] = t;
    let n = (b - a).cross(&(c - a)).normalize();
    let h = n.dot(&(p - a));
    let foot = p - n * h;
    let inside = [(a, b), (b, c), (c, a)]
        .iter()
        .all(|(u, v)| (v - u).cross(&(foot - u)).dot(&n) >= 0.0);
    if inside {
        return (h.abs(), n);
    }
    let seg = |u: Point3<f64>, v: Point3<f64>| {
        let s = ((p - u).dot(&(v - u)) / (v - u).norm_squared()).clamp(0.0, 1.0);
        (p - (u + (v - u) * s)).norm()
    };
    (seg(a, b).min(seg(b, c)).min(seg(c, a)), n)
}

/// The independent true-surface check of a feasible report against the generated mesh
/// (moved to the object's pose).
fn check_on_generated_mesh(name: &str, mesh: &TriMesh, scene: &Scene, report: &Value) {
    let bound = report["surface_check"]["deviation_bound"].as_f64().unwrap();
    let focus = common::point3(&report["stability"]["focus"]);
    let verts: Vec<Point3<f64>> = mesh.0.iter().map(|v| scene.object_pose * v).collect();
    for c in report["stability"]["contacts"].as_array().unwrap() {
        let p = common::point3(&c["point"]);
        let (d, n) = mesh
            .1
            .iter()
            .map(|t| triangle_distance(&p, t.map(|i| verts[i])))
            .min_by(|x, y| x.0.total_cmp(&y.0))
            .unwrap();
        // f32 STL rounding of the mesh adds < 1 µm.
        assert!(
            d <= bound + 1e-6,
            "{name}: contact {d} m from the mesh (bound {bound})"
        );
        let to_focus = (focus - p).normalize();
        let angle = to_focus.dot(&-n).clamp(-1.0, 1.0).acos();
        assert!(
            angle <= MU.atan() + 1e-9,
            "{name}: contact force {:.2}° off the true normal (cone {:.2}°)",
            angle.to_degrees(),
            MU.atan().to_degrees()
        );
    }
}

#[test]
fn every_corpus_mesh_on_a_table_plans_or_says_why() {
    let dir = ScratchDir::new("corpus");
    let urdf = grasp_testkit::asset("robots/puma560_salisbury.urdf");
    let mut outcomes = Vec::new();
    for (name, mesh) in corpus() {
        let path = dir.join(format!("{name}.stl"));
        write_binary_stl(&path, &mesh.0, &mesh.1).unwrap();
        let min_z = mesh
            .0
            .iter()
            .map(|v| v.z as f32 as f64)
            .fold(f64::INFINITY, f64::min);
        let text = corpus_scene_toml(&urdf, &path, min_z, MU);
        let scene =
            Scene::from_text(&text, false, dir.path()).unwrap_or_else(|e| panic!("{name}: {e}"));
        let facets = scene.object.face_count();
        let approx = scene.object.approximation().is_some();
        let (status, reason) = match plan(&scene) {
            Err(e) => ("refused".to_owned(), e.to_string()),
            Ok(p) => {
                let json = serde_json::to_value(&p.report).unwrap();
                common::check_required_keys(&json);
                if p.report.status == PlanStatus::Feasible {
                    assert_eq!(json["surface_check"]["passed"], true, "{name}");
                    let rebuilt = common::recheck_feasible(&json);
                    let redone = recheck_configuration(&rebuilt, &p.report).unwrap().unwrap();
                    let surface = redone
                        .surface
                        .expect("the re-check redoes the surface check");
                    assert!(surface.passed, "{name}: {}", redone.summary);
                    assert_eq!(Some(&surface), p.report.surface_check.as_ref(), "{name}");
                    check_on_generated_mesh(name, &mesh, &rebuilt, &json);
                }
                (
                    p.report.status.to_string(),
                    p.report.reason.clone().unwrap_or_default(),
                )
            }
        };
        eprintln!(
            "{name:24} {:6} tris {facets:4} faces approx={approx:5} {status}: {reason}",
            mesh.1.len()
        );
        outcomes.push((name, status, reason));
    }
    for (name, status, reason) in &outcomes {
        if status == "feasible" {
            continue;
        }
        let expected = EXPECTED_NOT_FEASIBLE.iter().find(|(n, _)| n == name);
        assert!(
            expected.is_some_and(|(_, why)| reason.contains(why)),
            "{name}: {status}: {reason}"
        );
    }
    let feasible = outcomes.iter().filter(|o| o.1 == "feasible").count();
    eprintln!("{feasible} of {} feasible", outcomes.len());
}
