//! A plan report reads back as the typed value it was written from: `PlanReport` (and its
//! `stability`, a `StableGrasp`) round-trip through their JSON.

use grasp_plan::{PlanReport, PlanStatus, Scene, plan};

#[test]
fn plan_report_round_trips_through_json() {
    let scene = Scene::builtin_default().expect("built-in scene");
    let report = plan(&scene).expect("plan").report;
    assert_eq!(report.status, PlanStatus::Feasible);
    let text = report.to_json_pretty();
    let back: PlanReport = serde_json::from_str(&text).expect("a plan report");
    assert_eq!(back, report);
    assert_eq!(back.to_json_pretty(), text);
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(value["stability"]["status"], "stable");
    assert_eq!(value["stability"]["schema_version"], 1);
}

#[test]
fn a_report_without_a_grasp_has_a_null_stability() {
    let mut report = plan(&Scene::builtin_default().unwrap()).unwrap().report;
    report.stability = None;
    let value = serde_json::to_value(&report).unwrap();
    assert!(value["stability"].is_null());
    let back: PlanReport = serde_json::from_value(value).unwrap();
    assert_eq!(back.stability, None);
}
