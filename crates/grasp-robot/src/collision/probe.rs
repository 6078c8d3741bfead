//! Clearance of a free sphere from the obstacles of a [`World`] — used before planning to
//! discard grasps whose fingertip spheres would sit inside an obstacle (a table under the
//! object's bottom face, a wall beside a side face).

use nalgebra::Point3;

use super::World;
use super::convert::{point_from_glam, point_to_glam};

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
    }
}
