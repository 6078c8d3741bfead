//! Independent re-check of a final configuration, from scratch: fresh forward kinematics
//! on a new workspace, joint limits from the model, fingertip error against the targets,
//! and a fresh collision query with zero clearance. A report says `feasible` only when
//! this passes.

use grasp_robot::collision::{CollisionChecker, CollisionSettings, Proximity, TipContact};
use grasp_robot::{FingertipSet, RobotData, check_joint_limits, forward_kinematics};
use nalgebra::Point3;

use crate::eliminate::{TIP_CONTACT_TOLERANCE, collision_record};
use crate::report::VerificationReport;
use crate::scene::Scene;
use crate::trace::CollisionRecord;

/// Slack on joint limits (rad) for round-off.
pub const LIMIT_SLACK: f64 = 1e-9;

/// The re-check with the pairs it found.
#[derive(Debug, Clone)]
pub struct Verification {
    /// The figures.
    pub report: VerificationReport,
    /// Overlapping pairs (zero clearance).
    pub collisions: Vec<CollisionRecord>,
    /// One line describing what failed ("" when it passed).
    pub summary: String,
}

/// Re-checks `q` for the scene: `targets` are the fingertip sphere centres and `contacts`
/// the contact points on the object, both in finger order.
pub fn verify_configuration(
    scene: &Scene,
    tips: &FingertipSet,
    q: &[f64],
    targets: &[Point3<f64>; 3],
    contacts: &[Point3<f64>; 3],
) -> Result<Verification, grasp_robot::Error> {
    let model = &scene.robot;
    let tolerance = scene.file.settings.feasibility.tip_tolerance;
    let limits = check_joint_limits(model, q, LIMIT_SLACK)?;
    let mut data = RobotData::new(model);
    data.set_base_pose(scene.base_pose);
    forward_kinematics(model, &mut data, q)?;
    let now = tips.positions(&data)?;
    let fingertip_error = (0..3)
        .map(|f| (now[f] - targets[f]).norm())
        .fold(0.0, f64::max);
    let mut checker = CollisionChecker::new(model, &CollisionSettings::default())?;
    let rules: Vec<TipContact> = (0..3)
        .map(|f| TipContact {
            link: tips.links()[f],
            point: contacts[f],
            tolerance: TIP_CONTACT_TOLERANCE,
        })
        .collect();
    checker.set_tip_contacts(model, &rules)?;
    let mut found: Vec<Proximity> = Vec::new();
    checker.query(model, &mut data, &scene.world, &mut found)?;
    let names: Vec<String> = scene.obstacle_names();
    let collisions: Vec<CollisionRecord> = found
        .iter()
        .filter(|p| p.is_collision())
        .map(|p| collision_record(model, &names, p, 0.0, 0.0))
        .collect();
    let limits_ok = limits.is_ok();
    let passed = limits_ok && fingertip_error <= tolerance && collisions.is_empty();
    let mut problems = Vec::new();
    if !limits_ok {
        problems.push(limits.to_string());
    }
    if fingertip_error > tolerance {
        problems.push(format!(
            "fingertip error {fingertip_error:.2e} m > {tolerance:.1e} m"
        ));
    }
    if !collisions.is_empty() {
        problems.push(format!("{} colliding pairs", collisions.len()));
    }
    Ok(Verification {
        report: VerificationReport {
            limits_ok,
            limit_violations: limits
                .violations
                .iter()
                .map(|v| model.dof_joint(v.dof).name.clone())
                .collect(),
            fingertip_error,
            tip_tolerance: tolerance,
            collisions: collisions.len(),
            passed,
        },
        collisions,
        summary: problems.join("; "),
    })
}
