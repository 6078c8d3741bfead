//! The whole-body IK (tips on three targets + the palm's approach axis, all joints at once)
//! on the UR5e + Barrett BH8-282 (coupled spread and outer links) and the Puma 560 +
//! Salisbury hand: the task Jacobian it uses matches central finite differences; on random
//! reachable targets (FK of random in-limit configurations, seeded from the arm IK of a
//! palm pose 1 cm / 5° off the true one, as the planner seeds it from the ideal-grasp palm)
//! it converges (success rate bounded below, time per solve printed); on the Puma every
//! converged solution is a closed-form branch for its own palm pose with the same tips. The
//! UR5e's FK follows the published DH table (computed here independently).

mod common;

use std::time::Instant;

use grasp_robot::ik::arm_hand::ArmHandKinematics;
use grasp_robot::ik::finger::finger_ik;
use grasp_robot::ik::generic::{GenericArm, GenericIkSettings};
use grasp_robot::ik::puma::{PUMA560_SALISBURY_DESCRIPTION, puma_ik};
use grasp_robot::ik::whole_body::{
    WholeBodyIk, WholeBodySettings, WholeBodyStatus, WholeBodyTarget,
};
use grasp_robot::ik::wrap_angle;
use grasp_robot::{RobotData, RobotDescription, RobotModel, forward_kinematics};
use nalgebra::{Isometry3, Matrix4, Point3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;
use rand::rngs::StdRng;

fn ur5e_barrett() -> (RobotModel, RobotDescription) {
    let model = RobotModel::from_urdf_file(common::asset("ur5e_barrett.urdf")).unwrap();
    let text = std::fs::read_to_string(common::asset("ur5e_barrett.robot.toml")).unwrap();
    let d = RobotDescription::from_toml(&text, "ur5e_barrett.robot.toml").unwrap();
    (model, d)
}

fn puma_salisbury() -> (RobotModel, RobotDescription) {
    let d = RobotDescription::from_toml(PUMA560_SALISBURY_DESCRIPTION, "puma").unwrap();
    (common::combined(), d)
}

/// Standard DH A_i = Rz(θ) Tz(d) Tx(a) Rx(α) as a 4 × 4 matrix.
fn dh(theta: f64, d: f64, a: f64, alpha: f64) -> Matrix4<f64> {
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = alpha.sin_cos();
    Matrix4::new(
        ct,
        -st * ca,
        st * sa,
        a * ct,
        st,
        ct * ca,
        -ct * sa,
        a * st,
        0.0,
        sa,
        ca,
        d,
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

#[test]
fn ur5e_fk_follows_the_published_dh_table() {
    use std::f64::consts::FRAC_PI_2;
    // Universal Robots' UR5e table: (a, d, α).
    let table = [
        (0.0, 0.1625, FRAC_PI_2),
        (-0.425, 0.0, 0.0),
        (-0.3922, 0.0, 0.0),
        (0.0, 0.1333, FRAC_PI_2),
        (0.0, 0.0997, -FRAC_PI_2),
        (0.0, 0.0996, 0.0),
    ];
    let (model, d) = ur5e_barrett();
    d.validate(&model).unwrap();
    let tool = model.link_index("ur5e_tool0").unwrap();
    let arm: Vec<usize> = d
        .arm_joints
        .iter()
        .map(|j| model.dof_index(j).unwrap())
        .collect();
    let mut data = RobotData::new(&model);
    let mut rng = common::rng(5);
    for trial in 0..50 {
        let mut q = common::random_q(&model, &mut rng, 0.0);
        if trial == 0 {
            q.fill(0.0);
        }
        forward_kinematics(&model, &mut data, &q).unwrap();
        let mut want = Matrix4::identity();
        for (i, &(a, dd, alpha)) in table.iter().enumerate() {
            want *= dh(q[arm[i]], dd, a, alpha);
        }
        let err = (data.link_pose(tool).to_homogeneous() - want).abs().max();
        assert!(
            err < 1e-12,
            "FK differs from the DH table by {err:e} at {q:?}"
        );
    }
    // q = 0: the flange at (a2 + a3, −(d4 + d6), d1 − d5), the published zero pose.
    forward_kinematics(&model, &mut data, &vec![0.0; model.dof()]).unwrap();
    let p = data.link_pose(tool).translation.vector;
    assert!(
        (p - Vector3::new(-0.8172, -0.2329, 0.0628)).norm() < 1e-12,
        "{p:?}"
    );
}

#[test]
fn the_barrett_hand_follows_its_manual_dh_and_couplings() {
    // Fingertip sphere centre of F2 in the palm frame from the manual's modified DH
    // (Tx(a) Rx(α) Rz(θ) Tz(d)) with q_outer = q_inner / 3 and Φ3 = 42°, tip A3 − D3.
    let (model, d) = ur5e_barrett();
    let wb = WholeBodyIk::from_description(&model, &d, WholeBodySettings::default()).unwrap();
    let palm = model.link_index("bh_palm").unwrap();
    let tip = model.link_index("bh_f2_tip").unwrap();
    let spread = model.dof_index("bh_f1_spread").unwrap();
    let inner = model.dof_index("bh_f2_inner_joint").unwrap();
    let mut data = RobotData::new(&model);
    let mut rng = common::rng(9);
    for _ in 0..20 {
        let mut q = common::random_q(&model, &mut rng, 0.0);
        wb.clamp_and_couple(&mut q);
        forward_kinematics(&model, &mut data, &q).unwrap();
        let got = data.link_pose(palm).inverse() * data.link_pose(tip);
        let (s, t2) = (q[spread], q[inner]);
        let t3 = t2 / 3.0 + 42f64.to_radians();
        let rz = |t: f64| Isometry3::rotation(Vector3::z() * t);
        let want = Isometry3::translation(0.025, 0.0, 0.0)
            * rz(s - std::f64::consts::FRAC_PI_2)
            * Isometry3::translation(0.0, 0.0, 0.084)
            * Isometry3::translation(0.05, 0.0, 0.0)
            * Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2)
            * rz(t2)
            * Isometry3::translation(0.07, 0.0, 0.0)
            * rz(t3)
            * Point3::new(0.05 - 0.0095, 0.0, 0.0);
        assert!((got.translation.vector - want.coords).norm() < 1e-12);
    }
}

fn check_jacobian(model: &RobotModel, d: &RobotDescription, seed: u64) {
    let wb = WholeBodyIk::from_description(model, d, WholeBodySettings::default()).unwrap();
    let mut ws = wb.workspace(model);
    let mut rng = common::rng(seed);
    let h = 1e-6;
    for _ in 0..10 {
        let mut q = common::random_q(model, &mut rng, 0.05);
        wb.clamp_and_couple(&mut q);
        let jac = wb.task_jacobian(model, &mut ws, &q).unwrap();
        for k in 0..model.dof() {
            let free = wb.free_dofs.contains(&k);
            let mut plus = q.clone();
            let mut minus = q.clone();
            plus[k] += h;
            minus[k] -= h;
            let fd = (wb.task_value(model, &mut ws, &plus).unwrap()
                - wb.task_value(model, &mut ws, &minus).unwrap())
                / (2.0 * h);
            for r in 0..12 {
                if free {
                    assert!(
                        (jac[(r, k)] - fd[r]).abs() < 1e-7,
                        "J[{r},{k}] = {} vs finite difference {}",
                        jac[(r, k)],
                        fd[r]
                    );
                } else {
                    assert_eq!(jac[(r, k)], 0.0, "a coupled or unused joint has a column");
                }
            }
        }
    }
}

#[test]
fn the_task_jacobian_matches_finite_differences() {
    let (model, d) = ur5e_barrett();
    check_jacobian(&model, &d, 1);
    // The followers (F2 spread, three outer joints) have no column of their own.
    let wb = WholeBodyIk::from_description(&model, &d, WholeBodySettings::default()).unwrap();
    assert_eq!(wb.free_dofs.len(), 6 + 1 + 3);
    let (model, d) = puma_salisbury();
    check_jacobian(&model, &d, 2);
}

/// A pose `p` moved by up to 1 cm and turned by up to 5° (random axis).
fn nudge(p: &Isometry3<f64>, rng: &mut StdRng) -> Isometry3<f64> {
    let mut v =
        || Vector3::new(rng.random(), rng.random(), rng.random()) * 2.0 - Vector3::repeat(1.0);
    let t = v() * (0.01 / 3f64.sqrt());
    let axis = v().try_normalize(1e-9).unwrap_or(Vector3::x());
    Isometry3::from_parts(
        Translation3::from(p.translation.vector + t),
        UnitQuaternion::from_scaled_axis(axis * 5f64.to_radians()) * p.rotation,
    )
}

struct Trial {
    q_true: Vec<f64>,
    target: WholeBodyTarget,
    seeds: Vec<Vec<f64>>,
}

/// Random reachable targets: FK of a random in-limit configuration (couplings applied),
/// seeds from the generic arm IK of the nudged palm pose, fingers at the preferred posture.
fn trials(model: &RobotModel, d: &RobotDescription, n: usize, seed: u64) -> Vec<Trial> {
    let wb = WholeBodyIk::from_description(model, d, WholeBodySettings::default()).unwrap();
    let arm = GenericArm::new(
        model,
        d.arm_joints
            .iter()
            .map(|j| model.dof_index(j).unwrap())
            .collect(),
        wb.palm_link,
        wb.couplings.clone(),
        GenericIkSettings::default(),
    )
    .unwrap();
    let preferred = d.preferred_q(model).unwrap();
    let mut data = RobotData::new(model);
    let mut rng = common::rng(seed);
    (0..n)
        .map(|_| {
            let mut q = common::random_q(model, &mut rng, 0.05);
            wb.clamp_and_couple(&mut q);
            forward_kinematics(model, &mut data, &q).unwrap();
            let palm = *data.link_pose(wb.palm_link);
            let target = WholeBodyTarget {
                tips: wb.tips.positions(&data).unwrap(),
                approach: palm.rotation * wb.approach_in_palm,
            };
            let seeds = arm
                .solve(
                    model,
                    &Isometry3::identity(),
                    &nudge(&palm, &mut rng),
                    &preferred,
                )
                .unwrap();
            Trial {
                q_true: q,
                target,
                seeds,
            }
        })
        .collect()
}

/// Solves every trial; returns (converged count, solutions, times in ms).
fn run(
    model: &RobotModel,
    d: &RobotDescription,
    trials: &[Trial],
) -> (usize, Vec<Option<Vec<f64>>>, Vec<f64>) {
    let wb = WholeBodyIk::from_description(model, d, WholeBodySettings::default()).unwrap();
    let mut ws = wb.workspace(model);
    let preferred = d.preferred_q(model).unwrap();
    let mut data = RobotData::new(model);
    let mut times = Vec::new();
    let mut out = Vec::new();
    let mut converged = 0;
    for t in trials {
        let start = Instant::now();
        let s = wb
            .solve(
                model,
                &mut ws,
                &Isometry3::identity(),
                &t.target,
                &t.seeds,
                &preferred,
            )
            .unwrap();
        times.push(start.elapsed().as_secs_f64() * 1e3);
        assert!(t.q_true.len() == s.q.len());
        // Whatever the status: inside the limits, couplings exact.
        assert!(
            grasp_robot::check_joint_limits(model, &s.q, 1e-12)
                .unwrap()
                .is_ok()
        );
        for c in &wb.couplings {
            assert!((s.q[c.follower] - (c.multiplier * s.q[c.leader] + c.offset)).abs() < 1e-12);
        }
        if s.status == WholeBodyStatus::Converged {
            converged += 1;
            forward_kinematics(model, &mut data, &s.q).unwrap();
            let tips = wb.tips.positions(&data).unwrap();
            for (got, want) in tips.iter().zip(&t.target.tips) {
                assert!((got - want).norm() < 1e-9);
            }
            let a = data.link_pose(wb.palm_link).rotation * wb.approach_in_palm;
            assert!(a.angle(&t.target.approach) <= 0.5 + 1e-12);
            out.push(Some(s.q));
        } else {
            out.push(None);
        }
    }
    (converged, out, times)
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn success_rate(name: &str, model: &RobotModel, d: &RobotDescription, seed: u64) {
    let n = 100;
    let trials = trials(model, d, n, seed);
    let (converged, _, mut times) = run(model, d, &trials);
    times.sort_by(f64::total_cmp);
    eprintln!(
        "whole-body IK on the {name}: success {converged}/{n}, time per solve median {:.3} ms, \
         p95 {:.3} ms",
        percentile(&times, 0.5),
        percentile(&times, 0.95)
    );
    assert!(
        converged * 10 >= n * 9,
        "whole-body IK success {converged}/{n} on the {name} is below 90 %"
    );
}

#[test]
fn whole_body_ik_converges_on_random_reachable_targets_of_the_ur5e_barrett() {
    let (model, d) = ur5e_barrett();
    success_rate("UR5e + Barrett BH8-282", &model, &d, 21);
}

#[test]
fn whole_body_ik_converges_on_random_reachable_targets_of_the_puma_salisbury() {
    let (model, d) = puma_salisbury();
    success_rate("Puma 560 + Salisbury", &model, &d, 22);
}

#[test]
fn on_the_puma_the_whole_body_solution_is_a_closed_form_branch() {
    let (model, d) = puma_salisbury();
    let closed = ArmHandKinematics::from_description(&model, &d).unwrap();
    let trials = trials(&model, &d, 40, 23);
    let (converged, sols, _) = run(&model, &d, &trials);
    assert!(converged >= 36, "{converged}/40");
    let tips = WholeBodyIk::from_description(&model, &d, WholeBodySettings::default())
        .unwrap()
        .tips;
    let palm = model.link_index(&d.palm_link).unwrap();
    let mut data = RobotData::new(&model);
    let puma = closed.puma.as_ref().unwrap();
    let mut checked = 0;
    let (mut worst_joint, mut worst_tip) = (0.0f64, 0.0f64);
    for q in sols.iter().flatten() {
        forward_kinematics(&model, &mut data, q).unwrap();
        let palm_world = data.link_pose(palm) * closed.palm_frame;
        let own_tips = tips.positions(&data).unwrap();
        // The arm: one of the 8 closed-form branches for the solution's own palm pose.
        let t06 = closed.wrist_pose_for_palm(&Isometry3::identity(), &palm_world);
        let same_arm = puma_ik(puma, &t06)
            .iter()
            .any(|b| (0..6).all(|i| wrap_angle(b.q[i] - q[closed.arm_dofs[i]]).abs() < 1e-6));
        assert!(same_arm, "arm of {q:?} is no closed-form branch");
        // Each finger: one of the closed-form finger solutions for its tip (limits not
        // applied: at a stretched finger on a joint limit the acos keeps half the digits
        // and may land 1e-8 rad outside), and that solution puts the tip where the
        // whole-body solution has it.
        for (f, tip) in own_tips.iter().enumerate() {
            let p = closed.point_in_finger_base(f, &palm_world, tip);
            let g = &closed.fingers[f];
            let dofs = closed.finger_dofs[f];
            let same = finger_ik(g, &p)
                .iter()
                .find(|s| (0..3).all(|k| wrap_angle(s.q[k] - q[dofs[k]]).abs() < 1e-6))
                .copied();
            let Some(same) = same else {
                panic!("finger {f} of {q:?} is no closed-form solution");
            };
            assert!((g.forward(same.q) - p).norm() < 1e-6);
            worst_tip = worst_tip.max((g.forward(same.q) - p).norm());
            for k in 0..3 {
                worst_joint = worst_joint.max(wrap_angle(same.q[k] - q[dofs[k]]).abs());
            }
            assert!((g.forward(std::array::from_fn(|k| q[dofs[k]])) - p).norm() < 1e-9);
        }
        checked += 1;
    }
    assert_eq!(checked, converged);
    eprintln!(
        "whole-body vs closed form on the Puma: {checked} solutions, largest joint gap \
         {worst_joint:.1e} rad, largest tip gap {worst_tip:.1e} m"
    );
}

#[test]
fn the_description_decides_the_ik_path() {
    use grasp_robot::ik::arm_hand::{IkPath, ik_path};
    let (puma, d) = puma_salisbury();
    assert_eq!(ik_path(&puma, &d).unwrap(), IkPath::ClosedFormFingers);
    let mut generic_arm = d.clone();
    generic_arm.ik.closed_form = None;
    assert_eq!(
        ik_path(&puma, &generic_arm).unwrap(),
        IkPath::ClosedFormFingers
    );
    // Coupling two Salisbury finger joints: no longer the closed-form finger type.
    let mut coupled = generic_arm.clone();
    coupled.mimic.push(grasp_robot::description::MimicSpec {
        joint: "finger2_joint1".into(),
        leader: "finger1_joint1".into(),
        multiplier: -1.0,
        offset: 0.0,
    });
    assert_eq!(ik_path(&puma, &coupled).unwrap(), IkPath::WholeBody);
    let err = ArmHandKinematics::from_description(&puma, &coupled)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("fingers[0].joints") && err.contains("whole-body"),
        "{err}"
    );
    // The Barrett: F3 has two joints, the outer links are coupled.
    let (ur5e, d) = ur5e_barrett();
    assert_eq!(ik_path(&ur5e, &d).unwrap(), IkPath::WholeBody);
    let err = ArmHandKinematics::from_description(&ur5e, &d)
        .unwrap_err()
        .to_string();
    assert!(err.contains("fingers[0].joints"), "{err}");
    assert_eq!(err.lines().count(), 1);
    // Asking for the Puma closed form with such fingers is an error, not a silent switch.
    let mut wrong = coupled;
    wrong.ik.closed_form = Some(grasp_robot::ClosedForm::Puma560);
    assert!(ik_path(&puma, &wrong).is_err());
}

#[test]
fn a_finger_with_the_right_lengths_but_other_axes_is_not_a_closed_form_finger() {
    // Barrett F1 has three joints whose distances look like a1, a2, a3, but its outer
    // joint is bent by Φ3 = 42°: the closed-form check must refuse it.
    let (model, _) = ur5e_barrett();
    let err = grasp_robot::ik::finger::FingerGeometry::from_model(
        &model,
        ["bh_f1_spread", "bh_f1_inner_joint", "bh_f1_outer_joint"],
        "bh_f1_tip",
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("closed-form layout"), "{err}");
}

#[test]
fn the_ur5e_barrett_does_not_touch_itself_at_its_preferred_posture() {
    use grasp_robot::{CollisionChecker, CollisionSettings, World};
    let (model, d) = ur5e_barrett();
    let checker = CollisionChecker::new(&model, &CollisionSettings::default()).unwrap();
    // Finger links against the palm and the other fingers are among the checked pairs.
    let pairs = checker.self_collision_link_pairs(&model);
    let link = |n: &str| model.link_index(n).unwrap();
    assert!(
        pairs.contains(&(link("bh_palm"), link("bh_f1_outer")))
            || pairs.contains(&(link("bh_f1_outer"), link("bh_palm")))
    );
    let world = World::new();
    let mut data = RobotData::new(&model);
    let mut out = Vec::new();
    let preferred = d.preferred_q(&model).unwrap();
    // The preferred posture, the hand open (all flexions 0) and closed halfway with the
    // fingers spread to 90°.
    let mut open = preferred.clone();
    let mut spread = preferred.clone();
    for f in ["f1", "f2", "f3"] {
        open[model.dof_index(&format!("bh_{f}_inner_joint")).unwrap()] = 0.0;
        open[model.dof_index(&format!("bh_{f}_outer_joint")).unwrap()] = 0.0;
    }
    for j in ["bh_f1_spread", "bh_f2_spread"] {
        spread[model.dof_index(j).unwrap()] = std::f64::consts::FRAC_PI_2;
    }
    for q in [&preferred, &open, &spread] {
        forward_kinematics(&model, &mut data, q).unwrap();
        checker.query(&model, &mut data, &world, &mut out).unwrap();
        let names: Vec<_> = out
            .iter()
            .map(|p| (&model.links()[p.link].name, p.other, p.distance))
            .collect();
        assert!(out.is_empty(), "self-collision at {q:?}: {names:?}");
    }
    // Finger against finger is checked too.
    assert!(
        pairs.contains(&(link("bh_f1_outer"), link("bh_f3_outer")))
            || pairs.contains(&(link("bh_f3_outer"), link("bh_f1_outer")))
    );
}
