//! The hand's inverse kinematics as the planner sees it ([`HandKinematics`]), and the
//! default configuration of the ideal grasp (§4.1, `docs/design.md` §4.1) for hands on the
//! whole-body path ([`grasp_robot::ik::arm_hand::IkPath::WholeBody`]).
//!
//! Whole-body placement: the palm faces the grasp plane from one side (z_palm = −s·**m**),
//! turned about **m** so that the thumb axis points from the two finger targets toward the
//! thumb target, as on the closed-form path; its origin is put where the fingertips of the
//! description's preferred posture would have their centroid on the targets' centroid
//! (the "standoff" read from the model once). The generic arm IK places the palm link
//! there (finger joints at the preferred posture); its solutions seed the whole-body IK,
//! which puts the three tips on their targets with the approach axis along −s·**m**, inside
//! the limits and with the couplings held. Nothing here names a robot: everything comes
//! from the URDF and the description.

use grasp_core::StableGrasp;
use grasp_robot::description::{Coupling, RobotDescription};
use grasp_robot::ik::arm_hand::{ArmHandKinematics, IkPath, ik_path};
use grasp_robot::ik::generic::{GenericArm, GenericIkSettings};
use grasp_robot::ik::whole_body::{
    WholeBodyIk, WholeBodySettings, WholeBodyStatus, WholeBodyTarget,
};
use grasp_robot::{RobotData, RobotModel, forward_kinematics};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::types::{DefaultWrist, PalmFrame, WristReach, WristSolution, tip_targets};

/// The inverse kinematics of a scene's robot, chosen by [`ik_path`] from its description.
#[derive(Debug, Clone)]
pub enum HandKinematics {
    /// Closed-form fingers (and the Puma closed form or the generic arm IK for the palm).
    ClosedForm(Box<ArmHandKinematics>),
    /// Arm and hand solved together by the whole-body IK.
    WholeBody(Box<WholeBodyHand>),
}

impl HandKinematics {
    /// The kinematics the description's [`IkPath`] asks for (description validated
    /// against the model first).
    pub fn from_description(
        model: &RobotModel,
        description: &RobotDescription,
    ) -> Result<Self, grasp_robot::Error> {
        Ok(match ik_path(model, description)? {
            IkPath::ClosedFormFingers => HandKinematics::ClosedForm(Box::new(
                ArmHandKinematics::from_description(model, description)?,
            )),
            IkPath::WholeBody => {
                HandKinematics::WholeBody(Box::new(WholeBodyHand::new(model, description)?))
            }
        })
    }

    /// The closed-form kinematics, if the robot is on that path.
    pub fn closed_form(&self) -> Option<&ArmHandKinematics> {
        match self {
            HandKinematics::ClosedForm(k) => Some(k),
            HandKinematics::WholeBody(_) => None,
        }
    }

    /// The canonical palm frame (z = approach, −y = thumb axis) in the palm link's frame.
    pub fn palm_frame(&self) -> Isometry3<f64> {
        match self {
            HandKinematics::ClosedForm(k) => k.palm_frame,
            HandKinematics::WholeBody(h) => h.palm_frame,
        }
    }

    /// `q` indices of each finger's joints (finger order; any number per finger).
    pub fn finger_dofs(&self) -> Vec<Vec<usize>> {
        match self {
            HandKinematics::ClosedForm(k) => k.finger_dofs.iter().map(|f| f.to_vec()).collect(),
            HandKinematics::WholeBody(h) => h.finger_dofs.clone(),
        }
    }

    /// The joint couplings `q[follower] = multiplier · q[leader] + offset` (empty on the
    /// closed-form path, which refuses coupled finger joints).
    pub fn couplings(&self) -> &[Coupling] {
        match self {
            HandKinematics::ClosedForm(k) => &k.generic.couplings,
            HandKinematics::WholeBody(h) => &h.ik.couplings,
        }
    }
}

/// Everything the whole-body placement needs, read once from the model and description.
#[derive(Debug, Clone)]
pub struct WholeBodyHand {
    /// The whole-body IK (tips, palm approach axis, couplings, limits).
    pub ik: WholeBodyIk,
    /// The generic arm IK that places the palm link (seeds of the whole-body IK).
    pub arm: GenericArm,
    /// The canonical palm frame in the palm link's frame (as [`ArmHandKinematics::palm_frame`]).
    pub palm_frame: Isometry3<f64>,
    /// Centroid of the fingertip centres at the preferred posture, in the canonical palm
    /// frame: where the palm is put relative to the targets' centroid.
    pub preferred_tip_centroid: Vector3<f64>,
    /// `q` indices of each finger's joints.
    pub finger_dofs: Vec<Vec<usize>>,
    /// The preferred posture (full `q`; couplings applied).
    pub preferred: Vec<f64>,
}

impl WholeBodyHand {
    /// Reads the hand of `description` (validated against `model`).
    pub fn new(model: &RobotModel, d: &RobotDescription) -> Result<Self, grasp_robot::Error> {
        let ik = WholeBodyIk::from_description(model, d, WholeBodySettings::default())?;
        let arm_dofs: Vec<usize> = d
            .arm_joints
            .iter()
            .map(|n| model.dof_index(n))
            .collect::<Result<_, _>>()?;
        let arm = GenericArm::new(
            model,
            arm_dofs,
            ik.palm_link,
            ik.couplings.clone(),
            GenericIkSettings::default(),
        )?;
        let finger_dofs = d
            .fingers
            .iter()
            .map(|f| f.joints.iter().map(|j| model.dof_index(j)).collect())
            .collect::<Result<Vec<Vec<usize>>, _>>()?;
        let palm_frame = canonical_palm_frame(d);
        let mut preferred = d.preferred_q(model)?;
        ik.clamp_and_couple(&mut preferred);
        let mut data = RobotData::new(model);
        forward_kinematics(model, &mut data, &preferred)?;
        let palm = *data.link_pose(ik.palm_link) * palm_frame;
        let tips = ik.tips.positions(&data)?;
        let centroid = tips
            .iter()
            .map(|p| palm.inverse_transform_point(p).coords)
            .sum::<Vector3<f64>>()
            / 3.0;
        Ok(Self {
            ik,
            arm,
            palm_frame,
            preferred_tip_centroid: centroid,
            finger_dofs,
            preferred,
        })
    }

    /// Posture cost of a solution: squared distance of its hand joints from the preferred
    /// posture (orders the finger assignments of one thumb choice).
    fn posture_cost(&self, q: &[f64]) -> f64 {
        self.finger_dofs
            .iter()
            .flatten()
            .map(|&k| (q[k] - self.preferred[k]).powi(2))
            .sum()
    }
}

/// The canonical palm frame of a description: z = approach, y = −thumb, x = y × z.
fn canonical_palm_frame(d: &RobotDescription) -> Isometry3<f64> {
    let (a, t) = (d.approach(), d.thumb());
    let y = -t;
    let x = y.cross(&a);
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            Matrix3::from_columns(&[x, y, a]),
        )),
    )
}

/// The default configuration of the ideal grasp for a whole-body hand (module docs): the
/// palm pose, the generic arm IK for it, then the whole-body IK seeded by those arm
/// solutions. `q_ref` orders the arm solutions (nearest first).
#[allow(clippy::too_many_arguments)]
pub fn whole_body_wrist(
    hand: &WholeBodyHand,
    model: &RobotModel,
    base_pose: &Isometry3<f64>,
    grasp: &StableGrasp,
    tip_radius: f64,
    assignment: [usize; 3],
    side: f64,
    q_ref: &[f64],
) -> Result<DefaultWrist, grasp_robot::Error> {
    let targets = tip_targets(grasp, tip_radius);
    let mut tips = [Point3::origin(); 3];
    for (c, &f) in assignment.iter().enumerate() {
        tips[f] = targets[c];
    }
    let palm = palm_pose(hand, grasp, &tips, side);
    let link_target = palm * hand.palm_frame.inverse();
    let mut arm_ref = q_ref.to_vec();
    for &k in hand.finger_dofs.iter().flatten() {
        arm_ref[k] = hand.preferred[k];
    }
    hand.ik.clamp_and_couple(&mut arm_ref);
    let mut seeds = hand.arm.solve(model, base_pose, &link_target, &arm_ref)?;
    if seeds.is_empty() {
        seeds.push(arm_ref);
    }
    let target = WholeBodyTarget {
        tips,
        approach: palm.rotation * Vector3::z(),
    };
    let mut ws = hand.ik.workspace(model);
    let solution = hand
        .ik
        .solve(model, &mut ws, base_pose, &target, &seeds, &hand.preferred)?;
    let (solutions, reach, cost) = if solution.status == WholeBodyStatus::Converged {
        let cost = hand.posture_cost(&solution.q);
        let distance = distance(&solution.q, q_ref);
        (
            vec![WristSolution {
                q: solution.q,
                distance,
            }],
            WristReach::Reachable,
            cost,
        )
    } else {
        (Vec::new(), WristReach::WholeBodyOutOfReach, f64::INFINITY)
    };
    Ok(DefaultWrist {
        assignment,
        side,
        palm,
        tips_by_finger: tips,
        cost,
        reach,
        solutions,
    })
}

/// The palm pose of the module docs for tips in finger order (finger 1, finger 2, thumb).
fn palm_pose(
    hand: &WholeBodyHand,
    grasp: &StableGrasp,
    tips: &[Point3<f64>; 3],
    side: f64,
) -> Isometry3<f64> {
    let PalmFrame { centre, x, y, z } = PalmFrame::new(&grasp.plane.normal, tips, side);
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
        Matrix3::from_columns(&[x, y, z]),
    ));
    let origin = centre - rotation * hand.preferred_tip_centroid;
    Isometry3::from_parts(Translation3::from(origin.coords), rotation)
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}
