//! The default wrist configuration — the "ideal grasp" of §4.1 (see `docs/design.md` §4.1),
//! split by path: `closed_form` (closed-form fingers: the ideal-grasp objective minimised
//! by Nelder–Mead), `whole_body` (hands on the whole-body IK path, and [`HandKinematics`],
//! the planner's view of the hand's IK), both on `types` (the outcome types, finger
//! assignments, tip targets and palm frame they share). The arrows run one way:
//! `mod` → `closed_form`, `whole_body` → `types`.

mod closed_form;
mod types;
pub mod whole_body;

use grasp_core::StableGrasp;
use grasp_robot::RobotModel;
use nalgebra::{Isometry3, Point3};

pub use closed_form::UNREACHABLE_FINGER_COST;
use closed_form::closed_form_wrist;
pub use types::{
    DefaultWrist, IdealGraspWeights, WristReach, WristSolution, finger_assignments, tip_targets,
};
pub use whole_body::HandKinematics;
use whole_body::whole_body_wrist;

/// Finds the ideal palm pose for one assignment and side, then solves the whole-robot IK:
/// closed-form fingers by the objective of the module docs, whole-body hands by
/// [`whole_body_wrist`]. `weights` apply to the closed-form path.
///
/// `q_ref` picks the arm branch order (nearest first).
#[allow(clippy::too_many_arguments)]
pub fn default_wrist(
    kin: &HandKinematics,
    model: &RobotModel,
    base_pose: &Isometry3<f64>,
    grasp: &StableGrasp,
    tip_radius: f64,
    assignment: [usize; 3],
    side: f64,
    weights: &IdealGraspWeights,
    q_ref: &[f64],
) -> Result<DefaultWrist, grasp_robot::Error> {
    match kin {
        HandKinematics::ClosedForm(k) => closed_form_wrist(
            k, base_pose, grasp, tip_radius, assignment, side, weights, q_ref,
        ),
        HandKinematics::WholeBody(h) => whole_body_wrist(
            h, model, base_pose, grasp, tip_radius, assignment, side, q_ref,
        ),
    }
}

/// The palm side the robot approaches from first: the side of the plane `reference` (the
/// description's `approach_reference`, world frame — e.g. the arm's shoulder) is on.
pub fn approach_side(reference: &Point3<f64>, grasp: &StableGrasp) -> f64 {
    if grasp.plane.normal.dot(&(reference - grasp.focus)) >= 0.0 {
        1.0
    } else {
        -1.0
    }
}
