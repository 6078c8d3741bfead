//! IK round trips: random in-limit q → FK (of the URDF model) → IK contains q, and every
//! returned solution reproduces the target.

#![allow(clippy::needless_range_loop)]

mod common;

use std::f64::consts::TAU;

use grasp_robot::ik::arm_hand::ArmHandKinematics;
use grasp_robot::ik::finger::{FingerGeometry, finger_ik, finger_ik_in_limits};
use grasp_robot::ik::puma::{PumaGeometry, puma_ik, puma_ik_in_limits, puma_ik_nearest};
use grasp_robot::ik::wrap_angle;
use grasp_robot::{FingertipSet, RobotData, RobotModel, forward_kinematics};
use nalgebra::{Isometry3, Point3, Vector3};
use rand::Rng;

fn pose_err(a: &Isometry3<f64>, b: &Isometry3<f64>) -> f64 {
    (a.to_homogeneous() - b.to_homogeneous()).abs().max()
}

fn same_angles(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.iter().zip(b).all(|(x, y)| wrap_angle(x - y).abs() < tol)
}

#[test]
fn finger_geometry_read_from_the_urdf_is_the_proposed_default() {
    let model = common::combined();
    for f in ["finger1", "finger2", "thumb"] {
        let g = FingerGeometry::from_model(
            &model,
            [
                &format!("{f}_joint1"),
                &format!("{f}_joint2"),
                &format!("{f}_joint3"),
            ],
            &format!("{f}_tip"),
        )
        .unwrap();
        let d = FingerGeometry::default();
        assert!(
            (g.a1 - d.a1).abs() < 1e-12
                && (g.a2 - d.a2).abs() < 1e-12
                && (g.a3 - d.a3).abs() < 1e-12
        );
        for k in 0..3 {
            assert!((g.limits[k].0 - d.limits[k].0).abs() < 1e-12);
            assert!((g.limits[k].1 - d.limits[k].1).abs() < 1e-12);
        }
    }
}

#[test]
fn finger_forward_and_ik_match_the_urdf_and_round_trip() {
    let model = RobotModel::from_urdf_file(common::asset("salisbury_hand.urdf")).unwrap();
    assert_eq!(model.dof(), 9);
    let geom = FingerGeometry::default();
    let tips = FingertipSet::salisbury(&model).unwrap();
    let bases =
        ["finger1_base", "finger2_base", "thumb_base"].map(|n| model.link_index(n).unwrap());
    let mut data = RobotData::new(&model);
    let mut rng = common::rng(21);
    let mut branches_seen = [0usize; 4];
    for _ in 0..200 {
        let q = common::random_q(&model, &mut rng, 0.01);
        forward_kinematics(&model, &mut data, &q).unwrap();
        let tip_world = tips.positions(&data).unwrap();
        for f in 0..3 {
            let th = [q[3 * f], q[3 * f + 1], q[3 * f + 2]];
            let p = data
                .link_pose(bases[f])
                .inverse_transform_point(&tip_world[f]);
            // The closed-form forward model is the URDF's.
            assert!((geom.forward(th) - p).norm() < 1e-12);
            let all = finger_ik(&geom, &p);
            assert!(
                all.iter().any(|s| same_angles(&s.q, &th, 1e-7)),
                "IK misses {th:?}"
            );
            for s in all.iter() {
                assert!(
                    (geom.forward(s.q) - p).norm() < 1e-10,
                    "solution {s:?} misses the target"
                );
                branches_seen[2 * usize::from(s.reversed) + usize::from(s.elbow_positive)] += 1;
            }
            let lim = finger_ik_in_limits(&geom, &p);
            assert!(lim.iter().any(|s| same_angles(&s.q, &th, 1e-7)));
            assert!(lim.iter().all(|s| geom.in_limits(s.q, 1e-9)));
        }
    }
    // All four branches (θ₁ two ways × θ₃ ±) occur.
    assert!(branches_seen.iter().all(|&n| n > 0), "{branches_seen:?}");
}

#[test]
fn finger_ik_out_of_reach_is_empty_and_jacobian_is_right() {
    let g = FingerGeometry::default();
    assert!(finger_ik(&g, &Point3::new(0.2, 0.0, 0.0)).is_empty());
    assert!(finger_ik(&g, &Point3::new(f64::NAN, 0.0, 0.0)).is_empty());
    let q = [0.3, 0.4, 0.9];
    let j = g.jacobian(q);
    for k in 0..3 {
        let (mut a, mut b) = (q, q);
        a[k] += 1e-6;
        b[k] -= 1e-6;
        let fd = (g.forward(a) - g.forward(b)) / 2e-6;
        assert!((j.column(k) - fd).norm() < 1e-8);
    }
    let rho = g.a1 + g.a2 * q[1].cos() + g.a3 * (q[1] + q[2]).cos();
    assert!((j.determinant() + rho * g.a2 * g.a3 * q[2].sin()).abs() < 1e-12);
}

#[test]
fn puma_ik_all_eight_branches_reproduce_the_pose_and_contain_q() {
    let model = RobotModel::from_urdf_file(common::asset("puma560.urdf")).unwrap();
    let wrist = model.link_index("puma_link6").unwrap();
    let geom = PumaGeometry::default();
    let mut data = RobotData::new(&model);
    let mut rng = common::rng(8);
    for _ in 0..300 {
        let q: [f64; 6] = common::random_q(&model, &mut rng, 0.01).try_into().unwrap();
        forward_kinematics(&model, &mut data, &q).unwrap();
        let t = *data.link_pose(wrist);
        assert!(pose_err(&geom.forward(&q), &t) < 1e-12);
        let sols = puma_ik(&geom, &t);
        assert_eq!(sols.len(), 8, "q = {q:?}");
        for s in sols.iter() {
            assert!(pose_err(&geom.forward(&s.q), &t) < 1e-9, "branch {s:?}");
        }
        // All 8 branch combinations are distinct.
        let mut tags: Vec<_> = sols
            .iter()
            .map(|s| (s.shoulder as u8, s.elbow as u8, s.wrist as u8))
            .collect();
        tags.sort();
        tags.dedup();
        assert_eq!(tags.len(), 8);
        assert!(
            sols.iter().any(|s| same_angles(&s.q, &q, 1e-7)),
            "IK misses {q:?}"
        );
        // Nearest in-limit branch to q itself is q (joint-wise, with 2π representatives).
        let near = puma_ik_nearest(&geom, &t, &q).unwrap();
        for i in 0..6 {
            assert!(
                (near.q[i] - q[i]).abs() < 1e-7,
                "joint {i}: {} vs {}",
                near.q[i],
                q[i]
            );
        }
        for (s, _) in puma_ik_in_limits(&geom, &t, &q) {
            assert!(geom.in_limits(&s.q, 1e-12));
            assert!(pose_err(&geom.forward(&s.q), &t) < 1e-9);
        }
    }
}

#[test]
fn puma_nearest_uses_the_two_pi_representative_of_joint_six() {
    let geom = PumaGeometry::default();
    let q = [0.2, 0.5, -1.0, 0.3, 0.6, 3.0];
    let t = geom.forward(&q);
    // Reference near q₆ − 2π: the solution should be q₆ − 2π (still inside ±266°).
    let mut r = q;
    r[5] = 3.0 - TAU + 0.1;
    let near = puma_ik_nearest(&geom, &t, &r).unwrap();
    assert!((near.q[5] - (3.0 - TAU)).abs() < 1e-7, "{}", near.q[5]);
    assert!(pose_err(&geom.forward(&near.q), &t) < 1e-9);
}

#[test]
fn puma_ik_unreachable_and_singular() {
    let geom = PumaGeometry::default();
    let far = Isometry3::translation(3.0, 0.0, 0.5);
    assert!(puma_ik(&geom, &far).is_empty());
    // q₅ = 0: wrist singular; solutions still reproduce the pose.
    let q = [0.1, 0.4, -0.8, 0.7, 0.0, -0.5];
    let t = geom.forward(&q);
    let sols = puma_ik(&geom, &t);
    assert!(!sols.is_empty());
    for s in sols.iter() {
        assert!(pose_err(&geom.forward(&s.q), &t) < 1e-9);
    }
}

#[test]
fn arm_hand_ik_round_trip_on_the_combined_robot() {
    let model = common::combined();
    let kin = ArmHandKinematics::from_model(&model).unwrap();
    assert!(
        (kin.flange_in_wrist.translation.vector - Vector3::new(0.0, 0.0, 0.056)).norm() < 1e-15
    );
    let tips = FingertipSet::salisbury(&model).unwrap();
    let palm = model.link_index("palm").unwrap();
    let mut data = RobotData::new(&model);
    let base = Isometry3::new(Vector3::new(0.1, -0.3, 0.0), Vector3::new(0.0, 0.0, 0.4));
    data.set_base_pose(base);
    let mut rng = common::rng(4);
    let mut check = RobotData::new(&model);
    check.set_base_pose(base);
    for _ in 0..40 {
        let q = common::random_q(&model, &mut rng, 0.01);
        forward_kinematics(&model, &mut data, &q).unwrap();
        let palm_w = *data.link_pose(palm);
        let tip_w = tips.positions(&data).unwrap();
        // Transforms exposed for the next stage agree with FK.
        let t06 = kin.wrist_pose_for_palm(&base, &palm_w);
        assert!(
            pose_err(
                &kin.puma
                    .as_ref()
                    .unwrap()
                    .forward(&q[..6].try_into().unwrap()),
                &t06
            ) < 1e-10
        );
        let mut q_ref = q.clone();
        for v in q_ref.iter_mut() {
            *v += rng.random_range(-0.05..0.05);
        }
        let sols = kin.solve(&base, &palm_w, &tip_w, &q_ref).unwrap();
        assert!(!sols.is_empty());
        assert!(sols.windows(2).all(|w| w[0].distance <= w[1].distance));
        let best = &sols[0];
        for k in 0..15 {
            assert!(
                (best.q[k] - q[k]).abs() < 1e-6,
                "joint {k}: {} vs {}",
                best.q[k],
                q[k]
            );
        }
        for s in &sols {
            forward_kinematics(&model, &mut check, &s.q).unwrap();
            assert!(pose_err(check.link_pose(palm), &palm_w) < 1e-9);
            let t = tips.positions(&check).unwrap();
            for f in 0..3 {
                assert!((t[f] - tip_w[f]).norm() < 1e-9);
            }
            assert!(
                grasp_robot::check_joint_limits(&model, &s.q, 0.0)
                    .unwrap()
                    .is_ok()
            );
        }
    }
    assert!(matches!(
        kin.solve(
            &base,
            &Isometry3::identity(),
            &[Point3::origin(); 3],
            &[0.0; 3]
        ),
        Err(grasp_robot::Error::WrongLength { .. })
    ));
}

#[test]
fn arm_hand_layout_rejects_a_model_without_a_hand() {
    let model = RobotModel::from_urdf_file(common::asset("puma560.urdf")).unwrap();
    assert!(matches!(
        ArmHandKinematics::from_model(&model),
        Err(grasp_robot::Error::UnknownJoint { .. })
    ));
}
