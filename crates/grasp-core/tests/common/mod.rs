//! Random contact generators shared by the quality agreement tests (`core_quality_fast.rs`,
//! `core_grip_fast.rs`).

use grasp_core::quality::QualityContact;
use nalgebra::{Point3, Vector3};
use rand::Rng;
use rand::rngs::StdRng;

/// A random unit vector (rejection sampling in the unit ball).
pub fn unit(rng: &mut StdRng) -> Vector3<f64> {
    loop {
        let v = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
        let n = v.norm();
        if n > 0.1 && n <= 1.0 {
            return v / n;
        }
    }
}

/// A contact on a unit sphere with its normal tilted up to ~0.3 rad from the radial one
/// (a generic convex object), or on a face of the box [−a, a]³ (structured: many
/// coplanar wrenches).
pub fn random_contact(rng: &mut StdRng, on_box: bool) -> QualityContact {
    if on_box {
        let a = [1.0, 0.7, 0.4];
        let face = rng.random_range(0..6usize);
        let axis = face / 2;
        let sign = if face % 2 == 0 { 1.0 } else { -1.0 };
        let mut p: [f64; 3] = std::array::from_fn(|i| rng.random_range(-0.9..0.9) * a[i]);
        p[axis] = sign * a[axis];
        let mut n = [0.0; 3];
        n[axis] = sign;
        QualityContact {
            point: Point3::from(p),
            normal: Vector3::from(n),
        }
    } else {
        let p = unit(rng);
        let n = (p + 0.3 * unit(rng)).normalize();
        QualityContact {
            point: Point3::from(p),
            normal: n,
        }
    }
}
