//! Large generated meshes for the scale test and benchmark: never committed, built in
//! memory or written to a temp dir; and the process's resident memory, for bounding it.

use nalgebra::Point3;
use std::collections::HashMap;
use std::io::Write;
use std::path::Path;

/// A box surface with an n×n grid of squares per face, two triangles per square: 12n².
pub fn tessellated_box(n: usize, size: [f64; 3]) -> (Vec<Point3<f64>>, Vec<[usize; 3]>) {
    let mut index: HashMap<[usize; 3], usize> = HashMap::new();
    let mut verts = Vec::new();
    let mut tris = Vec::with_capacity(12 * n * n);
    let mut vid = |g: [usize; 3], verts: &mut Vec<Point3<f64>>| {
        *index.entry(g).or_insert_with(|| {
            let c = |k: usize| size[k] * (g[k] as f64 / n as f64 - 0.5);
            verts.push(Point3::new(c(0), c(1), c(2)));
            verts.len() - 1
        })
    };
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        for side in [0, n] {
            for i in 0..n {
                for j in 0..n {
                    let g = |a: usize, b: usize| {
                        let mut p = [0; 3];
                        p[axis] = side;
                        p[u] = a;
                        p[v] = b;
                        p
                    };
                    let q = [g(i, j), g(i + 1, j), g(i + 1, j + 1), g(i, j + 1)]
                        .map(|p| vid(p, &mut verts));
                    // (u, v, axis) is right-handed: CCW about +axis seen from outside at side n.
                    if side == n {
                        tris.push([q[0], q[1], q[2]]);
                        tris.push([q[0], q[2], q[3]]);
                    } else {
                        tris.push([q[0], q[2], q[1]]);
                        tris.push([q[0], q[3], q[2]]);
                    }
                }
            }
        }
    }
    (verts, tris)
}

/// `n` points of a Fibonacci sphere scaled to the semi-axes `radii`: evenly spread, in
/// general position, so that their hull is a convex polyhedron with 2n − 4 triangles.
pub fn fibonacci_points(n: usize, radii: [f64; 3]) -> Vec<Point3<f64>> {
    let ga = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let a = ga * i as f64;
            Point3::new(radii[0] * r * a.cos(), radii[1] * r * a.sin(), radii[2] * z)
        })
        .collect()
}

/// A UV ellipsoid with `s` longitudes and `m` latitude bands, radii jittered so that no two
/// triangles are coplanar: 2·s·(m − 1) triangles.
pub fn noisy_ellipsoid(s: usize, m: usize, radii: [f64; 3]) -> (Vec<Point3<f64>>, Vec<[usize; 3]>) {
    let mut verts = vec![
        Point3::new(0.0, 0.0, radii[2]),
        Point3::new(0.0, 0.0, -radii[2]),
    ];
    let jitter = |i: usize, j: usize| {
        let h = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
            ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
        let h = (h ^ (h >> 29)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        1.0 + 1e-3 * ((h >> 11) as f64 / (1u64 << 53) as f64 - 0.5)
    };
    for i in 1..m {
        let phi = std::f64::consts::PI * i as f64 / m as f64;
        for j in 0..s {
            let th = 2.0 * std::f64::consts::PI * j as f64 / s as f64;
            let r = jitter(i, j);
            verts.push(Point3::new(
                r * radii[0] * phi.sin() * th.cos(),
                r * radii[1] * phi.sin() * th.sin(),
                r * radii[2] * phi.cos(),
            ));
        }
    }
    let at = |i: usize, j: usize| 2 + (i - 1) * s + j % s;
    let mut tris = Vec::with_capacity(2 * s * (m - 1));
    for j in 0..s {
        tris.push([0, at(1, j), at(1, j + 1)]);
        tris.push([1, at(m - 1, j + 1), at(m - 1, j)]);
    }
    for i in 1..m - 1 {
        for j in 0..s {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            tris.push([a, b, c]);
            tris.push([a, c, d]);
        }
    }
    (verts, tris)
}

/// Triangles for `n` ≈ `target` of the tessellated box: the grid size n with 12n² ≥ target.
pub fn box_grid_for(target: usize) -> usize {
    ((target as f64 / 12.0).sqrt().ceil() as usize).max(1)
}

/// Writes a binary STL (little-endian, zero normals: readers recompute them).
pub fn write_binary_stl(
    path: &Path,
    verts: &[Point3<f64>],
    tris: &[[usize; 3]],
) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    w.write_all(&[0u8; 80])?;
    w.write_all(&(tris.len() as u32).to_le_bytes())?;
    for t in tris {
        w.write_all(&[0u8; 12])?;
        for &v in t {
            for c in verts[v].iter() {
                w.write_all(&(*c as f32).to_le_bytes())?;
            }
        }
        w.write_all(&[0u8; 2])?;
    }
    w.flush()
}

/// Peak resident set size of this process (kB), from `/proc/self/status` (Linux).
pub fn peak_rss_kb() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    s.lines()
        .find(|l| l.starts_with("VmHWM"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

/// Current resident set size (kB).
pub fn rss_kb() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    s.lines()
        .find(|l| l.starts_with("VmRSS"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

/// Resets the peak RSS to the current RSS (`echo 5 > /proc/self/clear_refs`); false when
/// the kernel does not allow it.
pub fn reset_peak_rss() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// A triangle mesh: vertices and counter-clockwise (from outside) triangles.
pub type TriMesh = (Vec<Point3<f64>>, Vec<[usize; 3]>);

/// A surface of revolution about +z through the profile points `(r, z)` (bottom to top),
/// `segments` around. A profile end with r = 0 becomes a pole vertex; a profile end with
/// r > 0 is closed by a flat cap when `cap_bottom` / `cap_top` (else left open).
pub fn revolved(
    profile: &[(f64, f64)],
    segments: usize,
    cap_bottom: bool,
    cap_top: bool,
) -> TriMesh {
    let mut verts = Vec::new();
    let mut rings: Vec<Vec<usize>> = Vec::new();
    for &(r, z) in profile {
        if r == 0.0 {
            verts.push(Point3::new(0.0, 0.0, z));
            rings.push(vec![verts.len() - 1; segments]);
        } else {
            let ring = (0..segments)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / segments as f64;
                    verts.push(Point3::new(r * a.cos(), r * a.sin(), z));
                    verts.len() - 1
                })
                .collect();
            rings.push(ring);
        }
    }
    let mut tris = Vec::new();
    for w in rings.windows(2) {
        let (lo, hi) = (&w[0], &w[1]);
        for k in 0..segments {
            let k1 = (k + 1) % segments;
            // Outward for a profile going up: lo[k], lo[k1], hi[k1], hi[k].
            if lo[k] != lo[k1] {
                tris.push([lo[k], lo[k1], hi[k1]]);
            }
            if hi[k] != hi[k1] {
                tris.push([lo[k], hi[k1], hi[k]]);
            }
        }
    }
    let mut cap = |ring: &[usize], z: f64, up: bool, verts: &mut Vec<Point3<f64>>| {
        verts.push(Point3::new(0.0, 0.0, z));
        let c = verts.len() - 1;
        for k in 0..segments {
            let (a, b) = (ring[k], ring[(k + 1) % segments]);
            tris.push(if up { [c, a, b] } else { [c, b, a] });
        }
    };
    let (first, last) = (profile[0], profile[profile.len() - 1]);
    if cap_bottom && first.0 > 0.0 {
        cap(&rings[0], first.1, false, &mut verts);
    }
    if cap_top && last.0 > 0.0 {
        cap(&rings[rings.len() - 1], last.1, true, &mut verts);
    }
    (verts, tris)
}

/// A UV sphere of radius `r`: `stacks` latitude bands, `segments` around.
pub fn uv_sphere(r: f64, stacks: usize, segments: usize) -> TriMesh {
    let profile: Vec<(f64, f64)> = (0..=stacks)
        .map(|i| {
            let t = std::f64::consts::PI * (1.0 - i as f64 / stacks as f64);
            let (r, z) = (r * t.sin(), r * t.cos());
            (if i == 0 || i == stacks { 0.0 } else { r }, z)
        })
        .collect();
    revolved(&profile, segments, false, false)
}

/// A closed cylinder of radius `r` and height `h` centred at the origin.
pub fn cylinder(r: f64, h: f64, segments: usize) -> TriMesh {
    revolved(&[(r, -h / 2.0), (r, h / 2.0)], segments, true, true)
}

/// A capsule: a cylinder of radius `r` and straight length `h` with hemispherical ends.
pub fn capsule(r: f64, h: f64, stacks: usize, segments: usize) -> TriMesh {
    let half = stacks / 2;
    let mut profile = Vec::new();
    for i in 0..=half {
        let t = std::f64::consts::FRAC_PI_2 * i as f64 / half as f64;
        profile.push((
            if i == 0 { 0.0 } else { r * t.sin() },
            -h / 2.0 - r * t.cos(),
        ));
    }
    for i in 0..=half {
        let t = std::f64::consts::FRAC_PI_2 * (1.0 - i as f64 / half as f64);
        profile.push((
            if i == half { 0.0 } else { r * t.sin() },
            h / 2.0 + r * t.cos(),
        ));
    }
    revolved(&profile, segments, false, false)
}

/// A torus about +z (centred at the origin, lying flat): tube centre radius `big`, tube
/// radius `small`, `rings` around the axis and `sides` around the tube; closed, genus 1,
/// wound outward.
pub fn torus(big: f64, small: f64, rings: usize, sides: usize) -> TriMesh {
    use std::f64::consts::TAU;
    let mut verts = Vec::with_capacity(rings * sides);
    for i in 0..rings {
        let a = TAU * i as f64 / rings as f64;
        for j in 0..sides {
            let b = TAU * j as f64 / sides as f64;
            let rho = big + small * b.cos();
            verts.push(Point3::new(rho * a.cos(), rho * a.sin(), small * b.sin()));
        }
    }
    let id = |i: usize, j: usize| (i % rings) * sides + (j % sides);
    let mut tris = Vec::with_capacity(2 * rings * sides);
    for i in 0..rings {
        for j in 0..sides {
            // (a, b) → outward normal (cos b cos a, cos b sin a, sin b): a, then b, turns
            // counter-clockwise seen from outside.
            let (p, q, r, t) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            tris.push([p, q, r]);
            tris.push([p, r, t]);
        }
    }
    (verts, tris)
}

/// A cup: a cylinder of radius `r`, height `h`, with a bottom and no top (open).
pub fn open_cup(r: f64, h: f64, segments: usize) -> TriMesh {
    revolved(&[(r, 0.0), (r, h)], segments, true, false)
}

/// A washer (annulus prism) with radii `r_in` < `r_out` and thickness `t`: its flat top
/// and bottom are planar faces with a hole.
pub fn washer(r_in: f64, r_out: f64, t: f64, segments: usize) -> TriMesh {
    let mut verts = Vec::new();
    // Rings: 0 outer bottom, 1 outer top, 2 inner top, 3 inner bottom.
    let rings: Vec<Vec<usize>> = [(r_out, 0.0), (r_out, t), (r_in, t), (r_in, 0.0)]
        .iter()
        .map(|&(r, z)| {
            (0..segments)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / segments as f64;
                    verts.push(Point3::new(r * a.cos(), r * a.sin(), z));
                    verts.len() - 1
                })
                .collect()
        })
        .collect();
    let mut tris = Vec::new();
    // The closed profile loop outer-bottom → outer-top → inner-top → inner-bottom → back
    // is traversed so that each band, like `revolved`, faces outward.
    for b in 0..4 {
        let (lo, hi) = (&rings[b], &rings[(b + 1) % 4]);
        for k in 0..segments {
            let k1 = (k + 1) % segments;
            tris.push([lo[k], lo[k1], hi[k1]]);
            tris.push([lo[k], hi[k1], hi[k]]);
        }
    }
    (verts, tris)
}

/// `mesh` with every triangle given its own copies of its vertices (a texture-mapped
/// export: positions duplicated along every seam), optionally nudged by up to `jitter`
/// (float rounding of the export).
pub fn unwelded(mesh: &TriMesh, jitter: f64) -> TriMesh {
    let mut verts = Vec::new();
    let mut tris = Vec::new();
    for (i, t) in mesh.1.iter().enumerate() {
        let mut out = [0; 3];
        for (k, &v) in t.iter().enumerate() {
            let s = if (i + k) % 2 == 0 { jitter } else { -jitter };
            verts.push(mesh.0[v] + nalgebra::Vector3::new(s, -s, s) / 3f64.sqrt());
            out[k] = verts.len() - 1;
        }
        tris.push(out);
    }
    (verts, tris)
}

/// `mesh` with `count` zero-area slivers (a triangle repeating a vertex) and a duplicate
/// of its first triangle added, and its second triangle wound the other way.
pub fn with_slivers(mesh: &TriMesh, count: usize) -> TriMesh {
    let (verts, mut tris) = mesh.clone();
    for k in 0..count {
        let t = tris[k % tris.len()];
        tris.push([t[0], t[1], t[1]]);
    }
    tris.push(tris[0]);
    tris[1].swap(1, 2);
    (verts, tris)
}

/// `mesh` with the triangles `[from, to)` removed (a missing scan patch: open).
pub fn with_missing_patch(mesh: &TriMesh, from: usize, to: usize) -> TriMesh {
    let (verts, mut tris) = mesh.clone();
    tris.drain(from..to);
    (verts, tris)
}

/// A noisy scan of a box: [`tessellated_box`] with every vertex moved by a deterministic
/// pseudo-random offset of up to `noise` (so nothing is coplanar: 12n² triangles).
pub fn noisy_box_scan(n: usize, size: [f64; 3], noise: f64) -> TriMesh {
    let (mut verts, tris) = tessellated_box(n, size);
    let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut r = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for v in &mut verts {
        *v += nalgebra::Vector3::new(r(), r(), r()) * noise;
    }
    (verts, tris)
}

/// |x|^e with the sign of x (superquadric exponents).
fn signed_pow(x: f64, e: f64) -> f64 {
    x.signum() * x.abs().powf(e)
}

/// A closed surface over a latitude/longitude grid: `point(u, v)` with latitude u in
/// (−π/2, π/2) on `stacks − 1` rings and longitude v in [0, 2π) on `segments`, plus the
/// poles `point(∓π/2, 0)`; wound outward like [`uv_sphere`].
pub fn uv_surface(
    stacks: usize,
    segments: usize,
    point: impl Fn(f64, f64) -> Point3<f64>,
) -> TriMesh {
    use std::f64::consts::{FRAC_PI_2, PI, TAU};
    let mut verts = vec![point(-FRAC_PI_2, 0.0)];
    let mut rings: Vec<Vec<usize>> = vec![vec![0; segments]];
    for i in 1..stacks {
        let u = -FRAC_PI_2 + PI * i as f64 / stacks as f64;
        let ring = (0..segments)
            .map(|k| {
                verts.push(point(u, TAU * k as f64 / segments as f64));
                verts.len() - 1
            })
            .collect();
        rings.push(ring);
    }
    verts.push(point(FRAC_PI_2, 0.0));
    rings.push(vec![verts.len() - 1; segments]);
    let mut tris = Vec::new();
    for w in rings.windows(2) {
        let (lo, hi) = (&w[0], &w[1]);
        for k in 0..segments {
            let k1 = (k + 1) % segments;
            if lo[k] != lo[k1] {
                tris.push([lo[k], lo[k1], hi[k1]]);
            }
            if hi[k] != hi[k1] {
                tris.push([lo[k], hi[k1], hi[k]]);
            }
        }
    }
    (verts, tris)
}

/// A superquadric with semi-axes `radii` and shape exponents `e1` (latitude) and `e2`
/// (longitude): 1, 1 is an ellipsoid, small exponents a rounded box, 2 an octahedron-like
/// shape.
pub fn superquadric(radii: [f64; 3], e1: f64, e2: f64, stacks: usize, segments: usize) -> TriMesh {
    uv_surface(stacks, segments, |u, v| {
        let (cu, su) = (u.cos(), u.sin());
        Point3::new(
            radii[0] * signed_pow(cu, e1) * signed_pow(v.cos(), e2),
            radii[1] * signed_pow(cu, e1) * signed_pow(v.sin(), e2),
            radii[2] * signed_pow(su, e1),
        )
    })
}

/// Moves every vertex by a deterministic pseudo-random offset of up to `noise` per axis.
pub fn jittered(mesh: &TriMesh, noise: f64, seed: u64) -> TriMesh {
    let (mut verts, tris) = mesh.clone();
    let mut s: u64 = seed | 1;
    let mut r = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for v in &mut verts {
        *v += nalgebra::Vector3::new(r(), r(), r()) * noise;
    }
    (verts, tris)
}

/// A noisy scan of a closed cylinder (radius `r`, height `h`, base at z = 0): `rings`
/// bands of `segments` quads on the side, fan caps, every vertex jittered by up to
/// `noise`: 2·segments·(rings + 1) triangles.
pub fn noisy_cylinder_scan(r: f64, h: f64, segments: usize, rings: usize, noise: f64) -> TriMesh {
    let profile: Vec<(f64, f64)> = (0..=rings)
        .map(|i| (r, h * i as f64 / rings as f64))
        .collect();
    jittered(
        &revolved(&profile, segments, true, true),
        noise,
        0x2545_f491_4f6c_dd1d,
    )
}

/// A solid mug with a handle (non-convex, genus 1): a closed cylinder of radius `r` and
/// height `h` (base at z = 0, `segments` around, `rings` bands) with a square-section handle
/// on the +x side, a half ring in the xz plane joining the side quads of bands `rings / 4`
/// and `3 rings / 4` at longitude index 0, `steps` sections along it.
pub fn mug_with_handle(r: f64, h: f64, segments: usize, rings: usize, steps: usize) -> TriMesh {
    let dz = h / rings as f64;
    let (j1, j2) = (rings / 4, 3 * rings / 4);
    let at = |i: usize, k: usize| i * segments + k % segments;
    let mut verts = Vec::new();
    for i in 0..=rings {
        for k in 0..segments {
            let a = std::f64::consts::TAU * k as f64 / segments as f64;
            verts.push(Point3::new(r * a.cos(), r * a.sin(), dz * i as f64));
        }
    }
    let mut tris = Vec::new();
    for i in 0..rings {
        for k in 0..segments {
            if k == 0 && (i == j1 || i == j2) {
                continue; // the handle's ends
            }
            let (a, b, c, d) = (at(i, k), at(i, k + 1), at(i + 1, k + 1), at(i + 1, k));
            tris.push([a, b, c]);
            tris.push([a, c, d]);
        }
    }
    for (ring, z, up) in [(0, 0.0, false), (rings, h, true)] {
        verts.push(Point3::new(0.0, 0.0, z));
        let c = verts.len() - 1;
        for k in 0..segments {
            let (a, b) = (at(ring, k), at(ring, k + 1));
            tris.push(if up { [c, a, b] } else { [c, b, a] });
        }
    }
    // Handle sections: corners (s, t) ∈ [(−,−), (+,−), (+,+), (−,+)] along y and along
    // the path's outward normal N; the end sections are the body's quads.
    let wy = 0.5 * r * (std::f64::consts::TAU / segments as f64).sin();
    let wn = 0.5 * dz;
    let (z_lo, z_hi) = (dz * (j1 as f64 + 0.5), dz * (j2 as f64 + 0.5));
    let (zc, rho) = (0.5 * (z_lo + z_hi), 0.5 * (z_hi - z_lo));
    let signs = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
    let mut sections: Vec<[usize; 4]> = vec![[at(j1 + 1, 0), at(j1 + 1, 1), at(j1, 1), at(j1, 0)]];
    for step in 1..steps {
        let th = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * step as f64 / steps as f64;
        let p = Point3::new(r + rho * th.cos(), wy, zc + rho * th.sin());
        let n = nalgebra::Vector3::new(th.cos(), 0.0, th.sin());
        sections.push(signs.map(|(s, t)| {
            verts.push(p + nalgebra::Vector3::y() * (s * wy) + n * (t * wn));
            verts.len() - 1
        }));
    }
    sections.push([at(j2, 0), at(j2, 1), at(j2 + 1, 1), at(j2 + 1, 0)]);
    for w in sections.windows(2) {
        let (a, b) = (w[0], w[1]);
        for k in 0..4 {
            let k1 = (k + 1) % 4;
            tris.push([a[k], b[k1], a[k1]]);
            tris.push([a[k], b[k], b[k1]]);
        }
    }
    (verts, tris)
}

/// A bottle's profile `(r, z)` for [`revolved`]: body, shoulder and a 13 mm neck.
pub const BOTTLE_PROFILE: [(f64, f64); 7] = [
    (0.0, 0.0),
    (0.032, 0.0),
    (0.033, 0.06),
    (0.028, 0.085),
    (0.013, 0.1),
    (0.013, 0.12),
    (0.0, 0.12),
];

/// The generated corpus of realistic meshes (no downloads) for the table-scene test and
/// benchmark: `(name, mesh)`, sizes 5–10 cm, bases near z = 0 or centred (see
/// [`corpus_scene_toml`], which sets every one on the table).
pub fn corpus() -> Vec<(&'static str, TriMesh)> {
    let cyl = cylinder(0.03, 0.09, 24);
    let cup_profile = [(0.0, 0.0), (0.028, 0.0), (0.036, 0.09), (0.0, 0.09)];
    // Added last, not tuned on: a wine glass (foot, stem, bowl open at the top).
    let glass = [
        (0.0, 0.0),
        (0.032, 0.0),
        (0.032, 0.004),
        (0.005, 0.012),
        (0.005, 0.07),
        (0.028, 0.085),
        (0.036, 0.115),
        (0.035, 0.15),
    ];
    vec![
        ("sphere_16x32", uv_sphere(0.035, 16, 32)),
        ("sphere_32x64", uv_sphere(0.035, 32, 64)),
        ("cylinder_24", cyl.clone()),
        ("cylinder_128", cylinder(0.03, 0.09, 128)),
        ("capsule_16x32", capsule(0.025, 0.05, 16, 32)),
        ("capsule_32x64", capsule(0.025, 0.05, 32, 64)),
        (
            "superquadric_box",
            superquadric([0.03, 0.025, 0.04], 0.3, 0.3, 24, 48),
        ),
        (
            "superquadric_ellipsoid",
            superquadric([0.035, 0.028, 0.045], 1.0, 1.0, 24, 48),
        ),
        ("bottle", revolved(&BOTTLE_PROFILE, 48, false, false)),
        ("cup_closed", revolved(&cup_profile, 48, false, false)),
        ("cup_open", open_cup(0.035, 0.09, 48)),
        ("mug_with_handle", mug_with_handle(0.035, 0.09, 48, 24, 12)),
        ("washer", washer(0.012, 0.035, 0.012, 48)),
        ("seams", unwelded(&cyl, 1e-9)),
        ("slivers", with_slivers(&cyl, 5)),
        (
            "missing_patch",
            with_missing_patch(&uv_sphere(0.035, 32, 64), 900, 910),
        ),
        (
            "noisy_box_scan",
            noisy_box_scan(30, [0.06, 0.05, 0.08], 2e-5),
        ),
        (
            "noisy_cylinder_scan",
            noisy_cylinder_scan(0.032, 0.09, 200, 40, 5e-5),
        ),
        ("torus", torus(0.035, 0.014, 48, 24)),
        ("wine_glass", revolved(&glass, 48, false, false)),
        ("sphere_24x48", uv_sphere(0.04, 24, 48)),
    ]
}

/// Writes `mesh` as `dir/name.stl` and returns [`corpus_scene_toml`] for it: the lowest
/// point taken after the STL's f32 rounding, so the mesh as read stands exactly on the
/// table.
pub fn write_corpus_scene(
    dir: &Path,
    urdf: &Path,
    name: &str,
    mesh: &TriMesh,
    mu: f64,
) -> std::io::Result<String> {
    let path = dir.join(format!("{name}.stl"));
    write_binary_stl(&path, &mesh.0, &mesh.1)?;
    let min_z = mesh
        .0
        .iter()
        .map(|v| v.z as f32 as f64)
        .fold(f64::INFINITY, f64::min);
    Ok(corpus_scene_toml(urdf, &path, min_z, mu))
}

/// A scene (TOML) with the Puma + Salisbury hand and `mesh_path` standing on a table in
/// front of it: the mesh's lowest point `min_z` (mesh frame) is set on the table top.
pub fn corpus_scene_toml(urdf: &Path, mesh_path: &Path, min_z: f64, mu: f64) -> String {
    let z = 0.45 - min_z;
    format!(
        "[robot]\nurdf = {:?}\n\n[object]\nmesh = {:?}\npose = {{ position = [0.35, 0.45, {z}] }}\n\
         mu = {mu}\n\n[[obstacles]]\nname = \"table\"\nbox = [1.0, 0.7, 0.45]\n\
         pose = {{ position = [0.35, 0.60, 0.225] }}\n",
        urdf.display().to_string(),
        mesh_path.display().to_string()
    )
}
