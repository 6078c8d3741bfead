//! What both default-wrist paths share (§4.1): the outcome types, the finger-to-contact
//! assignments, the fingertip targets and the palm frame the placement starts from.

use grasp_core::StableGrasp;
use nalgebra::{Isometry3, Point3, Vector3};

/// Whether a default wrist placement can be used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WristReach {
    /// Every finger reaches its target and the arm reaches the palm pose
    /// ([`DefaultWrist::solutions`] is not empty).
    Reachable,
    /// Some finger cannot reach its contact from any palm pose found (the objective's
    /// optimum is at least [`UNREACHABLE_FINGER_COST`](super::UNREACHABLE_FINGER_COST));
    /// the arm IK was not tried.
    FingerOutOfReach,
    /// The fingers reach, but no whole-robot IK solution in limits reaches the palm pose.
    ArmOutOfReach,
    /// Whole-body path: no start of the whole-body IK put the tips on their targets with
    /// the palm facing the plane, inside the limits.
    WholeBodyOutOfReach,
}

/// One configuration of a default wrist.
#[derive(Debug, Clone, PartialEq)]
pub struct WristSolution {
    /// Joint values in the model's `q` order, inside the limits (couplings held).
    pub q: Vec<f64>,
    /// Euclidean distance to the reference `q`.
    pub distance: f64,
}

/// Weights of the ideal-grasp objective (documented in the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdealGraspWeights {
    /// σ_a: abduction scale (rad). Default 0.5.
    pub abduction_scale: f64,
    /// θ₂*: preferred proximal flexion (rad). Default 0.4.
    pub proximal_flexion: f64,
    /// θ₃*: preferred distal flexion (rad). Default 0.9.
    pub distal_flexion: f64,
    /// σ_f: flexion scale (rad). Default 0.8.
    pub flexion_scale: f64,
    /// w_a: approach weight. Default 2.
    pub approach_weight: f64,
    /// σ_r: reach scale (m). Default 0.01.
    pub reach_scale: f64,
    /// h₀: initial palm height above the plane (m). Default 0.09.
    pub initial_height: f64,
}

impl Default for IdealGraspWeights {
    fn default() -> Self {
        Self {
            abduction_scale: 0.5,
            proximal_flexion: 0.4,
            distal_flexion: 0.9,
            flexion_scale: 0.8,
            approach_weight: 2.0,
            reach_scale: 0.01,
            initial_height: 0.09,
        }
    }
}

/// Finger-to-contact assignments to try, best first: `assignment[c]` is the finger
/// (0 = finger 1, 1 = finger 2, 2 = thumb) on contact c.
///
/// The thumb goes where it opposes the other two best: contact i scores
/// `−dᵢ · (dⱼ + dₖ)` with d the unit force directions (toward the focus). For each thumb
/// choice, both orders of the two fingers follow.
pub fn finger_assignments(grasp: &StableGrasp) -> Vec<[usize; 3]> {
    let d: [Vector3<f64>; 3] = std::array::from_fn(|i| grasp.contacts[i].force_direction);
    let mut thumbs: Vec<(usize, f64)> = (0..3)
        .map(|i| {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            (i, -d[i].dot(&(d[j] + d[k])))
        })
        .collect();
    thumbs.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let mut out = Vec::with_capacity(6);
    for (t, _) in thumbs {
        let (j, k) = ((t + 1) % 3, (t + 2) % 3);
        for (f1, f2) in [(j, k), (k, j)] {
            let mut a = [0usize; 3];
            a[t] = 2;
            a[f1] = 0;
            a[f2] = 1;
            out.push(a);
        }
    }
    out
}

/// Fingertip sphere centres for a grasp: contact point + r · outward normal, contact order.
pub fn tip_targets(grasp: &StableGrasp, tip_radius: f64) -> [Point3<f64>; 3] {
    std::array::from_fn(|i| grasp.contacts[i].point + grasp.contacts[i].normal * tip_radius)
}

/// An ideal palm placement with its IK solutions.
#[derive(Debug, Clone)]
pub struct DefaultWrist {
    /// Finger on each contact (see [`finger_assignments`]).
    pub assignment: [usize; 3],
    /// Palm side of the plane: +1 on the +**m** side, −1 on the other.
    pub side: f64,
    /// The palm pose (world).
    pub palm: Isometry3<f64>,
    /// Fingertip targets in finger order (finger 1, finger 2, thumb).
    pub tips_by_finger: [Point3<f64>; 3],
    /// Objective value E at the optimum.
    pub cost: f64,
    /// Whether the placement can be used (and if not, what cannot reach).
    pub reach: WristReach,
    /// Whole-robot IK solutions in limits, nearest the reference first (empty = the arm
    /// cannot reach the palm pose).
    pub solutions: Vec<WristSolution>,
}

/// The palm frame both wrist paths start from, for tips in finger order (finger 1,
/// finger 2, thumb) and grasp-plane normal m: the tips' centroid, +y from the thumb
/// toward the two fingers projected into the plane (any in-plane direction when they
/// coincide), z = −side·m (the palm faces the object from that side), x = y × z.
pub(crate) struct PalmFrame {
    pub centre: Point3<f64>,
    pub x: Vector3<f64>,
    pub y: Vector3<f64>,
    pub z: Vector3<f64>,
}

impl PalmFrame {
    pub(crate) fn new(m: &Vector3<f64>, tips: &[Point3<f64>; 3], side: f64) -> Self {
        let centre = Point3::from((tips[0].coords + tips[1].coords + tips[2].coords) / 3.0);
        let toward_fingers = (tips[0].coords + tips[1].coords) / 2.0 - tips[2].coords;
        let mut y = toward_fingers - m * m.dot(&toward_fingers);
        if y.norm() < 1e-9 {
            y = grasp_core::plane::any_perpendicular(m);
        }
        let y = y.normalize();
        let z = -side * m;
        Self {
            centre,
            x: y.cross(&z),
            y,
            z,
        }
    }
}
