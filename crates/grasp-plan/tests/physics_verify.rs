//! Physics check of planned grasps (issue 9): stable grasps hold in rapier; the same grasps
//! fail with too little simulated friction; pushes outside the friction cones fail.

use grasp_core::{Polyhedron, StabilitySettings, rank_triples};
use grasp_plan::objects::{ObjectKind, generate_objects};
use grasp_plan::physics::{PhysicsContact, PhysicsSettings, PhysicsVerification, verify_physics};
use nalgebra::{Point3, Vector3};

const MU: f64 = 0.5;
const TIP_RADIUS: f64 = 0.01;

fn best_grasp(poly: &Polyhedron, mu: f64) -> [PhysicsContact; 3] {
    let grasps = rank_triples(poly, mu, &StabilitySettings::default(), 1).expect("rank");
    PhysicsContact::from_grasp(grasps.first().expect("a stable grasp"))
}

fn check(
    poly: &Polyhedron,
    c: &[PhysicsContact],
    mu: f64,
    s: &PhysicsSettings,
) -> PhysicsVerification {
    verify_physics(poly, c, mu, TIP_RADIUS, s).expect("valid input")
}

fn objects_of_each_kind() -> Vec<(String, Polyhedron)> {
    let objs = generate_objects(9, 7).expect("objects");
    let mut out = vec![(
        "cuboid".to_owned(),
        Polyhedron::cuboid(0.08, 0.06, 0.1).expect("cuboid"),
    )];
    // Random convex polyhedra are not included: about half of their best grasps fail in
    // this simulation (see `sweep_generated_objects`), an open problem of the model.
    for kind in [ObjectKind::Box, ObjectKind::Prism] {
        out.extend(
            objs.iter()
                .filter(|o| o.kind == kind)
                .take(2)
                .map(|o| (o.name.clone(), o.polyhedron.clone())),
        );
    }
    out
}

#[test]
fn stable_grasps_of_boxes_and_prisms_hold() {
    let s = PhysicsSettings::default();
    for (name, poly) in objects_of_each_kind() {
        let c = best_grasp(&poly, MU);
        let v = check(&poly, &c, MU, &s);
        assert!(v.passed, "{name}: {}", v.summary());
        assert_eq!(v.disturbances.len(), 6);
        assert_eq!(v.steps, 3250);
        assert!((v.simulated_s - 6.5).abs() < 1e-9);
        assert!(v.push_forces_n.iter().all(|f| *f > 0.0));
    }
}

#[test]
fn the_same_grasps_fail_with_a_fifth_of_the_planned_friction() {
    let s = PhysicsSettings::default().with_friction_scale(0.2);
    for (name, poly) in objects_of_each_kind() {
        let c = best_grasp(&poly, MU);
        let v = check(&poly, &c, MU, &s);
        assert!(!v.passed, "{name}: passed with μ/5: {}", v.summary());
        assert!((v.mu_simulated - 0.1).abs() < 1e-12);
    }
}

/// Three contacts on a 10 cm cube in the plane z = 0.05: two on the ±x faces near the
/// bottom (y = −0.04), one on the +y face, forces toward the focus (0, 0, 0.05). The side
/// forces make 38.7° with their normals: inside the cone for μ = 1 (45°), outside for
/// μ = 0.5 (26.6°). Magnitudes from planar equilibrium: m₁ = m₂, m₃ = 1.25 m₁.
fn cube_with_steep_contacts() -> (Polyhedron, Vec<PhysicsContact>) {
    let cube = Polyhedron::cuboid(0.1, 0.1, 0.1).expect("cube");
    let c = cube.centroid();
    let z = c.z;
    let focus = Point3::new(c.x, c.y, z);
    let p = [
        Point3::new(c.x - 0.05, c.y - 0.04, z),
        Point3::new(c.x + 0.05, c.y - 0.04, z),
        Point3::new(c.x, c.y + 0.05, z),
    ];
    let n = [-Vector3::x(), Vector3::x(), Vector3::y()];
    let m3 = 2.0 * 0.04 / 0.05_f64.hypot(0.04);
    let m = [1.0 / (2.0 + m3), 1.0 / (2.0 + m3), m3 / (2.0 + m3)];
    let contacts = (0..3)
        .map(|i| PhysicsContact {
            point: p[i],
            normal: n[i],
            force_direction: (focus - p[i]).normalize(),
            force_magnitude: m[i],
        })
        .collect();
    (cube, contacts)
}

#[test]
fn contacts_outside_their_friction_cones_fail() {
    let (cube, contacts) = cube_with_steep_contacts();
    // Sanity of the construction: equilibrium of the pushes.
    let sum: Vector3<f64> = contacts
        .iter()
        .map(|c| c.force_magnitude * c.force_direction)
        .sum();
    assert!(sum.norm() < 1e-12);
    let s = PhysicsSettings::default();
    let inside = check(&cube, &contacts, 1.0, &s);
    assert!(
        inside.passed,
        "μ = 1 (inside the cones): {}",
        inside.summary()
    );
    let outside = check(&cube, &contacts, 0.5, &s);
    assert!(
        !outside.passed,
        "μ = 0.5 (outside the cones): {}",
        outside.summary()
    );
}

#[test]
fn contacts_and_mu_round_trip_through_the_stability_json() {
    let poly = Polyhedron::cuboid(0.08, 0.06, 0.1).expect("cuboid");
    let g = rank_triples(&poly, MU, &StabilitySettings::default(), 1).expect("rank");
    let (c, mu) = PhysicsContact::from_stability_json(&g[0].to_json_value()).expect("json");
    assert_eq!(mu, MU);
    assert_eq!(c.as_slice(), PhysicsContact::from_grasp(&g[0]).as_slice());
}

#[test]
fn invalid_settings_and_input_are_errors() {
    let poly = Polyhedron::cuboid(0.08, 0.06, 0.1).expect("cuboid");
    let c = best_grasp(&poly, MU);
    let s = PhysicsSettings {
        density: 0.0,
        ..PhysicsSettings::default()
    };
    let e = verify_physics(&poly, &c, MU, TIP_RADIUS, &s).unwrap_err();
    assert!(e.to_string().contains("physics.density"), "{e}");
    let s = PhysicsSettings {
        dt: 0.5,
        ..PhysicsSettings::default()
    };
    assert!(s.validate().unwrap_err().to_string().contains("physics.dt"));
    let s = PhysicsSettings::default();
    let e = verify_physics(&poly, &c[..2], MU, TIP_RADIUS, &s).unwrap_err();
    assert!(e.to_string().contains("contacts"), "{e}");
    let e = verify_physics(&poly, &c, MU, -1.0, &s).unwrap_err();
    assert!(e.to_string().contains("tip_radius"), "{e}");
}

/// The sweep of the issue: the best analytically stable grasp of each of `N` generated
/// objects, verified in simulation. Run once with
/// `cargo test --release -p grasp-plan --test physics_verify -- --ignored --nocapture`.
#[test]
#[ignore = "sweep over 100 objects; run explicitly and report"]
fn sweep_generated_objects() {
    let n = 100;
    let s = PhysicsSettings::default();
    let objs = generate_objects(n, 2026).expect("objects");
    let (mut stable, mut passed) = (0, 0);
    let mut per_kind = std::collections::BTreeMap::new();
    let start = std::time::Instant::now();
    for o in &objs {
        let Ok(g) = rank_triples(&o.polyhedron, MU, &StabilitySettings::default(), 1) else {
            continue;
        };
        let Some(g) = g.first() else { continue };
        stable += 1;
        let v = check(&o.polyhedron, &PhysicsContact::from_grasp(g), MU, &s);
        *per_kind.entry(o.kind.name()).or_insert((0, 0)) = {
            let (a, b) = per_kind.get(o.kind.name()).copied().unwrap_or((0, 0));
            (a + usize::from(v.passed), b + 1)
        };
        if v.passed {
            passed += 1;
        } else {
            println!("{} ({}): {}", o.name, o.kind.name(), v.summary());
        }
    }
    let secs = start.elapsed().as_secs_f64();
    println!(
        "physics sweep: {passed}/{stable} analytically stable grasps pass ({:.1} %), {n} objects, {:.1} ms per object (rank + verify)",
        100.0 * passed as f64 / stable.max(1) as f64,
        1e3 * secs / n as f64
    );
    println!("per kind (passed, stable): {per_kind:?}");
}
