//! Benchmarks of the robot model's per-iteration hot path (collision elimination, §4.2):
//! FK of all links, FK + the 9 × 15 fingertip Jacobian, and one collision query of the
//! whole robot against a table + block (+ target) scene; the arm + hand IK (closed form,
//! generic) on the Puma and the whole-body IK on both shipped robots.
//!
//! Run: `cargo bench --bench robot -- --warm-up-time 1 --measurement-time 3`.
#![allow(missing_docs)] // criterion_group! generates undocumented items

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use grasp_rs::grasp_robot::ik::arm_hand::ArmHandKinematics;
use grasp_rs::grasp_robot::ik::puma::puma_ik_nearest;
use grasp_rs::grasp_robot::poses::with_open_hand;
use grasp_rs::grasp_robot::{
    CollisionChecker, CollisionSettings, FingertipSet, Matrix9xX, RobotData, RobotModel, World,
    fingertip_jacobian, forward_kinematics,
};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

fn model() -> RobotModel {
    RobotModel::from_urdf_file(grasp_testkit::asset("robots/puma560_salisbury.urdf"))
        .expect("shipped URDF")
}

/// Arm reaching forward and down, hand open: the palm over the table, next to the block.
fn q_reach() -> [f64; 15] {
    with_open_hand([0.1, 0.4, -0.3, 0.2, 1.3, 0.3])
}

fn kinematics(c: &mut Criterion) {
    let model = model();
    let mut data = RobotData::new(&model);
    let tips = FingertipSet::salisbury(&model).unwrap();
    let mut j = Matrix9xX::zeros(model.dof());
    let q = q_reach();
    c.bench_function("robot/fk_all_links", |b| {
        b.iter(|| forward_kinematics(&model, &mut data, black_box(&q)).unwrap())
    });
    c.bench_function("robot/fk_plus_fingertip_jacobian_9x15", |b| {
        b.iter(|| {
            forward_kinematics(&model, &mut data, black_box(&q)).unwrap();
            fingertip_jacobian(&model, &data, &tips, &mut j).unwrap();
            black_box(&j);
        })
    });
}

/// The §4.4-like scene: the hand pointing down over a 4 cm cube on a table, a block between
/// the cube and the robot base; the palm slightly too low so that a few pairs collide.
fn scene(model: &RobotModel) -> (RobotData, World) {
    let kin = ArmHandKinematics::from_model(model).unwrap();
    let table_top = 0.40;
    let target = Point3::new(0.55, -0.15, table_top + 0.02);
    let palm = Isometry3::from_parts(
        Translation3::new(target.x, target.y, table_top + 0.125),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    );
    let t06 = kin.wrist_pose_for_palm(&Isometry3::identity(), &palm);
    let arm = puma_ik_nearest(
        kin.puma.as_ref().unwrap(),
        &t06,
        &[0.0, 0.6, -0.6, 0.0, 1.0, 0.0],
    )
    .expect("reachable");
    let mut q = with_open_hand(arm.q);
    for f in 0..3 {
        q[6 + 3 * f + 1] = 0.5;
        q[6 + 3 * f + 2] = 0.6;
    }
    let mut data = RobotData::new(model);
    forward_kinematics(model, &mut data, &q).unwrap();
    let mut world = World::new();
    world
        .add_box(
            "table",
            Vector3::new(0.5, 0.8, 0.2),
            Isometry3::translation(0.7, 0.0, table_top - 0.2),
        )
        .unwrap();
    world
        .add_box(
            "block",
            Vector3::new(0.02, 0.12, 0.08),
            Isometry3::translation(target.x - 0.075, target.y, table_top + 0.08),
        )
        .unwrap();
    let h = 0.02;
    let cube: Vec<Point3<f64>> = (0..8)
        .map(|i| {
            Point3::new(
                if i & 1 == 0 { -h } else { h },
                if i & 2 == 0 { -h } else { h },
                if i & 4 == 0 { -h } else { h },
            )
        })
        .collect();
    world
        .set_target_convex_hull(
            "target",
            &cube,
            Isometry3::translation(target.x, target.y, target.z),
        )
        .unwrap();
    (data, world)
}

/// Whole arm + hand IK for one palm pose and three fingertip targets (FK of a reaching
/// configuration), on the Puma: the closed form and the generic damped least squares (the
/// description without `[ik]`), both from the preferred posture.
fn arm_hand_ik(c: &mut Criterion) {
    use grasp_rs::grasp_robot::RobotDescription;
    use grasp_rs::grasp_robot::ik::puma::PUMA560_SALISBURY_DESCRIPTION;
    let model = model();
    let desc = RobotDescription::from_toml(PUMA560_SALISBURY_DESCRIPTION, "puma").unwrap();
    let mut generic_desc = desc.clone();
    generic_desc.ik.closed_form = None;
    let closed = ArmHandKinematics::from_description(&model, &desc).unwrap();
    let generic = ArmHandKinematics::from_description(&model, &generic_desc).unwrap();
    let q_pref = desc.preferred_q(&model).unwrap();
    let mut data = RobotData::new(&model);
    forward_kinematics(&model, &mut data, &q_reach()).unwrap();
    let palm = *data.link_pose(model.link_index(&desc.palm_link).unwrap());
    let tips = FingertipSet::salisbury(&model)
        .unwrap()
        .positions(&data)
        .unwrap();
    let base = Isometry3::identity();
    c.bench_function("robot/arm_hand_ik_closed_form_puma", |b| {
        b.iter(|| black_box(closed.solve(&base, &palm, &tips, &q_pref).unwrap()))
    });
    c.bench_function("robot/arm_hand_ik_generic_puma", |b| {
        b.iter(|| black_box(generic.solve(&base, &palm, &tips, &q_pref).unwrap()))
    });
}

/// Whole-body IK (tips + approach axis, all joints; `ik::whole_body`) per robot: 16
/// reachable targets (FK of seeded random in-limit configurations), each seeded from the
/// generic arm IK of its palm pose moved 1 cm and turned 5°, solved in turn; one iteration
/// is one solve.
fn whole_body_ik(c: &mut Criterion) {
    use grasp_rs::grasp_robot::RobotDescription;
    use grasp_rs::grasp_robot::ik::generic::{GenericArm, GenericIkSettings};
    use grasp_rs::grasp_robot::ik::puma::PUMA560_SALISBURY_DESCRIPTION;
    use grasp_rs::grasp_robot::ik::whole_body::{WholeBodyIk, WholeBodySettings, WholeBodyTarget};
    use rand::{Rng, SeedableRng};
    let ur5e = RobotModel::from_urdf_file(grasp_testkit::asset("robots/ur5e_barrett.urdf"))
        .expect("shipped URDF");
    let ur5e_text =
        std::fs::read_to_string(grasp_testkit::asset("robots/ur5e_barrett.robot.toml")).unwrap();
    let robots = [
        (
            "ur5e_barrett",
            ur5e,
            RobotDescription::from_toml(&ur5e_text, "ur5e").unwrap(),
        ),
        (
            "puma560_salisbury",
            model(),
            RobotDescription::from_toml(PUMA560_SALISBURY_DESCRIPTION, "puma").unwrap(),
        ),
    ];
    for (name, model, desc) in &robots {
        let wb = WholeBodyIk::from_description(model, desc, WholeBodySettings::default()).unwrap();
        let arm_dofs = desc
            .arm_joints
            .iter()
            .map(|j| model.dof_index(j).unwrap())
            .collect();
        let arm = GenericArm::new(
            model,
            arm_dofs,
            wb.palm_link,
            wb.couplings.clone(),
            GenericIkSettings::default(),
        )
        .unwrap();
        let preferred = desc.preferred_q(model).unwrap();
        let mut rng = rand::rngs::StdRng::seed_from_u64(14);
        let mut data = RobotData::new(model);
        let base = Isometry3::identity();
        let cases: Vec<(WholeBodyTarget, Vec<Vec<f64>>)> = (0..16)
            .map(|_| {
                let mut q: Vec<f64> = (0..model.dof())
                    .map(|k| {
                        let (lo, hi) = model.dof_limits(k);
                        let m = 0.05 * (hi - lo);
                        rng.random_range(lo + m..hi - m)
                    })
                    .collect();
                wb.clamp_and_couple(&mut q);
                forward_kinematics(model, &mut data, &q).unwrap();
                let palm = *data.link_pose(wb.palm_link);
                let target = WholeBodyTarget {
                    tips: wb.tips.positions(&data).unwrap(),
                    approach: palm.rotation * wb.approach_in_palm,
                };
                let axis = Vector3::new(rng.random(), rng.random(), rng.random())
                    .add_scalar(-0.5)
                    .normalize();
                let nudged = Isometry3::from_parts(
                    Translation3::from(palm.translation.vector + axis * 0.01),
                    UnitQuaternion::from_scaled_axis(axis * 5f64.to_radians()) * palm.rotation,
                );
                let seeds = arm.solve(model, &base, &nudged, &preferred).unwrap();
                (target, seeds)
            })
            .collect();
        let mut ws = wb.workspace(model);
        let mut group = c.benchmark_group(format!("whole_body_ik/{name}"));
        let mut i = 0;
        group.bench_function("solve_16_reachable_targets_in_turn", |b| {
            b.iter(|| {
                let (target, seeds) = &cases[i % cases.len()];
                i += 1;
                black_box(
                    wb.solve(model, &mut ws, &base, target, seeds, &preferred)
                        .unwrap(),
                )
            })
        });
        group.finish();
    }
}

fn collision(c: &mut Criterion) {
    let model = model();
    let (mut data, world) = scene(&model);
    let checker = CollisionChecker::new(&model, &CollisionSettings::default()).unwrap();
    let mut out = Vec::with_capacity(64);
    checker.query(&model, &mut data, &world, &mut out).unwrap();
    eprintln!(
        "collision scene: {} colliding pairs: {:?}",
        out.len(),
        out.iter()
            .map(|p| (&model.links()[p.link].name, p.other, p.distance))
            .collect::<Vec<_>>()
    );
    c.bench_function("robot/collision_query_table_block_target", |b| {
        b.iter(|| {
            checker
                .query(&model, &mut data, black_box(&world), &mut out)
                .unwrap();
            black_box(out.len());
        })
    });
    let near =
        CollisionChecker::new(&model, &CollisionSettings::default().with_margin(0.05)).unwrap();
    c.bench_function("robot/proximity_query_margin_5cm", |b| {
        b.iter(|| {
            near.query(&model, &mut data, black_box(&world), &mut out)
                .unwrap();
            black_box(out.len());
        })
    });
}

criterion_group!(robot, kinematics, collision, arm_hand_ik, whole_body_ik);
criterion_main!(robot);
