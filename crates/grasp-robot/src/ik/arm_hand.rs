//! Inverse kinematics of the whole arm + hand: a palm pose and three fingertip targets →
//! all 15-joint solutions inside the limits (`docs/design.md` §4.1: "finger IK for each tip
//! and Puma IK for the palm pose").
//!
//! Chain of frames: `world ← base` (the base pose) `← wrist` (arm IK: closed form or generic)
//! `← flange ← palm` (fixed) `← finger base` (one per finger, closed-form finger IK). Every
//! name comes from the robot's [`RobotDescription`].

use std::sync::Arc;

use nalgebra::{Isometry3, Point3};

use super::finger::{FingerGeometry, FingerIkSolution, finger_ik};
use super::generic::{GenericArm, GenericIkSettings};
use super::puma::{PumaGeometry, PumaIkSolution, puma_ik, representative_in_limits};
use crate::description::{ClosedForm, RobotDescription};
use crate::error::Error;
use crate::kinematics::{RobotData, forward_kinematics};
use crate::model::RobotModel;

/// The fixed transforms and joint layout of an arm + hand model, read once from the model
/// and its [`RobotDescription`].
///
/// "Palm frame" below is the description's canonical palm frame: z = the approach axis,
/// −y = the thumb axis (from the first two fingers toward the third), x = y × z, at the palm
/// link's origin ([`ArmHandKinematics::palm_frame`] in the palm link).
#[derive(Debug, Clone)]
pub struct ArmHandKinematics {
    /// Closed-form arm (description `ik.closed_form = "puma560"`): DH lengths of the
    /// roboticstoolbox defaults, checked against the model's FK; limits from the model.
    /// `None`: the generic IK ([`ArmHandKinematics::generic`]).
    pub puma: Option<PumaGeometry>,
    /// The generic arm IK (always available; used when `puma` is `None`).
    pub generic: GenericArm,
    /// Finger geometry per finger (from the model).
    pub fingers: [FingerGeometry; 3],
    /// Pose of the flange link (description `flange_link`, default the palm link) in the
    /// wrist link's frame.
    pub flange_in_wrist: Isometry3<f64>,
    /// Pose of the palm frame in the flange frame.
    pub palm_in_flange: Isometry3<f64>,
    /// The canonical palm frame in the palm link's frame (a rotation).
    pub palm_frame: Isometry3<f64>,
    /// Pose of each finger base frame (first finger joint's frame) in the palm frame.
    pub finger_bases: [Isometry3<f64>; 3],
    /// `q` indices of the arm joints.
    pub arm_dofs: Vec<usize>,
    /// `q` indices of each finger's joints.
    pub finger_dofs: [[usize; 3]; 3],
    /// Whether the palm and flange are rigidly attached to the wrist link.
    palm_rigid_on_wrist: bool,
    model: Arc<RobotModel>,
    dof: usize,
    limits: Vec<(f64, f64)>,
}

/// Which inverse kinematics solves a robot's grasps; the description decides
/// ([`ik_path`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IkPath {
    /// Every finger is a 3-joint closed-form finger ([`FingerGeometry::from_model`]: an
    /// abduction and two parallel flexions, checked against the chain) and no coupling
    /// touches a finger joint: closed-form finger IK, the arm by the Puma closed form
    /// (`ik.closed_form = "puma560"`) or the generic palm-pose IK ([`ArmHandKinematics`]).
    ClosedFormFingers,
    /// Any other hand (two-joint fingers, coupled or differently laid-out joints): the
    /// whole-body IK of arm and hand together ([`super::whole_body::WholeBodyIk`]).
    WholeBody,
}

/// The IK path of a robot (see [`IkPath`]); the description is validated first. A
/// description asking for `ik.closed_form` whose fingers do not fit is an error naming
/// the finger.
pub fn ik_path(model: &RobotModel, d: &RobotDescription) -> Result<IkPath, Error> {
    d.validate(model)?;
    let couplings = d.couplings(model)?;
    match (0..3).try_for_each(|f| closed_form_finger(model, d, f, &couplings).map(|_| ())) {
        Ok(()) => Ok(IkPath::ClosedFormFingers),
        Err(e) if d.ik.closed_form.is_some() => Err(e),
        Err(_) => Ok(IkPath::WholeBody),
    }
}

/// A closed-form finger: its geometry, `q` indices and base frame (parent link of its first
/// joint, that joint's origin).
type ClosedFormFinger = (FingerGeometry, [usize; 3], (usize, Isometry3<f64>));

/// Finger `f` of the description as a closed-form finger.
fn closed_form_finger(
    model: &RobotModel,
    d: &RobotDescription,
    f: usize,
    couplings: &[crate::description::Coupling],
) -> Result<ClosedFormFinger, Error> {
    let spec = &d.fingers[f];
    let field = format!("fingers[{f}].joints");
    let bad = |reason: String| Error::Description {
        field: field.clone(),
        reason: format!("{reason} (such a hand needs the whole-body IK)"),
    };
    let joints: [&str; 3] = match spec.joints.as_slice() {
        [a, b, c] => [a, b, c],
        _ => {
            return Err(bad(format!(
                "{} joints given; the finger IK needs 3 (abduction, proximal, distal)",
                spec.joints.len()
            )));
        }
    };
    let mut dofs = [0; 3];
    for (k, j) in joints.iter().enumerate() {
        dofs[k] = model.dof_index(j)?;
        if couplings
            .iter()
            .any(|c| c.follower == dofs[k] || c.leader == dofs[k])
        {
            return Err(bad(format!(
                "`{j}` is coupled by a mimic; the closed-form finger IK has free joints only"
            )));
        }
    }
    let geometry = FingerGeometry::from_model(model, joints, &spec.tip_link)
        .map_err(|e| bad(e.to_string()))?;
    let j1 = &model.joints()[model.joint_index(joints[0])?];
    Ok((geometry, dofs, (j1.parent_link, j1.origin)))
}

/// An arm solution: the full `q` (arm joints solved) and the closed-form branch, if any.
type ArmSolution = (Vec<f64>, Option<PumaIkSolution>);

/// One full arm + hand solution.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmHandIkSolution {
    /// Joint values in the model's `q` order, inside the limits.
    pub q: Vec<f64>,
    /// Euclidean distance to the reference `q`.
    pub distance: f64,
    /// The arm branch of the closed form (`None` from the generic IK).
    pub arm: Option<PumaIkSolution>,
    /// The finger branches, finger order.
    pub fingers: [FingerIkSolution; 3],
}

impl ArmHandKinematics {
    /// Reads the layout of the shipped Puma 560 + Salisbury hand, whose description is
    /// compiled in ([`super::puma::PUMA560_SALISBURY_DESCRIPTION`]).
    pub fn from_model(model: &RobotModel) -> Result<Self, Error> {
        let d = RobotDescription::from_toml(
            super::puma::PUMA560_SALISBURY_DESCRIPTION,
            "puma560_salisbury.robot.toml",
        )?;
        // A model without the shipped names: the model's own error (unknown joint/link).
        for j in d
            .arm_joints
            .iter()
            .chain(d.fingers.iter().flat_map(|f| &f.joints))
        {
            model.dof_index(j)?;
        }
        Self::from_description(model, &d)
    }

    /// Reads the layout a description names (validated against the model first). With
    /// `ik.closed_form = "puma560"` checks that the wrist link follows the Puma DH model
    /// (FK at three configurations to 1e-9 m / rad) and that flange, palm and finger bases
    /// are fixed to it. Fingers: three revolute joints in the layout of
    /// [`FingerGeometry::from_model`], not coupled (closed-form finger IK on both arm
    /// paths); any other hand is an error naming the finger — its path is
    /// [`IkPath::WholeBody`] ([`ik_path`]).
    pub fn from_description(model: &RobotModel, d: &RobotDescription) -> Result<Self, Error> {
        d.validate(model)?;
        let arm_dofs: Vec<usize> = d
            .arm_joints
            .iter()
            .map(|n| model.dof_index(n))
            .collect::<Result<_, _>>()?;
        let couplings = d.couplings(model)?;
        let mut finger_dofs = [[0; 3]; 3];
        let mut fingers = [FingerGeometry::default(); 3];
        let mut base_frames = [(0usize, Isometry3::identity()); 3];
        for f in 0..3 {
            (fingers[f], finger_dofs[f], base_frames[f]) =
                closed_form_finger(model, d, f, &couplings)?;
        }
        let wrist = model.link_index(&d.wrist_link)?;
        let palm = model.link_index(&d.palm_link)?;
        let flange = match &d.flange_link {
            Some(n) => model.link_index(n).map_err(|_| Error::Description {
                field: "flange_link".into(),
                reason: format!("no link `{n}` in the URDF"),
            })?,
            None => palm,
        };
        let (a, t) = (d.approach(), d.thumb());
        let y = -t;
        let x = y.cross(&a);
        let palm_frame = Isometry3::from_parts(
            nalgebra::Translation3::identity(),
            nalgebra::UnitQuaternion::from_rotation_matrix(
                &nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[
                    x, y, a,
                ])),
            ),
        );
        let body = |l: usize| model.links()[l].body;
        let palm_rigid_on_wrist = body(flange) == body(wrist) && body(palm) == body(wrist);
        let mut data = RobotData::new(model);
        let puma = match d.ik.closed_form {
            Some(ClosedForm::Puma560) => Some(Self::check_puma(
                model,
                d,
                &arm_dofs,
                wrist,
                palm_rigid_on_wrist,
                &base_frames,
                &mut data,
            )?),
            None => None,
        };
        forward_kinematics(model, &mut data, &vec![0.0; model.dof()])?;
        let tw = *data.link_pose(wrist);
        let flange_in_wrist = tw.inverse() * data.link_pose(flange);
        let palm_in_flange = data.link_pose(flange).inverse() * data.link_pose(palm) * palm_frame;
        let palm_w = *data.link_pose(palm) * palm_frame;
        let finger_bases = base_frames.map(|(l, o)| palm_w.inverse() * data.link_pose(l) * o);
        let generic = GenericArm::new(
            model,
            arm_dofs.clone(),
            palm,
            couplings,
            GenericIkSettings::default(),
        )?;
        Ok(ArmHandKinematics {
            puma,
            generic,
            fingers,
            flange_in_wrist,
            palm_in_flange,
            palm_frame,
            finger_bases,
            arm_dofs,
            finger_dofs,
            palm_rigid_on_wrist,
            model: Arc::new(model.clone()),
            dof: model.dof(),
            limits: (0..model.dof()).map(|k| model.dof_limits(k)).collect(),
        })
    }

    /// The Puma closed form's preconditions: 6 arm joints, palm and finger bases rigid on
    /// the wrist link, the wrist link following the DH model.
    fn check_puma(
        model: &RobotModel,
        d: &RobotDescription,
        arm_dofs: &[usize],
        wrist: usize,
        palm_rigid_on_wrist: bool,
        base_frames: &[(usize, Isometry3<f64>); 3],
        data: &mut RobotData,
    ) -> Result<PumaGeometry, Error> {
        let layout = |message: String| Error::Layout { message };
        if arm_dofs.len() != 6 {
            return Err(Error::Description {
                field: "ik.closed_form".into(),
                reason: format!("puma560 needs 6 arm joints, {} given", arm_dofs.len()),
            });
        }
        let rigid = |l: usize| model.links()[l].body == model.links()[wrist].body;
        if !palm_rigid_on_wrist || base_frames.iter().any(|(l, _)| !rigid(*l)) {
            return Err(layout(format!(
                "the palm, flange and finger bases are not all rigidly attached to `{}`",
                d.wrist_link
            )));
        }
        let mut puma = PumaGeometry::default();
        for (i, &k) in arm_dofs.iter().enumerate() {
            puma.limits[i] = model.dof_limits(k);
        }
        let mut q = vec![0.0; model.dof()];
        let tests = [
            [0.0; 6],
            [0.3, -0.4, 0.5, -0.6, 0.7, -0.8],
            [1.1, 0.9, -2.0, 0.4, -1.2, 2.5],
        ];
        for qa in &tests {
            for (i, &k) in arm_dofs.iter().enumerate() {
                q[k] = qa[i];
            }
            forward_kinematics(model, data, &q)?;
            let want = puma.forward(qa);
            let got = data.link_pose(wrist);
            let err = (got.to_homogeneous() - want.to_homogeneous()).abs().max();
            if err > 1e-9 {
                return Err(layout(format!(
                    "link `{}` does not follow the Puma 560 DH model (error {err:.3e})",
                    d.wrist_link
                )));
            }
        }
        Ok(puma)
    }

    /// The arm configurations (full `q`: arm joints solved, the rest from `q_ref`) that put
    /// the palm frame at `palm_world`, with the closed-form branch when there is one.
    fn arm_solutions(
        &self,
        base_pose: &Isometry3<f64>,
        palm_world: &Isometry3<f64>,
        q_ref: &[f64],
    ) -> Result<Vec<ArmSolution>, Error> {
        if let Some(puma) = &self.puma {
            let t06 = self.wrist_pose_for_palm(base_pose, palm_world);
            let arm_ref: [f64; 6] = std::array::from_fn(|i| q_ref[self.arm_dofs[i]]);
            return Ok(puma_ik(puma, &t06)
                .iter()
                .filter_map(|s| representative_in_limits(puma, s, &arm_ref))
                .map(|s| {
                    let mut q = q_ref.to_vec();
                    for i in 0..6 {
                        q[self.arm_dofs[i]] = s.q[i];
                    }
                    (q, Some(s))
                })
                .collect());
        }
        let target = palm_world * self.palm_frame.inverse();
        Ok(self
            .generic
            .solve(&self.model, base_pose, &target, q_ref)?
            .into_iter()
            .map(|q| (q, None))
            .collect())
    }

    /// Whether the palm is rigidly attached to the wrist link (then
    /// [`ArmHandKinematics::palm_in_wrist`] is a constant).
    pub fn palm_rigid_on_wrist(&self) -> bool {
        self.palm_rigid_on_wrist
    }

    /// Pose of the palm in the wrist-centre frame {6}.
    pub fn palm_in_wrist(&self) -> Isometry3<f64> {
        self.flange_in_wrist * self.palm_in_flange
    }

    /// The wrist-centre pose T₀₆ (in the robot base frame) that puts the palm at
    /// `palm_world`, for a robot whose base is at `base_pose` in the world.
    pub fn wrist_pose_for_palm(
        &self,
        base_pose: &Isometry3<f64>,
        palm_world: &Isometry3<f64>,
    ) -> Isometry3<f64> {
        base_pose.inverse() * palm_world * self.palm_in_wrist().inverse()
    }

    /// A world point expressed in finger `f`'s base frame, for the palm at `palm_world`.
    pub fn point_in_finger_base(
        &self,
        f: usize,
        palm_world: &Isometry3<f64>,
        p_world: &Point3<f64>,
    ) -> Point3<f64> {
        (palm_world * self.finger_bases[f]).inverse_transform_point(p_world)
    }

    /// All full solutions inside the limits for the palm at `palm_world` and fingertip
    /// centres at `tips_world` (finger 1, finger 2, thumb), for a robot with base at
    /// `base_pose`; sorted by distance to `q_ref` (length n, model order), nearest first.
    /// Each arm branch's angles are mapped to the in-limit representatives nearest
    /// `q_ref`. An empty list means unreachable (not an error).
    pub fn solve(
        &self,
        base_pose: &Isometry3<f64>,
        palm_world: &Isometry3<f64>,
        tips_world: &[Point3<f64>; 3],
        q_ref: &[f64],
    ) -> Result<Vec<ArmHandIkSolution>, Error> {
        if q_ref.len() != self.dof {
            return Err(Error::WrongLength {
                what: "q_ref",
                expected: self.dof,
                got: q_ref.len(),
            });
        }
        crate::error::check_finite(q_ref, || "q_ref".into())?;
        let arms = self.arm_solutions(base_pose, palm_world, q_ref)?;
        let mut finger_sols: [Vec<FingerIkSolution>; 3] = Default::default();
        for f in 0..3 {
            let p = self.point_in_finger_base(f, palm_world, &tips_world[f]);
            finger_sols[f] = finger_ik(&self.fingers[f], &p)
                .iter()
                .filter(|s| self.fingers[f].in_limits(s.q, 1e-9))
                .map(|s| {
                    let mut s = *s;
                    for (k, v) in s.q.iter_mut().enumerate() {
                        let (lo, hi) = self.fingers[f].limits[k];
                        *v = v.clamp(lo, hi);
                    }
                    s
                })
                .collect();
        }
        let mut out = Vec::new();
        for arm in &arms {
            for a in &finger_sols[0] {
                for b in &finger_sols[1] {
                    for c in &finger_sols[2] {
                        let mut q = arm.0.clone();
                        for (f, s) in [a, b, c].into_iter().enumerate() {
                            for k in 0..3 {
                                q[self.finger_dofs[f][k]] = s.q[k];
                            }
                        }
                        if q.iter()
                            .zip(&self.limits)
                            .any(|(&v, &(lo, hi))| v < lo || v > hi)
                        {
                            continue;
                        }
                        let distance = q
                            .iter()
                            .zip(q_ref)
                            .map(|(x, y)| (x - y) * (x - y))
                            .sum::<f64>()
                            .sqrt();
                        out.push(ArmHandIkSolution {
                            q,
                            distance,
                            arm: arm.1,
                            fingers: [*a, *b, *c],
                        });
                    }
                }
            }
        }
        out.sort_by(|x, y| x.distance.total_cmp(&y.distance));
        Ok(out)
    }
}
