//! Bounds on the chords of a contact polygon (a contact edge lies on one): the leaf the
//! triple ranking and the pair pruning both bound margins with.

use nalgebra::Point3;

/// Relative inflation of the chord bounds against round-off.
pub(super) const BOUND_SLACK: f64 = 1e-9;

/// An upper bound on the length of any chord of the polygon `pts` (a contact edge lies on
/// one, so it bounds the margin of any triple using the face): its diameter (exact for up
/// to [`EXACT_DIAMETER_VERTICES`] vertices, else twice the largest distance from the first
/// vertex), inflated by [`BOUND_SLACK`]; −∞ for an empty polygon (no contact fits).
pub(super) fn chord_bound(pts: &[Point3<f64>]) -> f64 {
    if pts.is_empty() {
        return f64::NEG_INFINITY;
    }
    let d = if pts.len() <= EXACT_DIAMETER_VERTICES {
        let mut d2: f64 = 0.0;
        for (i, p) in pts.iter().enumerate() {
            for q in &pts[i + 1..] {
                d2 = d2.max((q - p).norm_squared());
            }
        }
        d2.sqrt()
    } else {
        2.0 * pts.iter().map(|q| (q - pts[0]).norm()).fold(0.0, f64::max)
    };
    d * (1.0 + BOUND_SLACK)
}

/// Polygons up to this many vertices get their exact diameter in [`chord_bound`].
const EXACT_DIAMETER_VERTICES: usize = 256;
