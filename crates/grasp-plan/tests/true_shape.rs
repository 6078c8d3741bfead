//! The convex decomposition of the true shape (`grasp_plan::true_shape`): convex meshes
//! are one piece (their hull), non-convex ones are split and fit the mesh, the result is
//! deterministic and cached by the mesh's SHA-256, bad settings and meshes are errors.

use std::sync::Arc;

use grasp_plan::true_shape::{DecompositionSettings, decompose};
use grasp_testkit::meshes::{TriMesh, cylinder, uv_sphere};
use grasp_testkit::nonconvex::{l_shape, u_channel, walled_cup};

fn u32_tris(m: &TriMesh) -> Vec<[u32; 3]> {
    m.1.iter().map(|t| t.map(|i| i as u32)).collect()
}

#[test]
fn convex_meshes_are_one_piece_their_hull() {
    for mesh in [cylinder(0.03, 0.09, 48), uv_sphere(0.035, 16, 32)] {
        let d = decompose("object", &mesh.0, &u32_tris(&mesh), &Default::default()).unwrap();
        assert!(d.convex);
        assert_eq!(d.pieces.len(), 1);
        assert_eq!(d.pieces[0], mesh.0);
        assert!(d.max_deviation <= 1e-3 && (d.volume_ratio - 1.0).abs() < 1e-9);
    }
}

#[test]
fn non_convex_meshes_split_into_pieces_that_fit() {
    for (name, mesh, pieces_at_least) in [
        ("l", l_shape(0.07, 0.03, 0.05), 2),
        ("u", u_channel(0.08, 0.012, 0.04, 0.07), 3),
        ("cup", walled_cup(0.035, 0.005, 0.09, 48), 5),
    ] {
        let s = DecompositionSettings::default();
        let d = decompose(name, &mesh.0, &u32_tris(&mesh), &s).unwrap();
        assert!(!d.convex, "{name}");
        assert!(
            d.pieces.len() >= pieces_at_least,
            "{name}: {}",
            d.pieces.len()
        );
        assert!(d.pieces.len() <= s.max_pieces as usize);
        assert!(d.max_deviation < 3e-3, "{name}: {}", d.max_deviation);
        assert!(
            (0.9..1.25).contains(&d.volume_ratio),
            "{name}: {}",
            d.volume_ratio
        );
        // Every piece's points lie within the mesh's bounding box (V-HACD's exact hulls
        // are built from the mesh's own triangles).
        let lo = mesh.0.iter().fold([f64::INFINITY; 3], |a, p| {
            [a[0].min(p.x), a[1].min(p.y), a[2].min(p.z)]
        });
        let hi = mesh.0.iter().fold([f64::NEG_INFINITY; 3], |a, p| {
            [a[0].max(p.x), a[1].max(p.y), a[2].max(p.z)]
        });
        for p in d.pieces.iter().flatten() {
            for k in 0..3 {
                assert!(p[k] >= lo[k] - 1e-9 && p[k] <= hi[k] + 1e-9, "{name}: {p}");
            }
        }
    }
}

#[test]
fn decompositions_are_deterministic_and_cached_by_mesh_and_settings() {
    let mesh = u_channel(0.08, 0.012, 0.04, 0.07);
    let tris = u32_tris(&mesh);
    let s = DecompositionSettings::default();
    let a = decompose("object", &mesh.0, &tris, &s).unwrap();
    let b = decompose("object", &mesh.0, &tris, &s).unwrap();
    assert!(Arc::ptr_eq(&a, &b), "the second call is the cached result");
    // Other settings are another key and a fresh computation; the same mesh moved by one
    // ulp too.
    let coarse = DecompositionSettings {
        resolution: 32,
        ..s
    };
    let c = decompose("object", &mesh.0, &tris, &coarse).unwrap();
    assert!(!Arc::ptr_eq(&a, &c));
    let mut moved = mesh.0.clone();
    moved[0].x = f64::from_bits(moved[0].x.to_bits() + 1);
    let m = decompose("object", &moved, &tris, &s).unwrap();
    assert!(!Arc::ptr_eq(&a, &m));
    assert_eq!(m.pieces.len(), a.pieces.len(), "deterministic");
}

#[test]
fn bad_settings_and_meshes_are_errors_naming_the_field() {
    let mesh = l_shape(0.07, 0.03, 0.05);
    let tris = u32_tris(&mesh);
    for (s, field) in [
        (
            DecompositionSettings {
                resolution: 2,
                ..Default::default()
            },
            "resolution",
        ),
        (
            DecompositionSettings {
                concavity: 0.0,
                ..Default::default()
            },
            "concavity",
        ),
        (
            DecompositionSettings {
                max_pieces: 0,
                ..Default::default()
            },
            "max_pieces",
        ),
        (
            DecompositionSettings {
                convex_tolerance: f64::NAN,
                ..Default::default()
            },
            "convex_tolerance",
        ),
    ] {
        let e = decompose("object", &mesh.0, &tris, &s)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(&format!("settings.decomposition.{field}")),
            "{e}"
        );
    }
    // Too few pieces allowed: a one-line error, never a silent hull.
    let tight = DecompositionSettings {
        max_pieces: 1,
        concavity: 0.0005,
        ..Default::default()
    };
    let cup = walled_cup(0.035, 0.005, 0.09, 48);
    let e = decompose("obstacles[1] (bin)", &cup.0, &u32_tris(&cup), &tight)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("obstacles[1] (bin)") && e.contains("max_pieces"),
        "{e}"
    );
    // Inside out: no volume.
    let flipped: Vec<[u32; 3]> = tris.iter().map(|&[a, b, c]| [a, c, b]).collect();
    let e = decompose("object", &mesh.0, &flipped, &Default::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("encloses no volume"), "{e}");
}
