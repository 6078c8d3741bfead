//! Bad scenes give a clear, typed error naming the file, line or field — or an honest
//! status — and never a panic.

use grasp_rs::grasp_plan::{PlanError, PlanStatus, Scene, plan};

const ROBOT: &str = r#"
[robot]
urdf = "assets/robots/puma560_salisbury.urdf"
"#;

fn root() -> &'static std::path::Path {
    grasp_testkit::repo_root()
}

fn scene(text: &str) -> Result<Scene, PlanError> {
    Scene::from_text(text, false, root())
}

fn good_object() -> &'static str {
    "[object]\nbox = [0.05, 0.06, 0.06]\npose = { position = [0.3, 0.62, 0.48] }\nmu = 0.5\n"
}

#[test]
fn malformed_toml_names_the_line() {
    let err = scene(&format!("{ROBOT}\n[object\nbox = [0.05, 0.06, 0.06]\n")).unwrap_err();
    match &err {
        PlanError::SceneParse { message, .. } => assert!(message.contains("line 5"), "{message}"),
        e => panic!("unexpected {e:?}"),
    }
}

#[test]
fn unknown_field_is_named() {
    let err = scene(&format!("{ROBOT}{}colour = \"red\"\n", good_object())).unwrap_err();
    match &err {
        PlanError::SceneParse { message, .. } => {
            assert!(message.contains("colour"), "{message}");
            assert!(message.contains("line"), "{message}");
        }
        e => panic!("unexpected {e:?}"),
    }
}

#[test]
fn wrong_type_is_named() {
    let err = scene(&format!(
        "{ROBOT}[object]\nbox = [0.05, 0.06, 0.06]\nmu = \"high\"\n"
    ))
    .unwrap_err();
    assert!(matches!(err, PlanError::SceneParse { .. }), "{err:?}");
    assert!(err.to_string().contains("line 6"), "{err}");
}

#[test]
fn unknown_focus_method_names_the_line_and_the_allowed_values() {
    let text = format!(
        "{ROBOT}{}\n[settings.stability]\nmethod = \"simplex\"\n",
        good_object()
    );
    let err = scene(&text).unwrap_err();
    assert!(matches!(err, PlanError::SceneParse { .. }), "{err:?}");
    let message = err.to_string();
    for needle in ["method", "simplex", "lp", "regions", "line"] {
        assert!(message.contains(needle), "{needle}: {message}");
    }
    let ok = scene(&text.replace("simplex", "regions")).unwrap();
    assert_eq!(
        ok.file.settings.stability.method,
        grasp_rs::grasp_core::FocusMethod::Regions
    );
}

#[test]
fn missing_mesh_names_the_file() {
    let err = scene(&format!(
        "{ROBOT}[object]\nmesh = \"no/such/part.obj\"\nmu = 0.5\n"
    ))
    .unwrap_err();
    assert!(matches!(err, PlanError::Object { .. }), "{err:?}");
    assert!(err.to_string().contains("part.obj"), "{err}");
}

#[test]
fn missing_urdf_names_the_file() {
    let err = scene(&format!(
        "[robot]\nurdf = \"nowhere/robot.urdf\"\n{}",
        good_object()
    ))
    .unwrap_err();
    assert!(matches!(err, PlanError::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("nowhere/robot.urdf"), "{err}");
}

#[test]
fn urdf_that_is_a_directory_is_an_error() {
    let err = scene(&format!("[robot]\nurdf = \"assets\"\n{}", good_object())).unwrap_err();
    assert!(err.to_string().contains("directory"), "{err}");
}

#[test]
fn nan_pose_is_rejected() {
    let err = scene(&format!(
        "{ROBOT}[object]\nbox = [0.05, 0.06, 0.06]\npose = {{ position = [nan, 0.6, 0.5] }}\nmu = 0.5\n"
    ))
    .unwrap_err();
    match &err {
        PlanError::InvalidScene { field, .. } => assert_eq!(field, "object.pose"),
        e => panic!("unexpected {e:?}"),
    }
}

#[test]
fn non_positive_mu_is_rejected() {
    for mu in ["0.0", "-0.5", "inf"] {
        let err = scene(&format!(
            "{ROBOT}[object]\nbox = [0.05, 0.06, 0.06]\nmu = {mu}\n"
        ))
        .unwrap_err();
        match &err {
            PlanError::InvalidScene { field, .. } => assert_eq!(field, "object.mu"),
            e => panic!("unexpected {e:?}"),
        }
    }
}

#[test]
fn nonexistent_fingertip_link_is_named() {
    let text = format!(
        "[robot]\nurdf = \"assets/robots/puma560_salisbury.urdf\"\nfingertip_links = [\"finger1_tip\", \"finger9_tip\", \"thumb_tip\"]\n{}",
        good_object()
    );
    let err = scene(&text).unwrap_err();
    match &err {
        PlanError::InvalidScene { field, reason } => {
            assert_eq!(field, "robot.fingertip_links");
            assert!(reason.contains("finger9_tip"), "{reason}");
        }
        e => panic!("unexpected {e:?}"),
    }
}

#[test]
fn bad_face_triple_is_rejected() {
    let err = scene(&format!("{ROBOT}{}faces = [0, 1, 9]\n", good_object())).unwrap_err();
    assert!(
        matches!(&err, PlanError::InvalidScene { field, .. } if field == "object.faces"),
        "{err:?}"
    );
    let err = scene(&format!("{ROBOT}{}faces = [0, 1, 1]\n", good_object())).unwrap_err();
    assert!(
        matches!(&err, PlanError::InvalidScene { field, .. } if field == "object.faces"),
        "{err:?}"
    );
}

#[test]
fn obstacle_with_two_shapes_is_rejected() {
    let text = format!(
        "{ROBOT}{}[[obstacles]]\nname = \"odd\"\nbox = [1, 1, 1]\nsphere = 0.2\n",
        good_object()
    );
    let err = scene(&text).unwrap_err();
    assert!(err.to_string().contains("odd"), "{err}");
}

#[test]
fn bad_setting_is_named() {
    let text = format!(
        "{ROBOT}{}[settings.feasibility]\nmax_step = -1.0\n",
        good_object()
    );
    let err = scene(&text).unwrap_err();
    match &err {
        PlanError::InvalidSettings { field, .. } => {
            assert_eq!(field, "settings.feasibility.max_step")
        }
        e => panic!("unexpected {e:?}"),
    }
}

#[test]
fn scene_file_errors_name_the_file() {
    let dir = grasp_testkit::ScratchDir::new("bad-scene");
    let path = dir.join("broken.toml");
    std::fs::write(&path, "[robot\n").unwrap();
    let err = Scene::load(&path).unwrap_err();
    assert!(err.to_string().contains("broken.toml"), "{err}");
    let err = Scene::load(dir.join("absent.toml")).unwrap_err();
    assert!(err.to_string().contains("absent.toml"), "{err}");
}

/// JSON scenes are accepted and checked the same way.
#[test]
fn json_scene_is_accepted() {
    let text = r#"{"robot": {"urdf": "assets/robots/puma560_salisbury.urdf"},
                   "object": {"box": [0.05, 0.06, 0.06], "pose": {"position": [0.3, 0.62, 0.48]}, "mu": 0.5}}"#;
    let s = Scene::from_text(text, true, root()).unwrap();
    assert_eq!(s.object.face_count(), 6);
    let err = Scene::from_text(&text.replace("\"mu\"", "\"muu\""), true, root()).unwrap_err();
    assert!(err.to_string().contains("muu"), "{err}");
}

/// An object out of reach is a status, not an error.
#[test]
fn unreachable_object_is_an_infeasible_status() {
    let text = format!(
        "{ROBOT}[object]\nbox = [0.05, 0.06, 0.06]\npose = {{ position = [0.0, 2.5, 0.5] }}\nmu = 0.5\nfaces = [2, 3, 4]\n"
    );
    let s = scene(&text).unwrap();
    let p = plan(&s).unwrap();
    assert_eq!(p.report.status, PlanStatus::Infeasible);
    let reason = p.report.reason.clone().unwrap();
    assert!(reason.contains("reach"), "{reason}");
}

/// A triple without a stable grasp is a status with the reason.
#[test]
fn triple_without_stable_grasp_is_a_status() {
    // +x, +y, +z of a box: all three normals in one half-space.
    let text = format!("{ROBOT}{}faces = [0, 2, 4]\n", good_object());
    let s = scene(&text).unwrap();
    let p = plan(&s).unwrap();
    assert_eq!(p.report.status, PlanStatus::NoStableGrasp);
    assert!(p.report.reason.is_some());
}
