//! Environment-aware candidates (beyond the paper): before ranking, the parts of object
//! faces where a fingertip sphere touching the face would come closer than the
//! feasibility clearance to an obstacle (the support table, a wall) are cut from the
//! faces' contact regions ([`ContactClip`]s), so the ranking sees only what the robot can
//! touch.
//!
//! A fingertip of radius ρ touching face f (outward normal **n**) at **p** has its centre
//! at **c** = **p** + ρ**n**; it is clear of a convex obstacle O when dist(**c**, O) ≥ ρ + the
//! clearance =: R. For a reference centre outside O with nearest point **q** on O and unit
//! direction **u** from **q** to it, O lies in {x : (x − **q**)·**u** ≤ 0}, so every contact
//! with (**p** + ρ**n** − **q**)·**u** ≥ R is clear: a half-space of **p**, exact when the
//! reference faces a flat side (a table top), conservative at edges and corners. Among
//! the reference centres of the face's vertices and centroid, the half-space keeping the
//! largest area is used. A face no reference centre of which is outside O, and a face near
//! a bare triangle-mesh obstacle (an open mesh), loses its whole region (conservative).
//!
//! A decomposed body (a closed non-convex obstacle mesh such as a bin or a shelf, and the
//! object itself when it is not convex) is clipped piece by piece: each convex piece gives
//! its own half-space, so the bin's floor cuts the low band of a side face, as the table
//! does, instead of dropping the face. The object's own pieces use R = ρ − τ_fit (the
//! fingertip may touch the object, only not go into it; τ_fit is the fingertip contact
//! tolerance, which also covers pieces bulging past a concave face): a face whose tip
//! would hit another part of the object (a groove narrower than the tip) loses what the
//! tip cannot reach, and the report lists `object` among the bodies that cut.
//!
//! The edge margin e (`settings.stability.edge_margin`) keeps contacts off the face's
//! *edges*, where a fingertip rolling through its friction cone would leave the face. A cut
//! line is no edge: the face goes on past it, and the fingertip's centre **p** + ρ**n**
//! (all the clearance depends on) does not move as it rolls. So on a convex face the clip
//! handed to the stability stage is the clear half-space moved e outward in the face's
//! plane ([`margin_free_clip`]): the stage's inset by e (regions.rs) then moves the cut line
//! back to where it is exact, and the contact region is (face inset by e) ∩ (clear
//! half-space) instead of the inset of the clipped face, which lost e of touchable face
//! along every cut. (Erosion by a disc distributes over the intersection of half-planes,
//! so this is exact.) Non-convex faces shrink their chords at both ends after the cut and
//! keep the unmoved clip (conservative).
//!
//! The object itself can rule out a face: on a convex-hull stand-in of an open mesh
//! ([`grasp_core::MeshRepair::stand_in`]) a hull face that does not lie on the open mesh
//! ([`grasp_core::approx::face_on_surface`], e.g. the lid over a cup's opening) touches
//! nothing and loses its region too (counted as dropped); the true-surface check would
//! refuse any contact there.

use grasp_core::stability::{ContactClip, clip_contact_polygon};
use grasp_core::{Polyhedron, StabilitySettings};
use grasp_robot::collision::{Body, World};
use nalgebra::{Point3, Vector3};

use crate::report::ContactRegionsReport;

/// Slack (m) added to the required distance against round-off, so that a contact on the
/// boundary of its clipped region is not reported blocked.
const DISTANCE_SLACK: f64 = 1e-9;

/// `stab` with the contact clips for the obstacles of `world` (fingertip radius
/// `tip_radius`, required gap `clearance`) and for the object's own other parts (the
/// target's convex pieces, when it is decomposed; required gap −`self_tolerance`), and
/// what they removed.
pub(super) fn restrict_to_reachable(
    object: &Polyhedron,
    world: &World,
    tip_radius: f64,
    clearance: f64,
    self_tolerance: f64,
    stab: StabilitySettings,
) -> (StabilitySettings, ContactRegionsReport) {
    let mut report = ContactRegionsReport::default();
    let mut clips = stab.contact_clips.clone();
    let stand_in = object.repair().stand_in.is_some();
    // The bodies whose pieces cut regions: every obstacle at the clearance, then the object
    // itself (a concavity narrower than the tip) with the fingertip allowed to touch.
    let mut blockers: Vec<(&Body, f64)> = world
        .obstacles()
        .iter()
        .map(|b| (b, tip_radius + clearance + DISTANCE_SLACK))
        .collect();
    // (Only for tips larger than the tolerance: a point contact fits anywhere.)
    if let Some(t) = world.target().filter(|t| t.piece_count() > 1)
        && tip_radius > self_tolerance
    {
        blockers.push((t, tip_radius - self_tolerance));
    }
    for f in 0..object.face_count() {
        let pts: Vec<Point3<f64>> = object.face_points(f).collect();
        let face = &object.faces()[f];
        report.area_total_m2 += face.area;
        if stand_in && !grasp_core::approx::face_on_surface(object, f) {
            clips.push(keep_nothing(f, face));
            report.faces_dropped += 1;
            report.area_removed_m2 += face.area;
            continue;
        }
        let mut kept = pts.clone();
        let mut touched = false;
        for &(body, reach) in &blockers {
            for k in 0..body.piece_count() {
                let tip = FaceTip {
                    f,
                    face,
                    pts: &pts,
                    tip_radius,
                    reach,
                };
                if !tip.near(body, k) {
                    continue;
                }
                touched = true;
                let clip = tip.best_clip(body, k);
                if !report.obstacles.contains(&body.name) {
                    report.obstacles.push(body.name.clone());
                }
                kept = clip_contact_polygon(&kept, face.convex, &clip);
                clips.push(if face.convex {
                    margin_free_clip(clip, &face.normal, stab.edge_margin)
                } else {
                    clip
                });
            }
        }
        if touched {
            let left = if kept.len() >= 3 {
                polygon_area(&kept, &face.normal)
            } else {
                0.0
            };
            if left <= 0.0 {
                report.faces_dropped += 1;
            } else if left < face.area * (1.0 - 1e-12) {
                report.faces_clipped += 1;
            }
            report.area_removed_m2 += (face.area - left).max(0.0);
        }
    }
    let stab = StabilitySettings {
        contact_clips: clips,
        ..stab
    };
    (stab, report)
}

/// A fingertip of `tip_radius` touching face `f` (vertices `pts`), which must keep its
/// centre `reach` from a body's piece.
struct FaceTip<'a> {
    f: usize,
    face: &'a grasp_core::Face,
    pts: &'a [Point3<f64>],
    tip_radius: f64,
    reach: f64,
}

impl FaceTip<'_> {
    /// Whether the tip touching the face anywhere could come within `reach` of piece `k`
    /// of `body`: the sphere of the face's fingertip centres (about the centroid's, radius
    /// the face's radius) grown by `reach` meets it.
    fn near(&self, body: &Body, k: usize) -> bool {
        let radius = self
            .pts
            .iter()
            .map(|p| (p - self.face.centroid).norm())
            .fold(0.0, f64::max);
        let centre = self.face.centroid + self.face.normal * self.tip_radius;
        body.piece_clearance(k, &centre, radius + self.reach)
            .is_some_and(|gap| gap < 0.0)
    }

    /// The half-space of contacts on the face clear of piece `k` of `body` that keeps the
    /// largest area (see the module documentation); one that keeps nothing when the piece
    /// is not convex or no reference centre is outside it.
    fn best_clip(&self, body: &Body, k: usize) -> ContactClip {
        let n = self.face.normal;
        let nothing = keep_nothing(self.f, self.face);
        let mut best: Option<(f64, ContactClip)> = None;
        for p in self.pts.iter().chain(std::iter::once(&self.face.centroid)) {
            let Some((q, u)) = body.piece_separating_plane(k, &(p + n * self.tip_radius)) else {
                continue;
            };
            let clip = ContactClip {
                face: self.f,
                normal: u,
                offset: u.dot(&q.coords) + self.reach - self.tip_radius * u.dot(&n),
            };
            let kept = clip_contact_polygon(self.pts, self.face.convex, &clip);
            let area = if kept.len() >= 3 {
                polygon_area(&kept, &n)
            } else {
                0.0
            };
            if best.as_ref().is_none_or(|(a, _)| area > *a) {
                best = Some((area, clip));
            }
        }
        match best {
            Some((area, clip)) if area > 0.0 => clip,
            _ => nothing,
        }
    }
}

/// `clip` (on a convex face of unit normal `n`) with its line moved `edge_margin` outward
/// in the face's plane, so that the stability stage's edge-margin inset leaves the cut
/// where the clip put it (see the module documentation). A clip whose normal is along `n`
/// (a whole face kept or dropped) is unchanged.
fn margin_free_clip(clip: ContactClip, n: &Vector3<f64>, edge_margin: f64) -> ContactClip {
    let in_plane = (clip.normal - n * clip.normal.dot(n)).norm();
    ContactClip {
        offset: clip.offset - edge_margin * in_plane,
        ..clip
    }
}

/// A clip of face `f` that keeps nothing: **n**·p ≥ h + 1 m on a face in **n**·p = h.
fn keep_nothing(f: usize, face: &grasp_core::Face) -> ContactClip {
    ContactClip {
        face: f,
        normal: face.normal,
        offset: face.offset + 1.0,
    }
}

/// Area of the planar polygon `pts` with unit normal `n`.
fn polygon_area(pts: &[Point3<f64>], n: &Vector3<f64>) -> f64 {
    let mut s = Vector3::zeros();
    for j in 0..pts.len() {
        s += pts[j].coords.cross(&pts[(j + 1) % pts.len()].coords);
    }
    (s.dot(n) / 2.0).abs()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The square face x = 0, 0 ≤ y, z ≤ 0.02 (normal +x) cut to z ≥ 0.005, then inset by
    /// e on every edge (as the stability stage does): the moved clip leaves the cut at
    /// z = 0.005, the unmoved one at z = 0.005 + e.
    #[test]
    fn moved_clip_leaves_the_cut_where_it_was_after_the_inset() {
        let e = 0.004;
        let n = Vector3::x();
        let face = [[0.0, 0.0], [0.02, 0.0], [0.02, 0.02], [0.0, 0.02]]
            .map(|[y, z]| Point3::new(0.0, y, z));
        // The clear half-space of a table under the face: u = +z (any tilt out of the face).
        let u = Vector3::new(0.3, 0.0, 1.0);
        let clip = ContactClip {
            face: 0,
            normal: u,
            offset: u.dot(&Vector3::new(0.0, 0.0, 0.005)),
        };
        let inset_square = |pts: &[Point3<f64>]| -> f64 {
            // Lowest z of the polygon after the inset by e (a rectangle here).
            pts.iter().map(|p| p.z).fold(f64::INFINITY, f64::min) + e
        };
        let moved = margin_free_clip(clip.clone(), &n, e);
        let cut_moved = clip_contact_polygon(&face, true, &moved);
        let cut_exact = clip_contact_polygon(&face, true, &clip);
        assert!((inset_square(&cut_moved) - 0.005).abs() < 1e-12);
        assert!((inset_square(&cut_exact) - (0.005 + e)).abs() < 1e-12);
        // A clip along the face normal (the whole face kept or dropped) does not move.
        let along = ContactClip {
            face: 0,
            normal: n * 2.0,
            offset: 0.1,
        };
        assert_eq!(margin_free_clip(along.clone(), &n, e), along);
    }
}
