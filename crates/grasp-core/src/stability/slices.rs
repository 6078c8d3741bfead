//! The common-offset chord test of the triple search (`docs/design.md` "Pair-level
//! pruning"): in the plane {**x** : **m**·**x** = d} every contact segment of face i lies
//! on the slice of its contact polygon at that d, so a grasp in orientation **m** with
//! margin ≥ L needs one offset d at which all three slices are at least L long.
//!
//! For a planar convex polygon, the slice length along **t** = **m** × **n** is a concave
//! function of d, linear between consecutive vertex heights **m**·**p** (Brunn–Minkowski
//! in the plane): the offsets where it is ≥ L form one interval, found exactly from the
//! lengths at the vertex heights. The test fails when the three intervals do not meet.

// `!(x > 0.0)` is deliberate: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use nalgebra::{Point3, Vector3};

/// Relative slack on the slice lengths and the interval ends against round-off.
const SLICE_SLACK: f64 = 1e-9;

/// Whether some offset d gives every polygon of `polys` (planar, convex, unit normals
/// `normals`) a slice of length ≥ `min_len` in the planes of unit normal `m`; `true`
/// (cannot exclude) when a slice direction is undefined. `scale` sizes the absolute slack.
pub(super) fn common_offset_admits(
    polys: &[&[Point3<f64>]; 3],
    normals: &[Vector3<f64>; 3],
    m: &Vector3<f64>,
    min_len: f64,
    scale: f64,
) -> bool {
    let slack = SLICE_SLACK * scale;
    let mut lo = f64::NEG_INFINITY;
    let mut hi = f64::INFINITY;
    for (pts, n) in polys.iter().zip(normals) {
        let t = m.cross(n);
        let len = t.norm();
        if !(len > 1e-12) || pts.len() < 2 {
            return true;
        }
        let Some((a, b)) = superlevel_interval(pts, &(t / len), m, min_len - slack) else {
            return false;
        };
        lo = lo.max(a);
        hi = hi.min(b);
    }
    lo <= hi + slack
}

/// The convex hull of the planar polygon `pts` (unit normal `n`), as a subset of its
/// vertices in counter-clockwise order about `n` (Andrew's monotone chain in the plane):
/// every slice of `pts` lies in the same slice of its hull, so the test holds for a
/// non-convex face through its hull.
pub(super) fn planar_hull(pts: &[Point3<f64>], n: &Vector3<f64>) -> Vec<Point3<f64>> {
    if pts.len() < 3 {
        return pts.to_vec();
    }
    let u = crate::plane::any_perpendicular(n);
    let v = n.cross(&u);
    let mut idx: Vec<(f64, f64, usize)> = pts
        .iter()
        .enumerate()
        .map(|(i, p)| (u.dot(&p.coords), v.dot(&p.coords), i))
        .collect();
    idx.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let turn = |o: &(f64, f64, usize), a: &(f64, f64, usize), b: &(f64, f64, usize)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f64, f64, usize)> = Vec::with_capacity(2 * idx.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64, usize)>> = if pass == 0 {
            Box::new(idx.iter())
        } else {
            Box::new(idx.iter().rev())
        };
        for p in iter {
            while hull.len() >= start + 2
                && turn(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(*p);
        }
        hull.pop();
    }
    hull.into_iter().map(|(_, _, i)| pts[i]).collect()
}

/// Directions of the circumscribed polygon of [`slice_outline`].
const OUTLINE_SIDES: usize = 16;

/// A convex polygon in the plane of the planar polygon `pts` (unit normal `n`) that
/// contains it, with at most [`OUTLINE_SIDES`] vertices: its convex hull when that is
/// small, else the intersection of the hull's supporting half-planes in
/// [`OUTLINE_SIDES`] equally spaced directions (each vertex where two consecutive
/// supporting lines meet). Its slices contain those of `pts`, so the slice test stays
/// necessary while costing O(sides²) per face instead of O(vertices²).
pub(super) fn slice_outline(pts: &[Point3<f64>], n: &Vector3<f64>) -> Vec<Point3<f64>> {
    let hull = planar_hull(pts, n);
    if hull.len() <= OUTLINE_SIDES {
        return hull;
    }
    let u = crate::plane::any_perpendicular(n);
    let v = n.cross(&u);
    let c = n.dot(&hull[0].coords);
    let dir = |j: usize| {
        let phi = std::f64::consts::TAU * j as f64 / OUTLINE_SIDES as f64;
        (phi.cos(), phi.sin())
    };
    let support: Vec<f64> = (0..OUTLINE_SIDES)
        .map(|j| {
            let (a, b) = dir(j);
            hull.iter()
                .map(|p| a * u.dot(&p.coords) + b * v.dot(&p.coords))
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .collect();
    // Widened by a relative 1e-12 of the extent so round-off never cuts the polygon.
    let extent = support.iter().map(|h| h.abs()).fold(0.0, f64::max);
    (0..OUTLINE_SIDES)
        .map(|j| {
            let k = (j + 1) % OUTLINE_SIDES;
            let ((a1, b1), (a2, b2)) = (dir(j), dir(k));
            let (h1, h2) = (support[j] + 1e-12 * extent, support[k] + 1e-12 * extent);
            let det = a1 * b2 - a2 * b1;
            let x = (h1 * b2 - h2 * b1) / det;
            let y = (a1 * h2 - a2 * h1) / det;
            Point3::from(u * x + v * y + n * c)
        })
        .collect()
}

/// The offsets d where the slice of the convex polygon `pts` by the plane **m**·**x** = d
/// is at least `min_len` long along **t**: an interval, `None` when empty.
fn superlevel_interval(
    pts: &[Point3<f64>],
    t: &Vector3<f64>,
    m: &Vector3<f64>,
    min_len: f64,
) -> Option<(f64, f64)> {
    let mut heights: Vec<f64> = pts.iter().map(|p| m.dot(&p.coords)).collect();
    heights.sort_by(f64::total_cmp);
    heights.dedup();
    let lengths: Vec<f64> = heights
        .iter()
        .map(|&d| slice_length(pts, t, m, d) * (1.0 + SLICE_SLACK))
        .collect();
    let above: Vec<usize> = (0..heights.len())
        .filter(|&j| lengths[j] >= min_len)
        .collect();
    let (&first, &last) = (above.first()?, above.last()?);
    // Linear between breakpoints: where the length crosses min_len.
    let cross = |j: usize, k: usize| {
        let (dj, dk, lj, lk) = (heights[j], heights[k], lengths[j], lengths[k]);
        if lk > lj {
            dj + (dk - dj) * ((min_len - lj) / (lk - lj)).clamp(0.0, 1.0)
        } else {
            dj
        }
    };
    let a = if first > 0 {
        cross(first - 1, first)
    } else {
        heights[0]
    };
    let b = if last + 1 < heights.len() {
        cross(last + 1, last)
    } else {
        heights[last]
    };
    Some((a.min(heights[first]), b.max(heights[last])))
}

/// The extent along **t** of the convex polygon `pts` cut by the plane **m**·**x** = d
/// (edges crossing or touching it; 0 when it misses).
fn slice_length(pts: &[Point3<f64>], t: &Vector3<f64>, m: &Vector3<f64>, d: f64) -> f64 {
    let k = pts.len();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for j in 0..k {
        let (p, q) = (pts[j], pts[(j + 1) % k]);
        let (hp, hq) = (m.dot(&p.coords) - d, m.dot(&q.coords) - d);
        let mut add = |x: Point3<f64>| {
            let s = t.dot(&x.coords);
            lo = lo.min(s);
            hi = hi.max(s);
        };
        if hp == 0.0 {
            add(p);
        }
        if (hp < 0.0 && hq > 0.0) || (hp > 0.0 && hq < 0.0) {
            add(p + (q - p) * (hp / (hp - hq)));
        }
    }
    if hi >= lo { hi - lo } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng, rngs::StdRng};

    /// The interval test against brute force: random convex polygons (regular polygons
    /// sheared in random planes) and random plane normals; an offset sampled where all
    /// three slices are long enough is always inside the common interval.
    #[test]
    fn never_excludes_an_offset_where_all_slices_are_long_enough() {
        let mut rng = StdRng::seed_from_u64(17);
        let mut hits = 0;
        for _ in 0..3000 {
            let m = Vector3::new(rng.random(), rng.random::<f64>(), rng.random::<f64>())
                .map(|x: f64| x - 0.5)
                .normalize();
            let mut polys = Vec::new();
            let mut normals = Vec::new();
            for _ in 0..3 {
                let n = (m * rng.random_range(-0.4..0.4)
                    + Vector3::new(rng.random(), rng.random::<f64>(), rng.random::<f64>())
                        .map(|x: f64| x - 0.5))
                .normalize();
                let u = n.cross(&Vector3::new(0.3, 0.5, 0.8)).normalize();
                let v = n.cross(&u);
                let c = Point3::from(m * rng.random_range(-0.01..0.01));
                let k = rng.random_range(3..7);
                let (a, b) = (rng.random_range(0.005..0.02), rng.random_range(0.005..0.02));
                let pts: Vec<Point3<f64>> = (0..k)
                    .map(|j| {
                        let phi = std::f64::consts::TAU * j as f64 / k as f64;
                        c + u * (a * phi.cos()) + v * (b * phi.sin())
                    })
                    .collect();
                polys.push(pts);
                normals.push(n);
            }
            let polys = [0, 1, 2].map(|i| polys[i].as_slice());
            let normals = [normals[0], normals[1], normals[2]];
            let min_len = rng.random_range(0.0..0.02);
            let admits = common_offset_admits(&polys, &normals, &m, min_len, 0.05);
            for _ in 0..50 {
                let d = rng.random_range(-0.03..0.03);
                let ok = (0..3).all(|i| {
                    let t = m.cross(&normals[i]).normalize();
                    slice_length(polys[i], &t, &m, d) >= min_len
                });
                if ok {
                    hits += 1;
                    assert!(admits, "offset {d} has all slices ≥ {min_len}");
                }
            }
        }
        assert!(hits > 100, "{hits}");
    }

    /// A random unit normal n and an orthonormal in-plane pair (u, v) with u × v = n.
    fn random_plane(rng: &mut StdRng) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let n = Vector3::new(rng.random(), rng.random::<f64>(), rng.random::<f64>())
            .map(|x: f64| x - 0.5)
            .normalize();
        let u = crate::plane::any_perpendicular(&n);
        (n, u, n.cross(&u))
    }

    /// The hull is convex (left turns about n) and contains every input point.
    #[test]
    fn planar_hull_contains_the_polygon() {
        let mut rng = StdRng::seed_from_u64(5);
        for _ in 0..200 {
            let (n, u, v) = random_plane(&mut rng);
            let pts: Vec<Point3<f64>> = (0..rng.random_range(3..30))
                .map(|_| {
                    Point3::from(u * rng.random_range(-1.0..1.0) + v * rng.random_range(-1.0..1.0))
                })
                .collect();
            let hull = planar_hull(&pts, &n);
            assert!(hull.len() >= 3);
            for j in 0..hull.len() {
                let (a, b) = (hull[j], hull[(j + 1) % hull.len()]);
                for p in &pts {
                    assert!(
                        n.dot(&(b - a).cross(&(p - a))) >= -1e-12,
                        "outside the hull"
                    );
                }
            }
        }
    }

    /// The outline contains the polygon and has at most OUTLINE_SIDES vertices.
    #[test]
    fn slice_outline_contains_the_polygon() {
        let mut rng = StdRng::seed_from_u64(8);
        for _ in 0..200 {
            let (n, u, v) = random_plane(&mut rng);
            let c = n * rng.random_range(-0.1..0.1);
            let k = rng.random_range(3..200);
            let pts: Vec<Point3<f64>> = (0..k)
                .map(|j| {
                    let phi = std::f64::consts::TAU * j as f64 / k as f64;
                    let r = rng.random_range(0.5..1.0);
                    Point3::from(c + u * (r * phi.cos()) + v * (0.6 * r * phi.sin()))
                })
                .collect();
            let outline = slice_outline(&pts, &n);
            assert!(outline.len() <= OUTLINE_SIDES);
            for j in 0..outline.len() {
                let (a, b) = (outline[j], outline[(j + 1) % outline.len()]);
                assert!(n.dot(&(a - Point3::from(c))).abs() < 1e-12);
                for p in &pts {
                    assert!(
                        n.dot(&(b - a).cross(&(p - a))) >= -1e-12,
                        "outside the outline"
                    );
                }
            }
        }
    }
}
