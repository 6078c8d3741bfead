//! End-to-end plans on scenes other than the paper's: every `feasible` report passes the
//! independent re-check, and a scene without a feasible grasp says so and what blocked it.

mod common;

use grasp_rs::grasp_plan::{PlanStatus, Scene, plan};

fn run(name: &str) -> (Scene, grasp_rs::grasp_plan::Plan, serde_json::Value) {
    let scene =
        Scene::load(grasp_testkit::test_scene(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let p = plan(&scene).unwrap();
    let json = serde_json::to_value(&p.report).unwrap();
    common::check_required_keys(&json);
    (scene, p, json)
}

/// Plans a scene that must be feasible and re-checks the report independently.
fn run_feasible(name: &str) -> serde_json::Value {
    let (_, p, json) = run(name);
    assert_eq!(
        p.report.status,
        PlanStatus::Feasible,
        "{name}: {:?}",
        p.report.reason
    );
    common::recheck_feasible(&json);
    json
}

#[test]
fn rotated_object_with_searched_triple_is_feasible() {
    run_feasible("rotated_box.toml");
}

#[test]
fn object_near_the_reach_limit_is_feasible() {
    let json = run_feasible("reach_limit.toml");
    // The object really is near the limit: the wrist is far from the shoulder.
    let w = &json["wrist_pose"]["position"];
    let shoulder = nalgebra::Vector3::new(0.0, 0.0, 0.67183);
    let reach = (common::vec3(w) - shoulder).norm();
    assert!(reach > 0.6, "wrist only {reach} m from the shoulder");
}

#[test]
fn mesh_object_between_walls_is_feasible() {
    run_feasible("walls_both_sides.toml");
}

#[test]
fn caged_object_is_honestly_infeasible() {
    let (_, p, json) = run("caged.toml");
    assert_eq!(p.report.status, PlanStatus::Infeasible);
    let reason = p.report.reason.clone().unwrap();
    assert!(
        reason.contains("cage"),
        "the reason should name what blocked: {reason}"
    );
    assert!(!json["collisions"].as_array().unwrap().is_empty());
    assert!(!p.report.verification.passed);
    assert!(!p.report.candidates.is_empty());
}

#[test]
fn out_of_reach_object_is_infeasible_with_the_reason() {
    let (_, p, _) = run("out_of_reach.toml");
    assert_eq!(p.report.status, PlanStatus::Infeasible);
    assert!(p.report.reason.as_deref().unwrap().contains("reach"));
    assert!(p.report.candidates.iter().all(|c| c.arm_branch.is_none()));
}
