//! Clearance of a free sphere from the obstacles of a [`World`] — used before planning to
//! discard grasps whose fingertip spheres would sit inside an obstacle (a table under the
//! object's bottom face, a wall beside a side face).

use nalgebra::{Point3, Vector3};

use super::convert::{point_from_glam, point_to_glam};
use super::world::{Body, World};

impl World {
    /// The obstacle nearest to a sphere of `radius` at `centre` and its signed clearance
    /// (m): the distance between the surfaces, negative when they overlap. `None` without
    /// obstacles. The target object is not considered.
    pub fn sphere_clearance(&self, centre: &Point3<f64>, radius: f64) -> Option<(usize, f64)> {
        (0..self.obstacles.len())
            .filter_map(|i| Some((i, self.obstacle_clearance(i, centre, radius)?)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// The signed clearance (m) of a sphere of `radius` at `centre` from obstacle `index`
    /// alone (as [`World::sphere_clearance`]; a decomposed obstacle: the smallest over its
    /// pieces); `None` for an index out of range.
    pub fn obstacle_clearance(
        &self,
        index: usize,
        centre: &Point3<f64>,
        radius: f64,
    ) -> Option<f64> {
        let b = self.obstacles.get(index)?;
        (0..b.piece_count())
            .filter_map(|k| b.piece_clearance(k, centre, radius))
            .min_by(f64::total_cmp)
    }

    /// Number of convex pieces of obstacle `index` (1 for a single shape); 0 out of range.
    pub fn obstacle_piece_count(&self, index: usize) -> usize {
        self.obstacles.get(index).map_or(0, Body::piece_count)
    }

    /// The signed clearance of a sphere from piece `piece` of obstacle `index` alone.
    pub fn part_clearance(
        &self,
        index: usize,
        piece: usize,
        centre: &Point3<f64>,
        radius: f64,
    ) -> Option<f64> {
        self.obstacles
            .get(index)?
            .piece_clearance(piece, centre, radius)
    }

    /// A plane separating `point` from obstacle `index` when the obstacle is convex (box,
    /// sphere, cylinder, convex hull) and `point` lies outside it: the obstacle's nearest
    /// point **q** and the unit direction **u** from it toward `point`; the obstacle lies
    /// in {x : (x − **q**)·**u** ≤ 0}, so every x with (x − **q**)·**u** ≥ r is at least r
    /// from it (exact for a point facing a flat side). `None` for a non-convex obstacle
    /// (triangle mesh, convex pieces: see [`World::part_separating_plane`]), a point inside
    /// or on it, or an index out of range.
    pub fn separating_plane(
        &self,
        index: usize,
        point: &Point3<f64>,
    ) -> Option<(Point3<f64>, Vector3<f64>)> {
        let b = self.obstacles.get(index)?;
        if !b.shape.is_convex() {
            return None;
        }
        self.part_separating_plane(index, 0, point)
    }

    /// [`World::separating_plane`] for piece `piece` of obstacle `index` (each piece of a
    /// decomposed obstacle is convex; a single shape is its own piece 0). `None` when the
    /// piece is not convex (a triangle mesh), `point` is inside or on it, or out of range.
    pub fn part_separating_plane(
        &self,
        index: usize,
        piece: usize,
        point: &Point3<f64>,
    ) -> Option<(Point3<f64>, Vector3<f64>)> {
        self.obstacles
            .get(index)?
            .piece_separating_plane(piece, point)
    }

    /// Whether obstacle `index` is convex (see [`World::separating_plane`]).
    pub fn obstacle_is_convex(&self, index: usize) -> bool {
        self.obstacles
            .get(index)
            .is_some_and(|b| b.shape.is_convex())
    }

    /// Whether every piece of obstacle `index` is convex (a convex shape or a convex
    /// decomposition; not a bare triangle mesh).
    pub fn obstacle_is_solid(&self, index: usize) -> bool {
        self.obstacles.get(index).is_some_and(|b| {
            (0..b.piece_count()).all(|k| b.piece(k).is_some_and(|(s, _, _)| s.is_convex()))
        })
    }
}

impl Body {
    /// The signed clearance (m) of a sphere of `radius` at `centre` from piece `k` alone
    /// (negative: overlap); `None` out of range.
    pub fn piece_clearance(&self, k: usize, centre: &Point3<f64>, radius: f64) -> Option<f64> {
        let (shape, pose, _) = self.piece(k)?;
        let proj = shape.project_point(pose, point_to_glam(centre), false);
        let gap = (point_from_glam(proj.point) - centre).norm();
        Some(if proj.is_inside { -gap } else { gap } - radius)
    }

    /// A plane separating `point` from piece `k` (see [`World::separating_plane`]): the
    /// piece's nearest point **q** and the unit direction **u** toward `point`. `None` when
    /// the piece is not convex (a triangle mesh), `point` is inside or on it, or out of
    /// range.
    pub fn piece_separating_plane(
        &self,
        k: usize,
        point: &Point3<f64>,
    ) -> Option<(Point3<f64>, Vector3<f64>)> {
        let (shape, pose, _) = self.piece(k)?;
        if !shape.is_convex() {
            return None;
        }
        let proj = shape.project_point(pose, point_to_glam(point), true);
        let q = point_from_glam(proj.point);
        let d = point - q;
        let len = d.norm();
        (!proj.is_inside && len > 0.0).then(|| (q, d / len))
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Isometry3, Point3, Vector3};

    use crate::collision::World;

    #[test]
    fn sphere_clearance_against_a_box() {
        let mut w = World::new();
        assert!(w.sphere_clearance(&Point3::origin(), 0.1).is_none());
        // Table: top face at z = 0.
        w.add_box(
            "table",
            Vector3::new(0.5, 0.5, 0.1),
            Isometry3::translation(0.0, 0.0, -0.1),
        )
        .unwrap();
        let (i, d) = w
            .sphere_clearance(&Point3::new(0.0, 0.0, 0.03), 0.01)
            .unwrap();
        assert_eq!(i, 0);
        assert!((d - 0.02).abs() < 1e-12, "{d}");
        let (_, d) = w
            .sphere_clearance(&Point3::new(0.0, 0.0, -0.02), 0.01)
            .unwrap();
        assert!((d + 0.03).abs() < 1e-12, "{d}");
        // The separating plane of a point above the table is its top face.
        let (q, u) = w.separating_plane(0, &Point3::new(0.1, 0.2, 0.05)).unwrap();
        assert!((q - Point3::new(0.1, 0.2, 0.0)).norm() < 1e-12, "{q}");
        assert!((u - Vector3::z()).norm() < 1e-12, "{u}");
        assert!(
            w.separating_plane(0, &Point3::new(0.0, 0.0, -0.02))
                .is_none()
        );
        assert!(
            w.separating_plane(1, &Point3::new(0.0, 0.0, 0.05))
                .is_none()
        );
        assert!(w.obstacle_is_convex(0));
        let d = w
            .obstacle_clearance(0, &Point3::new(0.0, 0.0, 0.03), 0.01)
            .unwrap();
        assert!((d - 0.02).abs() < 1e-12, "{d}");
        assert!(w.obstacle_clearance(1, &Point3::origin(), 0.01).is_none());
    }
}
