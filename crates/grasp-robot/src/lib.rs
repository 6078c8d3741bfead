//! Robot model for grasp-rs (`docs/design.md` §3): a Puma 560 arm with a Salisbury hand —
//! or any URDF tree of revolute, continuous, prismatic and fixed joints.
//!
//! * [`RobotModel`] — immutable: joint tree, axes, origins, limits, collision shapes, read
//!   from URDF (urdf-rs). [`RobotData`] — per-thread workspace (link poses, joint axes,
//!   collision scratch).
//! * [`forward_kinematics`], [`point_jacobian`], [`point_position_jacobian`],
//!   [`add_point_force_torques`], [`fingertip_jacobian`] — allocation-free.
//! * [`limits`] — distance to the nearest limit, clamping, a readable check.
//! * [`ik`] — closed-form finger IK, Puma 560 IK (8 branches), nearest in-limit branch,
//!   and the whole arm + hand for a palm pose and three fingertip targets.
//! * [`collision`] — parry3d-f64 queries: robot vs obstacles, target, itself.
//!
//! The shipped robots are in `assets/robots/` of the repository (`puma560.urdf`,
//! `salisbury_hand.urdf`, `puma560_salisbury.urdf`); the hand's dimensions are proposed
//! values (`docs/design.md` Appendix A). `ur5e_barrett.urdf`: a UR5e with a Barrett
//! BH8-282 (published dimensions; coupled spread and outer links, whole-body IK).
//!
//! ```
//! use grasp_robot::{RobotModel, RobotData, FingertipSet, Matrix9xX, forward_kinematics, fingertip_jacobian};
//! let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/robots/puma560_salisbury.urdf");
//! let model = RobotModel::from_urdf_file(urdf)?;
//! let mut data = RobotData::new(&model);
//! let tips = FingertipSet::salisbury(&model)?;
//! let mut j = Matrix9xX::zeros(model.dof());
//! forward_kinematics(&model, &mut data, &vec![0.0; model.dof()])?;
//! fingertip_jacobian(&model, &data, &tips, &mut j)?;
//! assert_eq!(model.dof(), 15);
//! # Ok::<(), grasp_robot::Error>(())
//! ```

pub mod collision;
pub mod description;
mod error;
pub mod ik;
mod kinematics;
pub mod limits;
mod model;
pub mod urdf_meshes;

pub use collision::{CollisionChecker, CollisionSettings, Other, Proximity, TipContact, World};
pub use description::Coupling;
pub use description::{ClosedForm, RobotDescription};
pub use error::Error;
pub use kinematics::{
    FingertipSet, Matrix9xX, RobotData, add_point_force_torques, fingertip_jacobian,
    forward_kinematics, point_jacobian, point_position_jacobian,
};
pub use limits::{
    LimitDistance, LimitReport, check_joint_limits, clamp_to_limits, joint_limit_distances,
};
pub use model::{Geometry, Joint, JointKind, JointLimits, Link, LinkShape, Mimic, RobotModel};
pub use urdf_meshes::PackageSearch;

/// Named rest poses of the shipped robots (rad).
pub mod poses {
    use std::f64::consts::FRAC_PI_2;
    /// Puma 560 zero pose `qz` (wrist centre at (0.4521, −0.15005, 1.10363)).
    pub const PUMA_QZ: [f64; 6] = [0.0; 6];
    /// Puma 560 "ready" pose `qr` (arm straight up).
    pub const PUMA_QR: [f64; 6] = [0.0, FRAC_PI_2, -FRAC_PI_2, 0.0, 0.0, 0.0];
    /// Puma 560 `qs` (forearm horizontal).
    pub const PUMA_QS: [f64; 6] = [0.0, 0.0, -FRAC_PI_2, 0.0, 0.0, 0.0];
    /// Open hand, per finger `[θ₁, θ₂, θ₃]`: no abduction, proximal bent slightly outward
    /// (−0.2 rad), distal bent slightly inward (0.4 rad) — tips well apart.
    pub const FINGER_OPEN: [f64; 3] = [0.0, -0.2, 0.4];
    /// A 15-joint configuration: an arm pose followed by the open hand (three fingers).
    pub fn with_open_hand(arm: [f64; 6]) -> [f64; 15] {
        let mut q = [0.0; 15];
        q[..6].copy_from_slice(&arm);
        for f in 0..3 {
            q[6 + 3 * f..9 + 3 * f].copy_from_slice(&FINGER_OPEN);
        }
        q
    }
}
