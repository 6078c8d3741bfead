//! Incremental 3-D convex hull (beneath–beyond), for [`Polyhedron::convex_hull`].
//!
//! O(n·F): each point removes the hull triangles it sees (signed distance above a
//! tolerance relative to the cloud's extent) and closes the hole with a cone of new
//! triangles over the horizon. Points within the tolerance of the hull are dropped, so
//! coplanar points never create slivers.
//!
//! [`Polyhedron::convex_hull`]: crate::Polyhedron::convex_hull

// `!(x > 0.0)` is deliberate: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use nalgebra::{Point3, Vector3};
use std::collections::HashSet;

/// Outward counter-clockwise hull triangles (indices into `points`), or `None` when the
/// points span less than three dimensions.
pub(crate) fn hull_triangles(points: &[Point3<f64>]) -> Option<Vec<[usize; 3]>> {
    let n = points.len();
    if n < 4 {
        return None;
    }
    let mut lo = points[0].coords;
    let mut hi = points[0].coords;
    for p in points {
        lo = lo.inf(&p.coords);
        hi = hi.sup(&p.coords);
    }
    let scale = (hi - lo).norm();
    if !(scale > 0.0) {
        return None;
    }
    let eps = 1e-10 * scale;
    // Initial tetrahedron from extreme points.
    let i0 = (0..n).min_by(|&a, &b| points[a].x.total_cmp(&points[b].x))?;
    let i1 = (0..n).max_by(|&a, &b| {
        (points[a] - points[i0])
            .norm()
            .total_cmp(&(points[b] - points[i0]).norm())
    })?;
    let d01 = (points[i1] - points[i0]).normalize();
    let line_dist = |p: &Point3<f64>| {
        let v = p - points[i0];
        (v - d01 * v.dot(&d01)).norm()
    };
    let i2 = (0..n).max_by(|&a, &b| line_dist(&points[a]).total_cmp(&line_dist(&points[b])))?;
    if line_dist(&points[i2]) <= eps {
        return None;
    }
    let nrm = (points[i1] - points[i0])
        .cross(&(points[i2] - points[i0]))
        .normalize();
    let pd = |p: &Point3<f64>| (p - points[i0]).dot(&nrm);
    let i3 = (0..n).max_by(|&a, &b| pd(&points[a]).abs().total_cmp(&pd(&points[b]).abs()))?;
    if pd(&points[i3]).abs() <= eps {
        return None;
    }
    let inner: Vector3<f64> =
        (points[i0].coords + points[i1].coords + points[i2].coords + points[i3].coords) / 4.0;
    let mut faces: Vec<([usize; 3], Vector3<f64>, f64)> = Vec::new();
    let push = |faces: &mut Vec<([usize; 3], Vector3<f64>, f64)>, t: [usize; 3]| {
        let (a, b, c) = (points[t[0]], points[t[1]], points[t[2]]);
        let mut nn = (b - a).cross(&(c - a));
        let len = nn.norm();
        nn /= len;
        let mut t = t;
        if nn.dot(&(inner - a.coords)) > 0.0 {
            t.swap(1, 2);
            nn = -nn;
        }
        let off = nn.dot(&points[t[0]].coords);
        faces.push((t, nn, off));
    };
    for t in [[i0, i1, i2], [i0, i1, i3], [i0, i2, i3], [i1, i2, i3]] {
        push(&mut faces, t);
    }
    let used: HashSet<usize> = [i0, i1, i2, i3].into_iter().collect();
    for p in 0..n {
        if used.contains(&p) {
            continue;
        }
        let pp = points[p].coords;
        let visible: Vec<bool> = faces
            .iter()
            .map(|(_, nn, off)| nn.dot(&pp) - off > eps)
            .collect();
        if !visible.iter().any(|&v| v) {
            continue;
        }
        let mut vis_edges: HashSet<(usize, usize)> = HashSet::new();
        for (f, _, _) in faces
            .iter()
            .zip(&visible)
            .filter(|(_, v)| **v)
            .map(|(f, _)| f)
        {
            for k in 0..3 {
                vis_edges.insert((f[k], f[(k + 1) % 3]));
            }
        }
        let mut horizon: Vec<(usize, usize)> = vis_edges
            .iter()
            .copied()
            .filter(|&(a, b)| !vis_edges.contains(&(b, a)))
            .collect();
        horizon.sort_unstable();
        let mut kept: Vec<([usize; 3], Vector3<f64>, f64)> = faces
            .iter()
            .zip(&visible)
            .filter(|(_, v)| !**v)
            .map(|(f, _)| *f)
            .collect();
        for (a, b) in horizon {
            let (pa, pb) = (points[a], points[b]);
            let mut nn = (pb - pa).cross(&(points[p] - pa));
            let len = nn.norm();
            if !(len > 0.0) {
                continue;
            }
            nn /= len;
            kept.push(([a, b, p], nn, nn.dot(&pa.coords)));
        }
        faces = kept;
    }
    Some(faces.into_iter().map(|(t, _, _)| t).collect())
}
