//! Every analytic Jacobian against central finite differences of forward kinematics.

#![allow(clippy::needless_range_loop)]

mod common;

use grasp_robot::{
    FingertipSet, Matrix9xX, RobotData, RobotModel, add_point_force_torques, fingertip_jacobian,
    forward_kinematics, point_jacobian, point_position_jacobian,
};
use nalgebra::{Matrix3xX, Matrix6xX, Point3, Vector3};
use rand::Rng;

const H: f64 = 1e-6;

/// Central difference of the world position of `local` on `link`, and of the link's
/// orientation (as a rotation vector of R(q+h)·R(q−h)ᵀ / 2h).
fn fd_column(
    model: &RobotModel,
    q: &[f64],
    k: usize,
    link: usize,
    local: &Point3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let mut d = RobotData::new(model);
    let mut qp = q.to_vec();
    qp[k] += H;
    forward_kinematics(model, &mut d, &qp).unwrap();
    let (pp, rp) = (d.link_pose(link) * local, d.link_pose(link).rotation);
    qp[k] -= 2.0 * H;
    forward_kinematics(model, &mut d, &qp).unwrap();
    let (pm, rm) = (d.link_pose(link) * local, d.link_pose(link).rotation);
    (
        (pp - pm) / (2.0 * H),
        (rp * rm.inverse()).scaled_axis() / (2.0 * H),
    )
}

fn check_model(model: &RobotModel, seed: u64, configs: usize) {
    let mut rng = common::rng(seed);
    let mut data = RobotData::new(model);
    let mut j6 = Matrix6xX::zeros(model.dof());
    let mut j3 = Matrix3xX::zeros(model.dof());
    for _ in 0..configs {
        let q = common::random_q(model, &mut rng, 0.02);
        forward_kinematics(model, &mut data, &q).unwrap();
        for _ in 0..4 {
            let link = rng.random_range(0..model.links().len());
            let local = Point3::new(
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.2..0.2),
            );
            let world = data.link_pose(link) * local;
            point_jacobian(model, &data, link, &world, &mut j6).unwrap();
            point_position_jacobian(model, &data, link, &world, &mut j3).unwrap();
            let force = Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            let mut tau = vec![0.0; model.dof()];
            add_point_force_torques(model, &data, link, &world, &force, &mut tau).unwrap();
            for k in 0..model.dof() {
                let (v, w) = fd_column(model, &q, k, link, &local);
                let col = j6.column(k);
                let ev = (col.fixed_rows::<3>(0) - v).norm();
                let ew = (col.fixed_rows::<3>(3) - w).norm();
                assert!(
                    ev < 1e-7 && ew < 1e-7,
                    "link {} dof {k}: v err {ev:e}, ω err {ew:e}",
                    model.links()[link].name
                );
                assert_eq!(j3.column(k), col.fixed_rows::<3>(0));
                assert!((tau[k] - v.dot(&force)).abs() < 1e-7, "J^T f, dof {k}");
            }
        }
    }
}

#[test]
fn point_jacobians_match_finite_differences_combined_robot() {
    check_model(&common::combined(), 11, 6);
}

#[test]
fn point_jacobians_match_finite_differences_with_prismatic_and_continuous_joints() {
    // A small tree: a slider, then a continuous joint with a tilted axis, and a branch.
    let urdf = r#"<robot name="t">
      <link name="a"/><link name="b"/><link name="c"/><link name="d"/>
      <joint name="slide" type="prismatic"><parent link="a"/><child link="b"/>
        <origin xyz="0.1 0 0.2" rpy="0.3 0 0"/><axis xyz="1 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="spin" type="continuous"><parent link="b"/><child link="c"/>
        <origin xyz="0 0.3 0" rpy="0 0.4 0.2"/><axis xyz="0 0.6 0.8"/></joint>
      <joint name="side" type="revolute"><parent link="b"/><child link="d"/>
        <origin xyz="0.2 0 0" rpy="0 0 1"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
    </robot>"#;
    let model = RobotModel::from_urdf_str(urdf).unwrap();
    assert_eq!(model.dof_names(), ["slide", "spin", "side"]);
    check_model(&model, 5, 10);
}

#[test]
fn fingertip_jacobian_9x15_matches_finite_differences() {
    let model = common::combined();
    let tips = FingertipSet::salisbury(&model).unwrap();
    let mut data = RobotData::new(&model);
    let mut j = Matrix9xX::zeros(15);
    let mut rng = common::rng(3);
    for _ in 0..8 {
        let q = common::random_q(&model, &mut rng, 0.02);
        forward_kinematics(&model, &mut data, &q).unwrap();
        fingertip_jacobian(&model, &data, &tips, &mut j).unwrap();
        let mut nonzero = 0;
        for k in 0..15 {
            for (i, &link) in tips.links().iter().enumerate() {
                let (v, _) = fd_column(&model, &q, k, link, &Point3::origin());
                let e = (j.fixed_view::<3, 1>(3 * i, k) - v).norm();
                assert!(e < 1e-7, "tip {i} dof {k}: err {e:e}");
                if v.norm() > 1e-9 {
                    nonzero += 1;
                }
            }
        }
        // Each tip depends on the 6 arm joints and its own 3 finger joints only.
        assert!((20..=27).contains(&nonzero), "{nonzero}");
        for i in 0..3 {
            for f in 0..3 {
                if f != i {
                    for k in 0..3 {
                        assert_eq!(j.fixed_view::<3, 1>(3 * i, 6 + 3 * f + k).norm(), 0.0);
                    }
                }
            }
        }
    }
}

#[test]
fn jacobian_size_and_state_are_checked() {
    let model = common::combined();
    let mut data = RobotData::new(&model);
    let mut j = Matrix6xX::zeros(15);
    // Before any FK.
    assert!(matches!(
        point_jacobian(&model, &data, 3, &Point3::origin(), &mut j),
        Err(grasp_robot::Error::KinematicsNotComputed)
    ));
    forward_kinematics(&model, &mut data, &[0.0; 15]).unwrap();
    let mut wrong = Matrix6xX::zeros(14);
    assert!(matches!(
        point_jacobian(&model, &data, 3, &Point3::origin(), &mut wrong),
        Err(grasp_robot::Error::WrongLength {
            expected: 15,
            got: 14,
            ..
        })
    ));
    assert!(matches!(
        point_jacobian(&model, &data, 999, &Point3::origin(), &mut j),
        Err(grasp_robot::Error::LinkIndex { index: 999, .. })
    ));
    assert!(matches!(
        forward_kinematics(&model, &mut data, &[0.0; 6]),
        Err(grasp_robot::Error::WrongLength {
            what: "q",
            expected: 15,
            got: 6
        })
    ));
    let mut q = [0.0; 15];
    q[4] = f64::NAN;
    assert!(matches!(
        forward_kinematics(&model, &mut data, &q),
        Err(grasp_robot::Error::NotFinite { .. })
    ));
    assert!(!data.kinematics_valid());
}

#[test]
fn base_pose_moves_every_link_rigidly() {
    let model = common::combined();
    let mut a = RobotData::new(&model);
    let mut b = RobotData::new(&model);
    let base = nalgebra::Isometry3::new(Vector3::new(0.5, -0.2, 0.1), Vector3::new(0.0, 0.0, 0.7));
    b.set_base_pose(base);
    let q = common::random_q(&model, &mut common::rng(9), 0.05);
    forward_kinematics(&model, &mut a, &q).unwrap();
    forward_kinematics(&model, &mut b, &q).unwrap();
    for l in 0..model.links().len() {
        let e = ((base * a.link_pose(l)).to_homogeneous() - b.link_pose(l).to_homogeneous())
            .abs()
            .max();
        assert!(e < 1e-12);
    }
}
