//! The true surface near each face, for the true-surface checks (`docs/design.md` §2.14):
//! the surface's elements (the true triangles, or an exact polyhedron's own faces) with
//! their bounding boxes and normals, and per face the elements that a contact on it can
//! come within the distance bound δ of (`reach`: every element whose box is within δ of
//! the face's box and which comes within 2δ of its plane).
//! Built once per polyhedron, on first use, from plain data (no polyhedron type here).

// `!(x > 0.0)` is deliberate: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::surface::closest_on_triangle;
use nalgebra::{Point3, Vector3};
use std::sync::{Arc, OnceLock};

/// The elements of a true surface, by index: what the index and the checks need of them.
pub(crate) trait SurfaceElements {
    /// How many there are.
    fn count(&self) -> usize;
    /// Element `i`'s axis-aligned box (lo, hi).
    fn bounds(&self, i: usize) -> (Point3<f64>, Point3<f64>);
    /// Element `i`'s outward unit normal (`None` when degenerate).
    fn normal(&self, i: usize) -> Option<Vector3<f64>>;
    /// Distance from `p` to element `i`.
    fn distance(&self, i: usize, p: &Point3<f64>) -> f64;
    /// The range (min, max) of **n**·v over element `i`'s vertices v.
    fn heights(&self, i: usize, n: &Vector3<f64>) -> (f64, f64);
}

/// Distance from `p` to the triangle (for [`SurfaceElements`] over triangles).
pub(crate) fn triangle_distance(p: &Point3<f64>, [a, b, c]: &[Point3<f64>; 3]) -> f64 {
    (closest_on_triangle(p, a, b, c) - p).norm()
}

/// The range of **n**·p over a point set.
pub(crate) fn heights_of<'a>(
    pts: impl IntoIterator<Item = &'a Point3<f64>>,
    n: &Vector3<f64>,
) -> (f64, f64) {
    pts.into_iter()
        .map(|p| n.dot(&p.coords))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), h| {
            (lo.min(h), hi.max(h))
        })
}

/// The box of a point set.
pub(crate) fn bounds_of<'a>(
    pts: impl IntoIterator<Item = &'a Point3<f64>>,
) -> (Point3<f64>, Point3<f64>) {
    let mut lo = Point3::from(Vector3::repeat(f64::INFINITY));
    let mut hi = Point3::from(Vector3::repeat(f64::NEG_INFINITY));
    for p in pts {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    (lo, hi)
}

/// What the index is built from, per face: its box, unit normal and plane offset.
pub(crate) struct FaceBox {
    pub(crate) lo: Point3<f64>,
    pub(crate) hi: Point3<f64>,
    pub(crate) normal: Vector3<f64>,
    /// Plane offset h (the face lies in **n**·x = h).
    pub(crate) offset: f64,
}

/// The index of module docs.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SurfaceIndex {
    /// Per face: elements whose box is within δ of the face's box and which come within δ
    /// of its plane.
    pub(crate) reach: Vec<Vec<u32>>,
    /// Per element, its outward unit normal (NaN when degenerate): the in-search check
    /// tests the cone first and measures the distance only where the force leaves it.
    pub(crate) normals: Vec<Vector3<f64>>,
    /// δ (m).
    pub(crate) bound: f64,
}

impl SurfaceIndex {
    /// The index over `elements` for the faces `faces` with distance bound `bound`.
    /// Elements are filed in a uniform grid ([`Grid`]), so each face visits only the
    /// cells its box (inflated by δ) can overlap.
    pub(crate) fn build(elements: &impl SurfaceElements, faces: &[FaceBox], bound: f64) -> Self {
        let grid = Grid::new(elements, faces, bound);
        let slack = Vector3::repeat(bound);
        let mut reach = Vec::with_capacity(faces.len());
        for f in faces {
            let (lo, hi) = (f.lo - slack, f.hi + slack);
            // The contacts looked up lie within δ of the face's plane: an element whose
            // heights over it all differ from h by more than 2δ cannot come within δ of one.
            let near_plane = |i: usize| {
                let (a, b) = elements.heights(i, &f.normal);
                a <= f.offset + 2.0 * bound && b >= f.offset - 2.0 * bound
            };
            let mut near: Vec<u32> = grid
                .overlapping(&lo.coords, &hi.coords)
                .filter(|&i| {
                    let (elo, ehi) = elements.bounds(i as usize);
                    (0..3).all(|k| elo[k] <= hi[k] && ehi[k] >= lo[k]) && near_plane(i as usize)
                })
                .collect();
            near.sort_unstable();
            reach.push(near);
        }
        let normals = (0..elements.count())
            .map(|i| elements.normal(i).unwrap_or(Vector3::repeat(f64::NAN)))
            .collect();
        Self {
            reach,
            normals,
            bound,
        }
    }
}

/// A uniform grid over the elements, in compressed form: each element filed once, under
/// the cell of its box's low corner, in one sorted list (12 bytes an element, whatever the
/// cell size). The cell is at least the largest element extent, so a box query visits the
/// cells of its own box widened by one cell below.
struct Grid {
    cell: f64,
    origin: Vector3<f64>,
    /// (cell key, element), sorted.
    filed: Vec<(u64, u32)>,
}

/// Bits of each axis of a packed cell key.
const KEY_BITS: u32 = 21;

impl Grid {
    /// The cell: the median face extent, at least δ and the largest element extent (and at
    /// least 2⁻²¹ of the whole extent, so the keys fit).
    fn new(elements: &impl SurfaceElements, faces: &[FaceBox], bound: f64) -> Self {
        let count = elements.count();
        let boxes = (0..count).map(|i| elements.bounds(i));
        let (mut lo, mut hi) = (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        );
        let mut largest: f64 = 0.0;
        for (a, b) in boxes {
            lo = lo.inf(&a.coords);
            hi = hi.sup(&b.coords);
            largest = largest.max((b - a).amax());
        }
        let mut extents: Vec<f64> = faces
            .iter()
            .map(|f| (f.hi - f.lo).amax())
            .filter(|e| e.is_finite())
            .collect();
        extents.sort_by(f64::total_cmp);
        let median = extents.get(extents.len() / 2).copied().unwrap_or(0.0);
        let whole = (hi - lo).amax();
        let cell = median
            .max(bound)
            .max(largest)
            .max(whole / f64::from(1u32 << (KEY_BITS - 1)))
            .max(f64::MIN_POSITIVE);
        let origin = if lo.x.is_finite() {
            lo
        } else {
            Vector3::zeros()
        };
        let mut grid = Self {
            cell,
            origin,
            filed: Vec::with_capacity(count),
        };
        for i in 0..count {
            let (a, _) = elements.bounds(i);
            let key = Self::key(grid.cell_of(&a.coords));
            grid.filed.push((key, i as u32));
        }
        grid.filed.sort_unstable();
        grid
    }

    /// The cell coordinates of a point (clamped to the key range).
    fn cell_of(&self, p: &Vector3<f64>) -> [u64; 3] {
        let max = f64::from((1u32 << KEY_BITS) - 1);
        let c = (p - self.origin) / self.cell;
        [c.x, c.y, c.z].map(|x| x.floor().clamp(0.0, max) as u64)
    }

    fn key([x, y, z]: [u64; 3]) -> u64 {
        (x << (2 * KEY_BITS)) | (y << KEY_BITS) | z
    }

    /// The elements filed in the cells a box [`lo`, `hi`] can overlap (a superset: the
    /// caller tests the boxes).
    fn overlapping(&self, lo: &Vector3<f64>, hi: &Vector3<f64>) -> impl Iterator<Item = u32> + '_ {
        let a = self.cell_of(&(lo - Vector3::repeat(self.cell)));
        let b = self.cell_of(hi);
        (a[0]..=b[0]).flat_map(move |x| {
            (a[1]..=b[1]).flat_map(move |y| {
                let (start, end) = (Self::key([x, y, a[2]]), Self::key([x, y, b[2]]));
                let from = self.filed.partition_point(|&(k, _)| k < start);
                self.filed[from..]
                    .iter()
                    .take_while(move |&&(k, _)| k <= end)
                    .map(|&(_, i)| i)
            })
        })
    }
}

/// The lazily built [`SurfaceIndex`] of a polyhedron: a cache, so it takes no part in
/// equality (two polyhedra are equal whether or not either has built it).
#[derive(Debug, Clone, Default)]
pub(crate) struct IndexCell(OnceLock<Arc<SurfaceIndex>>);

impl PartialEq for IndexCell {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl IndexCell {
    /// The index, built by `build` on first use.
    pub(crate) fn get_or_init(&self, build: impl FnOnce() -> SurfaceIndex) -> &SurfaceIndex {
        self.0.get_or_init(|| Arc::new(build()))
    }
}

/// Distance from `p` to the planar polygon `pts` (unit normal `n`): the height above its
/// plane when the foot lies inside (crossing number in the plane), else the distance to
/// the nearest edge.
pub(crate) fn polygon_distance(p: &Point3<f64>, pts: &[Point3<f64>], n: &Vector3<f64>) -> f64 {
    let o = pts[0];
    let height = n.dot(&(p - o));
    let foot = p - n * height;
    let e1 = (pts[1] - o).normalize();
    let e2 = n.cross(&e1);
    let plane = |q: &Point3<f64>| ((q - o).dot(&e1), (q - o).dot(&e2));
    let (fx, fy) = plane(&foot);
    let k = pts.len();
    let mut inside = false;
    for j in 0..k {
        let ((ax, ay), (bx, by)) = (plane(&pts[j]), plane(&pts[(j + 1) % k]));
        if (ay > fy) != (by > fy) && fx < ax + (fy - ay) * (bx - ax) / (by - ay) {
            inside = !inside;
        }
    }
    if inside {
        return height.abs();
    }
    (0..k)
        .map(|j| {
            let (a, b) = (pts[j], pts[(j + 1) % k]);
            let d = b - a;
            let t = ((p - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
            let t = if t.is_finite() { t } else { 0.0 };
            (p - (a + d * t)).norm()
        })
        .fold(f64::INFINITY, f64::min)
}
