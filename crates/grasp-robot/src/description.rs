//! The robot description: everything the grasp planner needs about an arm + three-fingered
//! hand that its URDF does not say — which joints are the arm, which link is the wrist and
//! which the palm (with its approach and thumb axes), each finger's joints and fingertip
//! link, the fingertip radius, joint couplings, the preferred posture and whether a
//! closed-form IK applies. A small TOML file beside the URDF (`<urdf stem>.robot.toml`),
//! described by `assets/schema/robot-description.schema.json`.
//!
//! ```toml
//! arm_joints = ["j1", "j2", "j3", "j4", "j5", "j6", "j7"]
//! wrist_link = "link7"
//! palm_link = "palm"
//! approach_axis = [0.0, 0.0, 1.0]   # palm frame: out of the palm toward the object
//! thumb_axis = [0.0, -1.0, 0.0]     # palm frame: from the two fingers toward the third
//! tip_radius = 0.01
//! [preferred_posture]               # rad, joints not named are 0
//! j2 = 0.5
//! [[fingers]]                       # three; the third opposes the other two
//! name = "f1"
//! joints = ["f1_abduct", "f1_proximal", "f1_distal"]
//! tip_link = "f1_tip"
//! # … two more …
//! [[mimic]]                         # optional: joint = multiplier · leader + offset
//! joint = "f2_abduct"
//! leader = "f1_abduct"
//! multiplier = -1.0
//! ```
//!
//! Couplings: the URDF's `<mimic>` joints ([`RobotModel::couplings`]) apply by themselves;
//! `[[mimic]]` adds couplings of joints the URDF leaves free, and
//! [`RobotDescription::couplings`] gives both as one list.
//!
//! [`RobotDescription::validate`] checks it against the model once; every error is one line
//! naming the field ([`Error::Description`]).

use std::collections::BTreeMap;

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::Error;
pub use crate::model::Coupling;
use crate::model::RobotModel;

/// A closed-form IK the description can select (fast path).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClosedForm {
    /// Puma 560 arm (8 branches, checked against the model's FK on load) with 3-joint
    /// fingers (abduction + two flexions).
    Puma560,
}

/// `[ik]`: which inverse kinematics solves the arm.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IkSpec {
    /// A closed form for the arm; absent = generic damped least squares: the arm on the
    /// palm pose ([`crate::ik::generic`]) when the fingers are 3-joint closed-form
    /// fingers, else the whole-body IK ([`crate::ik::whole_body`]); the switch is
    /// [`crate::ik::arm_hand::ik_path`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub closed_form: Option<ClosedForm>,
}

/// `[[fingers]]`: one finger.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FingerSpec {
    /// Finger name in reports.
    pub name: String,
    /// The finger's actuated joints, palm to tip: abduction, proximal and distal flexion
    /// for the closed-form finger IK; any other list (a two-joint finger, coupled
    /// flexions) goes to the whole-body IK.
    pub joints: Vec<String>,
    /// The fingertip link (its origin is the fingertip sphere centre).
    pub tip_link: String,
}

/// `[[mimic]]`: `joint = multiplier · leader + offset`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MimicSpec {
    /// The coupled (following) joint.
    pub joint: String,
    /// The joint it follows.
    pub leader: String,
    /// Default 1.
    #[serde(default = "one")]
    pub multiplier: f64,
    /// Default 0 (rad or m).
    #[serde(default)]
    pub offset: f64,
}

fn one() -> f64 {
    1.0
}

/// A robot description (module docs). Every field is read once and validated against the
/// model by [`RobotDescription::validate`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotDescription {
    /// The arm joints, base to wrist (actuated joints of the URDF).
    pub arm_joints: Vec<String>,
    /// The link whose pose reports call `wrist_pose`.
    pub wrist_link: String,
    /// The tool flange link (optional; default the palm link).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flange_link: Option<String>,
    /// The palm link (rigidly attached to the last arm joint's child).
    pub palm_link: String,
    /// In the palm frame: the direction out of the palm toward the object (non-zero).
    pub approach_axis: [f64; 3],
    /// In the palm frame: the direction from the first two fingers toward the third
    /// (non-zero, not parallel to `approach_axis`; its component across it is used).
    pub thumb_axis: [f64; 3],
    /// The three fingers; the third opposes the other two.
    pub fingers: Vec<FingerSpec>,
    /// Fingertip sphere radius (m, finite, ≥ 0).
    pub tip_radius: f64,
    /// Joint couplings beyond the URDF's `<mimic>` joints (which apply without being
    /// listed; see [`RobotDescription::couplings`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub mimic: Vec<MimicSpec>,
    /// The reference posture (rad or m per joint name; joints not named are 0): orders IK
    /// branches and seeds the generic IK.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub preferred_posture: BTreeMap<String, f64>,
    /// A point in the robot base frame: the palm approaches the grasp plane first from the
    /// side this point is on. Default: the origin of the second arm joint at q = 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub approach_reference: Option<[f64; 3]>,
    /// Which IK solves the arm.
    #[serde(default)]
    pub ik: IkSpec,
}

fn bad(field: impl Into<String>, reason: impl Into<String>) -> Error {
    Error::Description {
        field: field.into(),
        reason: reason.into(),
    }
}

impl RobotDescription {
    /// Parses TOML text; `name` (the file) is used in errors.
    pub fn from_toml(text: &str, name: &str) -> Result<Self, Error> {
        toml::from_str(text).map_err(|e| {
            let msg = e.message().trim().to_owned();
            let line = e
                .span()
                .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
            bad(
                name,
                match line {
                    Some(l) => format!("line {l}: {msg}"),
                    None => msg,
                },
            )
        })
    }

    /// Where the description of `urdf` is looked for by default: `<urdf stem>.robot.toml`
    /// in the URDF's directory.
    pub fn path_beside(urdf: &std::path::Path) -> std::path::PathBuf {
        let name = urdf.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let stem = name.strip_suffix(".urdf").unwrap_or(name);
        urdf.with_file_name(format!("{stem}.robot.toml"))
    }

    /// Reads and parses a description file (not validated against a model).
    pub fn from_file(path: &std::path::Path) -> Result<Self, Error> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| bad(&name, e.to_string()))?;
        Self::from_toml(&text, &name)
    }

    /// Fingertip link names, finger order.
    pub fn tip_links(&self) -> [&str; 3] {
        std::array::from_fn(|f| {
            self.fingers
                .get(f)
                .map_or("", |finger| finger.tip_link.as_str())
        })
    }

    /// Finger names, finger order.
    pub fn finger_names(&self) -> [&str; 3] {
        std::array::from_fn(|f| {
            self.fingers
                .get(f)
                .map_or("", |finger| finger.name.as_str())
        })
    }

    /// Unit approach axis in the palm frame (validated non-zero).
    pub fn approach(&self) -> Vector3<f64> {
        Vector3::from(self.approach_axis).normalize()
    }

    /// Unit thumb axis in the palm frame, made perpendicular to the approach axis.
    pub fn thumb(&self) -> Vector3<f64> {
        let a = self.approach();
        let t = Vector3::from(self.thumb_axis);
        (t - a * a.dot(&t)).normalize()
    }

    /// The preferred posture as a full `q` (model order).
    pub fn preferred_q(&self, model: &RobotModel) -> Result<Vec<f64>, Error> {
        let mut q = vec![0.0; model.dof()];
        for (name, &v) in &self.preferred_posture {
            let k = model.dof_index(name).map_err(|_| {
                bad(
                    format!("preferred_posture.{name}"),
                    "no actuated joint of that name in the URDF",
                )
            })?;
            if !v.is_finite() {
                return Err(bad(format!("preferred_posture.{name}"), "not finite"));
            }
            q[k] = v;
        }
        Ok(q)
    }

    /// The approach reference point in the base frame (see the field).
    pub fn approach_reference_point(&self, model: &RobotModel) -> Result<Point3<f64>, Error> {
        if let Some(p) = self.approach_reference {
            return Ok(Point3::from(p));
        }
        let joint = self
            .arm_joints
            .get(1)
            .or(self.arm_joints.first())
            .ok_or_else(|| bad("arm_joints", "is empty"))?;
        let mut data = crate::kinematics::RobotData::new(model);
        crate::kinematics::forward_kinematics(model, &mut data, &vec![0.0; model.dof()])?;
        let j = &model.joints()[model.joint_index(joint)?];
        Ok(data.link_pose(j.parent_link) * Point3::from(j.origin.translation.vector))
    }

    /// Every coupling of the robot resolved to `q` indices: the URDF's `<mimic>` joints
    /// ([`RobotModel::couplings`]) followed by this description's `[[mimic]]` entries, which
    /// may couple only joints the URDF leaves free (one list, one model of coupling).
    pub fn couplings(&self, model: &RobotModel) -> Result<Vec<Coupling>, Error> {
        let urdf = model.couplings();
        let name = |dof: usize| model.dof_joint(dof).name.as_str();
        let mut out: Vec<Coupling> = Vec::with_capacity(urdf.len() + self.mimic.len());
        out.extend_from_slice(urdf);
        for (i, m) in self.mimic.iter().enumerate() {
            let dof = |name: &str, what: &str| {
                model.dof_index(name).map_err(|_| {
                    bad(
                        format!("mimic[{i}].{what}"),
                        format!("no actuated joint `{name}` in the URDF"),
                    )
                })
            };
            let follower = dof(&m.joint, "joint")?;
            let leader = dof(&m.leader, "leader")?;
            if !(m.multiplier.is_finite() && m.offset.is_finite()) {
                return Err(bad(
                    format!("mimic[{i}]"),
                    "multiplier and offset must be finite",
                ));
            }
            if let Some(c) = urdf.iter().find(|c| c.follower == follower) {
                return Err(bad(
                    format!("mimic[{i}].joint"),
                    format!(
                        "`{}` already mimics `{}` in the URDF (<mimic>)",
                        m.joint,
                        name(c.leader)
                    ),
                ));
            }
            if let Some(c) = urdf.iter().find(|c| c.follower == leader) {
                return Err(bad(
                    format!("mimic[{i}].leader"),
                    format!(
                        "`{}` mimics `{}` in the URDF: couple to the free joint directly",
                        m.leader,
                        name(c.leader)
                    ),
                ));
            }
            if let Some(c) = urdf.iter().find(|c| c.leader == follower) {
                return Err(bad(
                    format!("mimic[{i}].joint"),
                    format!(
                        "`{}` leads `{}` in the URDF (<mimic>) and cannot follow another joint",
                        m.joint,
                        name(c.follower)
                    ),
                ));
            }
            if out.iter().any(|c| c.follower == follower) {
                return Err(bad(
                    format!("mimic[{i}].joint"),
                    format!("`{}` already mimics another joint", m.joint),
                ));
            }
            out.push(Coupling {
                follower,
                leader,
                multiplier: m.multiplier,
                offset: m.offset,
            });
        }
        // A leader that follows a joint itself: a cycle (or a chain, refused too, so every
        // leader is a free joint). The URDF's couplings are free of both (checked above).
        for (i, c) in out.iter().enumerate().skip(urdf.len()) {
            let i = i - urdf.len();
            let Some(next) = out.iter().find(|d| d.follower == c.leader) else {
                continue;
            };
            let mut at = next.leader;
            let mut steps = 0;
            while at != c.follower && steps < out.len() {
                match out.iter().find(|d| d.follower == at) {
                    Some(d) => at = d.leader,
                    None => break,
                }
                steps += 1;
            }
            let what = if at == c.follower || c.leader == c.follower {
                "mimic cycle"
            } else {
                "mimic chain (couple to the free joint directly)"
            };
            return Err(bad(
                format!("mimic[{i}].leader"),
                format!(
                    "`{}` mimics another joint itself: {what}",
                    self.mimic[i].leader
                ),
            ));
        }
        Ok(out)
    }

    /// Checks the description against `model`: every name exists, each finger's joints
    /// are an ancestor chain of its tip link, the axes are non-zero and not parallel, the
    /// tip radius is finite and ≥ 0, couplings name free leaders (no cycle), the preferred
    /// posture names actuated joints, and the palm rides on the last arm joint.
    pub fn validate(&self, model: &RobotModel) -> Result<(), Error> {
        if self.arm_joints.is_empty() {
            return Err(bad("arm_joints", "is empty"));
        }
        for (i, j) in self.arm_joints.iter().enumerate() {
            model.dof_index(j).map_err(|_| {
                bad(
                    format!("arm_joints[{i}]"),
                    format!("no actuated joint `{j}` in the URDF"),
                )
            })?;
        }
        let link = |field: &str, name: &str| {
            model
                .link_index(name)
                .map_err(|_| bad(field, format!("no link `{name}` in the URDF")))
        };
        link("wrist_link", &self.wrist_link)?;
        let palm = link("palm_link", &self.palm_link)?;
        for (field, axis) in [
            ("approach_axis", self.approach_axis),
            ("thumb_axis", self.thumb_axis),
        ] {
            let v = Vector3::from(axis);
            if !(v.iter().all(|x| x.is_finite()) && v.norm() > 1e-9) {
                return Err(bad(field, format!("{axis:?} has zero length")));
            }
        }
        let a = Vector3::from(self.approach_axis).normalize();
        let t = Vector3::from(self.thumb_axis).normalize();
        if a.cross(&t).norm() < 1e-6 {
            return Err(bad("thumb_axis", "is parallel to approach_axis"));
        }
        if !(self.tip_radius.is_finite() && self.tip_radius >= 0.0) {
            return Err(bad(
                "tip_radius",
                format!("{} must be finite and >= 0", self.tip_radius),
            ));
        }
        if self.fingers.len() != 3 {
            return Err(bad(
                "fingers",
                format!("{} fingers given, the planner needs 3", self.fingers.len()),
            ));
        }
        for (f, finger) in self.fingers.iter().enumerate() {
            self.validate_finger(model, f, finger)?;
        }
        let last_arm = model.joint_index(self.arm_joints.last().expect("non-empty"))?;
        let arm_dof = model.joints()[last_arm].dof.expect("actuated (checked)");
        if !model.link_dofs(palm).contains(&arm_dof) {
            return Err(bad(
                "palm_link",
                format!(
                    "`{}` is not moved by the last arm joint `{}`",
                    self.palm_link,
                    model.joints()[last_arm].name
                ),
            ));
        }
        self.couplings(model)?;
        self.preferred_q(model)?;
        Ok(())
    }

    fn validate_finger(
        &self,
        model: &RobotModel,
        f: usize,
        finger: &FingerSpec,
    ) -> Result<(), Error> {
        let field = |what: &str| format!("fingers[{f}].{what}");
        let tip = model.link_index(&finger.tip_link).map_err(|_| {
            bad(
                field("tip_link"),
                format!("no link `{}` in the URDF", finger.tip_link),
            )
        })?;
        if finger.joints.is_empty() {
            return Err(bad(field("joints"), "is empty"));
        }
        let mut previous: Option<usize> = None;
        for (k, j) in finger.joints.iter().enumerate() {
            let dof = model.dof_index(j).map_err(|_| {
                bad(
                    field(&format!("joints[{k}]")),
                    format!("no actuated joint `{j}` in the URDF"),
                )
            })?;
            if !model.link_dofs(tip).contains(&dof) {
                return Err(bad(
                    field("tip_link"),
                    format!(
                        "the finger's joints do not end in `{}`: joint `{j}` does not move it",
                        finger.tip_link
                    ),
                ));
            }
            if self.arm_joints.contains(j) {
                return Err(bad(
                    field(&format!("joints[{k}]")),
                    format!("`{j}` is an arm joint"),
                ));
            }
            if previous.is_some_and(|p| p >= dof) {
                return Err(bad(
                    field(&format!("joints[{k}]")),
                    "joints must be listed palm to tip",
                ));
            }
            previous = Some(dof);
        }
        // Only arm joints and the finger's own joints may move the tip.
        for &d in model.link_dofs(tip) {
            let name = &model.dof_joint(d).name;
            if !finger.joints.contains(name) && !self.arm_joints.contains(name) {
                return Err(bad(
                    field("joints"),
                    format!(
                        "joint `{name}` moves `{}` but is not listed",
                        finger.tip_link
                    ),
                ));
            }
        }
        Ok(())
    }
}
