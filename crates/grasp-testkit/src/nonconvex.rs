//! Generated non-convex solids (no downloads) for the true-shape tests: prisms of
//! non-convex outlines (an L, a U-channel, stars, a block with a groove), solids of
//! revolution with concavities (a bowl, a dumbbell), and an open-top bin to put things in.
//! Every mesh is closed and wound counter-clockwise seen from outside.

use nalgebra::Point3;

use crate::meshes::{BOTTLE_PROFILE, TriMesh, revolved};

/// Twice the signed area of the polygon `p` (counter-clockwise: positive).
fn signed_area2(p: &[(f64, f64)]) -> f64 {
    (0..p.len())
        .map(|i| {
            let (a, b) = (p[i], p[(i + 1) % p.len()]);
            a.0 * b.1 - b.0 * a.1
        })
        .sum()
}

/// Ear-clipping triangulation of a simple counter-clockwise polygon: index triples.
fn ear_clip(p: &[(f64, f64)]) -> Vec<[usize; 3]> {
    let cross = |a: (f64, f64), b: (f64, f64), c: (f64, f64)| {
        (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
    };
    let inside = |q: (f64, f64), a, b, c| {
        cross(a, b, q) > 0.0 && cross(b, c, q) > 0.0 && cross(c, a, q) > 0.0
    };
    let mut idx: Vec<usize> = (0..p.len()).collect();
    let mut out = Vec::new();
    while idx.len() > 3 {
        let n = idx.len();
        let ear = (0..n).find(|&k| {
            let (ia, ib, ic) = (idx[(k + n - 1) % n], idx[k], idx[(k + 1) % n]);
            let (a, b, c) = (p[ia], p[ib], p[ic]);
            cross(a, b, c) > 1e-15
                && idx
                    .iter()
                    .all(|&j| j == ia || j == ib || j == ic || !inside(p[j], a, b, c))
        });
        let k = ear.expect("a simple polygon always has an ear");
        out.push([idx[(k + n - 1) % n], idx[k], idx[(k + 1) % n]]);
        idx.remove(k);
    }
    out.push([idx[0], idx[1], idx[2]]);
    out
}

/// The prism of the simple polygon `outline` (x, y; either winding) from z = 0 to `h`.
pub fn extruded(outline: &[(f64, f64)], h: f64) -> TriMesh {
    let mut p = outline.to_vec();
    if signed_area2(&p) < 0.0 {
        p.reverse();
    }
    let n = p.len();
    let mut verts: Vec<Point3<f64>> = p.iter().map(|&(x, y)| Point3::new(x, y, 0.0)).collect();
    verts.extend(p.iter().map(|&(x, y)| Point3::new(x, y, h)));
    let mut tris = Vec::new();
    for [a, b, c] in ear_clip(&p) {
        tris.push([a, c, b]); // bottom, seen from below
        tris.push([a + n, b + n, c + n]);
    }
    for i in 0..n {
        let j = (i + 1) % n;
        tris.push([i, j, j + n]);
        tris.push([i, j + n, i + n]);
    }
    (verts, tris)
}

/// An L-shaped prism: a `size` × `size` square with its upper-right `size − arm` square
/// removed, `h` tall.
pub fn l_shape(size: f64, arm: f64, h: f64) -> TriMesh {
    extruded(
        &[
            (0.0, 0.0),
            (size, 0.0),
            (size, arm),
            (arm, arm),
            (arm, size),
            (0.0, size),
        ],
        h,
    )
}

/// A U-channel lying on its back: width `w` (x), walls `t` thick, `depth` deep, `length`
/// long (y); the slot between the walls is open upward (+z).
pub fn u_channel(w: f64, t: f64, depth: f64, length: f64) -> TriMesh {
    // Outline in the x–z plane, extruded along y, then turned so the slot opens to +z.
    let outline = [
        (0.0, 0.0),
        (w, 0.0),
        (w, depth + t),
        (w - t, depth + t),
        (w - t, t),
        (t, t),
        (t, depth + t),
        (0.0, depth + t),
    ];
    let (v, tris) = extruded(&outline, length);
    // (x, y, z) of the prism → (x, z, y): the outline's y becomes height. The swap mirrors,
    // so the winding is reversed.
    let v = v.into_iter().map(|p| Point3::new(p.x, p.z, p.y)).collect();
    (v, tris.into_iter().map(|[a, b, c]| [a, c, b]).collect())
}

/// A star prism: `points` tips at radius `r_out`, notches at `r_in`, `h` tall.
pub fn star_prism(points: usize, r_out: f64, r_in: f64, h: f64) -> TriMesh {
    let outline: Vec<(f64, f64)> = (0..2 * points)
        .map(|k| {
            let a = std::f64::consts::PI * k as f64 / points as f64;
            let r = if k % 2 == 0 { r_out } else { r_in };
            (r * a.cos(), r * a.sin())
        })
        .collect();
    extruded(&outline, h)
}

/// A `size` × `size` × `h` block with a slot `gap` wide and `depth` deep cut into it from
/// one side (+x), through its whole height.
pub fn grooved_block(size: f64, gap: f64, depth: f64, h: f64) -> TriMesh {
    let (c, g) = (size / 2.0, gap / 2.0);
    extruded(
        &[
            (0.0, 0.0),
            (size, 0.0),
            (size, c - g),
            (size - depth, c - g),
            (size - depth, c + g),
            (size, c + g),
            (size, size),
            (0.0, size),
        ],
        h,
    )
}

/// A bowl: outer radius `r` at the rim, wall `t`, height `h`, flat foot.
pub fn bowl(r: f64, t: f64, h: f64, segments: usize) -> TriMesh {
    let profile = [
        (0.0, 0.0),
        (0.55 * r, 0.0),
        (0.85 * r, 0.35 * h),
        (r, h),
        (r - t, h),
        (0.85 * r - t, 0.35 * h + t / 2.0),
        (0.55 * r - t, t),
        (0.0, t),
    ];
    revolved(&profile, segments, false, false)
}

/// A cup with walls: outer radius `r`, wall and floor `t` thick, height `h`, open top
/// (one closed mesh: the cavity's surface is part of it).
pub fn walled_cup(r: f64, t: f64, h: f64, segments: usize) -> TriMesh {
    let profile = [
        (0.0, 0.0),
        (r, 0.0),
        (r, h),
        (r - t, h),
        (r - t, t),
        (0.0, t),
    ];
    revolved(&profile, segments, false, false)
}

/// A dumbbell standing on end: two discs of radius `r` and height `disc` joined by a bar
/// of radius `r_bar`, `h` tall overall.
pub fn dumbbell(r: f64, r_bar: f64, disc: f64, h: f64, segments: usize) -> TriMesh {
    let profile = [
        (0.0, 0.0),
        (r, 0.0),
        (r, disc),
        (r_bar, disc),
        (r_bar, h - disc),
        (r, h - disc),
        (r, h),
        (0.0, h),
    ];
    revolved(&profile, segments, false, false)
}

/// An open-top bin, axis-aligned: outer `size` (x, y, z), walls `wall` thick, floor
/// `floor` thick, standing on z = 0, centred on the z axis. One closed mesh.
pub fn bin(size: [f64; 3], wall: f64, floor: f64) -> TriMesh {
    // A square is a 4-segment solid of revolution turned by 45°; its half widths become
    // corner radii ·√2. Non-square bins are that square scaled per axis.
    let (a, s2) = (0.5, std::f64::consts::SQRT_2);
    let (tx, ty) = (wall / size[0], wall / size[1]);
    let t = tx.max(ty);
    let profile = [
        (0.0, 0.0),
        (a * s2, 0.0),
        (a * s2, size[2]),
        ((a - t) * s2, size[2]),
        ((a - t) * s2, floor),
        (0.0, floor),
    ];
    let (v, tris) = revolved(&profile, 4, false, false);
    let (c, s) = (
        std::f64::consts::FRAC_PI_4.cos(),
        std::f64::consts::FRAC_PI_4.sin(),
    );
    let v = v
        .into_iter()
        .map(|p| {
            let (x, y) = (c * p.x - s * p.y, s * p.x + c * p.y);
            Point3::new(x * size[0], y * size[1], p.z)
        })
        .collect();
    (v, tris)
}

/// The generated non-convex corpus `(name, mesh)`: sizes of household objects (4–10 cm).
pub fn nonconvex_corpus() -> Vec<(&'static str, TriMesh)> {
    use crate::meshes::{mug_with_handle, open_cup, torus};
    vec![
        ("torus", torus(0.035, 0.014, 48, 24)),
        ("mug_handle", mug_with_handle(0.035, 0.09, 48, 24, 12)),
        ("cup_walled", walled_cup(0.035, 0.005, 0.09, 48)),
        ("cup_open_mesh", open_cup(0.035, 0.09, 48)),
        ("l_shape", l_shape(0.07, 0.03, 0.05)),
        ("u_channel", u_channel(0.08, 0.012, 0.04, 0.07)),
        ("bowl", bowl(0.06, 0.006, 0.05, 48)),
        ("dumbbell", dumbbell(0.03, 0.012, 0.025, 0.11, 48)),
        ("bottle", revolved(&BOTTLE_PROFILE, 48, false, false)),
        ("star5", star_prism(5, 0.045, 0.02, 0.04)),
        ("star8", star_prism(8, 0.04, 0.025, 0.05)),
        ("groove_8mm", grooved_block(0.07, 0.008, 0.035, 0.05)),
    ]
}

/// A random lumpy blob (seeded): a star-shaped closed surface r(u, v) = 1 + Σ aₖ
/// sin(mₖv + φₖ) cos(nₖu) over the unit sphere (five terms, aₖ 0.05–0.25, frequencies 1–3),
/// scaled to semi-axes 3–6 × 2.5–5 × 1.5–3.5 cm: dents and bumps of the kind procedural
/// grasping benchmarks train on, most of them lying flat. Returns the mesh and its
/// semi-axes.
pub fn random_blob(seed: u64) -> (TriMesh, [f64; 3]) {
    use rand::{Rng, SeedableRng, rngs::StdRng};
    let mut rng = StdRng::seed_from_u64(seed);
    let terms: Vec<(f64, f64, f64, f64)> = (0..5)
        .map(|_| {
            (
                rng.random_range(0.05..0.25),
                rng.random_range(1.0..4.0f64).floor(),
                rng.random_range(1.0..4.0f64).floor(),
                rng.random_range(0.0..std::f64::consts::TAU),
            )
        })
        .collect();
    let size = [
        rng.random_range(0.03..0.06),
        rng.random_range(0.025..0.05),
        rng.random_range(0.015..0.035),
    ];
    let mesh = crate::meshes::uv_surface(24, 48, |u, v| {
        let r = 1.0
            + terms
                .iter()
                .map(|(a, m, n, ph)| a * (m * v + ph).sin() * (n * u).cos())
                .sum::<f64>();
        Point3::new(
            size[0] * r * u.cos() * v.cos(),
            size[1] * r * u.cos() * v.sin(),
            size[2] * r * u.sin(),
        )
    });
    (mesh, size)
}
