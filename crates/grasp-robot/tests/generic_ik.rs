//! The generic (damped least squares) arm IK on the Puma 560 + Salisbury hand agrees with
//! the closed form: for random reachable palm poses and fingertip targets (FK of random
//! in-limit configurations), every generic solution puts the palm and the fingertips on
//! their targets inside the limits and is one of the closed-form branches; the success rate
//! (a solution found from the preferred posture) is reported and bounded below.

mod common;

use std::time::Instant;

use grasp_robot::ik::arm_hand::ArmHandKinematics;
use grasp_robot::ik::puma::PUMA560_SALISBURY_DESCRIPTION;
use grasp_robot::ik::wrap_angle;
use grasp_robot::{FingertipSet, RobotData, RobotDescription, forward_kinematics};
use nalgebra::{Isometry3, Vector3};

#[test]
fn generic_and_closed_form_ik_agree_on_the_puma() {
    let model = common::combined();
    let closed_desc = RobotDescription::from_toml(PUMA560_SALISBURY_DESCRIPTION, "puma").unwrap();
    let mut generic_desc = closed_desc.clone();
    generic_desc.ik.closed_form = None;
    let closed = ArmHandKinematics::from_description(&model, &closed_desc).unwrap();
    let generic = ArmHandKinematics::from_description(&model, &generic_desc).unwrap();
    assert!(closed.puma.is_some() && generic.puma.is_none());
    let q_pref = closed_desc.preferred_q(&model).unwrap();
    let tips = FingertipSet::new(
        &model,
        closed_desc.tip_links().map(|t| (t, Vector3::zeros())),
    )
    .unwrap();
    let palm = model.link_index("palm").unwrap();
    let base = Isometry3::translation(0.1, -0.2, 0.0);
    let mut data = RobotData::new(&model);
    data.set_base_pose(base);
    let mut check = data.clone();
    let mut rng = common::rng(14);
    let (trials, mut solved) = (60, 0);
    let mut times = Vec::new();
    for _ in 0..trials {
        let q = common::random_q(&model, &mut rng, 0.05);
        forward_kinematics(&model, &mut data, &q).unwrap();
        let palm_w = *data.link_pose(palm);
        let tip_w = tips.positions(&data).unwrap();
        let reference = closed.solve(&base, &palm_w, &tip_w, &q_pref).unwrap();
        assert!(!reference.is_empty());
        let t = Instant::now();
        let sols = generic.solve(&base, &palm_w, &tip_w, &q_pref).unwrap();
        times.push(t.elapsed().as_secs_f64() * 1e3);
        if !sols.is_empty() {
            solved += 1;
        }
        for s in &sols {
            forward_kinematics(&model, &mut check, &s.q).unwrap();
            let palm_err = (check.link_pose(palm).to_homogeneous() - palm_w.to_homogeneous())
                .abs()
                .max();
            assert!(palm_err < 1e-7, "palm error {palm_err:e}");
            let got = tips.positions(&check).unwrap();
            for f in 0..3 {
                assert!((got[f] - tip_w[f]).norm() < 1e-7);
            }
            assert!(
                grasp_robot::check_joint_limits(&model, &s.q, 1e-12)
                    .unwrap()
                    .is_ok()
            );
            // The same configuration as one of the closed-form branches.
            assert!(
                reference.iter().any(|r| r
                    .q
                    .iter()
                    .zip(&s.q)
                    .all(|(a, b)| wrap_angle(a - b).abs() < 1e-5)),
                "a generic solution that is no closed-form branch: {:?}",
                s.q
            );
        }
    }
    times.sort_by(f64::total_cmp);
    let rate = solved as f64 / trials as f64;
    println!(
        "generic IK on the Puma: success {solved}/{trials} ({:.0} %), time per solve median \
         {:.2} ms, p95 {:.2} ms",
        rate * 100.0,
        times[times.len() / 2],
        times[times.len() * 95 / 100]
    );
    assert!(rate >= 0.6, "success rate {rate}");
}
