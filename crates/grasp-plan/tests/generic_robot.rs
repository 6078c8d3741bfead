//! A robot the planner was never written for: a generated 7-DOF arm carrying a generic
//! three-fingered hand, written by the test as a URDF plus its robot description (no
//! closed form), plans feasible grasps on a box — free-floating and on a table — through
//! the description and the generic IK only; each feasible report passes the independent
//! re-check on the scene rebuilt from the report.

use std::fmt::Write as _;
use std::path::Path;

use grasp_plan::report::PlanStatus;
use grasp_plan::scene::ResolveOptions;
use grasp_plan::verify::{recheck_configuration, scene_of_report};
use grasp_plan::{Scene, plan};
use grasp_testkit::ScratchDir;

/// Segment lengths of the generated arm (m): base → j2, j2 → j4, j4 → j6, j6 → flange.
const SEGMENTS: [f64; 4] = [0.34, 0.40, 0.39, 0.10];

/// A cylinder link from its joint frame along +z (length `len`), shortened at both ends so
/// that non-adjacent links never touch at the joints.
fn link(out: &mut String, name: &str, len: f64, radius: f64) {
    let l = (len - 0.13).max(0.02);
    writeln!(
        out,
        r#"  <link name="{name}"><collision><origin xyz="0 0 {c}"/><geometry><cylinder radius="{radius}" length="{l}"/></geometry></collision></link>"#,
        c = len / 2.0
    )
    .unwrap();
}

fn joint(out: &mut String, name: &str, parent: &str, child: &str, z: f64, axis: &str, limit: f64) {
    writeln!(
        out,
        r#"  <joint name="{name}" type="revolute"><origin xyz="0 0 {z}"/><parent link="{parent}"/><child link="{child}"/><axis xyz="{axis}"/><limit lower="{lo}" upper="{limit}" effort="10" velocity="1"/></joint>"#,
        lo = -limit
    )
    .unwrap();
}

/// A three-fingered hand (abduction + two flexions per finger, fingertip spheres), the
/// third finger opposite the other two, on `parent`.
fn hand(out: &mut String, parent: &str) {
    write!(
        out,
        r#"  <joint name="hand_mount" type="fixed"><origin xyz="0 0 0"/><parent link="{parent}"/><child link="hand_palm"/></joint>
  <link name="hand_palm"><collision><origin xyz="0 0 0.015"/><geometry><box size="0.09 0.09 0.03"/></geometry></collision></link>
"#
    )
    .unwrap();
    let fingers = [
        (
            "index",
            "0.025 0.025 0.035",
            "1.5707963267948966 -1.5707963267948966 0",
        ),
        (
            "middle",
            "-0.025 0.025 0.035",
            "1.5707963267948966 -1.5707963267948966 0",
        ),
        (
            "opposed",
            "0 -0.025 0.035",
            "1.5707963267948966 -1.5707963267948966 3.141592653589793",
        ),
    ];
    for (f, xyz, rpy) in fingers {
        write!(
            out,
            r#"  <link name="{f}_base"/>
  <joint name="{f}_mount" type="fixed"><origin xyz="{xyz}" rpy="{rpy}"/><parent link="hand_palm"/><child link="{f}_base"/></joint>
  <link name="{f}_l1"/>
  <joint name="{f}_abduct" type="revolute"><origin xyz="0 0 0"/><parent link="{f}_base"/><child link="{f}_l1"/><axis xyz="0 0 1"/><limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="1" velocity="1"/></joint>
  <link name="{f}_l2"><collision><origin xyz="0.025 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.008" length="0.03"/></geometry></collision></link>
  <joint name="{f}_proximal" type="revolute"><origin xyz="0.01 0 0" rpy="1.5707963267948966 0 0"/><parent link="{f}_l1"/><child link="{f}_l2"/><axis xyz="0 0 1"/><limit lower="-0.7853981633974483" upper="1.7453292519943295" effort="1" velocity="1"/></joint>
  <link name="{f}_l3"><collision><origin xyz="0.015 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.007" length="0.015"/></geometry></collision></link>
  <joint name="{f}_distal" type="revolute"><origin xyz="0.05 0 0"/><parent link="{f}_l2"/><child link="{f}_l3"/><axis xyz="0 0 1"/><limit lower="0" upper="2.356194490192345" effort="1" velocity="1"/></joint>
  <link name="{f}_tip"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <joint name="{f}_tip_joint" type="fixed"><origin xyz="0.035 0 0"/><parent link="{f}_l3"/><child link="{f}_tip"/></joint>
"#
        )
        .unwrap();
    }
}

/// The generated URDF: a 7-DOF arm (z, y, z, y, z, y, z axes) and the hand.
fn urdf() -> String {
    let mut s = String::from("<?xml version=\"1.0\"?>\n<robot name=\"generated_arm7\">\n");
    s.push_str("  <link name=\"base\"><collision><origin xyz=\"0 0 0.1\"/><geometry><cylinder radius=\"0.08\" length=\"0.2\"/></geometry></collision></link>\n");
    let axes = [
        "0 0 1", "0 1 0", "0 0 1", "0 1 0", "0 0 1", "0 1 0", "0 0 1",
    ];
    // Joint i sits at the end of the segment that carries it; the z joints split segments.
    let offsets = [
        SEGMENTS[0],
        0.0,
        SEGMENTS[1] / 2.0,
        SEGMENTS[1] / 2.0,
        SEGMENTS[2] / 2.0,
        SEGMENTS[2] / 2.0,
        SEGMENTS[3] / 2.0,
    ];
    let lengths = [
        0.0,
        SEGMENTS[1] / 2.0,
        SEGMENTS[1] / 2.0,
        SEGMENTS[2] / 2.0,
        SEGMENTS[2] / 2.0,
        SEGMENTS[3] / 2.0,
        SEGMENTS[3] / 2.0,
    ];
    let mut parent = "base".to_owned();
    for i in 0..7 {
        let child = format!("arm_link{}", i + 1);
        if lengths[i] > 0.14 {
            link(&mut s, &child, lengths[i], 0.045);
        } else {
            writeln!(s, "  <link name=\"{child}\"/>").unwrap();
        }
        let limit = if i % 2 == 0 { 2.9 } else { 2.0 };
        joint(
            &mut s,
            &format!("arm_j{}", i + 1),
            &parent,
            &child,
            offsets[i],
            axes[i],
            limit,
        );
        parent = child;
    }
    hand(&mut s, &parent);
    s.push_str("</robot>\n");
    s
}

const DESCRIPTION: &str = r#"
arm_joints = ["arm_j1", "arm_j2", "arm_j3", "arm_j4", "arm_j5", "arm_j6", "arm_j7"]
wrist_link = "arm_link7"
palm_link = "hand_palm"
approach_axis = [0.0, 0.0, 1.0]
thumb_axis = [0.0, -1.0, 0.0]
tip_radius = 0.01

[preferred_posture]
arm_j2 = 0.6
arm_j4 = -1.2
arm_j6 = -1.0

[[fingers]]
name = "index"
joints = ["index_abduct", "index_proximal", "index_distal"]
tip_link = "index_tip"

[[fingers]]
name = "middle"
joints = ["middle_abduct", "middle_proximal", "middle_distal"]
tip_link = "middle_tip"

[[fingers]]
name = "opposed"
joints = ["opposed_abduct", "opposed_proximal", "opposed_distal"]
tip_link = "opposed_tip"
"#;

fn write_robot(dir: &Path) {
    std::fs::write(dir.join("arm7_hand.urdf"), urdf()).unwrap();
    std::fs::write(dir.join("arm7_hand.robot.toml"), DESCRIPTION).unwrap();
}

fn scene_text(table: bool) -> String {
    let mut s = String::from(
        r#"[robot]
urdf = "arm7_hand.urdf"

[object]
box = [0.05, 0.06, 0.06]
pose = { position = [0.45, 0.15, 0.48] }
mu = 0.5
"#,
    );
    if table {
        s.push_str(
            r#"
[[obstacles]]
name = "table"
box = [0.5, 0.6, 0.45]
pose = { position = [0.55, 0.15, 0.225] }
"#,
        );
    }
    s
}

fn plan_and_recheck(dir: &Path, table: bool) {
    let scene = Scene::from_text(&scene_text(table), false, dir).unwrap();
    assert!(
        scene
            .kinematics
            .closed_form()
            .is_some_and(|k| k.puma.is_none()),
        "the generic IK must be used"
    );
    let p = plan(&scene).unwrap();
    assert_eq!(
        p.report.status,
        PlanStatus::Feasible,
        "table {table}: {:?}",
        p.report.reason
    );
    assert_eq!(p.report.fingers.len(), 3);
    let json = serde_json::to_value(&p.report).unwrap();
    assert!(
        json["scene"]["robot"]["description"]
            .as_str()
            .unwrap()
            .ends_with("arm7_hand.robot.toml")
    );
    let rebuilt = scene_of_report(&json, None, &ResolveOptions::default()).unwrap();
    let recheck = recheck_configuration(&rebuilt, &p.report).unwrap().unwrap();
    assert!(recheck.report.passed, "table {table}: {}", recheck.summary);
}

#[test]
fn a_generated_7dof_arm_with_a_generic_hand_plans_feasible_grasps() {
    let dir = ScratchDir::new("generic-robot");
    write_robot(dir.path());
    plan_and_recheck(dir.path(), false);
    plan_and_recheck(dir.path(), true);
}

#[test]
fn bad_descriptions_are_one_line_errors_naming_the_field() {
    let dir = ScratchDir::new("generic-robot-bad");
    write_robot(dir.path());
    let cases: [(&str, &str, &str); 5] = [
        (
            "wrist_link = \"arm_link7\"",
            "wrist_link = \"arm_link99\"",
            "wrist_link",
        ),
        (
            "tip_link = \"middle_tip\"",
            "tip_link = \"index_tip\"",
            "fingers[1].tip_link",
        ),
        (
            "approach_axis = [0.0, 0.0, 1.0]",
            "approach_axis = [0.0, 0.0, 0.0]",
            "approach_axis",
        ),
        (
            "[preferred_posture]",
            "[[mimic]]\njoint = \"index_abduct\"\nleader = \"middle_abduct\"\n[[mimic]]\njoint = \"middle_abduct\"\nleader = \"index_abduct\"\n[preferred_posture]",
            "mimic[0].leader",
        ),
        (
            "arm_j4 = -1.2",
            "arm_j44 = -1.2",
            "preferred_posture.arm_j44",
        ),
    ];
    for (from, to, field) in cases {
        let text = DESCRIPTION.replace(from, to);
        assert_ne!(text, DESCRIPTION);
        std::fs::write(dir.path().join("arm7_hand.robot.toml"), text).unwrap();
        let e = Scene::from_text(&scene_text(false), false, dir.path())
            .err()
            .unwrap_or_else(|| panic!("{field}: accepted"))
            .to_string();
        assert!(!e.contains('\n'), "{e}");
        assert!(e.contains(&format!("`{field}`")), "{field}: {e}");
    }
}

/// Success rate and time per solve of the generic IK on the generated arm: palm poses and
/// fingertip targets of random in-limit configurations, solved from the preferred posture.
#[test]
fn generic_ik_success_rate_on_the_generated_arm() {
    use grasp_robot::{FingertipSet, RobotData, forward_kinematics};
    use nalgebra::Vector3;
    let dir = ScratchDir::new("generic-robot-ik");
    write_robot(dir.path());
    let scene = Scene::from_text(&scene_text(false), false, dir.path()).unwrap();
    let model = &scene.robot;
    let kin = scene.kinematics.closed_form().expect("closed-form fingers");
    let q_pref = scene.description.preferred_q(model).unwrap();
    let tips = FingertipSet::new(
        model,
        scene.fingertip_names().map(|t| (t, Vector3::zeros())),
    )
    .unwrap();
    let palm = model.link_index("hand_palm").unwrap();
    let mut data = RobotData::new(model);
    let mut seed = 7u64;
    let mut uniform = || {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let (trials, mut solved) = (60, 0);
    let mut times = Vec::new();
    for _ in 0..trials {
        let q: Vec<f64> = (0..model.dof())
            .map(|k| {
                let (lo, hi) = model.dof_limits(k);
                let m = 0.05 * (hi - lo);
                lo + m + (hi - lo - 2.0 * m) * uniform()
            })
            .collect();
        forward_kinematics(model, &mut data, &q).unwrap();
        let palm_w = *data.link_pose(palm) * kin.palm_frame;
        let tip_w = tips.positions(&data).unwrap();
        let t = std::time::Instant::now();
        let sols = kin
            .solve(&nalgebra::Isometry3::identity(), &palm_w, &tip_w, &q_pref)
            .unwrap();
        times.push(t.elapsed().as_secs_f64() * 1e3);
        solved += usize::from(!sols.is_empty());
    }
    times.sort_by(f64::total_cmp);
    println!(
        "generic IK on the generated 7-DOF arm: success {solved}/{trials}, time per solve \
         median {:.2} ms, p95 {:.2} ms",
        times[times.len() / 2],
        times[times.len() * 95 / 100]
    );
    assert!(solved * 2 >= trials, "success {solved}/{trials}");
}
