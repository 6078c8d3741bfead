//! Regression tests of the fuzzing work (`fuzz/`): the in-memory mesh loaders the
//! fuzz targets call behave exactly as the file loaders, and the seed corpus' bad inputs
//! give typed errors. Every crash a fuzz run finds gets a test here (input inline).

use grasp_rs::grasp_core::{Error, MeshSettings, Polyhedron};
use grasp_testkit::repo_root as root;
use std::path::{Path, PathBuf};

fn corpus(target: &str, name: &str) -> PathBuf {
    root().join("fuzz/corpus").join(target).join(name)
}

fn obj(bytes: &[u8]) -> Result<Polyhedron, Error> {
    Polyhedron::from_obj_bytes(bytes, "case.obj", &MeshSettings::default())
}

fn stl(bytes: &[u8]) -> Result<Polyhedron, Error> {
    Polyhedron::from_stl_bytes(bytes, "case.stl", &MeshSettings::default())
}

#[test]
fn bytes_loaders_equal_file_loaders_on_the_assets() {
    let s = MeshSettings::default();
    for name in ["box.obj", "prism.obj", "lshape.obj", "box.stl"] {
        let path = root().join("assets/meshes").join(name);
        let bytes = std::fs::read(&path).unwrap();
        let from_file = Polyhedron::from_mesh_file(&path, &s).unwrap();
        let from_bytes = if name.ends_with(".obj") {
            obj(&bytes)
        } else {
            stl(&bytes)
        }
        .unwrap();
        assert_eq!(from_file, from_bytes, "{name}");
    }
    // Binary STL of the same box (committed seed): same polyhedron as the ASCII one.
    let ascii = stl(&std::fs::read(corpus("stl", "box.stl")).unwrap()).unwrap();
    let binary = stl(&std::fs::read(corpus("stl", "box_binary.stl")).unwrap()).unwrap();
    assert_eq!(ascii.face_count(), binary.face_count());
    assert!((ascii.volume() - binary.volume()).abs() < 1e-12);
}

#[test]
fn bytes_loader_errors_name_the_given_path() {
    match obj(b"v 0 0 0\nf 1 2 3\n") {
        Err(Error::Parse { path, .. }) => assert_eq!(path, Path::new("case.obj")),
        other => panic!("{other:?}"),
    }
    match stl(b"solid nothing") {
        Err(Error::Parse { path, .. }) => assert_eq!(path, Path::new("case.stl")),
        other => panic!("{other:?}"),
    }
}

#[test]
fn obj_bytes_loader_reads_no_material_file() {
    // `mtllib` naming a file that does not exist (or any file) is ignored, not opened.
    let text = "mtllib /nonexistent/x.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n\
                f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    let p = obj(text.as_bytes()).unwrap();
    assert_eq!(p.face_count(), 4);
    assert!((p.volume() - 1.0 / 6.0).abs() < 1e-12);
}

#[test]
fn corpus_bad_meshes_give_typed_errors() {
    let read = |name: &str| std::fs::read(corpus("obj", name)).unwrap();
    assert!(matches!(
        obj(&read("nan_vertex.obj")),
        Err(Error::NotFinite { .. })
    ));
    // Open and degenerate meshes are repaired (recorded), not refused.
    let open = obj(&read("open.obj")).unwrap();
    assert_eq!(
        open.repair().stand_in,
        Some(grasp_rs::grasp_core::StandIn::ConvexHull)
    );
    // Cut inside the last face line: tobj reads `f 1 4` as a line (ignored), so two
    // triangles remain — an open mesh, planned on its hull.
    let truncated = obj(&read("truncated.obj")).unwrap();
    assert_eq!(truncated.repair().open_edges, 4);
    assert_eq!(truncated.face_count(), 4);
    assert!(obj(&read("bad_index.obj")).is_err());
    // A flat sliver tetrahedron: after dropping its zero-area triangle it is open, and
    // its hull encloses no volume — refused (it cannot be an object).
    assert!(matches!(
        obj(&read("degenerate.obj")),
        Err(Error::DegenerateHull { count: 4 })
    ));
    // A consistently inward mesh is fixed, not refused (module docs of `polyhedron`).
    let flipped = obj(&read("tetra_flipped.obj")).unwrap();
    assert!(flipped.volume() > 0.0);
    let stl_read = |name: &str| std::fs::read(corpus("stl", name)).unwrap();
    assert!(stl(&stl_read("truncated_binary.stl")).is_err());
    let open_tetra = stl(&stl_read("open_tetra.stl")).unwrap();
    assert_eq!(open_tetra.face_count(), 4);
    assert_eq!(
        open_tetra.repair().stand_in,
        Some(grasp_rs::grasp_core::StandIn::ConvexHull)
    );
}

/// Found with the `urdf` target's harness: 50 000 nested elements overflowed the stack
/// inside the XML parser (SIGSEGV, not a panic). Now a typed error before parsing.
#[test]
fn deeply_nested_urdf_is_an_error_not_a_stack_overflow() {
    use grasp_rs::grasp_robot::{Error as RobotError, RobotModel};
    let deep = |n: usize| {
        format!(
            "<robot name=\"d\"><link name=\"a\"/>{}{}</robot>",
            "<x>".repeat(n),
            "</x>".repeat(n)
        )
    };
    // In a 2 MB thread, like a rayon worker of `grasp batch`.
    let result = std::thread::Builder::new()
        .stack_size(2 << 20)
        .spawn(move || {
            [300, 50_000].map(|n| match RobotModel::from_urdf_str(&deep(n)) {
                Err(RobotError::Urdf { message, .. }) => message,
                other => panic!("{n}: {other:?}"),
            })
        })
        .unwrap()
        .join()
        .unwrap();
    for message in result {
        assert!(message.contains("nested deeper than 256"), "{message}");
    }
    // Shallow documents still parse: `<` in comments, `>` in attribute values, CDATA.
    let ok = "<?xml version=\"1.0\"?><!-- <<<< --><robot name=\"a>b\">\
              <link name=\"l\"><![CDATA[ <<<< ]]></link></robot>";
    let model = RobotModel::from_urdf_str(ok).unwrap();
    assert_eq!(model.links().len(), 1);
    // The committed corpus seed (1000 levels) is refused the same way.
    let seed = std::fs::read_to_string(corpus("urdf", "deep_nesting.urdf")).unwrap();
    assert!(matches!(
        RobotModel::from_urdf_str(&seed),
        Err(RobotError::Urdf { .. })
    ));
}

/// Found by the stl fuzz target (fuzz/corpus/stl/crash_three_faces.stl): a binary STL of
/// coordinates around 1e11 whose convex-hull stand-in merged into a "polyhedron" of 3
/// faces. A closed polyhedron needs at least 4 planar faces: refused with that reason.
#[test]
fn fuzz_stl_three_face_repair_is_refused() {
    let bytes = std::fs::read(corpus("stl", "crash_three_faces.stl")).unwrap();
    match stl(&bytes) {
        Err(Error::TooFewFaces { count }) => assert!(count < 4),
        Err(e) => panic!("refused for another reason: {e}"),
        Ok(p) => panic!("accepted with {} faces", p.face_count()),
    }
}

/// Found by the obj fuzz smoke (fuzz/corpus/obj/crash_folded_facets.obj): a mangled box
/// OBJ (vertices at x = 204 and z = 250, a face line cut) whose hole-filled mesh was
/// approximated by 5 facets planar within the large bound of a 250 m object but folded
/// over themselves: the facets enclosed −1.3 m³ by the divergence theorem against the
/// mesh's 425 m³. The approximation now proves its facets close (else the exact faces stay).
#[test]
fn fuzz_obj_folded_facets_keep_the_exact_faces() {
    let bytes = std::fs::read(corpus("obj", "crash_folded_facets.obj")).unwrap();
    let poly = obj(&bytes).expect("a repaired mesh with volume");
    let d = poly.approximation().map_or(0.0, |a| a.max_plane_distance);
    let (mut volume3, mut area) = (0.0, 0.0);
    for f in poly.faces() {
        volume3 += f.area * f.offset;
        area += f.area;
    }
    let diag = {
        let (mut lo, mut hi) = (poly.vertices()[0].coords, poly.vertices()[0].coords);
        for v in poly.vertices() {
            lo = lo.inf(&v.coords);
            hi = hi.sup(&v.coords);
        }
        (hi - lo).norm()
    };
    assert!(
        (volume3 / 3.0 - poly.volume()).abs() <= 1e-6 * diag.powi(3) + 2.0 * area * d,
        "volume {} vs divergence {}",
        poly.volume(),
        volume3 / 3.0
    );
}

/// Found by the stl fuzz smoke (fuzz/corpus/stl/crash_far_volume.stl): a binary STL with a
/// few box triangles near the origin, degenerate ones, and a sliver 8·10¹¹ long at
/// 1.5·10¹⁴. Repair keeps only the far part, but the facet approximation took its deviation
/// bound from the bounding box of every vertex, unused ones near the origin included
/// (diagonal 2·10¹⁴): a bound of 1.3·10¹² on an object 8·10¹¹ long, whose 4 "facets"
/// enclosed 1.5× the mesh's volume. Tolerances now scale with the vertices the triangles
/// use: the exact faces stay, and their volume agrees with the divergence theorem.
#[test]
fn fuzz_stl_unused_far_vertices_do_not_widen_the_deviation_bound() {
    let bytes = std::fs::read(corpus("stl", "crash_far_volume.stl")).unwrap();
    let poly = stl(&bytes).expect("the repaired far sliver");
    let (mut lo, mut hi) = (poly.vertices()[0].coords, poly.vertices()[0].coords);
    for v in poly.vertices() {
        lo = lo.inf(&v.coords);
        hi = hi.sup(&v.coords);
    }
    let diag = (hi - lo).norm();
    if let Some(a) = poly.approximation() {
        assert!(
            a.deviation_bound <= MeshSettings::default().deviation * diag * (1.0 + 1e-12),
            "deviation bound {} on a {diag} object",
            a.deviation_bound
        );
    }
    // Divergence theorem about the origin, as the fuzz check computes it.
    let volume3: f64 = poly.faces().iter().map(|f| f.area * f.offset).sum();
    assert!(
        (volume3 / 3.0 - poly.volume()).abs() <= 1e-6 * diag.powi(3),
        "volume {} vs divergence {}",
        poly.volume(),
        volume3 / 3.0
    );
}

/// Fuzz crash (stl, 2026-12-25): a binary STL whose one triangle has its three vertices at
/// one point far from the origin made the weld tolerance 0, the grid cell
/// `f64::MIN_POSITIVE` and the cell key `i64::MAX`, whose neighbour cell overflowed. A
/// typed error now.
#[test]
fn a_mesh_collapsed_to_one_point_off_the_origin_is_an_error_not_an_overflow() {
    let mut bytes = vec![0u8; 80];
    bytes.extend(1u32.to_le_bytes());
    for v in [
        0.0f32, 0.0, 1.0, 2.72e23, 2.72e23, 2.72e23, 2.72e23, 2.72e23, 2.72e23, 2.72e23, 2.72e23,
        2.72e23,
    ] {
        bytes.extend(v.to_le_bytes());
    }
    bytes.extend([0u8; 2]);
    assert!(stl(&bytes).is_err());
}
