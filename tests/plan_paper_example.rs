//! The built-in default scene reproduces the paper's §4.4 example (Figures 6–9).

mod common;

use grasp_rs::grasp_core::plane::admissible;
use grasp_rs::grasp_plan::trace::Contact;
use grasp_rs::grasp_plan::{PlanStatus, Scene, plan};

fn default_plan() -> (Scene, grasp_rs::grasp_plan::Plan) {
    let scene = Scene::builtin_default().expect("built-in scene loads");
    let plan = plan(&scene).expect("plans");
    (scene, plan)
}

/// §4.4: "there are collisions between the robot wrist and the table, and between the upper
/// fingers and the block".
#[test]
fn default_configuration_collides_with_table_and_block() {
    let (_, plan) = default_plan();
    let first = &plan.trace.iterations[0];
    assert_eq!((first.round, first.iteration), (0, 0));
    let hits = |obstacle: &str, pred: &dyn Fn(&str) -> bool| {
        first.collisions.iter().any(|c| {
            c.depth > 0.0 && c.other == Contact::Obstacle(obstacle.into()) && pred(&c.link)
        })
    };
    assert!(
        hits("table", &|l| l == "palm" || l.starts_with("puma_link")),
        "wrist/palm vs table expected: {:?}",
        first.collisions
    );
    assert!(
        hits("block", &|l| l.starts_with("finger")
            || l.starts_with("thumb")),
        "fingers vs block expected: {:?}",
        first.collisions
    );
}

/// Figure 8: the wrist first moves up from the table (+z), then away from the block (+y);
/// its orientation changes little.
#[test]
fn wrist_rises_first_then_moves_away_from_the_block() {
    let (_, plan) = default_plan();
    let round0: Vec<_> = plan
        .trace
        .iterations
        .iter()
        .filter(|r| r.round == 0)
        .collect();
    assert!(round0.len() > 5);
    let start = round0[0].wrist;
    let end = round0.last().unwrap().wrist;
    let dz = end.translation.z - start.translation.z;
    let dy = end.translation.y - start.translation.y;
    assert!(dz > 0.005, "wrist rose only {dz} m");
    assert!(dy > 0.005, "wrist moved only {dy} m in +y");
    // The first iteration at which each coordinate has done 90 % of its change.
    let reached = |f: &dyn Fn(&nalgebra::Isometry3<f64>) -> f64, total: f64, s: f64| {
        round0
            .iter()
            .position(|r| (f(&r.wrist) - s) >= 0.9 * total)
            .unwrap()
    };
    let z90 = reached(&|w| w.translation.z, dz, start.translation.z);
    let y90 = reached(&|w| w.translation.y, dy, start.translation.y);
    assert!(
        z90 < y90,
        "z finished at iteration {z90}, y at {y90}: the wrist should rise first"
    );
    let turn = start.rotation.angle_to(&end.rotation).to_degrees();
    assert!(turn < 15.0, "wrist orientation changed {turn}°");
}

/// The report's `wrist_trajectory`, read back from its JSON, is Figure 8's data: one sample
/// per iteration of every round in order plus the state each round stopped at, and in it the wrist rises and moves away from the
/// block in round 0.
#[test]
fn report_records_the_wrist_trajectory_of_figure_8() {
    let (_, plan) = default_plan();
    let json: serde_json::Value = serde_json::from_str(&plan.report.to_json_pretty()).unwrap();
    let samples = json["wrist_trajectory"].as_array().expect("an array");
    assert_eq!(samples.len(), plan.report.iterations + plan.report.rounds);
    let mut expected = (0, 0);
    let mut round0 = Vec::new();
    for s in samples {
        let round = s["round"].as_u64().unwrap() as usize;
        let iteration = s["iteration"].as_u64().unwrap() as usize;
        if round != expected.0 {
            assert_eq!((round, iteration), (expected.0 + 1, 0), "rounds in order");
        } else {
            assert_eq!(iteration, expected.1, "iterations in order");
        }
        expected = (round, iteration + 1);
        let p: Vec<f64> = s["position"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(p.len(), 3);
        if round == 0 {
            round0.push(p);
        }
    }
    assert_eq!(expected.0 + 1, plan.report.rounds);
    let (first, last) = (&round0[0], round0.last().unwrap());
    assert!(
        last[2] - first[2] > 0.005,
        "{first:?} → {last:?}: the wrist rises"
    );
    assert!(
        last[1] - first[1] > 0.005,
        "{first:?} → {last:?}: away from the block"
    );
}

/// The end state is feasible and passes the independent re-check.
#[test]
fn default_plan_is_feasible_and_rechecks() {
    let (_, plan) = default_plan();
    assert_eq!(
        plan.report.status,
        PlanStatus::Feasible,
        "{:?}",
        plan.report.reason
    );
    let json: serde_json::Value = serde_json::from_str(&plan.report.to_json_pretty()).unwrap();
    common::check_required_keys(&json);
    common::recheck_feasible(&json);
    assert!(json["reason"].is_null());
    assert_eq!(json["collisions"].as_array().unwrap().len(), 0);
}

/// §4.3 / Figure 9: the adjustment finds a new grasp plane inside the leeway, and the grasp
/// in it is feasible.
#[test]
fn adjustment_finds_a_new_plane_inside_the_leeway_with_a_feasible_grasp() {
    let (scene, plan) = default_plan();
    assert!(
        plan.trace.rounds.len() >= 2,
        "no adjustment round: {:?}",
        plan.trace.rounds
    );
    let first = &plan.grasps[0];
    let second = &plan.grasps[1];
    let turn = first.plane.normal.angle(&second.plane.normal);
    assert!(turn > 0.01, "the plane did not change ({turn} rad)");
    assert!(
        turn <= first.plane.leeway + 1e-9,
        "turned {turn} rad, beyond the leeway {}",
        first.plane.leeway
    );
    let normals = std::array::from_fn(|i| scene.object.face(first.faces[i]).unwrap().normal);
    assert!(admissible(&second.plane.normal, &normals, scene.mu()));
    assert!(plan.trace.rounds[1].feasible, "{:?}", plan.trace.rounds[1]);
    // The reported grasp is the last feasible round's, in the adjusted plane.
    let reported = common::vec3(
        &serde_json::to_value(plan.report.stability.clone()).unwrap()["plane"]["normal"],
    );
    let last_feasible = plan.trace.rounds.iter().rposition(|r| r.feasible).unwrap();
    assert!((reported - plan.grasps[last_feasible].plane.normal).norm() < 1e-12);
}

/// Identical input gives identical output (timings aside).
#[test]
fn planning_is_deterministic() {
    let (_, a) = default_plan();
    let (_, b) = default_plan();
    let strip = |p: &grasp_rs::grasp_plan::Plan| {
        let mut v = serde_json::to_value(&p.report).unwrap();
        v.as_object_mut().unwrap().remove("timings");
        v.to_string()
    };
    assert_eq!(strip(&a), strip(&b));
}
