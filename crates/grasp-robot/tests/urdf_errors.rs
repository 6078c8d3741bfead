//! One test per bad-URDF class, asserting the error variant; plus joint ordering and
//! joint-limit helpers.

#![allow(clippy::needless_range_loop)]

mod common;

use grasp_robot::{
    Error, JointKind, LimitDistance, RobotModel, check_joint_limits, clamp_to_limits,
    joint_limit_distances,
};
use grasp_testkit::ScratchDir;

fn robot(body: &str) -> String {
    format!(r#"<robot name="t">{body}</robot>"#)
}

const REV: &str = r#"<limit lower="-1" upper="1" effort="1" velocity="1"/>"#;

fn joint(name: &str, kind: &str, parent: &str, child: &str, extra: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/><axis xyz="0 0 1"/>{extra}</joint>"#
    )
}

#[test]
fn unknown_parent_link() {
    let u = robot(&format!(
        r#"<link name="a"/><link name="b"/>{}"#,
        joint("j", "revolute", "nope", "b", REV)
    ));
    assert!(
        matches!(RobotModel::from_urdf_str(&u), Err(Error::UnknownParent { joint, link }) if joint == "j" && link == "nope")
    );
}

#[test]
fn unknown_child_link() {
    let u = robot(&format!(
        r#"<link name="a"/>{}"#,
        joint("j", "revolute", "a", "ghost", REV)
    ));
    assert!(
        matches!(RobotModel::from_urdf_str(&u), Err(Error::UnknownChild { link, .. }) if link == "ghost")
    );
}

#[test]
fn cycle() {
    // a → b → c → b would give b two parents; a pure cycle b → c → b with root a detached
    // from it is a cycle plus a second component.
    let u = robot(&format!(
        r#"<link name="a"/><link name="b"/><link name="c"/>{}{}"#,
        joint("j1", "revolute", "b", "c", REV),
        joint("j2", "revolute", "c", "b", REV)
    ));
    assert!(
        matches!(RobotModel::from_urdf_str(&u), Err(Error::Cycle { .. })),
        "{:?}",
        RobotModel::from_urdf_str(&u)
    );
    let all = robot(&format!(
        r#"<link name="b"/><link name="c"/>{}{}"#,
        joint("j1", "revolute", "b", "c", REV),
        joint("j2", "revolute", "c", "b", REV)
    ));
    assert!(matches!(
        RobotModel::from_urdf_str(&all),
        Err(Error::Cycle { .. })
    ));
}

#[test]
fn link_with_two_parents() {
    let u = robot(&format!(
        r#"<link name="a"/><link name="b"/><link name="c"/>{}{}{}"#,
        joint("j1", "revolute", "a", "b", REV),
        joint("j2", "revolute", "a", "c", REV),
        joint("j3", "revolute", "b", "c", REV)
    ));
    assert!(
        matches!(RobotModel::from_urdf_str(&u), Err(Error::SeveralParents { link, .. }) if link == "c")
    );
}

#[test]
fn several_roots() {
    let u = robot(&format!(
        r#"<link name="a"/><link name="b"/><link name="c"/>{}"#,
        joint("j", "fixed", "a", "b", "")
    ));
    assert!(
        matches!(RobotModel::from_urdf_str(&u), Err(Error::SeveralRoots { roots }) if roots == ["a", "c"])
    );
}

#[test]
fn missing_limits_on_a_revolute_joint() {
    let u = robot(&format!(
        r#"<link name="a"/><link name="b"/>{}"#,
        joint("elbow", "revolute", "a", "b", "")
    ));
    assert!(
        matches!(RobotModel::from_urdf_str(&u), Err(Error::MissingJointLimits { joint, .. }) if joint == "elbow")
    );
    // URDF 1.2: an omitted lower/upper means ±∞ — still no finite limit.
    let u12 = format!(
        r#"<robot name="t" version="1.2"><link name="a"/><link name="b"/>{}</robot>"#,
        joint(
            "elbow",
            "prismatic",
            "a",
            "b",
            r#"<limit effort="1" velocity="1"/>"#
        )
    );
    assert!(
        matches!(RobotModel::from_urdf_str(&u12), Err(Error::MissingJointLimits { joint, .. }) if joint == "elbow")
    );
    // Continuous joints need none.
    let c = robot(&format!(
        r#"<link name="a"/><link name="b"/>{}"#,
        joint("spin", "continuous", "a", "b", "")
    ));
    let m = RobotModel::from_urdf_str(&c).unwrap();
    assert_eq!(m.dof_limits(0), (f64::NEG_INFINITY, f64::INFINITY));
}

#[test]
fn inverted_limits() {
    let u = robot(&format!(
        r#"<link name="a"/><link name="b"/>{}"#,
        joint(
            "j",
            "revolute",
            "a",
            "b",
            r#"<limit lower="1" upper="-1" effort="1" velocity="1"/>"#
        )
    ));
    assert!(matches!(
        RobotModel::from_urdf_str(&u),
        Err(Error::InvalidJointLimits { .. })
    ));
}

#[test]
fn unsupported_joint_types() {
    for kind in ["floating", "planar"] {
        let u = robot(&format!(
            r#"<link name="a"/><link name="b"/>{}"#,
            joint("free", kind, "a", "b", "")
        ));
        assert!(
            matches!(RobotModel::from_urdf_str(&u), Err(Error::UnsupportedJointType { ref joint, kind: ref k }) if joint == "free" && k == kind),
            "{kind}"
        );
    }
}

#[test]
fn missing_mesh_file() {
    let u = robot(
        r#"<link name="a"><collision><geometry><mesh filename="meshes/absent.stl"/></geometry></collision></link>"#,
    );
    let dir = ScratchDir::new("robot-absent-mesh");
    assert!(
        matches!(RobotModel::from_urdf_str_in(&u, &dir), Err(Error::MeshNotFound { link, path }) if link == "a" && path.ends_with("absent.stl"))
    );
    // A missing *visual* mesh is not loaded, hence not an error.
    let v = robot(
        r#"<link name="a"><visual><geometry><mesh filename="meshes/absent.stl"/></geometry></visual></link>"#,
    );
    assert!(RobotModel::from_urdf_str_in(&v, &dir).is_ok());
}

#[test]
fn mesh_collision_becomes_its_convex_hull() {
    // A tetrahedron OBJ written to a temporary directory.
    let dir = ScratchDir::new("robot-mesh");
    std::fs::write(
        dir.join("tet.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
    )
    .unwrap();
    let u = robot(
        r#"<link name="a"><collision><geometry><mesh filename="tet.obj" scale="0.1 0.1 0.1"/></geometry></collision></link>"#,
    );
    let m = RobotModel::from_urdf_str_in(&u, &dir).unwrap();
    match &m.links()[0].collision[0].geometry {
        grasp_robot::Geometry::ConvexHull { points, .. } => {
            assert_eq!(points.len(), 4);
            assert!(points.iter().any(|p| (p.x - 0.1).abs() < 1e-7));
        }
        g => panic!("{g:?}"),
    }
}

#[test]
fn nan_in_origin_or_axis() {
    let u = robot(&format!(
        r#"<link name="a"/><link name="b"/><joint name="j" type="revolute"><origin xyz="0 NaN 0"/><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>{REV}</joint>"#
    ));
    assert!(
        matches!(RobotModel::from_urdf_str(&u), Err(Error::NotFinite { what }) if what.contains("`j`"))
    );
    let z = robot(
        &format!(
            r#"<link name="a"/><link name="b"/>{}"#,
            joint("j", "revolute", "a", "b", REV)
        )
        .replace("0 0 1", "0 0 0"),
    );
    assert!(matches!(
        RobotModel::from_urdf_str(&z),
        Err(Error::ZeroAxis { .. })
    ));
}

#[test]
fn malformed_xml_and_duplicates() {
    assert!(matches!(
        RobotModel::from_urdf_str("<robot"),
        Err(Error::Urdf { .. })
    ));
    assert!(matches!(
        RobotModel::from_urdf_file("/nonexistent/r.urdf"),
        Err(Error::Urdf { .. })
    ));
    let d = robot(r#"<link name="a"/><link name="a"/>"#);
    assert!(matches!(
        RobotModel::from_urdf_str(&d),
        Err(Error::DuplicateLink { .. })
    ));
    let bad_shape = robot(
        r#"<link name="a"><collision><geometry><sphere radius="-1"/></geometry></collision></link>"#,
    );
    assert!(matches!(
        RobotModel::from_urdf_str(&bad_shape),
        Err(Error::InvalidShape { .. })
    ));
}

#[test]
fn q_of_the_wrong_length() {
    let m = common::combined();
    let mut d = grasp_robot::RobotData::new(&m);
    assert!(matches!(
        grasp_robot::forward_kinematics(&m, &mut d, &[0.0; 16]),
        Err(Error::WrongLength {
            what: "q",
            expected: 15,
            got: 16
        })
    ));
}

#[test]
fn joint_order_is_arm_then_finger1_finger2_thumb() {
    let m = common::combined();
    let names = m.dof_names();
    let want: Vec<String> = (1..=6)
        .map(|i| format!("puma_joint{i}"))
        .chain(
            ["finger1", "finger2", "thumb"]
                .iter()
                .flat_map(|f| (1..=3).map(move |k| format!("{f}_joint{k}"))),
        )
        .collect();
    assert_eq!(names, want);
    assert!(m.actuated_joints().all(|j| j.kind == JointKind::Revolute));
    assert_eq!(m.links()[0].name, "base_link");
    // Parents precede children.
    for (i, j) in m.joints().iter().enumerate() {
        assert_eq!(j.child_link, i + 1);
        assert!(j.parent_link < j.child_link);
    }
}

#[test]
fn joint_limit_distances_clamp_and_report() {
    let m = common::combined();
    let mut q = vec![0.0; 15];
    let (lo1, hi1) = m.dof_limits(1);
    q[1] = lo1 + 0.1; // near the lower limit of joint 2
    q[3] = m.dof_limits(3).1 + 0.2; // beyond the upper limit of joint 4
    let mut d = vec![
        LimitDistance {
            distance: 0.0,
            direction: 0.0
        };
        15
    ];
    joint_limit_distances(&m, &q, &mut d).unwrap();
    assert!((d[1].distance - 0.1).abs() < 1e-12 && d[1].direction == 1.0);
    assert!((d[3].distance + 0.2).abs() < 1e-12 && d[3].direction == -1.0);
    let r = check_joint_limits(&m, &q, 1e-9).unwrap();
    assert_eq!(r.violations.len(), 1);
    assert_eq!(r.violations[0].joint, "puma_joint4");
    let text = r.to_string();
    assert!(
        text.contains("puma_joint4") && text.contains("outside"),
        "{text}"
    );
    clamp_to_limits(&m, &mut q).unwrap();
    assert!(check_joint_limits(&m, &q, 0.0).unwrap().is_ok());
    assert!((q[3] - m.dof_limits(3).1).abs() < 1e-15);
    assert!(q[1] > lo1 && q[1] < hi1);
    assert!(matches!(
        joint_limit_distances(&m, &q, &mut d[..3]),
        Err(Error::WrongLength { .. })
    ));
}
