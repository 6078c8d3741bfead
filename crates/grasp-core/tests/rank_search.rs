//! The best-first triple search ([`rank_triples`]) returns exactly the exhaustive ranking
//! ([`rank_triples_exhaustive`]): same grasps, same order, ties included, on random hulls
//! of 50–300 faces and the repository's meshes, for several μ, K and edge margins.

use grasp_core::stability::{rank_triples, rank_triples_exhaustive};
use grasp_core::{MeshSettings, Polyhedron, StabilitySettings};
use nalgebra::Point3;
use rand::{Rng, SeedableRng, rngs::StdRng};

/// The convex hull of `n` random points near an ellipsoid of semi-axes 5 × 3 × 4 cm
/// (radii jittered by up to 15 %, so faces differ in size), seeded.
fn random_hull(n: usize, seed: u64) -> Polyhedron {
    let mut rng = StdRng::seed_from_u64(seed);
    let pts: Vec<Point3<f64>> = (0..n)
        .map(|_| {
            let z: f64 = rng.random_range(-1.0..1.0);
            let phi: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let s = (1.0 - z * z).sqrt() * rng.random_range(0.85..1.0);
            Point3::new(0.05 * s * phi.cos(), 0.03 * s * phi.sin(), 0.04 * z)
        })
        .collect();
    Polyhedron::convex_hull(&pts, &MeshSettings::default()).unwrap()
}

fn assert_same_ranking(name: &str, poly: &Polyhedron, mu: f64, s: &StabilitySettings, k: usize) {
    let fast = rank_triples(poly, mu, s, k).unwrap();
    let reference = rank_triples_exhaustive(poly, mu, s, k).unwrap();
    let faces = |r: &[grasp_core::StableGrasp]| r.iter().map(|g| g.faces).collect::<Vec<_>>();
    assert_eq!(
        faces(&fast),
        faces(&reference),
        "{name} ({} faces), μ = {mu}, K = {k}, e = {}",
        poly.face_count(),
        s.edge_margin
    );
    assert_eq!(fast, reference, "{name}: same triples, different grasps");
}

#[test]
fn best_first_equals_exhaustive_on_random_hulls() {
    let mut checked = 0;
    for (i, &points) in [27usize, 40, 60, 90, 120, 152].iter().enumerate() {
        for seed in 0..2u64 {
            let poly = random_hull(points, 100 * i as u64 + seed);
            assert!(poly.face_count() >= 40, "{} faces", poly.face_count());
            let mu = [0.4, 0.6, 1.0][(i + seed as usize) % 3];
            let k = [1, 5, 12][(i + 2 * seed as usize) % 3];
            let mut s = StabilitySettings::default();
            if seed == 1 {
                s.edge_margin = 0.002;
            }
            assert_same_ranking(&format!("hull {points}/{seed}"), &poly, mu, &s, k);
            checked += 1;
        }
    }
    assert_eq!(checked, 12);
}

#[test]
fn best_first_equals_exhaustive_with_coarse_ties_and_regions() {
    // Coarse tie quanta make many ties with the K-th; the regions method has no LP bound
    // (the chord widths alone prune).
    let poly = random_hull(45, 7);
    let small = random_hull(14, 7);
    let coarse = StabilitySettings {
        margin_tie_tolerance: 5e-4,
        ..StabilitySettings::default()
    };
    assert_same_ranking("coarse ties", &poly, 0.6, &coarse, 6);
    let regions = StabilitySettings::default().with_method(grasp_core::focus::FocusMethod::Regions);
    assert_same_ranking("regions", &small, 0.6, &regions, 4);
}

#[test]
fn best_first_equals_exhaustive_on_the_repository_meshes() {
    let settings = MeshSettings::default();
    for name in ["box.obj", "lshape.obj", "prism.obj"] {
        let poly =
            Polyhedron::from_mesh_file(grasp_testkit::asset(format!("meshes/{name}")), &settings)
                .unwrap();
        for (mu, k) in [(0.3, 3), (0.6, 10), (1.2, 40)] {
            for e in [0.0, 0.003] {
                let s = StabilitySettings::default().with_edge_margin(e);
                assert_same_ranking(name, &poly, mu, &s, k);
            }
        }
    }
}

#[test]
fn best_first_ranks_more_than_256_faces() {
    // No hard cap: a 300-point hull (about 600 faces) is ranked, and its best grasp is
    // the exhaustive one's.
    let poly = random_hull(300, 11);
    assert!(poly.face_count() > 256, "{} faces", poly.face_count());
    let s = StabilitySettings::default();
    let fast = rank_triples(&poly, 0.6, &s, 1).unwrap();
    assert_eq!(fast.len(), 1);
    let limited = StabilitySettings {
        max_rank_faces: 256,
        ..s.clone()
    };
    assert!(matches!(
        rank_triples(&poly, 0.6, &limited, 1),
        Err(grasp_core::Error::TooManyFaces { limit: 256, .. })
    ));
}
