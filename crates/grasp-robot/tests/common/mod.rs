//! Shared helpers of the grasp-robot integration tests.
#![allow(dead_code)]

use grasp_robot::RobotModel;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// A shipped robot description under `assets/robots/`.
pub fn asset(name: &str) -> String {
    grasp_testkit::asset(format!("robots/{name}"))
        .display()
        .to_string()
}

pub fn combined() -> RobotModel {
    RobotModel::from_urdf_file(asset("puma560_salisbury.urdf")).unwrap()
}

pub fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

/// A uniformly random configuration strictly inside the limits (a `margin` fraction of
/// each range kept free at both ends).
pub fn random_q(model: &RobotModel, rng: &mut StdRng, margin: f64) -> Vec<f64> {
    (0..model.dof())
        .map(|k| {
            let (lo, hi) = model.dof_limits(k);
            let (lo, hi) = if lo.is_finite() {
                (lo, hi)
            } else {
                (-3.0, 3.0)
            };
            let m = margin * (hi - lo);
            rng.random_range(lo + m..hi - m)
        })
        .collect()
}
