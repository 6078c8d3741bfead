//! The generated corpus of realistic meshes (`grasp_testkit::meshes::corpus`: tessellated
//! spheres, cylinders and capsules, superquadrics, a bottle, closed and open cups, a mug
//! with a handle, a washer, seams, slivers, a missing patch, noisy box and cylinder scans of
//! 10⁴ triangles; added last and not tuned on: a torus, a wine glass open at the top, a
//! 24 × 48 sphere), each written as STL and set on a table in front of the robot. Every one
//! plans to `feasible` or to one of the outcomes listed in [`EXPECTED_NOT_FEASIBLE`] with
//! its reason; every feasible report passes the independent re-check of `tests/common`
//! (from the scene rebuilt from the report) and an independent true-surface check here:
//! each contact within the deviation bound of the generated mesh (its own point–triangle
//! distance, not the planner's) and the line to the focus inside the friction cone about
//! the generated mesh's normal there.

mod common;

use common::true_triangles::triangle_distance;
use grasp_rs::grasp_plan::verify::recheck_configuration;
use grasp_rs::grasp_plan::{PlanStatus, Scene, plan};
use grasp_testkit::ScratchDir;
use grasp_testkit::meshes::{TriMesh, corpus, write_corpus_scene};
use nalgebra::{Point3, Vector3};
use serde_json::Value;

const MU: f64 = 0.6;

/// Corpus meshes that do not plan to `feasible` today, with a part of the reason they give.
/// A mesh listed here that becomes feasible passes the test all the same.
///
/// * `washer` (r 12–35 mm, 12 mm thick, lying flat): `admits a stable grasp`, the table's
///   cut. A fingertip (r = 1 cm) touching a vertical face of the rim or the hole at height
///   z has its centre at height z, which must be ≥ r + the 4 mm clearance = 14 mm above the
///   table — above the 12 mm rim: all 38 side facets lose their whole region (67 % of
///   the face area), the top face is left and one face admits no grasp. Not a planner
///   weakness: this hand cannot pick a flat washer up without touching the table.
///
/// The 24-sided cylinder (and its seams/slivers variants), the 16 × 32 sphere and capsule,
/// the open cup and the mug were listed before the per-edge margins (`docs/design.md`
/// §2.12): their 8–9 mm facets, inset by 4.5 mm on every edge, left no contact region;
/// the open cup and the mug (convex-hull stand-ins) now also keep their open mesh as the
/// true surface, so a contact on the hull's lid over the opening is refused and the lid is
/// out of the contact regions.
const EXPECTED_NOT_FEASIBLE: &[(&str, &str)] = &[("washer", "admits a stable grasp")];

/// The normal of the generated-mesh triangle that the line p + s·n meets nearest to p
/// (facing along n), solving p + s·n = a + u·(b − a) + w·(c − a) for (s, u, w) directly.
fn normal_under(
    p: &Point3<f64>,
    n: &Vector3<f64>,
    verts: &[Point3<f64>],
    tris: &[[usize; 3]],
) -> Option<Vector3<f64>> {
    let mut best: Option<(f64, Vector3<f64>)> = None;
    for t in tris {
        let [a, b, c] = t.map(|i| verts[i]);
        let nt = (b - a).cross(&(c - a)).normalize();
        if nt.dot(n) <= 0.0 {
            continue;
        }
        let m = nalgebra::Matrix3::from_columns(&[-n, b - a, c - a]);
        let Some(x) = m.lu().solve(&(p - a)) else {
            continue;
        };
        let (s, u, w) = (x[0], x[1], x[2]);
        let eps = 1e-9;
        if u >= -eps && w >= -eps && u + w <= 1.0 + eps && best.is_none_or(|(d, _)| s.abs() < d) {
            best = Some((s.abs(), nt));
        }
    }
    best.map(|(_, nt)| nt)
}

/// The independent true-surface check of a feasible report against the generated mesh
/// (moved to the object's pose): the closest point within the bound, and the line to the
/// focus inside the friction cone about the normal of the mesh under the contact (along its
/// face's normal).
fn check_on_generated_mesh(name: &str, mesh: &TriMesh, scene: &Scene, report: &Value) {
    let bound = report["surface_check"]["deviation_bound"].as_f64().unwrap();
    let focus = common::point3(&report["stability"]["focus"]);
    let verts: Vec<Point3<f64>> = mesh.0.iter().map(|v| scene.object_pose * v).collect();
    for c in report["stability"]["contacts"].as_array().unwrap() {
        let p = common::point3(&c["point"]);
        let d = mesh
            .1
            .iter()
            .map(|t| triangle_distance(&p, t.map(|i| verts[i])))
            .fold(f64::INFINITY, f64::min);
        let face = scene
            .object
            .face(c["face"].as_u64().unwrap() as usize)
            .unwrap();
        let n = normal_under(&p, &face.normal, &verts, &mesh.1)
            .unwrap_or_else(|| panic!("{name}: no mesh under the contact"));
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
    let only = std::env::var("CORPUS_ONLY").ok();
    for (name, mesh) in corpus() {
        if only
            .as_ref()
            .is_some_and(|o| !o.split(',').any(|n| n == name))
        {
            continue;
        }
        let mut text = write_corpus_scene(dir.path(), &urdf, name, &mesh, MU).unwrap();
        if std::env::var("CORPUS_UNIFORM_MARGIN").is_ok() {
            // Diagnostics: the uniform edge margin of the previous planner.
            text.push_str("\n[settings.stability]\nuniform_edge_margin = true\n");
        }
        let scene =
            Scene::from_text(&text, false, dir.path()).unwrap_or_else(|e| panic!("{name}: {e}"));
        let facets = scene.object.face_count();
        let approx = scene.object.approximation().is_some();
        let (status, reason) = match plan(&scene) {
            Err(e) => ("refused".to_owned(), e.to_string()),
            Ok(p) => {
                let json = serde_json::to_value(&p.report).unwrap();
                if std::env::var("CORPUS_DEBUG").is_ok() {
                    eprintln!(
                        "{}\n{}",
                        json["surface_check"], json["stability"]["contacts"]
                    );
                }
                common::check_required_keys(&json);
                // The ranking's tolerance is the approximation's deviation bound, and
                // exact (0) on exact faces.
                let tolerance = scene
                    .object
                    .approximation()
                    .map_or(0.0, |a| a.deviation_bound);
                assert_eq!(p.report.ranking_tolerance_m, tolerance, "{name}");
                assert_eq!(approx, p.report.ranking_tolerance_m > 0.0, "{name}");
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
                let t = &p.report.timings;
                eprintln!(
                    "{name}: planned in {:.0} ms (stability {:.0} ms, feasibility {:.0} ms)",
                    t.total_ms, t.stability_ms, t.feasibility_ms
                );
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
    if only.is_none() {
        // Issue target: ≥ 95 % of the table scenes feasible.
        assert!(
            100 * feasible >= 95 * outcomes.len(),
            "{feasible} of {} feasible",
            outcomes.len()
        );
    }
}
