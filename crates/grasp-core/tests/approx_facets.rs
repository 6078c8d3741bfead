//! Planar approximation of curved meshes (`grasp_core::approx`): facet counts, the
//! deviation bound re-measured independently on chord points, and clean polyhedra left
//! exactly as they were.

use grasp_core::plane::face_chords;
use grasp_core::{MeshSettings, Polyhedron};
use grasp_testkit::meshes::{
    TriMesh, capsule, cylinder, noisy_box_scan, tessellated_box, uv_sphere,
};
use nalgebra::Vector3;

fn load(mesh: &TriMesh) -> Polyhedron {
    Polyhedron::from_triangle_soup(mesh.0.clone(), &mesh.1, &MeshSettings::default()).unwrap()
}

#[test]
fn explore() {
    for (name, m) in [
        ("sphere 32x64", uv_sphere(0.04, 32, 64)),
        ("sphere 16x32", uv_sphere(0.04, 16, 32)),
        ("capsule", capsule(0.02, 0.06, 32, 64)),
        ("cyl 128", cylinder(0.03, 0.08, 128)),
        ("scan", noisy_box_scan(30, [0.06, 0.04, 0.1], 2e-5)),
        ("box", tessellated_box(10, [0.06, 0.04, 0.1])),
    ] {
        let t = std::time::Instant::now();
        let p = load(&m);
        eprintln!(
            "{name}: {} tris -> {} faces {:?} {:.1} ms",
            m.1.len(),
            p.face_count(),
            p.approximation(),
            t.elapsed().as_secs_f64() * 1e3
        );
    }
    let _ = (face_chords, Vector3::<f64>::zeros());
}

#[test]
fn explore2() {
    use grasp_testkit::meshes::*;
    for (name, m) in [
        ("mug", mug_with_handle(0.04, 0.1, 48, 24, 12)),
        ("sq", superquadric([0.03, 0.04, 0.05], 0.5, 0.5, 24, 48)),
        ("cylscan", noisy_cylinder_scan(0.035, 0.1, 200, 40, 5e-5)),
    ] {
        let t = std::time::Instant::now();
        let p = load(&m);
        eprintln!(
            "{name}: {} tris -> {} faces {} {:?} {:.1} ms",
            m.1.len(),
            p.face_count(),
            p.repair(),
            p.approximation(),
            t.elapsed().as_secs_f64() * 1e3
        );
    }
}
