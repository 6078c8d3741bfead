//! Inverse kinematics of the whole arm + hand: a palm pose and three fingertip targets →
//! all 15-joint solutions inside the limits (`docs/design.md` §4.1: "finger IK for each tip
//! and Puma IK for the palm pose").
//!
//! Chain of frames (all fixed in the shipped `puma560_salisbury.urdf`):
//! `world ← base` (the base pose) `← {6}` (wrist centre, arm IK) `← flange` (0.056 m along
//! z₆) `← palm` (identity) `← finger base` (one per finger, finger IK).

use nalgebra::{Isometry3, Point3};

use super::finger::{FingerGeometry, FingerIkSolution, finger_ik};
use super::puma::{PumaGeometry, PumaIkSolution, puma_ik, representative_in_limits};
use crate::error::Error;
use crate::kinematics::{RobotData, forward_kinematics};
use crate::model::RobotModel;

/// Link and joint names of an arm + hand model. [`ArmHandNames::default`] = the shipped
/// `puma560_salisbury.urdf`.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmHandNames {
    /// The six arm joints, base to wrist.
    pub arm_joints: [String; 6],
    /// Link whose frame is the DH frame {6} (wrist centre). Default `puma_link6`.
    pub wrist_link: String,
    /// Tool flange link. Default `puma_flange`.
    pub flange_link: String,
    /// Palm link. Default `palm`.
    pub palm_link: String,
    /// Per finger (finger 1, finger 2, thumb): base link, three joints, tip link.
    pub fingers: [(String, [String; 3], String); 3],
}

impl Default for ArmHandNames {
    fn default() -> Self {
        let finger = |f: &str| {
            (
                format!("{f}_base"),
                [
                    format!("{f}_joint1"),
                    format!("{f}_joint2"),
                    format!("{f}_joint3"),
                ],
                format!("{f}_tip"),
            )
        };
        ArmHandNames {
            arm_joints: std::array::from_fn(|i| format!("puma_joint{}", i + 1)),
            wrist_link: "puma_link6".into(),
            flange_link: "puma_flange".into(),
            palm_link: "palm".into(),
            fingers: [finger("finger1"), finger("finger2"), finger("thumb")],
        }
    }
}

/// The fixed transforms and joint layout of an arm + hand model, read once from the model.
#[derive(Debug, Clone)]
pub struct ArmHandKinematics {
    /// Arm geometry (DH lengths: roboticstoolbox defaults, checked against the model's FK;
    /// limits from the model).
    pub puma: PumaGeometry,
    /// Finger geometry per finger (from the model).
    pub fingers: [FingerGeometry; 3],
    /// Pose of the tool flange in the wrist-centre frame {6}.
    pub flange_in_wrist: Isometry3<f64>,
    /// Pose of the palm frame in the flange frame.
    pub palm_in_flange: Isometry3<f64>,
    /// Pose of each finger base frame in the palm frame.
    pub finger_bases: [Isometry3<f64>; 3],
    /// `q` indices of the arm joints.
    pub arm_dofs: [usize; 6],
    /// `q` indices of each finger's joints.
    pub finger_dofs: [[usize; 3]; 3],
    dof: usize,
    limits: Vec<(f64, f64)>,
}

/// One full arm + hand solution.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmHandIkSolution {
    /// Joint values in the model's `q` order, inside the limits.
    pub q: Vec<f64>,
    /// Euclidean distance to the reference `q`.
    pub distance: f64,
    /// The arm branch.
    pub arm: PumaIkSolution,
    /// The finger branches (finger 1, finger 2, thumb).
    pub fingers: [FingerIkSolution; 3],
}

impl ArmHandKinematics {
    /// Reads the layout of the shipped `puma560_salisbury.urdf` (names of
    /// [`ArmHandNames::default`]).
    pub fn from_model(model: &RobotModel) -> Result<Self, Error> {
        Self::from_model_with_names(model, &ArmHandNames::default())
    }

    /// Reads the layout with explicit names. Checks that the arm's wrist link follows the
    /// Puma DH model (FK at three configurations to 1e-9 m / rad) and that the flange,
    /// palm and finger bases are fixed to it.
    pub fn from_model_with_names(model: &RobotModel, names: &ArmHandNames) -> Result<Self, Error> {
        let arm_dofs: [usize; 6] = {
            let mut a = [0; 6];
            for (i, n) in names.arm_joints.iter().enumerate() {
                a[i] = model.dof_index(n)?;
            }
            a
        };
        let mut finger_dofs = [[0; 3]; 3];
        let mut fingers = [FingerGeometry::default(); 3];
        for (f, (_, joints, tip)) in names.fingers.iter().enumerate() {
            for (k, j) in joints.iter().enumerate() {
                finger_dofs[f][k] = model.dof_index(j)?;
            }
            fingers[f] =
                FingerGeometry::from_model(model, [&joints[0], &joints[1], &joints[2]], tip)?;
        }
        let wrist = model.link_index(&names.wrist_link)?;
        let flange = model.link_index(&names.flange_link)?;
        let palm = model.link_index(&names.palm_link)?;
        let bases: Vec<usize> = names
            .fingers
            .iter()
            .map(|(b, _, _)| model.link_index(b))
            .collect::<Result<_, _>>()?;
        for (&l, n) in [flange, palm].iter().chain(&bases).zip(
            [&names.flange_link, &names.palm_link]
                .into_iter()
                .chain(names.fingers.iter().map(|f| &f.0)),
        ) {
            if model.links()[l].body != model.links()[wrist].body {
                return Err(Error::Layout {
                    message: format!(
                        "link `{n}` is not rigidly attached to `{}`",
                        names.wrist_link
                    ),
                });
            }
        }
        let mut puma = PumaGeometry::default();
        for (i, &k) in arm_dofs.iter().enumerate() {
            puma.limits[i] = model.dof_limits(k);
        }
        let mut data = RobotData::new(model);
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
            forward_kinematics(model, &mut data, &q)?;
            let want = puma.forward(qa);
            let got = data.link_pose(wrist);
            let err = (got.to_homogeneous() - want.to_homogeneous()).abs().max();
            if err > 1e-9 {
                return Err(Error::Layout {
                    message: format!(
                        "link `{}` does not follow the Puma 560 DH model (error {err:.3e})",
                        names.wrist_link
                    ),
                });
            }
        }
        let tw = *data.link_pose(wrist);
        let flange_in_wrist = tw.inverse() * data.link_pose(flange);
        let palm_in_flange = data.link_pose(flange).inverse() * data.link_pose(palm);
        let palm_w = *data.link_pose(palm);
        let finger_bases = [0, 1, 2].map(|f| palm_w.inverse() * data.link_pose(bases[f]));
        Ok(ArmHandKinematics {
            puma,
            fingers,
            flange_in_wrist,
            palm_in_flange,
            finger_bases,
            arm_dofs,
            finger_dofs,
            dof: model.dof(),
            limits: (0..model.dof()).map(|k| model.dof_limits(k)).collect(),
        })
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
        let t06 = self.wrist_pose_for_palm(base_pose, palm_world);
        let arm_ref: [f64; 6] = std::array::from_fn(|i| q_ref[self.arm_dofs[i]]);
        let arms: Vec<PumaIkSolution> = puma_ik(&self.puma, &t06)
            .iter()
            .filter_map(|s| representative_in_limits(&self.puma, s, &arm_ref))
            .collect();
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
                        let mut q = q_ref.to_vec();
                        for i in 0..6 {
                            q[self.arm_dofs[i]] = arm.q[i];
                        }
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
                            arm: *arm,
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
