//! Benchmark object sets: random convex polyhedra, boxes and prisms, reproducible from a
//! seed, so that batches and benchmarks run anywhere without downloaded datasets.
//!
//! Every object is sized for the Salisbury hand of the default robot: its largest extent is
//! 4–6.5 cm (boxes and convex hulls 4–6.5 cm along each axis; prisms 4–6.5 cm high over a
//! polygon in a circle 4.4–6.4 cm across), and it is placed in its own frame with its bounding box centred in x and y and its lowest point at
//! z = 0, so one scene template with the object frame on a table top fits them all.
//! Object `i` depends only on `(seed, i)`, not on the count.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use grasp_core::{MeshSettings, Polyhedron};
use nalgebra::{Point3, Vector3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use crate::error::PlanError;

/// The shape family of a generated object.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjectKind {
    /// Convex hull of 8–16 random points in an ellipsoid of semi-axes 2–3.2 cm, stretched
    /// along each axis to the ellipsoid's bounding box (4–6.4 cm along each axis).
    Convex,
    /// A box with random side lengths.
    Box,
    /// A right prism over a random convex 3–6-gon.
    Prism,
}

impl ObjectKind {
    /// Lower-case name (`convex`, `box`, `prism`).
    pub fn name(self) -> &'static str {
        match self {
            ObjectKind::Convex => "convex",
            ObjectKind::Box => "box",
            ObjectKind::Prism => "prism",
        }
    }
}

/// One generated object.
#[derive(Debug, Clone)]
pub struct GeneratedObject {
    /// Name, `obj_NNNN` (also the OBJ file stem and the batch item id).
    pub name: String,
    /// Shape family.
    pub kind: ObjectKind,
    /// The polyhedron in its own frame (lowest point at z = 0, centred in x, y).
    pub polyhedron: Polyhedron,
}

/// Generates `count` objects from `seed`; kinds cycle convex, box, prism.
pub fn generate_objects(count: usize, seed: u64) -> Result<Vec<GeneratedObject>, PlanError> {
    (0..count).map(|i| generate_object(seed, i)).collect()
}

/// Object `index` of the set with this seed.
pub fn generate_object(seed: u64, index: usize) -> Result<GeneratedObject, PlanError> {
    // Per-object stream: a SplitMix-style mix of (seed, index), so objects are independent.
    let mixed = seed
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add((index as u64).wrapping_mul(0xBF58_476D_1CE4_E5B9))
        ^ 0x94D0_49BB_1331_11EB;
    let mut rng = StdRng::seed_from_u64(mixed);
    let kind = [ObjectKind::Convex, ObjectKind::Box, ObjectKind::Prism][index % 3];
    let name = format!("obj_{index:04}");
    let err = |source| PlanError::Object {
        source_name: format!("generated {name} ({})", kind.name()),
        source,
    };
    let settings = MeshSettings::default();
    let poly = match kind {
        ObjectKind::Box => Polyhedron::cuboid(
            rng.random_range(0.04..0.065),
            rng.random_range(0.04..0.065),
            rng.random_range(0.04..0.065),
        )
        .map_err(err)?,
        ObjectKind::Prism => {
            let sides = rng.random_range(3..=6usize);
            let radius = rng.random_range(0.022..0.032);
            let height = rng.random_range(0.04..0.065);
            // Jittered angles keep the polygon convex (vertices on a circle, in order).
            let step = std::f64::consts::TAU / sides as f64;
            let mut pts = Vec::with_capacity(2 * sides);
            for k in 0..sides {
                let a = step * (k as f64 + rng.random_range(-0.25..0.25));
                for z in [0.0, height] {
                    pts.push(Point3::new(radius * a.cos(), radius * a.sin(), z));
                }
            }
            Polyhedron::convex_hull(&pts, &settings).map_err(err)?
        }
        ObjectKind::Convex => {
            let n = rng.random_range(8..=16usize);
            let axes = Vector3::new(
                rng.random_range(0.02..0.032),
                rng.random_range(0.02..0.032),
                rng.random_range(0.02..0.032),
            );
            let mut pts = Vec::with_capacity(n);
            while pts.len() < n {
                // Rejection sampling in the unit ball, then scaled to the ellipsoid.
                let v = Vector3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                );
                if v.norm_squared() <= 1.0 && v.norm_squared() > 0.09 {
                    pts.push(Point3::from(v.component_mul(&axes)));
                }
            }
            stretch_to_box(&mut pts, &(2.0 * axes));
            Polyhedron::convex_hull(&pts, &settings).map_err(err)?
        }
    };
    Ok(GeneratedObject {
        name,
        kind,
        polyhedron: rest_on_origin(&poly),
    })
}

/// Scales the points about their bounding box's centre, each axis on its own, so the box
/// measures `size`: the hull of 8–16 points in an ellipsoid spans only part of it (a third
/// to two thirds less along an axis), and a linear map keeps the hull convex. An axis the
/// points do not span is left as it is (the hull then fails as it would have).
fn stretch_to_box(pts: &mut [Point3<f64>], size: &Vector3<f64>) {
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for p in pts.iter() {
        lo = lo.inf(&p.coords);
        hi = hi.sup(&p.coords);
    }
    let extent = hi - lo;
    let centre = (lo + hi) / 2.0;
    let factor = Vector3::from_fn(|k, _| {
        if extent[k] > 0.0 {
            size[k] / extent[k]
        } else {
            1.0
        }
    });
    for p in pts.iter_mut() {
        p.coords = (p.coords - centre).component_mul(&factor);
    }
}

/// Translates the polyhedron so its bounding box is centred in x, y with min z = 0.
fn rest_on_origin(poly: &Polyhedron) -> Polyhedron {
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for v in poly.vertices() {
        lo = lo.inf(&v.coords);
        hi = hi.sup(&v.coords);
    }
    let shift = Vector3::new(-(lo.x + hi.x) / 2.0, -(lo.y + hi.y) / 2.0, -lo.z);
    poly.transformed(&nalgebra::Isometry3::translation(shift.x, shift.y, shift.z))
}

/// Wavefront OBJ text of a polyhedron: its vertices and polygon faces (CCW from outside).
pub fn to_obj(poly: &Polyhedron, comment: &str) -> String {
    let mut s = String::new();
    for line in comment.lines() {
        let _ = writeln!(s, "# {line}");
    }
    for v in poly.vertices() {
        // `{}` prints the shortest text that reads back to the same f64.
        let _ = writeln!(s, "v {} {} {}", v.x, v.y, v.z);
    }
    for f in poly.faces() {
        s.push('f');
        for &i in &f.vertices {
            let _ = write!(s, " {}", i + 1);
        }
        s.push('\n');
    }
    s
}

/// Writes the objects as `DIR/<name>.obj` and a batch manifest `DIR/objects.toml`
/// (`[[objects]]` with `id` and `mesh`, for `grasp batch --template SCENE`). Returns the
/// manifest path.
pub fn write_object_set(dir: &Path, objects: &[GeneratedObject]) -> Result<PathBuf, PlanError> {
    let write_err = |path: &Path, e: std::io::Error| PlanError::Write {
        path: path.display().to_string(),
        reason: e.to_string(),
    };
    std::fs::create_dir_all(dir).map_err(|e| write_err(dir, e))?;
    let mut manifest = String::from(
        "# Generated object set (grasp generate-objects); plan with\n\
         # grasp batch objects.toml --template SCENE --out results.jsonl\n",
    );
    for o in objects {
        let file = format!("{}.obj", o.name);
        let path = dir.join(&file);
        let text = to_obj(&o.polyhedron, &format!("{} ({})", o.name, o.kind.name()));
        std::fs::write(&path, text).map_err(|e| write_err(&path, e))?;
        let _ = write!(
            manifest,
            "\n[[objects]] # {}\nid = \"{}\"\nmesh = \"{file}\"\n",
            o.kind.name(),
            o.name
        );
    }
    let path = dir.join("objects.toml");
    std::fs::write(&path, manifest).map_err(|e| write_err(&path, e))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn objects_are_reproducible_sized_and_resting() {
        let a = generate_objects(12, 7).unwrap();
        let b = generate_objects(12, 7).unwrap();
        let c = generate_objects(12, 8).unwrap();
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.polyhedron, y.polyhedron);
        }
        assert!(a.iter().zip(&c).any(|(x, y)| x.polyhedron != y.polyhedron));
        // Object i does not depend on the count.
        assert_eq!(generate_object(7, 5).unwrap().polyhedron, a[5].polyhedron);
        for o in &a {
            let zmin = o
                .polyhedron
                .vertices()
                .iter()
                .map(|v| v.z)
                .fold(1.0, f64::min);
            assert!(zmin.abs() < 1e-12, "{} min z {zmin}", o.name);
            assert!(o.polyhedron.max_radius() < 0.06, "{}", o.name);
            assert!(o.polyhedron.volume() > 1e-6, "{}", o.name);
            assert!(o.polyhedron.face_count() >= 4);
        }
        // The documented sizes, over more objects: the largest extent 4–6.5 cm; boxes and
        // convex hulls 4–6.5 cm along each axis; prisms 4–6.5 cm high.
        for o in generate_objects(60, 19).unwrap() {
            let mut lo = Vector3::repeat(f64::INFINITY);
            let mut hi = Vector3::repeat(f64::NEG_INFINITY);
            for v in o.polyhedron.vertices() {
                lo = lo.inf(&v.coords);
                hi = hi.sup(&v.coords);
            }
            let extent = hi - lo;
            let in_range = |x: f64| (0.04 - 1e-9..=0.065 + 1e-9).contains(&x);
            assert!(in_range(extent.max()), "{} extent {extent:?}", o.name);
            match o.kind {
                ObjectKind::Box | ObjectKind::Convex => {
                    assert!(extent.iter().all(|&x| in_range(x)), "{} {extent:?}", o.name)
                }
                ObjectKind::Prism => assert!(in_range(extent.z), "{} {extent:?}", o.name),
            }
        }
        assert_eq!(a[1].kind, ObjectKind::Box);
        assert_eq!(a[1].polyhedron.face_count(), 6);
        assert_eq!(a[2].kind, ObjectKind::Prism);
    }

    #[test]
    fn obj_round_trip_keeps_faces() {
        let dir = grasp_testkit::ScratchDir::new("objects");
        let objs = generate_objects(6, 3).unwrap();
        let manifest = write_object_set(&dir, &objs).unwrap();
        assert!(manifest.exists());
        for o in &objs {
            let back = Polyhedron::from_obj_file(
                dir.join(format!("{}.obj", o.name)),
                &MeshSettings::default(),
            )
            .unwrap();
            assert_eq!(back.face_count(), o.polyhedron.face_count(), "{}", o.name);
            let dv = (back.volume() - o.polyhedron.volume()).abs();
            assert!(
                dv < 1e-6 * o.polyhedron.volume(),
                "{} volume differs by {dv}",
                o.name
            );
        }
    }
}
