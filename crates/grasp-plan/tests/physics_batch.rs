//! The batch runner with the physics check: each record carries the same
//! verification as a single `verify_report_stability` call, and none without the option.

use std::sync::Arc;

use grasp_plan::Scene;
use grasp_plan::batch::{BatchItem, ItemResult, plan_all, plan_all_with};
use grasp_plan::physics::{PhysicsSettings, verify_report_stability};

#[test]
fn batch_records_carry_the_physics_check_when_asked() {
    let scene = Arc::new(Scene::builtin_default().unwrap());
    let items = vec![
        BatchItem::scene("a", scene.clone()),
        BatchItem::scene("b", scene.clone()),
    ];
    let s = PhysicsSettings::default();
    let with = plan_all_with(&items, Some(2), Some(&s)).unwrap();
    let without = plan_all(&items, Some(1)).unwrap();
    for (w, o) in with.iter().zip(&without) {
        let ItemResult::Report(report) = &w.record.result else {
            panic!("{:?}", w.record.result)
        };
        let v = w.record.physics.as_ref().expect("physics in the record");
        let single =
            verify_report_stability(&scene, report.stability.as_ref().unwrap(), &s).unwrap();
        assert_eq!(v, &single, "deterministic, same as one call");
        assert!(v.passed, "{}", v.summary());
        let line: serde_json::Value = serde_json::from_str(&w.record.to_json_line()).unwrap();
        assert_eq!(line["physics"]["passed"], true);
        assert_eq!(line["physics"]["engine"], "rapier3d-f64");
        assert!(o.record.physics.is_none());
        assert!(!o.record.to_json_line().contains("\"physics\""));
    }
    let bad = PhysicsSettings {
        dt: -1.0,
        ..PhysicsSettings::default()
    };
    let e = plan_all_with(&items, Some(1), Some(&bad)).unwrap_err();
    assert!(e.to_string().contains("physics.dt"), "{e}");
}
