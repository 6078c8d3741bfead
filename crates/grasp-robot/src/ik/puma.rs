//! Closed-form inverse kinematics of the Puma 560 for the wrist-centre pose T₀₆
//! (`docs/design.md` §3).
//!
//! Standard DH (roboticstoolbox `rtb.models.DH.Puma560`), Aᵢ = Rz(qᵢ)·Tz(dᵢ)·Tx(aᵢ)·Rx(αᵢ),
//! α = (π/2, 0, −π/2, π/2, −π/2, 0). Following Paul & Zhang, "Computationally efficient
//! kinematics for manipulators with spherical wrists", IJRR 5(2), 1986 (the method of the
//! toolbox's `ikine_a`), derived here for this DH table:
//!
//! ```text
//! wrist centre p = A₁A₂A₃·(0, 0, d₄):
//!   X = a₂c₂ + a₃c₂₃ − d₄s₂₃,  Y = a₂s₂ + a₃s₂₃ + d₄c₂₃
//!   (pₓ, p_y) = Rz(q₁)·(X, −d₃),  p_z = d₁ + Y
//! shoulder:  X = ±√(pₓ² + p_y² − d₃²),  q₁ = atan2(p_y, pₓ) − atan2(−d₃, X)
//! elbow:     with L = √(a₃² + d₄²), φ = atan2(d₄, a₃), β = q₃ + φ:
//!            cos β = (X² + Y² − a₂² − L²)/(2a₂L),  β = ±acos(…)
//!            q₂ = atan2(Y, X) − atan2(L sin β, a₂ + L cos β)
//! wrist:     R₃₆ = R₀₃ᵀR₀₆ = Rz(q₄)·Ry(−q₅)·Rz(q₆)   (Rx(π/2)Rz(q₅)Rx(−π/2) = Ry(−q₅))
//!            no flip: q₅ = atan2(√(r₀₂² + r₁₂²), r₂₂), q₄ = atan2(−r₁₂, −r₀₂), q₆ = atan2(−r₂₁, r₂₀)
//!            flip:    (q₄ + π, −q₅, q₆ + π)
//! ```
//!
//! Branch names (our definitions): shoulder [`Shoulder::Right`] ⇔ X ≥ 0 (the wrist centre
//! in front of the shoulder in the q₁-rotated plane, as at q = 0), elbow [`Elbow::Up`] ⇔
//! β = +acos(…) (sin β ≥ 0, as at q = 0), wrist [`Wrist::NoFlip`] ⇔ q₅ ≥ 0.

/// The robot description of the shipped Puma 560 + Salisbury hand
/// (`assets/robots/puma560_salisbury.robot.toml`), compiled in.
pub const PUMA560_SALISBURY_DESCRIPTION: &str =
    include_str!("../../../../assets/robots/puma560_salisbury.robot.toml");

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::{SolutionList, nearest_in_limits, wrap_angle};
use crate::error::Error;

/// Puma 560 DH lengths (m) and joint limits (rad). Defaults: roboticstoolbox-python 1.5.0
/// `rtb.models.DH.Puma560` (`docs/design.md` Appendix A.1), the numbers of `puma560.urdf`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PumaGeometry {
    /// Shoulder height d₁. Default 0.67183.
    pub d1: f64,
    /// Upper arm a₂. Default 0.4318.
    pub a2: f64,
    /// Elbow offset a₃. Default 0.0203.
    pub a3: f64,
    /// Shoulder offset d₃. Default 0.15005.
    pub d3: f64,
    /// Forearm d₄. Default 0.4318.
    pub d4: f64,
    /// Joint limits (rad). Default ±160°, −45…225°, −225…45°, −110…170°, ±100°, ±266°.
    pub limits: [(f64, f64); 6],
}

impl Default for PumaGeometry {
    fn default() -> Self {
        let d = f64::to_radians;
        PumaGeometry {
            d1: 0.67183,
            a2: 0.4318,
            a3: 0.0203,
            d3: 0.15005,
            d4: 0.4318,
            limits: [
                (d(-160.0), d(160.0)),
                (d(-45.0), d(225.0)),
                (d(-225.0), d(45.0)),
                (d(-110.0), d(170.0)),
                (d(-100.0), d(100.0)),
                (d(-266.0), d(266.0)),
            ],
        }
    }
}

/// Shoulder branch (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shoulder {
    /// X ≥ 0.
    Right,
    /// X < 0.
    Left,
}
/// Elbow branch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Elbow {
    /// β = +acos.
    Up,
    /// β = −acos.
    Down,
}
/// Wrist branch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wrist {
    /// q₅ ≥ 0.
    NoFlip,
    /// q₅ < 0.
    Flip,
}

/// One arm IK solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PumaIkSolution {
    /// Joint angles (rad). From [`puma_ik`]: wrapped into (−π, π]; from the limit-aware
    /// functions: the in-limit representatives (qᵢ + 2πk) nearest the reference.
    pub q: [f64; 6],
    /// Shoulder branch.
    pub shoulder: Shoulder,
    /// Elbow branch.
    pub elbow: Elbow,
    /// Wrist branch.
    pub wrist: Wrist,
}

fn dh(theta: f64, d: f64, a: f64, alpha: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.0, 0.0, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta),
    ) * Isometry3::from_parts(
        Translation3::new(a, 0.0, d),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha),
    )
}

impl PumaGeometry {
    /// Checks lengths are finite and limits ordered.
    pub fn validate(&self) -> Result<(), Error> {
        let v = [self.d1, self.a2, self.a3, self.d3, self.d4];
        if v.iter().any(|x| !x.is_finite()) || self.a2 <= 0.0 || self.d4 <= 0.0 {
            return Err(Error::InvalidSetting {
                name: "PumaGeometry",
                message: format!("lengths {v:?} must be finite, a2 and d4 positive"),
            });
        }
        if self
            .limits
            .iter()
            .any(|&(lo, hi)| lo.is_nan() || hi.is_nan() || lo > hi)
        {
            return Err(Error::InvalidSetting {
                name: "PumaGeometry",
                message: "limits must be ordered (lower ≤ upper)".into(),
            });
        }
        Ok(())
    }

    /// T₀₆: pose of the DH frame {6} (the wrist centre) in the base frame.
    pub fn forward(&self, q: &[f64; 6]) -> Isometry3<f64> {
        use std::f64::consts::FRAC_PI_2 as H;
        dh(q[0], self.d1, 0.0, H)
            * dh(q[1], 0.0, self.a2, 0.0)
            * dh(q[2], self.d3, self.a3, -H)
            * dh(q[3], self.d4, 0.0, H)
            * dh(q[4], 0.0, 0.0, -H)
            * dh(q[5], 0.0, 0.0, 0.0)
    }

    /// Whether `q` is inside the limits with `tol` slack.
    pub fn in_limits(&self, q: &[f64; 6], tol: f64) -> bool {
        q.iter()
            .zip(&self.limits)
            .all(|(&v, &(lo, hi))| v >= lo - tol && v <= hi + tol)
    }
}

/// All closed-form solutions (up to 8) for the wrist-centre pose `t06` (base frame), not
/// filtered by limits; angles wrapped into (−π, π]. Out of reach → empty. At a wrist
/// singularity (sin q₅ = 0) q₄ = 0 is chosen and q₆ takes the whole rotation about z.
pub fn puma_ik(geom: &PumaGeometry, t06: &Isometry3<f64>) -> SolutionList<PumaIkSolution, 8> {
    let mut out = SolutionList::new();
    let p = t06.translation.vector;
    let r06 = t06.rotation.to_rotation_matrix();
    if !p.iter().all(|v| v.is_finite()) || !r06.matrix().iter().all(|v| v.is_finite()) {
        return out;
    }
    let (px, py, pz) = (p.x, p.y, p.z);
    let r2 = px * px + py * py - geom.d3 * geom.d3;
    if r2 < -1e-12 {
        return out;
    }
    let big_x = r2.max(0.0).sqrt();
    let y = pz - geom.d1;
    let l = geom.a3.hypot(geom.d4);
    let phi = geom.d4.atan2(geom.a3);
    for shoulder in [Shoulder::Right, Shoulder::Left] {
        if shoulder == Shoulder::Left && big_x == 0.0 {
            continue;
        }
        let x = if shoulder == Shoulder::Right {
            big_x
        } else {
            -big_x
        };
        let q1 = wrap_angle(py.atan2(px) - (-geom.d3).atan2(x));
        let cb = (x * x + y * y - geom.a2 * geom.a2 - l * l) / (2.0 * geom.a2 * l);
        if cb.abs() > 1.0 + 1e-12 {
            continue;
        }
        let b = cb.clamp(-1.0, 1.0).acos();
        for elbow in [Elbow::Up, Elbow::Down] {
            if elbow == Elbow::Down && b == 0.0 {
                continue;
            }
            let beta = if elbow == Elbow::Up { b } else { -b };
            let q2 = wrap_angle(y.atan2(x) - (l * beta.sin()).atan2(geom.a2 + l * beta.cos()));
            let q3 = wrap_angle(beta - phi);
            // R₀₃ from the first three DH rows.
            use std::f64::consts::FRAC_PI_2 as H;
            let r03 = (dh(q1, geom.d1, 0.0, H)
                * dh(q2, 0.0, geom.a2, 0.0)
                * dh(q3, geom.d3, geom.a3, -H))
            .rotation
            .to_rotation_matrix();
            let r36: Matrix3<f64> = (r03.inverse() * r06).into_inner();
            let s5 = r36[(0, 2)].hypot(r36[(1, 2)]);
            let (q4, q5, q6) = if s5 > 1e-12 {
                (
                    (-r36[(1, 2)]).atan2(-r36[(0, 2)]),
                    s5.atan2(r36[(2, 2)]),
                    (-r36[(2, 1)]).atan2(r36[(2, 0)]),
                )
            } else {
                // Rz(q₄)Ry(−q₅)Rz(q₆) with q₅ ∈ {0, π}: choose q₄ = 0.
                let q5 = if r36[(2, 2)] > 0.0 {
                    0.0
                } else {
                    std::f64::consts::PI
                };
                let m = Rotation3::from_matrix_unchecked(r36);
                // Ry(−q₅)Rz(q₆) = m  ⇒  Rz(q₆) = Ry(q₅)·m.
                let rz = Rotation3::from_axis_angle(&Vector3::y_axis(), q5) * m;
                (0.0, q5, rz[(1, 0)].atan2(rz[(0, 0)]))
            };
            for wrist in [Wrist::NoFlip, Wrist::Flip] {
                let q = match wrist {
                    Wrist::NoFlip => [q1, q2, q3, wrap_angle(q4), q5, wrap_angle(q6)],
                    Wrist::Flip => {
                        if s5 <= 1e-12 {
                            continue; // the flip gives the same pose family at a singularity
                        }
                        [
                            q1,
                            q2,
                            q3,
                            wrap_angle(q4 + std::f64::consts::PI),
                            -q5,
                            wrap_angle(q6 + std::f64::consts::PI),
                        ]
                    }
                };
                out.push(PumaIkSolution {
                    q,
                    shoulder,
                    elbow,
                    wrist,
                });
            }
        }
    }
    out
}

/// Maps a solution onto its in-limit representatives nearest `q_ref` (each joint: the
/// qᵢ + 2πk inside the limits nearest q_ref,ᵢ). `None` if some joint has none.
pub fn representative_in_limits(
    geom: &PumaGeometry,
    sol: &PumaIkSolution,
    q_ref: &[f64; 6],
) -> Option<PumaIkSolution> {
    let mut q = [0.0; 6];
    for i in 0..6 {
        let (lo, hi) = geom.limits[i];
        q[i] = nearest_in_limits(sol.q[i], q_ref[i], lo, hi)?;
    }
    Some(PumaIkSolution { q, ..*sol })
}

/// The in-limit solutions for `t06`, each mapped to the representatives nearest `q_ref`,
/// sorted by Euclidean joint distance to `q_ref` (nearest first).
pub fn puma_ik_in_limits(
    geom: &PumaGeometry,
    t06: &Isometry3<f64>,
    q_ref: &[f64; 6],
) -> Vec<(PumaIkSolution, f64)> {
    let mut v: Vec<(PumaIkSolution, f64)> = puma_ik(geom, t06)
        .iter()
        .filter_map(|s| representative_in_limits(geom, s, q_ref))
        .map(|s| {
            let d =
                s.q.iter()
                    .zip(q_ref)
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum::<f64>()
                    .sqrt();
            (s, d)
        })
        .collect();
    v.sort_by(|a, b| a.1.total_cmp(&b.1));
    v
}

/// The in-limit solution nearest `q_ref` (joint-wise wrapped distance), or `None` when the
/// pose is unreachable inside the limits.
pub fn puma_ik_nearest(
    geom: &PumaGeometry,
    t06: &Isometry3<f64>,
    q_ref: &[f64; 6],
) -> Option<PumaIkSolution> {
    puma_ik_in_limits(geom, t06, q_ref).first().map(|s| s.0)
}
