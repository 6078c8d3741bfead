//! Whole-body inverse kinematics of an arm + three-fingered hand: the three fingertip
//! centres onto three targets and the palm's approach axis toward a wanted direction, over
//! every free joint of arm and hand at once, for hands whose fingers are not the 3-joint
//! closed-form type of [`super::finger`] (coupled joints, two-joint fingers, other layouts).
//! [`super::arm_hand::ik_path`] selects it when the description's fingers are not all
//! uncoupled closed-form fingers ([`super::finger::FingerGeometry::from_model`]); such a
//! description is refused by [`super::arm_hand::ArmHandKinematics`].
//!
//! Damped least squares / Levenberg–Marquardt (Wampler 1986; Buss 2004) on the stacked task
//!
//! ```text
//! e = [ t₁* − t₁ ; t₂* − t₂ ; t₃* − t₃ ; w (â* − â) ]       (12: tips, approach axis)
//! J = [ J_tips (9 × n, eq. 2's J) ; −w [â]× J_ω ]            (J_ω: palm angular rows)
//! J ← J C                                                    (coupling matrix C: n × n_free)
//! Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e,  capped at `max_step`, q ← clamp(q + Δq)
//! λ  = λ₀ min(1, ‖e‖ / e₀)                                   (damping shrinks near the goal)
//! ```
//!
//! â is the palm's approach axis in the world, â* the wanted one, w the orientation weight
//! (m per rad, default 0.05: one radian of approach error weighs as much as 5 cm of
//! fingertip error); dâ/dt = ω × â gives its rows, so rotation about â is left to the tips. Two stages per start: the weighted 12-row task until it stalls or
//! converges, then the 9-row tip task alone (minimum-norm steps from stage 1's result) to
//! put the tips exactly on target; the approach error is then the price of reaching, a
//! soft objective. A follower of a coupling (`q_f = m q_l + c`) has no column of its own:
//! its column times `m` is added to its leader's. A joint at a limit whose last step pushed
//! outward is dropped from the next step (active set), the rest slide along.
//!
//! Starts: the given seeds (e.g. the arm IK solutions for an ideal-grasp palm pose, fingers
//! at the preferred posture), then the preferred posture, then deterministic
//! perturbations of the first seed. Model/Data split: [`WholeBodyIk`] is immutable, the
//! per-iteration scratch lives in a [`WholeBodyWorkspace`] made once per thread; an
//! iteration allocates nothing.

use nalgebra::{Matrix6xX, Point3, SMatrix, SVector, Vector3};

use crate::description::Coupling;
use crate::error::Error;
use crate::kinematics::{
    FingertipSet, Matrix9xX, RobotData, fingertip_jacobian, forward_kinematics, point_jacobian,
};
use crate::model::RobotModel;

type Matrix12 = SMatrix<f64, 12, 12>;
type Vector12 = SVector<f64, 12>;

/// Settings of the whole-body IK (defaults per field), validated by
/// [`WholeBodySettings::validate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WholeBodySettings {
    /// Iterations per start and stage (default 200).
    pub max_iterations: usize,
    /// Damping λ₀ (m) far from the target (default 0.02); it shrinks with the task error
    /// as λ = λ₀ · min(1, ‖e‖ / `damping_scale`) so that the last steps are Gauss–Newton.
    pub damping: f64,
    /// The task error below which the damping shrinks (m) (default 0.01).
    pub damping_scale: f64,
    /// Largest joint step per iteration, Euclidean (rad or m) (default 0.3).
    pub max_step: f64,
    /// Converged when every fingertip is this close to its target (m) (default 1e-9).
    pub tip_tolerance: f64,
    /// Weight w of the approach-axis rows (m per rad) (default 0.05).
    pub orientation_weight: f64,
    /// Stage 1 stops when the task error improves by less than this fraction over an
    /// iteration (default 1e-6).
    pub stall_ratio: f64,
    /// Largest approach-axis error a solution may keep (rad) (default 0.5 ≈ 29°).
    pub max_approach_error: f64,
    /// Total starts: seeds, the preferred posture, then perturbations (default 8).
    pub starts: usize,
    /// Amplitude of the perturbations (rad or m per joint, clipped to the limits)
    /// (default 0.6).
    pub perturbation: f64,
}

impl Default for WholeBodySettings {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            damping: 0.02,
            damping_scale: 0.01,
            max_step: 0.3,
            tip_tolerance: 1e-9,
            orientation_weight: 0.05,
            stall_ratio: 1e-6,
            max_approach_error: 0.5,
            starts: 8,
            perturbation: 0.6,
        }
    }
}

impl WholeBodySettings {
    /// Every real field finite and > 0 (`stall_ratio` and `orientation_weight` ≥ 0),
    /// iterations and starts ≥ 1.
    pub fn validate(&self) -> Result<(), Error> {
        super::check_settings(
            "WholeBodySettings",
            self.max_iterations,
            self.starts,
            &[
                ("damping", self.damping),
                ("damping_scale", self.damping_scale),
                ("max_step", self.max_step),
                ("tip_tolerance", self.tip_tolerance),
                ("max_approach_error", self.max_approach_error),
                ("perturbation", self.perturbation),
            ],
            &[
                ("orientation_weight", self.orientation_weight),
                ("stall_ratio", self.stall_ratio),
            ],
        )
    }
}

/// How a whole-body solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WholeBodyStatus {
    /// The tips are within `tip_tolerance` and the approach error within
    /// `max_approach_error`.
    Converged,
    /// The tips are on target but the approach axis is further than `max_approach_error`
    /// from the wanted one.
    ApproachTooFar,
    /// No start put the tips on their targets within the iterations.
    NotConverged,
}

/// The best configuration of one solve.
#[derive(Debug, Clone, PartialEq)]
pub struct WholeBodySolution {
    /// Full `q` (model order), inside the limits, couplings applied.
    pub q: Vec<f64>,
    /// How the solve ended.
    pub status: WholeBodyStatus,
    /// Largest fingertip distance to its target (m).
    pub tip_error: f64,
    /// Angle between the palm's approach axis and the wanted one (rad).
    pub approach_error: f64,
    /// Iterations of the start that produced `q`.
    pub iterations: usize,
}

/// Scratch of [`WholeBodyIk::solve`]: create once per thread with
/// [`WholeBodyIk::workspace`]; reused across solves.
#[derive(Debug, Clone)]
pub struct WholeBodyWorkspace {
    data: RobotData,
    tips_jac: Matrix9xX,
    palm_jac: Matrix6xX<f64>,
    q: Vec<f64>,
    best: Vec<f64>,
    step: Vec<f64>,
    locked: Vec<bool>,
}

/// The whole-body IK of one robot (immutable; module docs).
#[derive(Debug, Clone)]
pub struct WholeBodyIk {
    /// `q` indices of the free joints that move a fingertip or the palm (followers of a
    /// coupling excluded).
    pub free_dofs: Vec<usize>,
    /// The fingertip points (finger order).
    pub tips: FingertipSet,
    /// The palm link.
    pub palm_link: usize,
    /// Unit approach axis in the palm link's frame.
    pub approach_in_palm: Vector3<f64>,
    /// Couplings `q[follower] = multiplier · q[leader] + offset`.
    pub couplings: Vec<Coupling>,
    /// Settings.
    pub settings: WholeBodySettings,
    limits: Vec<(f64, f64)>,
    dof: usize,
}

/// The tips' targets and the wanted approach axis (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WholeBodyTarget {
    /// Fingertip centre targets, finger order.
    pub tips: [Point3<f64>; 3],
    /// Wanted approach axis of the palm (unit or not; normalised).
    pub approach: Vector3<f64>,
}

impl WholeBodyIk {
    /// The whole-body IK of `model` for the given fingertips, palm link and approach axis
    /// (palm link frame, non-zero), couplings and settings.
    pub fn new(
        model: &RobotModel,
        tips: FingertipSet,
        palm_link: usize,
        approach_in_palm: Vector3<f64>,
        couplings: Vec<Coupling>,
        settings: WholeBodySettings,
    ) -> Result<Self, Error> {
        settings.validate()?;
        if palm_link >= model.links().len() {
            return Err(Error::LinkIndex {
                index: palm_link,
                count: model.links().len(),
            });
        }
        let norm = approach_in_palm.norm();
        if !(norm.is_finite() && norm > 1e-12) {
            return Err(Error::InvalidSetting {
                name: "WholeBodyIk",
                message: "approach axis has zero length".into(),
            });
        }
        let mut moving: Vec<usize> = tips
            .links()
            .iter()
            .chain(std::iter::once(&palm_link))
            .flat_map(|&l| model.link_dofs(l).iter().copied())
            .collect();
        for c in &couplings {
            if moving.contains(&c.follower) {
                moving.push(c.leader);
            }
        }
        moving.sort_unstable();
        moving.dedup();
        moving.retain(|k| couplings.iter().all(|c| c.follower != *k));
        Ok(Self {
            free_dofs: moving,
            tips,
            palm_link,
            approach_in_palm: approach_in_palm / norm,
            couplings,
            settings,
            limits: (0..model.dof()).map(|k| model.dof_limits(k)).collect(),
            dof: model.dof(),
        })
    }

    /// The whole-body IK a description names (validated against `model` first): its tip
    /// links (origins = fingertip centres), palm link and approach axis, couplings.
    pub fn from_description(
        model: &RobotModel,
        description: &crate::description::RobotDescription,
        settings: WholeBodySettings,
    ) -> Result<Self, Error> {
        description.validate(model)?;
        let tips = FingertipSet::new(
            model,
            description.tip_links().map(|t| (t, Vector3::zeros())),
        )?;
        Self::new(
            model,
            tips,
            model.link_index(&description.palm_link)?,
            description.approach(),
            description.couplings(model)?,
            settings,
        )
    }

    /// A workspace for this model (the only allocation of a solve sequence).
    pub fn workspace(&self, model: &RobotModel) -> WholeBodyWorkspace {
        let n = model.dof();
        WholeBodyWorkspace {
            data: RobotData::new(model),
            tips_jac: Matrix9xX::zeros(n),
            palm_jac: Matrix6xX::zeros(n),
            q: vec![0.0; n],
            best: vec![0.0; n],
            step: vec![0.0; n],
            locked: vec![false; n],
        }
    }

    /// Applies the couplings, then clamps every joint into its limits.
    pub fn clamp_and_couple(&self, q: &mut [f64]) {
        for c in &self.couplings {
            q[c.follower] = c.multiplier * q[c.leader] + c.offset;
        }
        for (v, &(lo, hi)) in q.iter_mut().zip(&self.limits) {
            *v = v.clamp(lo, hi);
        }
    }

    /// Solves for `target` with the workspace's base pose set to `base_pose` (world pose of
    /// the model's root): starts from each of `seeds` (full `q`, model order), then
    /// `preferred`, then perturbations of the first seed (or `preferred`), up to
    /// `settings.starts` starts; stops at the first converged start. Returns the best
    /// configuration found (converged, else tips on target with the smallest approach
    /// error, else the smallest tip error) with its status; never panics on a bad target.
    pub fn solve(
        &self,
        model: &RobotModel,
        ws: &mut WholeBodyWorkspace,
        base_pose: &nalgebra::Isometry3<f64>,
        target: &WholeBodyTarget,
        seeds: &[Vec<f64>],
        preferred: &[f64],
    ) -> Result<WholeBodySolution, Error> {
        self.settings.validate()?;
        for s in seeds.iter().map(Vec::as_slice).chain([preferred]) {
            if s.len() != self.dof {
                return Err(Error::WrongLength {
                    what: "whole-body IK seed",
                    expected: self.dof,
                    got: s.len(),
                });
            }
            crate::error::check_finite(s, || "whole-body IK seed".into())?;
        }
        crate::error::check_finite(
            target
                .tips
                .iter()
                .flat_map(|p| p.coords.iter().copied())
                .chain(target.approach.iter().copied())
                .collect::<Vec<_>>()
                .as_slice(),
            || "whole-body IK target".into(),
        )?;
        let approach =
            target
                .approach
                .try_normalize(1e-12)
                .ok_or_else(|| Error::InvalidSetting {
                    name: "WholeBodyTarget",
                    message: "approach axis has zero length".into(),
                })?;
        let target = WholeBodyTarget {
            tips: target.tips,
            approach,
        };
        ws.data.set_base_pose(*base_pose);
        let first = seeds.first().map_or(preferred, Vec::as_slice);
        let mut rng = 0x9E37_79B9_7F4A_7C15u64;
        let mut best: Option<(WholeBodyStatus, f64, f64, usize)> = None;
        for start in 0..self.settings.starts {
            if let Some(s) = seeds.get(start) {
                ws.q.copy_from_slice(s);
            } else if start == seeds.len() {
                ws.q.copy_from_slice(preferred);
            } else {
                ws.q.copy_from_slice(first);
                for &k in &self.free_dofs {
                    rng = rng
                        .wrapping_mul(6_364_136_223_846_793_005)
                        .wrapping_add(1_442_695_040_888_963_407);
                    let u = (rng >> 11) as f64 / (1u64 << 53) as f64;
                    ws.q[k] += self.settings.perturbation * (2.0 * u - 1.0);
                }
            }
            self.clamp_and_couple(&mut ws.q);
            let mut iterations = self.descend(model, ws, &target, true)?;
            iterations += self.descend(model, ws, &target, false)?;
            let (tip_error, approach_error) = self.errors(model, ws, &target)?;
            let status = self.status(tip_error, approach_error);
            let rank = |s: WholeBodyStatus, t: f64, a: f64| match s {
                WholeBodyStatus::Converged => (0, a),
                WholeBodyStatus::ApproachTooFar => (1, a),
                WholeBodyStatus::NotConverged => (2, t),
            };
            let better = best.is_none_or(|(s, t, a, _)| {
                let (r0, v0) = rank(s, t, a);
                let (r1, v1) = rank(status, tip_error, approach_error);
                r1 < r0 || (r1 == r0 && v1 < v0)
            });
            if better {
                ws.best.copy_from_slice(&ws.q);
                best = Some((status, tip_error, approach_error, iterations));
            }
            if status == WholeBodyStatus::Converged {
                break;
            }
        }
        let Some((status, tip_error, approach_error, iterations)) = best else {
            unreachable!("settings.starts >= 1 (validated above)");
        };
        Ok(WholeBodySolution {
            q: ws.best.clone(),
            status,
            tip_error,
            approach_error,
            iterations,
        })
    }

    fn status(&self, tip_error: f64, approach_error: f64) -> WholeBodyStatus {
        // NaN errors (a non-finite FK) count as not converged.
        if tip_error.is_nan() || tip_error > self.settings.tip_tolerance {
            WholeBodyStatus::NotConverged
        } else if approach_error <= self.settings.max_approach_error {
            WholeBodyStatus::Converged
        } else {
            WholeBodyStatus::ApproachTooFar
        }
    }

    /// Largest tip error and approach angle at `ws.q`.
    fn errors(
        &self,
        model: &RobotModel,
        ws: &mut WholeBodyWorkspace,
        target: &WholeBodyTarget,
    ) -> Result<(f64, f64), Error> {
        forward_kinematics(model, &mut ws.data, &ws.q)?;
        let tips = self.tips.positions(&ws.data)?;
        let tip_error = (0..3)
            .map(|f| (target.tips[f] - tips[f]).norm())
            .fold(0.0, f64::max);
        let a = ws.data.link_pose(self.palm_link).rotation * self.approach_in_palm;
        let angle = a
            .cross(&target.approach)
            .norm()
            .atan2(a.dot(&target.approach));
        Ok((tip_error, angle))
    }

    /// One stage of damped least squares from `ws.q` (12 rows with the approach task, else
    /// the 9 tip rows); returns the iterations used.
    fn descend(
        &self,
        model: &RobotModel,
        ws: &mut WholeBodyWorkspace,
        target: &WholeBodyTarget,
        with_approach: bool,
    ) -> Result<usize, Error> {
        let s = &self.settings;
        let w = if with_approach {
            s.orientation_weight
        } else {
            0.0
        };
        ws.locked.fill(false);
        let mut previous = f64::INFINITY;
        for it in 0..s.max_iterations {
            forward_kinematics(model, &mut ws.data, &ws.q)?;
            let tips = self.tips.positions(&ws.data)?;
            let mut e = Vector12::zeros();
            let mut tip_error: f64 = 0.0;
            for (f, (want, got)) in target.tips.iter().zip(&tips).enumerate() {
                let d = want - got;
                tip_error = tip_error.max(d.norm());
                e.fixed_rows_mut::<3>(3 * f).copy_from(&d);
            }
            let a = ws.data.link_pose(self.palm_link).rotation * self.approach_in_palm;
            e.fixed_rows_mut::<3>(9)
                .copy_from(&((target.approach - a) * w));
            let norm = e.norm();
            let done = if with_approach {
                previous.is_finite() && previous - norm <= s.stall_ratio * previous
            } else {
                tip_error <= s.tip_tolerance
            };
            if done {
                return Ok(it);
            }
            previous = norm;
            fingertip_jacobian(model, &ws.data, &self.tips, &mut ws.tips_jac)?;
            if with_approach {
                let origin = Point3::from(ws.data.link_pose(self.palm_link).translation.vector);
                point_jacobian(model, &ws.data, self.palm_link, &origin, &mut ws.palm_jac)?;
            }
            self.reduce_couplings(ws, with_approach);
            let across = -a.cross_matrix() * w;
            let column = |ws: &WholeBodyWorkspace, k: usize| {
                let mut c = Vector12::zeros();
                c.fixed_rows_mut::<9>(0).copy_from(&ws.tips_jac.column(k));
                if with_approach {
                    c.fixed_rows_mut::<3>(9)
                        .copy_from(&(across * ws.palm_jac.fixed_view::<3, 1>(3, k)));
                }
                c
            };
            let lambda = s.damping * (norm / s.damping_scale).min(1.0);
            let mut jjt = Matrix12::identity() * (lambda * lambda).max(1e-18);
            for &k in &self.free_dofs {
                if !ws.locked[k] {
                    let c = column(ws, k);
                    jjt += c * c.transpose();
                }
            }
            let Some(y) = jjt.cholesky().map(|c| c.solve(&e)) else {
                return Ok(it);
            };
            let mut norm2 = 0.0;
            ws.step.fill(0.0);
            for &k in &self.free_dofs {
                if !ws.locked[k] {
                    let dq = column(ws, k).dot(&y);
                    ws.step[k] = dq;
                    norm2 += dq * dq;
                }
            }
            let scale = (s.max_step / norm2.sqrt().max(1e-300)).min(1.0);
            for &k in &self.free_dofs {
                let (lo, hi) = self.limits[k];
                let v = ws.q[k] + scale * ws.step[k];
                ws.locked[k] = (v <= lo && ws.step[k] < 0.0) || (v >= hi && ws.step[k] > 0.0);
                ws.q[k] = v;
            }
            self.clamp_and_couple(&mut ws.q);
        }
        Ok(s.max_iterations)
    }

    /// Adds each follower's columns (times its multiplier) to its leader's (J ← J C).
    fn reduce_couplings(&self, ws: &mut WholeBodyWorkspace, with_palm: bool) {
        for c in &self.couplings {
            let follower = ws.tips_jac.column(c.follower) * c.multiplier;
            let mut leader = ws.tips_jac.column_mut(c.leader);
            leader += follower;
            if with_palm {
                let follower = ws.palm_jac.column(c.follower) * c.multiplier;
                let mut leader = ws.palm_jac.column_mut(c.leader);
                leader += follower;
            }
        }
    }

    /// The reduced 12 × n task Jacobian at `q` (the rows of [`WholeBodyIk::task_value`];
    /// columns of followers zero, their effect in their leaders' columns; columns of joints
    /// outside `free_dofs` zero), as the solver uses it.
    pub fn task_jacobian(
        &self,
        model: &RobotModel,
        ws: &mut WholeBodyWorkspace,
        q: &[f64],
    ) -> Result<nalgebra::DMatrix<f64>, Error> {
        ws.q.copy_from_slice(q);
        forward_kinematics(model, &mut ws.data, &ws.q)?;
        fingertip_jacobian(model, &ws.data, &self.tips, &mut ws.tips_jac)?;
        let palm_pose = *ws.data.link_pose(self.palm_link);
        let origin = Point3::from(palm_pose.translation.vector);
        point_jacobian(model, &ws.data, self.palm_link, &origin, &mut ws.palm_jac)?;
        self.reduce_couplings(ws, true);
        let a = palm_pose.rotation * self.approach_in_palm;
        let across = -a.cross_matrix() * self.settings.orientation_weight;
        let mut out = nalgebra::DMatrix::zeros(12, self.dof);
        for &k in &self.free_dofs {
            out.view_mut((0, k), (9, 1))
                .copy_from(&ws.tips_jac.column(k));
            out.view_mut((9, k), (3, 1))
                .copy_from(&(across * ws.palm_jac.fixed_view::<3, 1>(3, k)));
        }
        Ok(out)
    }

    /// The task quantities at `q` whose derivative [`WholeBodyIk::task_jacobian`] is: the
    /// three tip positions (9) and the weighted approach axis (3), world frame. Couplings
    /// are applied to `q` first.
    pub fn task_value(
        &self,
        model: &RobotModel,
        ws: &mut WholeBodyWorkspace,
        q: &[f64],
    ) -> Result<Vector12, Error> {
        ws.q.copy_from_slice(q);
        for c in &self.couplings {
            ws.q[c.follower] = c.multiplier * ws.q[c.leader] + c.offset;
        }
        forward_kinematics(model, &mut ws.data, &ws.q)?;
        let tips = self.tips.positions(&ws.data)?;
        let mut v = Vector12::zeros();
        for (f, tip) in tips.iter().enumerate() {
            v.fixed_rows_mut::<3>(3 * f).copy_from(&tip.coords);
        }
        let a = ws.data.link_pose(self.palm_link).rotation * self.approach_in_palm;
        v.fixed_rows_mut::<3>(9)
            .copy_from(&(a * self.settings.orientation_weight));
        Ok(v)
    }
}
