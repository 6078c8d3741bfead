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
