//! The shipped Foxglove layout refers to what the recorder writes.

use grasp_plan::record::{
    FrameRecord, Metrics, TOPIC_METRICS, TOPIC_PHYSICS_RESULT, TOPIC_PHYSICS_SCENE,
    TOPIC_PHYSICS_TF, TOPIC_ROBOT, TOPIC_SCENE, TOPIC_TF, WORLD_FRAME, WRIST_FRAME,
};
use nalgebra::Isometry3;
use serde_json::Value;

fn layout() -> Value {
    let path = grasp_testkit::asset("foxglove/grasp-rs-layout.json");
    let text = std::fs::read_to_string(path).expect("layout file");
    serde_json::from_str(&text).expect("layout is JSON")
}

/// Panel ids in the layout tree (`first`/`second` splits down to id strings).
fn tree_ids(node: &Value, out: &mut Vec<String>) {
    match node {
        Value::String(id) => out.push(id.clone()),
        Value::Object(split) => {
            assert!(matches!(
                split["direction"].as_str(),
                Some("row") | Some("column")
            ));
            tree_ids(&split["first"], out);
            tree_ids(&split["second"], out);
        }
        other => panic!("bad layout node {other}"),
    }
}

#[test]
fn every_panel_in_the_tree_is_configured_and_vice_versa() {
    let l = layout();
    let mut ids = Vec::new();
    tree_ids(&l["layout"], &mut ids);
    ids.sort();
    let mut configured: Vec<String> = l["configById"]
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect();
    configured.sort();
    assert_eq!(ids, configured);
    let kinds: Vec<&str> = ids.iter().map(|i| i.split('!').next().unwrap()).collect();
    assert!(kinds.contains(&"3D") && kinds.contains(&"Plot") && kinds.contains(&"Table"));
}

#[test]
fn three_d_panel_follows_world_and_shows_the_recorded_topics() {
    let l = layout();
    let panel = &l["configById"]["3D!grasp"];
    assert_eq!(panel["followTf"], WORLD_FRAME);
    for topic in [
        TOPIC_TF,
        TOPIC_ROBOT,
        TOPIC_SCENE,
        TOPIC_PHYSICS_TF,
        TOPIC_PHYSICS_SCENE,
    ] {
        assert_eq!(panel["topics"][topic]["visible"], true, "{topic}");
    }
    assert!(panel["transforms"][format!("frame:{WRIST_FRAME}")].is_object());
}

#[test]
fn plot_paths_name_metrics_fields_that_exist() {
    let frame = FrameRecord {
        round: 0,
        iteration: 0,
        q: vec![],
        link_poses: vec![],
        wrist: Isometry3::identity(),
        collisions: vec![],
        fingertip_error: 0.0,
        torque_norm: 0.0,
        max_penetration: 0.0,
    };
    let fields = serde_json::to_value(Metrics::of_frame(0, &frame)).unwrap();
    let l = layout();
    let mut paths = Vec::new();
    for (id, cfg) in l["configById"].as_object().unwrap() {
        if id.starts_with("Plot!") {
            for p in cfg["paths"].as_array().unwrap() {
                paths.push(p["value"].as_str().unwrap().to_string());
            }
            assert_eq!(cfg["xAxisVal"], "custom");
            paths.push(cfg["xAxisPath"]["value"].as_str().unwrap().to_string());
        }
    }
    assert!(paths.contains(&format!("{TOPIC_METRICS}.wrist_x")));
    assert!(paths.contains(&format!("{TOPIC_METRICS}.iteration")));
    for path in &paths {
        let field = path
            .strip_prefix(&format!("{TOPIC_METRICS}."))
            .unwrap_or_else(|| panic!("{path} is not on {TOPIC_METRICS}"));
        assert!(fields.get(field).is_some(), "{path}: no such metrics field");
    }
    assert_eq!(l["configById"]["Table!metrics"]["topicPath"], TOPIC_METRICS);
    assert_eq!(
        l["configById"]["Table!physics"]["topicPath"],
        TOPIC_PHYSICS_RESULT
    );
}
