//! Environment-aware candidates: objects resting on a table are planned on the parts of
//! their faces a fingertip can touch clear of the table, so no plan ends "blocked by an
//! obstacle … table" while side grasps exist; the report says what was cut. Checked
//! independently: every reported contact's fingertip sphere clears the table top (a plane
//! at a known height) by the feasibility clearance.

use grasp_rs::grasp_core::{MeshSettings, Polyhedron};
use grasp_rs::grasp_plan::objects::to_obj;
use grasp_rs::grasp_plan::plan::plan;
use grasp_rs::grasp_plan::report::{PlanReport, PlanStatus};
use grasp_rs::grasp_plan::scene::Scene;
use grasp_testkit::meshes::{TriMesh, capsule, cylinder, uv_sphere};
use grasp_testkit::{ScratchDir, asset};
use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng, rngs::StdRng};

/// Height of the table top in the scenes below (box of height 0.45 centred at 0.225).
const TABLE_TOP: f64 = 0.45;
/// Default `settings.feasibility.clearance` and the robot's tip radius are read from the
/// report; the object rests 1 mm above the table.
const OBJECT_Z: f64 = 0.451;

/// `poly` moved so that its lowest point is at z = 0 and its bounding box is centred in x, y.
fn resting(poly: &Polyhedron) -> Polyhedron {
    let v = poly.vertices();
    let lo = v
        .iter()
        .fold(Vector3::repeat(f64::MAX), |a, p| a.inf(&p.coords));
    let hi = v
        .iter()
        .fold(Vector3::repeat(f64::MIN), |a, p| a.sup(&p.coords));
    let shift = Vector3::new(-(lo.x + hi.x) / 2.0, -(lo.y + hi.y) / 2.0, -lo.z);
    poly.transformed(&nalgebra::Isometry3::translation(shift.x, shift.y, shift.z))
}

fn load(mesh: &TriMesh) -> Polyhedron {
    Polyhedron::from_triangle_soup(mesh.0.clone(), &mesh.1, &MeshSettings::default()).unwrap()
}

/// Plans `poly` resting on the table in front of the robot.
fn plan_on_table(dir: &ScratchDir, name: &str, poly: &Polyhedron) -> PlanReport {
    plan_on_table_with(dir, name, poly, true)
}

/// [`plan_on_table`] with `settings.search.reachable_regions` given.
fn plan_on_table_with(
    dir: &ScratchDir,
    name: &str,
    poly: &Polyhedron,
    regions: bool,
) -> PlanReport {
    let mesh = dir.join(format!("{name}.obj"));
    std::fs::write(&mesh, to_obj(&resting(poly), name)).unwrap();
    let text = format!(
        "[robot]\nurdf = {:?}\n[object]\nmesh = {:?}\n\
         pose = {{ position = [0.30, 0.62, {OBJECT_Z}] }}\nmu = 0.5\n\
         [[obstacles]]\nname = \"table\"\nbox = [1.0, 0.7, 0.45]\n\
         pose = {{ position = [0.30, 0.65, 0.225] }}\n\
         [settings.search]\nmax_candidates = 8\nreachable_regions = {regions}\n[settings.feasibility]\nmax_iterations = 100\n",
        asset("robots/puma560_salisbury.urdf").display().to_string(),
        mesh.display().to_string()
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    let scene = Scene::load(&path).unwrap();
    let tip = scene.tip_radius();
    let clearance = scene.file.settings.feasibility.clearance;
    let report = plan(&scene).unwrap().report;
    if let Some(g) = &report.stability {
        for c in &g.contacts {
            let centre = c.point + c.normal * tip;
            assert!(
                centre.z - tip - TABLE_TOP >= clearance - 1e-9,
                "{name}: fingertip on face {} is {:.2} mm above the table",
                c.face,
                (centre.z - tip - TABLE_TOP) * 1e3
            );
        }
    }
    report
}

fn blocked_by_table(r: &PlanReport) -> bool {
    r.reason
        .as_deref()
        .is_some_and(|s| s.contains("blocked") && s.contains("table"))
}

#[test]
fn objects_on_a_table_are_never_blocked_by_the_table() {
    let dir = ScratchDir::new("table-reachable");
    let objects = [
        ("box", Polyhedron::cuboid(0.05, 0.06, 0.06).unwrap()),
        ("cylinder", load(&cylinder(0.03, 0.06, 8))),
        ("capsule", load(&capsule(0.025, 0.04, 4, 8))),
        ("sphere", load(&uv_sphere(0.035, 6, 8))),
    ];
    for (name, poly) in &objects {
        let r = plan_on_table(&dir, name, poly);
        assert!(!blocked_by_table(&r), "{name}: {:?}", r.reason);
        assert_ne!(
            r.status,
            PlanStatus::NoStableGrasp,
            "{name}: {:?}",
            r.reason
        );
        let regions = &r.candidate_regions;
        // The bottom face touches the table: its region is dropped (or cut away).
        assert!(regions.faces_dropped >= 1, "{name}: {regions:?}");
        assert_eq!(regions.obstacles, ["table"], "{name}");
        assert!(
            regions.area_removed_m2 > 0.0 && regions.area_removed_m2 < regions.area_total_m2,
            "{name}: {regions:?}"
        );
        if *name == "box" {
            // The bottom is dropped; the four sides lose a band above the table.
            assert_eq!((regions.faces_dropped, regions.faces_clipped), (1, 4));
        }
    }
}

/// The convex hull of `n` random points near an ellipsoid of semi-axes 3–4.5 cm (seeded).
fn random_hull(rng: &mut StdRng, n: usize) -> Polyhedron {
    let axes = Vector3::new(
        rng.random_range(0.03..0.045),
        rng.random_range(0.03..0.045),
        rng.random_range(0.03..0.045),
    );
    let pts: Vec<Point3<f64>> = (0..n)
        .map(|_| {
            let z: f64 = rng.random_range(-1.0..1.0);
            let phi: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let s = (1.0 - z * z).sqrt() * rng.random_range(0.9..1.0);
            Point3::new(axes.x * s * phi.cos(), axes.y * s * phi.sin(), axes.z * z)
        })
        .collect();
    Polyhedron::convex_hull(&pts, &MeshSettings::default()).unwrap()
}

/// Hulls of 100–260 faces on the table: never blocked by the table with the reachable
/// regions; the statuses with and without them are printed (the report's numbers).
#[test]
fn hulls_of_100_to_260_faces_on_a_table_are_not_blocked_by_the_table() {
    let dir = ScratchDir::new("table-hulls");
    let mut rng = StdRng::seed_from_u64(2026);
    let count = 12;
    let (mut feasible, mut before_feasible, mut before_blocked) = (0, 0, 0);
    for k in 0..count {
        let n = rng.random_range(52..=132);
        let poly = random_hull(&mut rng, n);
        let name = format!("hull{k}");
        let r = plan_on_table(&dir, &name, &poly);
        assert!(!blocked_by_table(&r), "hull {k}: {:?}", r.reason);
        let regions = &r.candidate_regions;
        assert!(
            regions.faces_dropped + regions.faces_clipped >= 1,
            "{regions:?}"
        );
        let before = plan_on_table_with(&dir, &name, &poly, false);
        assert_eq!(before.candidate_regions, Default::default());
        eprintln!(
            "hull {k}: {} faces, {} ({:?}); whole faces: {} ({:?}); {regions:?}",
            poly.face_count(),
            r.status,
            r.reason,
            before.status,
            before.reason
        );
        feasible += usize::from(r.status == PlanStatus::Feasible);
        before_feasible += usize::from(before.status == PlanStatus::Feasible);
        before_blocked += usize::from(blocked_by_table(&before));
    }
    eprintln!(
        "{count} hulls on the table: {feasible} feasible with reachable regions; \
         whole faces: {before_feasible} feasible, {before_blocked} blocked by the table"
    );
    assert!(
        feasible >= before_feasible,
        "{feasible} < {before_feasible} feasible"
    );
}
