//! The only place where nalgebra and parry's glam types meet.
//!
//! parry3d-f64 0.31 is built on glam (`DVec3`, `DQuat`, `Pose3`); the rest of grasp-rs uses
//! nalgebra 0.35. Every conversion goes through these functions.

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::glamx::DQuat;
use parry3d_f64::math::{Pose, Vector};

/// nalgebra vector → glam vector.
#[cfg_attr(not(test), allow(dead_code))]
#[inline]
pub(crate) fn vec_to_glam(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// nalgebra point → glam vector.
#[inline]
pub(crate) fn point_to_glam(p: &Point3<f64>) -> Vector {
    Vector::new(p.x, p.y, p.z)
}

/// glam vector → nalgebra vector.
#[inline]
pub(crate) fn vec_from_glam(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// glam vector → nalgebra point.
#[inline]
pub(crate) fn point_from_glam(v: Vector) -> Point3<f64> {
    Point3::new(v.x, v.y, v.z)
}

/// nalgebra isometry → parry pose.
#[inline]
pub(crate) fn iso_to_pose(iso: &Isometry3<f64>) -> Pose {
    let q = iso.rotation.quaternion();
    let t = &iso.translation.vector;
    Pose::from_parts(
        Vector::new(t.x, t.y, t.z),
        DQuat::from_xyzw(q.i, q.j, q.k, q.w),
    )
}

/// parry pose → nalgebra isometry.
#[cfg_attr(not(test), allow(dead_code))]
#[inline]
pub(crate) fn iso_from_pose(p: &Pose) -> Isometry3<f64> {
    let r = p.rotation;
    Isometry3::from_parts(
        Translation3::new(p.translation.x, p.translation.y, p.translation.z),
        UnitQuaternion::new_unchecked(Quaternion::new(r.w, r.x, r.y, r.z)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_round_trip_and_action_agree() {
        let iso = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.4, 0.5, -0.6));
        let pose = iso_to_pose(&iso);
        let p = Point3::new(0.7, -0.8, 0.9);
        let a = iso * p;
        let b = point_from_glam(pose * point_to_glam(&p));
        assert!((a - b).norm() < 1e-14, "{a} vs {b}");
        let back = iso_from_pose(&pose);
        assert!((back.to_homogeneous() - iso.to_homogeneous()).norm() < 1e-14);
        assert!((vec_from_glam(vec_to_glam(&p.coords)) - p.coords).norm() == 0.0);
    }
}
