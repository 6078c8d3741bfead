//! Generic arm inverse kinematics for any URDF arm: damped least squares
//! (Levenberg–Marquardt) on the 6-D palm pose task over the arm joints, with joint limits
//! (clamped every step) and couplings (a follower's Jacobian column is added to its
//! leader's), multi-start from the reference posture and deterministic perturbations of it.
//!
//! Step (Wampler 1986; Buss 2004 "Introduction to inverse kinematics with Jacobian
//! transpose, pseudoinverse and damped least squares methods"):
//!
//! ```text
//! e  = [p* − p ; log(R* Rᵀ)]            (world frame, 6)
//! Δq = Jᵀ (J Jᵀ + λ² I₆)⁻¹ e            (J: 6 × arm-DOF palm Jacobian)
//! q ← clamp(q + Δq, limits)             (step norm capped at `max_step`)
//! ```

use nalgebra::{Isometry3, Matrix6, Matrix6xX, Point3, Vector6};

use crate::description::Coupling;
use crate::error::Error;
use crate::kinematics::{RobotData, forward_kinematics, point_jacobian};
use crate::model::RobotModel;

/// Settings of the generic IK (defaults given per field).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GenericIkSettings {
    /// Iterations per start (default 150).
    pub max_iterations: usize,
    /// Damping λ (default 0.05).
    pub damping: f64,
    /// Largest joint step per iteration, Euclidean (rad) (default 0.4).
    pub max_step: f64,
    /// Converged when the position error is below this (m) (default 1e-9) ...
    pub position_tolerance: f64,
    /// ... and the orientation error below this (rad) (default 1e-9).
    pub rotation_tolerance: f64,
    /// Starts: the reference posture, then perturbations of it (default 12).
    pub starts: usize,
    /// Amplitude of the perturbations (rad per joint, clipped to the limits) (default 1.2).
    pub perturbation: f64,
}

impl Default for GenericIkSettings {
    fn default() -> Self {
        Self {
            max_iterations: 150,
            damping: 0.05,
            max_step: 0.4,
            position_tolerance: 1e-9,
            rotation_tolerance: 1e-9,
            starts: 12,
            perturbation: 1.2,
        }
    }
}

impl GenericIkSettings {
    /// Checks every field is finite and positive.
    pub fn validate(&self) -> Result<(), Error> {
        super::check_settings(
            "GenericIkSettings",
            self.max_iterations,
            self.starts,
            &[
                ("damping", self.damping),
                ("max_step", self.max_step),
                ("position_tolerance", self.position_tolerance),
                ("rotation_tolerance", self.rotation_tolerance),
                ("perturbation", self.perturbation),
            ],
            &[],
        )
    }
}

/// The arm part of a model for the generic IK: which joints move, which link is the
/// target, the limits and couplings.
#[derive(Debug, Clone)]
pub struct GenericArm {
    /// `q` indices of the free arm joints (followers of a coupling excluded).
    pub arm_dofs: Vec<usize>,
    /// The link whose pose is the task (the palm link).
    pub target_link: usize,
    /// Couplings (all of the model; those of arm joints are used).
    pub couplings: Vec<Coupling>,
    /// Settings.
    pub settings: GenericIkSettings,
    limits: Vec<(f64, f64)>,
}

/// Scratch of one solve (allocated once per call, not per iteration).
struct Workspace {
    data: RobotData,
    jac: Matrix6xX<f64>,
    q: Vec<f64>,
}

impl GenericArm {
    /// The arm of `model`: `arm_dofs` move `target_link`.
    pub fn new(
        model: &RobotModel,
        arm_dofs: Vec<usize>,
        target_link: usize,
        couplings: Vec<Coupling>,
        settings: GenericIkSettings,
    ) -> Result<Self, Error> {
        settings.validate()?;
        let arm_dofs = arm_dofs
            .into_iter()
            .filter(|k| couplings.iter().all(|c| c.follower != *k))
            .collect();
        Ok(Self {
            arm_dofs,
            target_link,
            couplings,
            settings,
            limits: (0..model.dof()).map(|k| model.dof_limits(k)).collect(),
        })
    }

    /// Arm configurations (full `q`, other joints as in `q_ref`, inside the limits) that
    /// put `target_link` at `target` (world) for a robot based at `base_pose`; distinct
    /// solutions (more than 1e-3 rad apart), nearest `q_ref` first. Empty = not reached
    /// from any start.
    pub fn solve(
        &self,
        model: &RobotModel,
        base_pose: &Isometry3<f64>,
        target: &Isometry3<f64>,
        q_ref: &[f64],
    ) -> Result<Vec<Vec<f64>>, Error> {
        let mut ws = Workspace {
            data: RobotData::new(model),
            jac: Matrix6xX::zeros(model.dof()),
            q: q_ref.to_vec(),
        };
        ws.data.set_base_pose(*base_pose);
        let mut found: Vec<Vec<f64>> = Vec::new();
        let mut rng = 0x9E37_79B9_7F4A_7C15u64;
        for start in 0..self.settings.starts {
            ws.q.copy_from_slice(q_ref);
            if start > 0 {
                for &k in &self.arm_dofs {
                    rng = rng
                        .wrapping_mul(6_364_136_223_846_793_005)
                        .wrapping_add(1_442_695_040_888_963_407);
                    let u = (rng >> 11) as f64 / (1u64 << 53) as f64;
                    ws.q[k] += self.settings.perturbation * (2.0 * u - 1.0);
                }
            }
            self.clamp_and_couple(&mut ws.q);
            if self.descend(model, target, &mut ws)?
                && found.iter().all(|s| distance(s, &ws.q) > 1e-3)
            {
                found.push(ws.q.clone());
            }
        }
        found.sort_by(|a, b| distance(a, q_ref).total_cmp(&distance(b, q_ref)));
        Ok(found)
    }

    /// Damped least squares from `ws.q`; `true` if it converged.
    fn descend(
        &self,
        model: &RobotModel,
        target: &Isometry3<f64>,
        ws: &mut Workspace,
    ) -> Result<bool, Error> {
        let s = &self.settings;
        let lambda2 = s.damping * s.damping;
        for _ in 0..s.max_iterations {
            forward_kinematics(model, &mut ws.data, &ws.q)?;
            let pose = ws.data.link_pose(self.target_link);
            let dp = target.translation.vector - pose.translation.vector;
            let dr = (target.rotation * pose.rotation.inverse()).scaled_axis();
            if dp.norm() < s.position_tolerance && dr.norm() < s.rotation_tolerance {
                return Ok(true);
            }
            let e = Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z);
            let origin = Point3::from(pose.translation.vector);
            point_jacobian(model, &ws.data, self.target_link, &origin, &mut ws.jac)?;
            for c in &self.couplings {
                let follower = ws.jac.column(c.follower) * c.multiplier;
                let mut leader = ws.jac.column_mut(c.leader);
                leader += follower;
            }
            let mut jjt = Matrix6::<f64>::identity() * lambda2;
            for &k in &self.arm_dofs {
                let col = ws.jac.column(k);
                jjt += col * col.transpose();
            }
            let Some(y) = jjt.cholesky().map(|c| c.solve(&e)) else {
                return Ok(false);
            };
            let mut norm2 = 0.0;
            for &k in &self.arm_dofs {
                norm2 += ws.jac.column(k).dot(&y).powi(2);
            }
            let scale = (s.max_step / norm2.sqrt().max(1e-300)).min(1.0);
            for &k in &self.arm_dofs {
                ws.q[k] += scale * ws.jac.column(k).dot(&y);
            }
            self.clamp_and_couple(&mut ws.q);
        }
        Ok(false)
    }

    fn clamp_and_couple(&self, q: &mut [f64]) {
        for c in &self.couplings {
            q[c.follower] = c.multiplier * q[c.leader] + c.offset;
        }
        for (v, &(lo, hi)) in q.iter_mut().zip(&self.limits) {
            *v = v.clamp(lo, hi);
        }
    }
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}
