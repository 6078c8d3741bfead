//! Restricted contact regions: [`ContactClip`]s of [`StabilitySettings::contact_clips`]
//! cut a face's contact polygon by half-spaces before the edge-margin inset, e.g. to keep
//! only the part of a face a fingertip can touch without entering an obstacle.

// `!(x > 0.0)` is deliberate: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::settings::StabilitySettings;
use super::triple::inset_polygon;
use crate::Error;
use crate::polyhedron::Polyhedron;
use nalgebra::{Point3, Vector3};

/// Contacts on face `face` must satisfy **w**·p ≥ c (**w** = `normal`, c = `offset`): a
/// half-space cutting the face's contact polygon ([`clip_contact_polygon`]): exact on a
/// convex face and on a non-convex face whose boundary meets the cut line twice; a
/// non-convex face the line would split into several pieces loses its contact region
/// (conservative).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactClip {
    /// Face index.
    pub face: usize,
    /// Normal **w** of the kept half-space (any length > 0, world frame).
    pub normal: Vector3<f64>,
    /// Offset c (m × |**w**|).
    pub offset: f64,
}

impl ContactClip {
    /// Finite, with a nonzero normal.
    pub(super) fn validate(&self, k: usize) -> Result<(), Error> {
        if !(self.normal.iter().all(|x| x.is_finite()) && self.offset.is_finite()) {
            return Err(Error::InvalidSetting {
                field: format!("StabilitySettings::contact_clips[{k}]"),
                reason: "not finite".into(),
            });
        }
        if !(self.normal.norm() > 0.0) {
            return Err(Error::InvalidSetting {
                field: format!("StabilitySettings::contact_clips[{k}]"),
                reason: "zero normal".into(),
            });
        }
        Ok(())
    }

    /// Whether `p` is in the kept half-space.
    fn keeps(&self, p: &Point3<f64>) -> bool {
        self.normal.dot(&p.coords) >= self.offset
    }
}

/// The polygon contacts may use on face `f`: the face polygon cut by the settings'
/// [`ContactClip`]s of that face, then — convex faces, e > 0 — inset by the edge margin
/// ([`inset_polygon`]); empty when nothing is left.
pub(super) fn contact_polygon(
    poly: &Polyhedron,
    f: usize,
    s: &StabilitySettings,
) -> Vec<Point3<f64>> {
    contact_polygon_with(
        poly,
        f,
        s.contact_clips.iter().filter(|c| c.face == f),
        s.edge_margin,
    )
}

/// [`contact_polygon`] with the clips of face `f` given and edge margin `e`.
pub(super) fn contact_polygon_with<'c>(
    poly: &Polyhedron,
    f: usize,
    clips: impl IntoIterator<Item = &'c ContactClip>,
    e: f64,
) -> Vec<Point3<f64>> {
    let face = &poly.faces()[f];
    let mut pts: Vec<Point3<f64>> = poly.face_points(f).collect();
    for clip in clips {
        pts = clip_contact_polygon(&pts, face.convex, clip);
        if pts.is_empty() {
            return pts;
        }
    }
    if e > 0.0 && face.convex {
        inset_polygon(&pts, &face.normal, e)
    } else {
        pts
    }
}

/// The face polygon `pts` (simple, planar; `convex` as [`crate::polyhedron::Face::convex`])
/// cut by the half-space of `clip`; empty when nothing of area is left.
///
/// Sutherland–Hodgman is exact on a convex polygon, and on any simple polygon whose
/// boundary changes side of the cut line exactly twice (or never): the kept part is then
/// one simple polygon. A non-convex polygon that the line crosses more often could fall
/// apart into several pieces; it is dropped (empty), which only ever removes contacts.
pub fn clip_contact_polygon(
    pts: &[Point3<f64>],
    convex: bool,
    clip: &ContactClip,
) -> Vec<Point3<f64>> {
    if !convex {
        let side = |p: &Point3<f64>| clip.keeps(p);
        let crossings = (0..pts.len())
            .filter(|&j| side(&pts[j]) != side(&pts[(j + 1) % pts.len()]))
            .count();
        if crossings > 2 {
            return Vec::new();
        }
    }
    clip_convex(pts, clip)
}

/// The polygon `pts` cut by the half-space of `clip` (Sutherland–Hodgman); empty when
/// fewer than 3 vertices remain.
fn clip_convex(pts: &[Point3<f64>], clip: &ContactClip) -> Vec<Point3<f64>> {
    let h = |p: &Point3<f64>| clip.normal.dot(&p.coords) - clip.offset;
    let mut out = Vec::with_capacity(pts.len() + 1);
    for j in 0..pts.len() {
        let (p, q) = (pts[j], pts[(j + 1) % pts.len()]);
        let (hp, hq) = (h(&p), h(&q));
        if hp >= 0.0 {
            out.push(p);
        }
        if (hp >= 0.0) != (hq >= 0.0) {
            out.push(p + (q - p) * (hp / (hp - hq)));
        }
    }
    if out.len() < 3 { Vec::new() } else { out }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_a_box_face_keeps_the_upper_part() {
        let b = Polyhedron::cuboid(0.08, 0.06, 0.04).unwrap();
        // A side face (normal ±x or ±y): keep z ≥ 0.005.
        let f = (0..b.face_count())
            .find(|&f| b.faces()[f].normal.x > 0.9)
            .unwrap();
        let s = StabilitySettings {
            contact_clips: vec![ContactClip {
                face: f,
                normal: Vector3::z(),
                offset: 0.005,
            }],
            ..StabilitySettings::default()
        };
        let p = contact_polygon(&b, f, &s);
        assert!(p.len() >= 4);
        assert!(p.iter().all(|q| q.z >= 0.005 - 1e-15));
        let zmax = p.iter().map(|q| q.z).fold(f64::MIN, f64::max);
        assert!((zmax - 0.02).abs() < 1e-12);
        // Another face is untouched; a clip above the face empties it.
        let other = (f + 1) % b.face_count();
        assert_eq!(
            contact_polygon(&b, other, &s).len(),
            b.faces()[other].vertices.len()
        );
        let gone = StabilitySettings {
            contact_clips: vec![ContactClip {
                face: f,
                normal: Vector3::z(),
                offset: 0.05,
            }],
            ..StabilitySettings::default()
        };
        assert!(contact_polygon(&b, f, &gone).is_empty());
    }
}
