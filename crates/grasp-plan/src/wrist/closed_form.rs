//! The default wrist for closed-form fingers — the "ideal grasp" of §4.1 (see
//! `docs/design.md` §4.1).
//!
//! Fingers are assigned to contacts with the thumb where it opposes the other two best.
//! Fingertip sphere centres are the contact points pushed out by the tip radius along the
//! face normal. The palm faces the grasp plane from one side (z_palm = −s·**m**), rotated
//! about **m** so that the palm's −y axis (finger 1, 2 → thumb) points from the two finger
//! targets toward the thumb target. Its in-plane offset (u, v), height h and a small extra
//! rotation ψ minimise the ideal-grasp objective
//!
//! ```text
//! E(u, v, h, ψ) = Σ_f [ (θ₁/σ_a)² + ((θ₂ − θ₂*)/σ_f)² + ((θ₃ − θ₃*)/σ_f)²          (posture)
//!                       + w_a (1 − d̂_f · (−n_f)) ]                                (approach)
//!               + Σ_f ((r_f − r̄)/σ_r)²                                           (equal reach)
//! ```
//!
//! over the finger IK solutions (the in-limit branch of least cost per finger): θ are the
//! finger joint angles, r_f the distance from finger f's base to its target, d̂_f the distal
//! link's direction and n_f the face normal. "Equalise the reach of the three fingers" is
//! the last term; "keep the hand profile small" is the posture term — no abduction splay
//! (θ₁ → 0) and a moderately curled finger rather than a stretched one — and the approach
//! term keeps the distal links pointing into their faces. A finger that cannot reach adds
//! `100 + 1000 · (how far out of reach or limits)` ([`UNREACHABLE_FINGER_COST`]), so the
//! search slides back into the workspace; an optimum at or above that cost is reported as
//! [`WristReach::FingerOutOfReach`]. Nelder–Mead from (0, 0, h₀, 0) solves it (4 variables, ~300 evaluations).

use grasp_core::StableGrasp;
use grasp_robot::ik::arm_hand::ArmHandKinematics;
use grasp_robot::ik::finger::{FingerGeometry, finger_ik};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::types::{
    DefaultWrist, IdealGraspWeights, PalmFrame, WristReach, WristSolution, tip_targets,
};
use crate::minimize::nelder_mead;

/// Base penalty of the ideal-grasp objective for a finger that cannot reach its target
/// (out of reach or joint limits; module docs). Every reachable placement costs less, so an
/// optimum at or above it means some finger cannot reach from any palm pose found.
pub const UNREACHABLE_FINGER_COST: f64 = 100.0;

/// Penalty per unit (m or rad) a finger is out of reach or out of its joint limits, on top
/// of [`UNREACHABLE_FINGER_COST`].
const OUT_OF_REACH_SLOPE: f64 = 1000.0;

/// Problem data of one placement.
struct Placement<'a> {
    kin: &'a ArmHandKinematics,
    tips: [Point3<f64>; 3],
    normals: [Vector3<f64>; 3],
    centre: Point3<f64>,
    m: Vector3<f64>,
    x0: Vector3<f64>,
    y0: Vector3<f64>,
    side: f64,
    w: IdealGraspWeights,
}

impl Placement<'_> {
    fn palm(&self, x: &[f64; 4]) -> Isometry3<f64> {
        let [u, v, h, psi] = *x;
        let z = -self.side * self.m;
        let (s, c) = psi.sin_cos();
        let xa = self.x0 * c + self.y0 * s;
        let ya = z.cross(&xa);
        let origin = self.centre + self.m * (self.side * h) + self.x0 * u + self.y0 * v;
        let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[xa, ya, z]));
        Isometry3::from_parts(
            Translation3::from(origin.coords),
            UnitQuaternion::from_rotation_matrix(&rot),
        )
    }

    fn cost(&self, x: &[f64; 4]) -> f64 {
        let palm = self.palm(x);
        let w = &self.w;
        let mut total = 0.0;
        let mut reach = [0.0; 3];
        for (f, reach_f) in reach.iter_mut().enumerate() {
            let base = palm * self.kin.finger_bases[f];
            let p = base.inverse_transform_point(&self.tips[f]);
            *reach_f = p.coords.norm();
            let geom = &self.kin.fingers[f];
            let mut best = f64::INFINITY;
            let mut best_violation = f64::INFINITY;
            for s in finger_ik(geom, &p).iter() {
                let violation = limit_violation(geom, s.q);
                if violation > 0.0 {
                    best_violation = best_violation.min(violation);
                    continue;
                }
                let [t1, t2, t3] = s.q;
                let posture = (t1 / w.abduction_scale).powi(2)
                    + ((t2 - w.proximal_flexion) / w.flexion_scale).powi(2)
                    + ((t3 - w.distal_flexion) / w.flexion_scale).powi(2);
                let distal = base.rotation * distal_direction(s.q);
                let approach = w.approach_weight * (1.0 + distal.dot(&self.normals[f]));
                best = best.min(posture + approach);
            }
            if best.is_finite() {
                total += best;
            } else {
                let out_of_reach = if best_violation.is_finite() {
                    best_violation
                } else {
                    let max = geom.a1 + geom.a2 + geom.a3;
                    (*reach_f - max).abs().max(1e-3)
                };
                total += UNREACHABLE_FINGER_COST + OUT_OF_REACH_SLOPE * out_of_reach;
            }
        }
        let mean = reach.iter().sum::<f64>() / 3.0;
        total
            + reach
                .iter()
                .map(|r| ((r - mean) / w.reach_scale).powi(2))
                .sum::<f64>()
    }
}

fn limit_violation(geom: &FingerGeometry, q: [f64; 3]) -> f64 {
    q.iter()
        .zip(&geom.limits)
        .map(|(v, (lo, hi))| (lo - v).max(0.0) + (v - hi).max(0.0))
        .sum()
}

/// Unit direction of the distal link (joint 3 → tip) in the finger base frame.
fn distal_direction(q: [f64; 3]) -> Vector3<f64> {
    let [t1, t2, t3] = q;
    let (rho, z) = ((t2 + t3).cos(), (t2 + t3).sin());
    Vector3::new(rho * t1.cos(), rho * t1.sin(), z)
}

/// [`default_wrist`] for closed-form fingers (module docs).
#[allow(clippy::too_many_arguments)]
pub(super) fn closed_form_wrist(
    kin: &ArmHandKinematics,
    base_pose: &Isometry3<f64>,
    grasp: &StableGrasp,
    tip_radius: f64,
    assignment: [usize; 3],
    side: f64,
    weights: &IdealGraspWeights,
    q_ref: &[f64],
) -> Result<DefaultWrist, grasp_robot::Error> {
    let targets = tip_targets(grasp, tip_radius);
    let mut tips = [Point3::origin(); 3];
    let mut normals = [Vector3::zeros(); 3];
    for (c, &f) in assignment.iter().enumerate() {
        tips[f] = targets[c];
        normals[f] = grasp.contacts[c].normal;
    }
    let m = grasp.plane.normal;
    let PalmFrame {
        centre,
        x: x0,
        y: y0,
        ..
    } = PalmFrame::new(&m, &tips, side);
    let problem = Placement {
        kin,
        tips,
        normals,
        centre,
        m,
        x0,
        y0,
        side,
        w: *weights,
    };
    let best = nelder_mead(
        |x| problem.cost(x),
        [0.0, 0.0, weights.initial_height, 0.0],
        [0.01, 0.01, 0.015, 0.2],
        1e-10,
        1500,
    );
    let palm = problem.palm(&best.x);
    let (solutions, reach) = if best.value < UNREACHABLE_FINGER_COST {
        let solutions: Vec<WristSolution> = kin
            .solve(base_pose, &palm, &tips, q_ref)?
            .into_iter()
            .map(|s| WristSolution {
                q: s.q,
                distance: s.distance,
            })
            .collect();
        let reach = if solutions.is_empty() {
            WristReach::ArmOutOfReach
        } else {
            WristReach::Reachable
        };
        (solutions, reach)
    } else if best.value >= UNREACHABLE_FINGER_COST {
        (Vec::new(), WristReach::FingerOutOfReach)
    } else {
        // A NaN optimum: nothing is solved, reported as before as the arm not reaching.
        (Vec::new(), WristReach::ArmOutOfReach)
    };
    Ok(DefaultWrist {
        assignment,
        side,
        palm,
        tips_by_finger: tips,
        cost: best.value,
        reach,
        solutions,
    })
}
