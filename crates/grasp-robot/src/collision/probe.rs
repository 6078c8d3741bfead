//! Clearance of a free sphere from the obstacles of a [`World`] — used before planning to
//! discard grasps whose fingertip spheres would sit inside an obstacle (a table under the
//! object's bottom face, a wall beside a side face).

use nalgebra::{Point3, Vector3};

use super::convert::{point_from_glam, point_to_glam};
use super::world::World;

impl World {
    /// The obstacle nearest to a sphere of `radius` at `centre` and its signed clearance
    /// (m): the distance between the surfaces, negative when they overlap. `None` without
    /// obstacles. The target object is not considered.
    pub fn sphere_clearance(&self, centre: &Point3<f64>, radius: f64) -> Option<(usize, f64)> {
        let c = point_to_glam(centre);
        self.obstacles
            .iter()
            .enumerate()
            .map(|(i, b)| {
                let proj = b.shape.project_point(&b.pose_p, c, false);
                let gap = (point_from_glam(proj.point) - centre).norm();
                let signed = if proj.is_inside { -gap } else { gap };
                (i, signed - radius)
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// The signed clearance (m) of a sphere of `radius` at `centre` from obstacle `index`
    /// alone (as [`World::sphere_clearance`]); `None` for an index out of range.
    pub fn obstacle_clearance(
        &self,
        index: usize,
        centre: &Point3<f64>,
        radius: f64,
    ) -> Option<f64> {
        let b = self.obstacles.get(index)?;
        let proj = b
            .shape
            .project_point(&b.pose_p, point_to_glam(centre), false);
        let gap = (point_from_glam(proj.point) - centre).norm();
        Some(if proj.is_inside { -gap } else { gap } - radius)
    }

    /// A plane separating `point` from obstacle `index` when the obstacle is convex (box,
    /// sphere, cylinder, convex hull) and `point` lies outside it: the obstacle's nearest
    /// point **q** and the unit direction **u** from it toward `point`; the obstacle lies
    /// in {x : (x − **q**)·**u** ≤ 0}, so every x with (x − **q**)·**u** ≥ r is at least r
    /// from it (exact for a point facing a flat side). `None` for a non-convex obstacle
    /// (triangle mesh), a point inside or on it, or an index out of range.
    pub fn separating_plane(
        &self,
        index: usize,
        point: &Point3<f64>,
    ) -> Option<(Point3<f64>, Vector3<f64>)> {
        let b = self.obstacles.get(index)?;
        if !b.shape.is_convex() {
            return None;
        }
        let proj = b.shape.project_point(&b.pose_p, point_to_glam(point), true);
        let q = point_from_glam(proj.point);
        let d = point - q;
        let len = d.norm();
        (!proj.is_inside && len > 0.0).then(|| (q, d / len))
    }

    /// Whether obstacle `index` is convex (see [`World::separating_plane`]).
    pub fn obstacle_is_convex(&self, index: usize) -> bool {
        self.obstacles
            .get(index)
            .is_some_and(|b| b.shape.is_convex())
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
