//! Forward kinematics and geometric Jacobians (`docs/design.md` §3).
//!
//! All algorithms take `(&RobotModel, &mut RobotData, …)`, check sizes on entry and
//! allocate nothing: the buffers live in [`RobotData`].
//!
//! # Frames and conventions
//! * World frame = `base_pose · (root link frame)`; the base pose is a setting of
//!   [`RobotData`] ([`RobotData::set_base_pose`], identity by default), so one model can be
//!   placed in several scenes.
//! * Geometric Jacobian of a point **p** fixed on a link, rows `[v; ω]` in the world frame:
//!   column k of an ancestor revolute joint with world axis **a**ₖ through **o**ₖ is
//!   `[aₖ × (p − oₖ); aₖ]`; of a prismatic joint `[aₖ; 0]`; joints that do not move the
//!   link give zero columns. (Same convention as roboticstoolbox's `jacob0`.)

use nalgebra::{
    Const, Dyn, Isometry3, Matrix3xX, Matrix6xX, OMatrix, Point3, Translation3, UnitQuaternion,
    Vector3,
};
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::math::Pose;

use crate::error::{Error, check_finite};
use crate::model::{JointKind, RobotModel};

/// The 9 × n stacked positional Jacobian of three fingertip points.
pub type Matrix9xX = OMatrix<f64, Const<9>, Dyn>;

/// Per-thread workspace: link poses after [`forward_kinematics`], joint axes in the world
/// frame, and collision scratch. Create one per thread with [`RobotData::new`].
#[derive(Debug, Clone)]
pub struct RobotData {
    base_pose: Isometry3<f64>,
    /// World pose of every link (model link order).
    link_poses: Vec<Isometry3<f64>>,
    /// World axis of every actuated joint (q order).
    axes: Vec<Vector3<f64>>,
    /// World position of every actuated joint's frame origin (q order).
    origins: Vec<Point3<f64>>,
    /// Whether `link_poses` are valid for the last `q`.
    fk_valid: bool,
    /// World pose of each robot collision shape (model's collision shape order).
    pub(crate) shape_poses: Vec<Pose>,
    /// World AABB of each robot collision shape.
    pub(crate) shape_aabbs: Vec<Aabb>,
}

impl RobotData {
    /// A workspace sized for `model`; base pose = identity.
    pub fn new(model: &RobotModel) -> Self {
        let n = model.dof();
        let ns = model.collision_shapes.len();
        RobotData {
            base_pose: Isometry3::identity(),
            link_poses: vec![Isometry3::identity(); model.links().len()],
            axes: vec![Vector3::z(); n],
            origins: vec![Point3::origin(); n],
            fk_valid: false,
            shape_poses: vec![Pose::IDENTITY; ns],
            shape_aabbs: vec![Aabb::new_invalid(); ns],
        }
    }

    /// Sets the pose of the model's root link in the world (invalidates the link poses).
    pub fn set_base_pose(&mut self, base: Isometry3<f64>) {
        self.base_pose = base;
        self.fk_valid = false;
    }

    /// The pose of the root link in the world.
    pub fn base_pose(&self) -> &Isometry3<f64> {
        &self.base_pose
    }

    /// World pose of link `link` (model link index) from the last [`forward_kinematics`].
    ///
    /// # Panics
    /// If `link` is out of range (use [`RobotModel::link_index`] to get valid indices).
    pub fn link_pose(&self, link: usize) -> &Isometry3<f64> {
        &self.link_poses[link]
    }

    /// World poses of all links, in model link order.
    pub fn link_poses(&self) -> &[Isometry3<f64>] {
        &self.link_poses
    }

    /// World pose of the link called `name`.
    pub fn link_pose_by_name(
        &self,
        model: &RobotModel,
        name: &str,
    ) -> Result<&Isometry3<f64>, Error> {
        self.check_fk()?;
        Ok(&self.link_poses[model.link_index(name)?])
    }

    /// Whether the link poses are up to date (set by [`forward_kinematics`]).
    pub fn kinematics_valid(&self) -> bool {
        self.fk_valid
    }

    pub(crate) fn check_fk(&self) -> Result<(), Error> {
        if self.fk_valid {
            Ok(())
        } else {
            Err(Error::KinematicsNotComputed)
        }
    }

    fn check_model(&self, model: &RobotModel) -> Result<(), Error> {
        if self.link_poses.len() != model.links().len() || self.axes.len() != model.dof() {
            return Err(Error::WrongLength {
                what: "RobotData (made for another model)",
                expected: model.links().len(),
                got: self.link_poses.len(),
            });
        }
        Ok(())
    }
}

/// Forward kinematics: the world pose of every link for joint values `q` (length
/// [`RobotModel::dof`], rad for revolute, m for prismatic joints).
///
/// `T_child = T_parent · origin · M(q)`, with `M` the rotation about (translation along)
/// the joint axis. Allocation-free; errors on wrong length or non-finite `q`.
pub fn forward_kinematics(
    model: &RobotModel,
    data: &mut RobotData,
    q: &[f64],
) -> Result<(), Error> {
    data.fk_valid = false;
    data.check_model(model)?;
    model.check_q(q)?;
    data.link_poses[0] = data.base_pose;
    for (j, joint) in model.joints().iter().enumerate() {
        let parent = data.link_poses[joint.parent_link];
        let mut pose = parent * joint.origin;
        match joint.kind {
            JointKind::Fixed => {}
            JointKind::Revolute | JointKind::Continuous => {
                let k = joint.dof.unwrap_or(0);
                pose.rotation *= UnitQuaternion::from_axis_angle(&joint.axis, q[k]);
                data.axes[k] = pose.rotation * joint.axis.into_inner();
                data.origins[k] = Point3::from(pose.translation.vector);
            }
            JointKind::Prismatic => {
                let k = joint.dof.unwrap_or(0);
                let axis_world = pose.rotation * joint.axis.into_inner();
                // The axis and origin of a prismatic joint: the joint frame before the slide.
                data.axes[k] = axis_world;
                data.origins[k] = Point3::from(pose.translation.vector);
                pose = Translation3::from(axis_world * q[k]) * pose;
            }
        }
        debug_assert_eq!(joint.child_link, j + 1);
        data.link_poses[j + 1] = pose;
    }
    data.fk_valid = true;
    Ok(())
}

fn check_link(model: &RobotModel, link: usize) -> Result<(), Error> {
    if link >= model.links().len() {
        return Err(Error::LinkIndex {
            index: link,
            count: model.links().len(),
        });
    }
    Ok(())
}

/// Geometric Jacobian (6 × n, rows `[v; ω]`, world frame) of the point `point` (world
/// coordinates) moving with link `link`, at the configuration of the last
/// [`forward_kinematics`]. `out` must have n = [`RobotModel::dof`] columns.
pub fn point_jacobian(
    model: &RobotModel,
    data: &RobotData,
    link: usize,
    point: &Point3<f64>,
    out: &mut Matrix6xX<f64>,
) -> Result<(), Error> {
    check_link(model, link)?;
    data.check_fk()?;
    check_cols(out.ncols(), model.dof(), "point_jacobian output columns")?;
    check_finite(point.coords.as_slice(), || "Jacobian point".into())?;
    out.fill(0.0);
    for &k in model.link_dofs(link) {
        let a = data.axes[k];
        let mut col = out.column_mut(k);
        if model.dof_joint(k).kind == JointKind::Prismatic {
            col.fixed_rows_mut::<3>(0).copy_from(&a);
        } else {
            col.fixed_rows_mut::<3>(0)
                .copy_from(&a.cross(&(point - data.origins[k])));
            col.fixed_rows_mut::<3>(3).copy_from(&a);
        }
    }
    Ok(())
}

/// Positional Jacobian (3 × n, world frame) of a world point moving with link `link`: the
/// first three rows of [`point_jacobian`]. This is J_l of eq. (3) for a collision witness
/// point.
pub fn point_position_jacobian(
    model: &RobotModel,
    data: &RobotData,
    link: usize,
    point: &Point3<f64>,
    out: &mut Matrix3xX<f64>,
) -> Result<(), Error> {
    check_link(model, link)?;
    data.check_fk()?;
    check_cols(
        out.ncols(),
        model.dof(),
        "point_position_jacobian output columns",
    )?;
    check_finite(point.coords.as_slice(), || "Jacobian point".into())?;
    out.fill(0.0);
    for &k in model.link_dofs(link) {
        out.column_mut(k)
            .copy_from(&position_column(model, data, k, point));
    }
    Ok(())
}

/// Adds `J_lᵀ f` to `tau` (length n) for a world force `f` applied at the world point
/// `point` moving with link `link` — the collision term of eq. (3) without forming J_l.
pub fn add_point_force_torques(
    model: &RobotModel,
    data: &RobotData,
    link: usize,
    point: &Point3<f64>,
    force: &Vector3<f64>,
    tau: &mut [f64],
) -> Result<(), Error> {
    check_link(model, link)?;
    data.check_fk()?;
    check_cols(tau.len(), model.dof(), "tau")?;
    for &k in model.link_dofs(link) {
        tau[k] += position_column(model, data, k, point).dot(force);
    }
    Ok(())
}

#[inline]
fn position_column(
    model: &RobotModel,
    data: &RobotData,
    k: usize,
    point: &Point3<f64>,
) -> Vector3<f64> {
    let a = data.axes[k];
    if model.dof_joint(k).kind == JointKind::Prismatic {
        a
    } else {
        a.cross(&(point - data.origins[k]))
    }
}

fn check_cols(got: usize, expected: usize, what: &'static str) -> Result<(), Error> {
    if got != expected {
        return Err(Error::WrongLength {
            what,
            expected,
            got,
        });
    }
    Ok(())
}

/// Three fingertip points: a link each and an offset in that link's frame (the fingertip
/// sphere centre). Validated against the model once, then used allocation-free.
#[derive(Debug, Clone, PartialEq)]
pub struct FingertipSet {
    links: [usize; 3],
    offsets: [Vector3<f64>; 3],
}

impl FingertipSet {
    /// Fingertips at the given links (names) and local offsets.
    pub fn new(model: &RobotModel, tips: [(&str, Vector3<f64>); 3]) -> Result<Self, Error> {
        let mut links = [0; 3];
        let mut offsets = [Vector3::zeros(); 3];
        for (i, (name, off)) in tips.iter().enumerate() {
            links[i] = model.link_index(name)?;
            check_finite(off.as_slice(), || format!("fingertip offset of `{name}`"))?;
            offsets[i] = *off;
        }
        Ok(FingertipSet { links, offsets })
    }

    /// The fingertip links a robot description names (finger order), whose frames are the
    /// fingertip sphere centres (zero offsets).
    pub fn from_description(
        model: &RobotModel,
        description: &crate::RobotDescription,
    ) -> Result<Self, Error> {
        Self::new(
            model,
            description.tip_links().map(|l| (l, Vector3::zeros())),
        )
    }

    /// The fingertips of the shipped Puma 560 + Salisbury hand's description
    /// (`assets/robots/puma560_salisbury.robot.toml`, compiled in), for models with its
    /// link names (the combined robot and the hand alone).
    pub fn salisbury(model: &RobotModel) -> Result<Self, Error> {
        let d = crate::RobotDescription::from_toml(
            crate::ik::puma::PUMA560_SALISBURY_DESCRIPTION,
            "puma560_salisbury.robot.toml",
        )?;
        Self::from_description(model, &d)
    }

    /// The three link indices.
    pub fn links(&self) -> [usize; 3] {
        self.links
    }

    /// The three offsets (link frames).
    pub fn offsets(&self) -> [Vector3<f64>; 3] {
        self.offsets
    }

    /// World positions of the three fingertip points after [`forward_kinematics`].
    pub fn positions(&self, data: &RobotData) -> Result<[Point3<f64>; 3], Error> {
        data.check_fk()?;
        Ok(std::array::from_fn(|i| {
            data.link_poses[self.links[i]] * Point3::from(self.offsets[i])
        }))
    }
}

/// The stacked 9 × n positional Jacobian J of the three fingertip points (rows 3i..3i+3 =
/// tip i), world frame, at the last [`forward_kinematics`]: ẋ_tips = J θ̇ (eq. 2's J).
pub fn fingertip_jacobian(
    model: &RobotModel,
    data: &RobotData,
    tips: &FingertipSet,
    out: &mut Matrix9xX,
) -> Result<(), Error> {
    data.check_fk()?;
    check_cols(
        out.ncols(),
        model.dof(),
        "fingertip_jacobian output columns",
    )?;
    out.fill(0.0);
    for i in 0..3 {
        let link = tips.links[i];
        check_link(model, link)?;
        let p = data.link_poses[link] * Point3::from(tips.offsets[i]);
        for &k in model.link_dofs(link) {
            let c = position_column(model, data, k, &p);
            out.fixed_view_mut::<3, 1>(3 * i, k).copy_from(&c);
        }
    }
    Ok(())
}
