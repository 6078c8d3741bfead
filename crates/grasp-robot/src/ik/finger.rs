//! Closed-form inverse kinematics of one 3-joint finger (`docs/design.md` §3 and Appendix
//! A.2).
//!
//! Finger DH in its base frame (joint 1 about the base z axis):
//! `(θ₁, d 0, a a₁, α +π/2), (θ₂, 0, a₂, 0), (θ₃, 0, a₃, 0)`. Fingertip centre:
//!
//! ```text
//! ρ = a₁ + a₂ cos θ₂ + a₃ cos(θ₂ + θ₃)
//! p = (ρ cos θ₁, ρ sin θ₁, a₂ sin θ₂ + a₃ sin(θ₂ + θ₃))
//! ```

use nalgebra::Point3;

use super::SolutionList;
use crate::error::Error;
use crate::model::{JointKind, RobotModel};

/// Geometry of one finger. Defaults: the **proposed** Salisbury-hand values of
/// `docs/design.md` Appendix A.2 (a₁ 0.010 m, a₂ 0.050 m, a₃ 0.035 m; θ₁ −90…90°, θ₂
/// −45…100°, θ₃ 0…135°).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerGeometry {
    /// Abduction axis → first flexion axis (m). Default 0.010.
    pub a1: f64,
    /// Proximal link (m). Default 0.050.
    pub a2: f64,
    /// Distal link, to the fingertip sphere centre (m). Default 0.035.
    pub a3: f64,
    /// Joint limits `(lower, upper)` (rad). Default ±90°, −45…100°, 0…135°.
    pub limits: [(f64, f64); 3],
}

impl Default for FingerGeometry {
    fn default() -> Self {
        let d = f64::to_radians;
        FingerGeometry {
            a1: 0.010,
            a2: 0.050,
            a3: 0.035,
            limits: [
                (d(-90.0), d(90.0)),
                (d(-45.0), d(100.0)),
                (d(0.0), d(135.0)),
            ],
        }
    }
}

/// One finger IK solution: joint angles and the branch that produced it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerIkSolution {
    /// `[θ₁, θ₂, θ₃]` (rad), θ₁ wrapped into (−π, π].
    pub q: [f64; 3],
    /// `false`: θ₁ = atan2(y, x) (ρ ≥ 0); `true`: θ₁ + π (ρ ≤ 0, reaching "backwards").
    pub reversed: bool,
    /// Sign chosen for θ₃ = ±acos(…): `true` for `+`.
    pub elbow_positive: bool,
}

impl FingerGeometry {
    /// Checks lengths are positive and finite and limits ordered.
    pub fn validate(&self) -> Result<(), Error> {
        for (name, v) in [("a1", self.a1), ("a2", self.a2), ("a3", self.a3)] {
            if !(v.is_finite() && v >= 0.0) || (name != "a1" && v == 0.0) {
                return Err(Error::InvalidSetting {
                    name: "FingerGeometry",
                    message: format!("{name} = {v} must be finite and positive"),
                });
            }
        }
        for (i, &(lo, hi)) in self.limits.iter().enumerate() {
            if lo.is_nan() || hi.is_nan() || lo > hi {
                return Err(Error::InvalidSetting {
                    name: "FingerGeometry",
                    message: format!("limits of joint {} = ({lo}, {hi}) are not ordered", i + 1),
                });
            }
        }
        Ok(())
    }

    /// Reads a finger from the model: `joints` are the three actuated joints (abduction,
    /// first and second flexion) in a direct chain, `tip_link` the fingertip link. The
    /// lengths are the distances between consecutive joint frames (and from the third joint
    /// frame to the tip link frame); limits are the joints' limits. The chain must follow
    /// the DH layout above: checked by comparing [`FingerGeometry::forward`] with the
    /// chain's own transforms at three configurations (1e-9 m), else [`Error::Layout`].
    pub fn from_model(
        model: &RobotModel,
        joints: [&str; 3],
        tip_link: &str,
    ) -> Result<Self, Error> {
        let idx: Vec<usize> = joints
            .iter()
            .map(|n| model.joint_index(n))
            .collect::<Result<_, _>>()?;
        let js: Vec<_> = idx.iter().map(|&i| &model.joints()[i]).collect();
        for (j, n) in js.iter().zip(joints) {
            if j.kind != JointKind::Revolute {
                return Err(Error::Layout {
                    message: format!("finger joint `{n}` is not revolute"),
                });
            }
        }
        for w in 0..2 {
            if js[w + 1].parent_link != js[w].child_link {
                return Err(Error::Layout {
                    message: format!(
                        "finger joints `{}` → `{}` are not a direct chain",
                        js[w].name,
                        js[w + 1].name
                    ),
                });
            }
        }
        // Tip link frame relative to the third joint's child frame, through fixed joints.
        let tip = model.link_index(tip_link)?;
        let mut t = nalgebra::Isometry3::identity();
        let mut l = tip;
        while l != js[2].child_link {
            let pj = model.links()[l].parent_joint.ok_or_else(|| Error::Layout {
                message: format!("`{tip_link}` is not below joint `{}`", js[2].name),
            })?;
            let j = &model.joints()[pj];
            if j.kind != JointKind::Fixed {
                return Err(Error::Layout {
                    message: format!(
                        "`{tip_link}` is moved by joint `{}` after the finger's third joint",
                        j.name
                    ),
                });
            }
            t = j.origin * t;
            l = j.parent_link;
        }
        let lim = |k: usize| {
            js[k]
                .limits
                .map(|l| (l.lower, l.upper))
                .unwrap_or((f64::NEG_INFINITY, f64::INFINITY))
        };
        let g = FingerGeometry {
            a1: js[1].origin.translation.vector.norm(),
            a2: js[2].origin.translation.vector.norm(),
            a3: t.translation.vector.norm(),
            limits: [lim(0), lim(1), lim(2)],
        };
        g.validate()?;
        // The lengths say nothing about the axes: the chain must reproduce the closed form.
        for q in [[0.0, 0.0, 0.0], [0.3, -0.4, 0.5], [-1.1, 0.9, 1.3]] {
            let turn = |k: usize| {
                nalgebra::Isometry3::from_parts(
                    nalgebra::Translation3::identity(),
                    nalgebra::UnitQuaternion::from_axis_angle(&js[k].axis, q[k]),
                )
            };
            let p =
                turn(0) * js[1].origin * turn(1) * js[2].origin * turn(2) * t * Point3::origin();
            let err = (p - g.forward(q)).norm();
            if err.is_nan() || err > 1e-9 {
                return Err(Error::Layout {
                    message: format!(
                        "finger `{}`…`{}` does not follow the closed-form layout (abduction \
                         about z, then two parallel flexions; tip off by {err:.3e} m)",
                        joints[0], tip_link
                    ),
                });
            }
        }
        Ok(g)
    }

    /// Fingertip centre in the finger base frame.
    pub fn forward(&self, q: [f64; 3]) -> Point3<f64> {
        let (s1, c1) = q[0].sin_cos();
        let rho = self.a1 + self.a2 * q[1].cos() + self.a3 * (q[1] + q[2]).cos();
        let z = self.a2 * q[1].sin() + self.a3 * (q[1] + q[2]).sin();
        Point3::new(rho * c1, rho * s1, z)
    }

    /// Fingertip Jacobian ∂p/∂θ (3 × 3) in the finger base frame.
    /// det J = −ρ a₂ a₃ sin θ₃ (singular straight or with the tip on the abduction axis).
    pub fn jacobian(&self, q: [f64; 3]) -> nalgebra::Matrix3<f64> {
        let (s1, c1) = q[0].sin_cos();
        let (s2, c2) = q[1].sin_cos();
        let (s23, c23) = (q[1] + q[2]).sin_cos();
        let rho = self.a1 + self.a2 * c2 + self.a3 * c23;
        let drho2 = -self.a2 * s2 - self.a3 * s23;
        let drho3 = -self.a3 * s23;
        let dz2 = self.a2 * c2 + self.a3 * c23;
        let dz3 = self.a3 * c23;
        nalgebra::Matrix3::new(
            -rho * s1,
            drho2 * c1,
            drho3 * c1, //
            rho * c1,
            drho2 * s1,
            drho3 * s1, //
            0.0,
            dz2,
            dz3,
        )
    }

    /// Whether `q` is inside the limits (with `tol` slack).
    pub fn in_limits(&self, q: [f64; 3], tol: f64) -> bool {
        q.iter()
            .zip(&self.limits)
            .all(|(&v, &(lo, hi))| v >= lo - tol && v <= hi + tol)
    }
}

/// All closed-form solutions for the fingertip centre `p` (finger base frame): θ₁ from
/// atan2(y, x) or atan2(y, x) + π (ρ = ±√(x² + y²)), then the planar 2R problem for
/// (u, z) = (ρ − a₁, z):
///
/// ```text
/// θ₃ = ±acos((u² + z² − a₂² − a₃²) / (2 a₂ a₃))
/// θ₂ = atan2(z, u) − atan2(a₃ sin θ₃, a₂ + a₃ cos θ₃)
/// ```
///
/// (u = ρ − a₁, not ρ: with a₁ ≠ 0 the first flexion axis sits a₁ out from the abduction
/// axis.) Up to 4 solutions, **not** filtered by limits (see
/// [`finger_ik_in_limits`]); none when out of reach. When x = y = 0, θ₁ is arbitrary and
/// 0 (and π) is returned. A `p` with a non-finite coordinate gives no solution.
pub fn finger_ik(geom: &FingerGeometry, p: &Point3<f64>) -> SolutionList<FingerIkSolution, 4> {
    let mut out = SolutionList::new();
    if !p.coords.iter().all(|v| v.is_finite()) {
        return out;
    }
    let r = p.x.hypot(p.y);
    let t1 = if r > 0.0 { p.y.atan2(p.x) } else { 0.0 };
    for reversed in [false, true] {
        let (th1, rho) = if reversed {
            (super::wrap_angle(t1 + std::f64::consts::PI), -r)
        } else {
            (t1, r)
        };
        let u = rho - geom.a1;
        let c3 =
            (u * u + p.z * p.z - geom.a2 * geom.a2 - geom.a3 * geom.a3) / (2.0 * geom.a2 * geom.a3);
        // Accept round-off just outside [-1, 1] (the fully stretched / folded finger).
        if c3.abs() > 1.0 + 1e-12 {
            continue;
        }
        let c3 = c3.clamp(-1.0, 1.0);
        let acos = c3.acos();
        for positive in [true, false] {
            if !positive && acos == 0.0 {
                continue; // θ₃ = 0: both signs give the same solution.
            }
            let th3 = if positive { acos } else { -acos };
            let th2 = p.z.atan2(u) - (geom.a3 * th3.sin()).atan2(geom.a2 + geom.a3 * th3.cos());
            out.push(FingerIkSolution {
                q: [th1, super::wrap_angle(th2), th3],
                reversed,
                elbow_positive: positive,
            });
        }
    }
    out
}

/// The solutions of [`finger_ik`] inside the finger's limits (1e-9 rad slack).
pub fn finger_ik_in_limits(
    geom: &FingerGeometry,
    p: &Point3<f64>,
) -> SolutionList<FingerIkSolution, 4> {
    let mut out = SolutionList::new();
    for s in finger_ik(geom, p).iter() {
        if geom.in_limits(s.q, 1e-9) {
            out.push(*s);
        }
    }
    out
}
