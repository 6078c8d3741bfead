//! URDF features of real robots, on URDFs written by the tests: `<mimic>` joints (and how
//! they combine with the robot description's couplings), continuous joints, chains of
//! fixed joints, STL/OBJ collision meshes with scale, refused mesh formats, and
//! `package://` URIs.

mod common;

use grasp_robot::ik::generic::{GenericArm, GenericIkSettings};
use grasp_robot::{
    CollisionChecker, CollisionSettings, Coupling, Error, Geometry, JointKind, PackageSearch,
    RobotData, RobotDescription, RobotModel, World, check_joint_limits, clamp_to_limits,
    forward_kinematics, joint_limit_distances,
};
use grasp_testkit::ScratchDir;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

fn robot(body: &str) -> String {
    format!(r#"<robot name="t">{body}</robot>"#)
}

const LIMIT: &str = r#"<limit lower="-2" upper="2" effort="1" velocity="1"/>"#;

/// A joint about z with `origin xyz` and an optional extra element (limit, mimic).
fn joint(name: &str, kind: &str, parent: &str, child: &str, xyz: &str, extra: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><origin xyz="{xyz}"/><parent link="{parent}"/><child link="{child}"/><axis xyz="0 0 1"/>{extra}</joint>"#
    )
}

fn links(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!(r#"<link name="{n}"/>"#))
        .collect()
}

fn mimic(of: &str, multiplier: &str, offset: &str) -> String {
    format!(r#"{LIMIT}<mimic joint="{of}" multiplier="{multiplier}" offset="{offset}"/>"#)
}

/// A planar 3R arm along x (links 0.3, 0.25, 0.2) whose third joint mimics the second.
fn planar_with_mimic(multiplier: &str, offset: &str) -> String {
    robot(&format!(
        "{}{}{}{}{}",
        links(&["base", "l1", "l2", "l3", "tool"]),
        joint("j1", "revolute", "base", "l1", "0 0 0", LIMIT),
        joint("j2", "revolute", "l1", "l2", "0.3 0 0", LIMIT),
        joint(
            "j3",
            "revolute",
            "l2",
            "l3",
            "0.25 0 0",
            &mimic("j2", multiplier, offset)
        ),
        joint("tool_joint", "fixed", "l3", "tool", "0.2 0 0", ""),
    ))
}

#[test]
fn mimic_joint_is_read_with_multiplier_and_offset() {
    let m = RobotModel::from_urdf_str(&planar_with_mimic("0.5", "0.1")).unwrap();
    assert_eq!(m.dof(), 3, "the mimic joint keeps its coordinate in q");
    let j3 = &m.joints()[m.joint_index("j3").unwrap()];
    let mm = j3.mimic.expect("j3 mimics j2");
    assert_eq!(m.joints()[mm.leader].name, "j2");
    assert_eq!((mm.multiplier, mm.offset), (0.5, 0.1));
    assert_eq!(
        m.couplings(),
        &[Coupling {
            follower: 2,
            leader: 1,
            multiplier: 0.5,
            offset: 0.1
        }]
    );
    assert!(m.is_mimic(2) && !m.is_mimic(1) && !m.is_mimic(0));
    let mut q = vec![0.3, -0.8, 9.0];
    m.apply_couplings(&mut q).unwrap();
    assert_eq!(q, vec![0.3, -0.8, 0.5 * -0.8 + 0.1]);
    // Defaults: multiplier 1, offset 0.
    let u = robot(&format!(
        "{}{}{}",
        links(&["a", "b", "c"]),
        joint("j1", "revolute", "a", "b", "0 0 0", LIMIT),
        joint(
            "j2",
            "revolute",
            "b",
            "c",
            "0 0 0",
            &format!(r#"{LIMIT}<mimic joint="j1"/>"#)
        ),
    ));
    let m = RobotModel::from_urdf_str(&u).unwrap();
    assert_eq!(
        (m.couplings()[0].multiplier, m.couplings()[0].offset),
        (1.0, 0.0)
    );
}

#[test]
fn mimic_of_a_mimic_is_composed_to_the_free_joint() {
    // j3 = 2·j2 + 0.1, j2 = −0.5·j1 + 0.3 ⇒ j3 = −1·j1 + 0.7.
    let u = robot(&format!(
        "{}{}{}{}",
        links(&["a", "b", "c", "d"]),
        joint("j1", "revolute", "a", "b", "0 0 0", LIMIT),
        joint(
            "j2",
            "revolute",
            "b",
            "c",
            "0 0 0",
            &mimic("j1", "-0.5", "0.3")
        ),
        joint(
            "j3",
            "revolute",
            "c",
            "d",
            "0 0 0",
            &mimic("j2", "2", "0.1")
        ),
    ));
    let m = RobotModel::from_urdf_str(&u).unwrap();
    let c = m.couplings();
    assert_eq!(c.len(), 2);
    assert_eq!((c[0].follower, c[0].leader), (1, 0));
    assert_eq!((c[1].follower, c[1].leader), (2, 0));
    assert!((c[1].multiplier + 1.0).abs() < 1e-15 && (c[1].offset - 0.7).abs() < 1e-15);
    let mut q = vec![0.4, 0.0, 0.0];
    m.apply_couplings(&mut q).unwrap();
    assert!((q[2] - (2.0 * (-0.5 * 0.4 + 0.3) + 0.1)).abs() < 1e-15);
}

fn mimic_error(u: &str) -> (String, String) {
    match RobotModel::from_urdf_str(u) {
        Err(e @ Error::Mimic { .. }) => {
            let line = e.to_string();
            let Error::Mimic { joint, .. } = e else {
                unreachable!()
            };
            (joint, line)
        }
        other => panic!("expected a mimic error, got {other:?}"),
    }
}

#[test]
fn mimic_cycles_and_bad_targets_are_one_line_errors_naming_the_joint() {
    let cycle = robot(&format!(
        "{}{}{}{}",
        links(&["a", "b", "c", "d"]),
        joint("j1", "revolute", "a", "b", "0 0 0", &mimic("j3", "1", "0")),
        joint("j2", "revolute", "b", "c", "0 0 0", &mimic("j1", "1", "0")),
        joint("j3", "revolute", "c", "d", "0 0 0", &mimic("j2", "1", "0")),
    ));
    let (joint_name, line) = mimic_error(&cycle);
    assert_eq!(joint_name, "j1");
    assert!(line.contains("mimic cycle j1 → j3 → j2 → j1"), "{line}");
    let itself = robot(&format!(
        "{}{}",
        links(&["a", "b"]),
        joint("j1", "revolute", "a", "b", "0 0 0", &mimic("j1", "1", "0")),
    ));
    assert!(mimic_error(&itself).1.contains("mimic cycle j1 → j1"));
    let unknown = robot(&format!(
        "{}{}",
        links(&["a", "b"]),
        joint(
            "j1",
            "revolute",
            "a",
            "b",
            "0 0 0",
            &mimic("ghost", "1", "0")
        ),
    ));
    let (joint_name, line) = mimic_error(&unknown);
    assert_eq!(joint_name, "j1");
    assert_eq!(line, "joint `j1`: <mimic>: unknown joint `ghost`");
    let fixed_target = robot(&format!(
        "{}{}{}",
        links(&["a", "b", "c"]),
        joint("f", "fixed", "a", "b", "0 0 0", ""),
        joint("j1", "revolute", "b", "c", "0 0 0", &mimic("f", "1", "0")),
    ));
    assert_eq!(
        mimic_error(&fixed_target).1,
        "joint `j1`: <mimic>: `f` is a fixed joint"
    );
    for (joint_name, line) in [mimic_error(&cycle), mimic_error(&unknown)] {
        assert_eq!(line.lines().count(), 1, "{line}");
        assert!(line.contains(&format!("`{joint_name}`")));
    }
}

/// A description of a 3-finger toy hand on a 1-joint arm, with `extra` appended.
fn hand_description(extra: &str) -> String {
    let mut d = String::from(
        r#"arm_joints = ["arm"]
wrist_link = "palm"
palm_link = "palm"
approach_axis = [0.0, 0.0, 1.0]
thumb_axis = [0.0, -1.0, 0.0]
tip_radius = 0.01
"#,
    );
    for f in ["f1", "f2", "f3"] {
        d += &format!(
            "[[fingers]]\nname = \"{f}\"\njoints = [\"{f}_a\", \"{f}_b\"]\ntip_link = \"{f}_tip\"\n"
        );
    }
    d + extra
}

/// The toy hand: `arm` moves `palm`; per finger `fK_a` (abduction), `fK_b`, and a fixed
/// tip. `f2_a` mimics `f1_a` in the URDF (multiplier −1).
fn hand_urdf() -> String {
    let mut body = links(&["base", "palm"]);
    body += &joint("arm", "revolute", "base", "palm", "0 0 0.5", LIMIT);
    for (k, f) in ["f1", "f2", "f3"].iter().enumerate() {
        body += &links(&[&format!("{f}_l1"), &format!("{f}_l2"), &format!("{f}_tip")]);
        let a_extra = if *f == "f2" {
            mimic("f1_a", "-1", "0")
        } else {
            LIMIT.to_string()
        };
        let x = format!("{} 0 0.02", 0.03 * k as f64 - 0.03);
        body += &joint(
            &format!("{f}_a"),
            "revolute",
            "palm",
            &format!("{f}_l1"),
            &x,
            &a_extra,
        );
        body += &joint(
            &format!("{f}_b"),
            "revolute",
            &format!("{f}_l1"),
            &format!("{f}_l2"),
            "0 0 0.02",
            LIMIT,
        );
        body += &joint(
            &format!("{f}_tip_joint"),
            "fixed",
            &format!("{f}_l2"),
            &format!("{f}_tip"),
            "0 0 0.05",
            "",
        );
    }
    robot(&body)
}

#[test]
fn urdf_mimic_and_description_couplings_form_one_list() {
    let m = RobotModel::from_urdf_str(&hand_urdf()).unwrap();
    let (f1a, f2a, f3a) = (
        m.dof_index("f1_a").unwrap(),
        m.dof_index("f2_a").unwrap(),
        m.dof_index("f3_a").unwrap(),
    );
    // Without [[mimic]]: the URDF's coupling alone.
    let d = RobotDescription::from_toml(&hand_description(""), "hand.robot.toml").unwrap();
    d.validate(&m).unwrap();
    assert_eq!(d.couplings(&m).unwrap(), m.couplings());
    assert_eq!(m.couplings()[0].follower, f2a);
    // A description coupling of a joint the URDF leaves free is appended.
    let extra = "[[mimic]]\njoint = \"f3_a\"\nleader = \"f1_a\"\nmultiplier = 2.0\n";
    let d = RobotDescription::from_toml(&hand_description(extra), "hand.robot.toml").unwrap();
    d.validate(&m).unwrap();
    let c = d.couplings(&m).unwrap();
    assert_eq!(c.len(), 2);
    assert_eq!((c[0].follower, c[0].leader), (f2a, f1a));
    assert_eq!(
        (c[1].follower, c[1].leader, c[1].multiplier),
        (f3a, f1a, 2.0)
    );
    // Coupling a URDF mimic joint again, or following one, is refused by field.
    let cases = [
        (
            "[[mimic]]\njoint = \"f2_a\"\nleader = \"f3_a\"\n",
            "robot description field `mimic[0].joint`: `f2_a` already mimics `f1_a` in the URDF (<mimic>)",
        ),
        (
            "[[mimic]]\njoint = \"f3_a\"\nleader = \"f2_a\"\n",
            "robot description field `mimic[0].leader`: `f2_a` mimics `f1_a` in the URDF: couple to the free joint directly",
        ),
        (
            "[[mimic]]\njoint = \"f1_a\"\nleader = \"f3_a\"\n",
            "robot description field `mimic[0].joint`: `f1_a` leads `f2_a` in the URDF (<mimic>) and cannot follow another joint",
        ),
    ];
    for (extra, expected) in cases {
        let d = RobotDescription::from_toml(&hand_description(extra), "hand.robot.toml").unwrap();
        assert_eq!(d.validate(&m).unwrap_err().to_string(), expected);
    }
}

#[test]
fn generic_ik_moves_only_the_free_joints_of_a_urdf_mimic() {
    // Planar 3R with j3 = 0.5·j2 + 0.1: reach a pose that the coupled arm reaches at
    // (j1, j2) = (0.4, −0.9), from a start elsewhere.
    let m = RobotModel::from_urdf_str(&planar_with_mimic("0.5", "0.1")).unwrap();
    let tool = m.link_index("tool").unwrap();
    let mut q_goal = vec![0.4, -0.9, 0.0];
    m.apply_couplings(&mut q_goal).unwrap();
    let mut data = RobotData::new(&m);
    forward_kinematics(&m, &mut data, &q_goal).unwrap();
    let target = *data.link_pose(tool);
    let settings = GenericIkSettings::default();
    let arm = GenericArm::new(&m, vec![0, 1, 2], tool, m.couplings().to_vec(), settings).unwrap();
    assert_eq!(
        arm.arm_dofs,
        vec![0, 1],
        "the mimic joint is not an unknown"
    );
    let sols = arm
        .solve(&m, &Isometry3::identity(), &target, &[0.0, 0.2, 0.0])
        .unwrap();
    assert!(!sols.is_empty());
    for q in &sols {
        assert!((q[2] - (0.5 * q[1] + 0.1)).abs() < 1e-12, "{q:?}");
        forward_kinematics(&m, &mut data, q).unwrap();
        let p = data.link_pose(tool).translation.vector;
        assert!((p - target.translation.vector).norm() < 1e-8, "{q:?}");
    }
}

/// base → (continuous, no <limit>) → l1 → (continuous, with a <limit> that URDF ignores).
fn continuous_urdf() -> String {
    robot(&format!(
        "{}{}{}{}",
        links(&["base", "l1", "l2", "tool"]),
        joint("spin", "continuous", "base", "l1", "0 0 0.1", ""),
        joint("wheel", "continuous", "l1", "l2", "0.3 0 0", LIMIT),
        joint("tool_joint", "fixed", "l2", "tool", "0.2 0 0", ""),
    ))
}

#[test]
fn continuous_joints_have_no_limits_in_checks_and_ik() {
    let m = RobotModel::from_urdf_str(&continuous_urdf()).unwrap();
    assert_eq!(m.dof(), 2);
    for k in 0..2 {
        assert_eq!(m.dof_joint(k).kind, JointKind::Continuous);
        assert!(m.dof_joint(k).limits.is_none());
        assert_eq!(m.dof_limits(k), (f64::NEG_INFINITY, f64::INFINITY));
    }
    let q = [7.5, -12.0];
    assert!(check_joint_limits(&m, &q, 0.0).unwrap().is_ok());
    let mut d = [grasp_robot::LimitDistance {
        distance: 0.0,
        direction: 9.0,
    }; 2];
    joint_limit_distances(&m, &q, &mut d).unwrap();
    assert!(
        d.iter()
            .all(|x| x.distance == f64::INFINITY && x.direction == 0.0)
    );
    let mut c = q;
    clamp_to_limits(&m, &mut c).unwrap();
    assert_eq!(c, q, "continuous joints are neither clamped nor wrapped");
    // FK is 2π-periodic in a continuous joint; the generic IK reaches a pose past ±π.
    let tool = m.link_index("tool").unwrap();
    let mut data = RobotData::new(&m);
    forward_kinematics(&m, &mut data, &[2.0 + std::f64::consts::TAU, 0.5]).unwrap();
    let wrapped = *data.link_pose(tool);
    forward_kinematics(&m, &mut data, &[2.0, 0.5]).unwrap();
    let target = *data.link_pose(tool);
    assert!((wrapped.translation.vector - target.translation.vector).norm() < 1e-12);
    let arm = GenericArm::new(&m, vec![0, 1], tool, vec![], GenericIkSettings::default()).unwrap();
    let sols = arm
        .solve(&m, &Isometry3::identity(), &target, &[3.0, 0.0])
        .unwrap();
    assert!(!sols.is_empty());
    forward_kinematics(&m, &mut data, &sols[0]).unwrap();
    let err = (data.link_pose(tool).translation.vector - target.translation.vector).norm();
    assert!(err < 1e-8, "{err} at {:?}", sols[0]);
}

#[test]
fn fixed_joint_chains_compose_and_form_one_rigid_body() {
    // base -f1- a -f2- b -rev- c -f3- d -f4- e -rev- g, with rotated fixed origins.
    let fixed = |name: &str, p: &str, c: &str, xyz: &str, rpy: &str| {
        format!(
            r#"<joint name="{name}" type="fixed"><origin xyz="{xyz}" rpy="{rpy}"/><parent link="{p}"/><child link="{c}"/></joint>"#
        )
    };
    let u = robot(&format!(
        "{}{}{}{}{}{}{}",
        links(&["base", "a", "b", "c", "d", "e", "g"]),
        fixed("f1", "base", "a", "0 0 0.1", "0.3 0 0"),
        fixed("f2", "a", "b", "0.05 0 0", "0 0.2 0.1"),
        joint("r1", "revolute", "b", "c", "0 0 0.2", LIMIT),
        fixed("f3", "c", "d", "0.1 0.02 0", "0 0 0.5"),
        fixed("f4", "d", "e", "0 0 0.07", "-0.4 0 0"),
        joint("r2", "revolute", "e", "g", "0.1 0 0", LIMIT),
    ));
    let m = RobotModel::from_urdf_str(&u).unwrap();
    assert_eq!(m.dof(), 2);
    let idx = |n: &str| m.link_index(n).unwrap();
    let body = |n: &str| m.links()[idx(n)].body;
    assert!(body("base") == body("a") && body("a") == body("b"));
    assert!(body("c") == body("d") && body("d") == body("e"));
    assert!(body("b") != body("c") && body("e") != body("g"));
    assert_eq!(m.link_dofs(idx("e")), &[0]);
    assert!(
        m.links_adjacent(idx("base"), idx("e")),
        "one moving joint apart"
    );
    assert!(m.links_adjacent(idx("d"), idx("g")));
    assert!(
        !m.links_adjacent(idx("a"), idx("g")),
        "two moving joints apart"
    );
    // FK of e = the product of the origins and the joint rotation, written out here.
    let iso = |x: f64, y: f64, z: f64, r: f64, p: f64, w: f64| {
        Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_euler_angles(r, p, w),
        )
    };
    let q1 = 0.7;
    let expected = iso(0.0, 0.0, 0.1, 0.3, 0.0, 0.0)
        * iso(0.05, 0.0, 0.0, 0.0, 0.2, 0.1)
        * iso(0.0, 0.0, 0.2, 0.0, 0.0, 0.0)
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), q1)
        * iso(0.1, 0.02, 0.0, 0.0, 0.0, 0.5)
        * iso(0.0, 0.0, 0.07, -0.4, 0.0, 0.0);
    let mut data = RobotData::new(&m);
    forward_kinematics(&m, &mut data, &[q1, 0.0]).unwrap();
    let got = data.link_pose(idx("e"));
    assert!((got.to_homogeneous() - expected.to_homogeneous()).norm() < 1e-14);
}

const CUBE_OBJ: &str = "v -0.5 -0.5 -0.5\nv 0.5 -0.5 -0.5\nv 0.5 0.5 -0.5\nv -0.5 0.5 -0.5\n\
v -0.5 -0.5 0.5\nv 0.5 -0.5 0.5\nv 0.5 0.5 0.5\nv -0.5 0.5 0.5\n\
f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n";

/// The unit cube of [`CUBE_OBJ`] as ASCII STL.
fn cube_stl() -> String {
    let v: Vec<[f64; 3]> = CUBE_OBJ
        .lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|l| {
            let c: Vec<f64> = l.split(' ').map(|x| x.parse().unwrap()).collect();
            [c[0], c[1], c[2]]
        })
        .collect();
    let mut s = String::from("solid cube\n");
    for l in CUBE_OBJ.lines().filter_map(|l| l.strip_prefix("f ")) {
        s += "facet normal 0 0 0\nouter loop\n";
        for i in l.split(' ') {
            let p = v[i.parse::<usize>().unwrap() - 1];
            s += &format!("vertex {} {} {}\n", p[0], p[1], p[2]);
        }
        s += "endloop\nendfacet\n";
    }
    s + "endsolid cube\n"
}

/// A robot whose one link carries `mesh` (a filename) scaled by 0.2 × 0.4 × 0.6.
fn mesh_robot(mesh: &str, visual: bool) -> String {
    let el = if visual { "visual" } else { "collision" };
    robot(&format!(
        r#"<link name="base"/><link name="arm"><{el}><origin xyz="1 0 0"/><geometry><mesh filename="{mesh}" scale="0.2 0.4 0.6"/></geometry></{el}></link>{}"#,
        joint("j", "revolute", "base", "arm", "0 0 0", LIMIT)
    ))
}

#[test]
fn stl_and_obj_collision_meshes_load_scaled_and_collide() {
    let dir = ScratchDir::new("urdf-mesh-scale");
    std::fs::write(dir.join("cube.obj"), CUBE_OBJ).unwrap();
    std::fs::write(dir.join("cube.STL"), cube_stl()).unwrap();
    for file in ["cube.obj", "cube.STL"] {
        let m = RobotModel::from_urdf_str_in(&mesh_robot(file, false), &dir).unwrap();
        let arm = m.link_index("arm").unwrap();
        let Geometry::ConvexHull { points, path } = &m.links()[arm].collision[0].geometry else {
            panic!("{file}: not a hull");
        };
        assert!(path.ends_with(file));
        for (axis, half) in [(0, 0.1), (1, 0.2), (2, 0.3)] {
            let max = points.iter().map(|p| p[axis]).fold(f64::MIN, f64::max);
            assert!((max - half).abs() < 1e-7, "{file} axis {axis}: {max}");
        }
        // A ball obstacle 0.05 m from the scaled box's +y face (at y = 0.2 around x = 1)
        // is reported at that distance with a 0.1 margin; one just inside penetrates.
        let checker =
            CollisionChecker::new(&m, &CollisionSettings::default().with_margin(0.1)).unwrap();
        let mut data = RobotData::new(&m);
        forward_kinematics(&m, &mut data, &[0.0]).unwrap();
        for (y, expected) in [(0.30, 0.05), (0.24, -0.01)] {
            let mut world = World::new();
            world
                .add_sphere("ball", 0.05, Isometry3::translation(1.0, y, 0.0))
                .unwrap();
            let mut out = Vec::new();
            checker.query(&m, &mut data, &world, &mut out).unwrap();
            assert_eq!(out.len(), 1, "{file}");
            assert!((out[0].distance - expected).abs() < 1e-6, "{file}: {out:?}");
        }
    }
}

#[test]
fn unreadable_mesh_formats_are_refused_by_name() {
    let dir = ScratchDir::new("urdf-mesh-dae");
    std::fs::write(dir.join("arm.dae"), "<COLLADA/>").unwrap();
    let err = RobotModel::from_urdf_str_in(&mesh_robot("arm.dae", false), &dir).unwrap_err();
    let line = err.to_string();
    assert!(
        matches!(&err, Error::UnsupportedMeshFormat { link, path, format } if link == "arm" && path.ends_with("arm.dae") && format == "COLLADA (.dae)"),
        "{err:?}"
    );
    assert!(line.contains("arm.dae") && line.contains("COLLADA") && line.contains(".stl"));
    // Refused by format even before looking for the file; a visual DAE is never read.
    let missing = RobotModel::from_urdf_str_in(&mesh_robot("gone.ply", false), &dir);
    assert!(
        matches!(missing, Err(Error::UnsupportedMeshFormat { format, .. }) if format == "PLY (.ply)")
    );
    let m = RobotModel::from_urdf_str_in(&mesh_robot("arm.dae", true), &dir).unwrap();
    assert!(matches!(
        m.links()[1].visual[0].geometry,
        Geometry::Mesh { .. }
    ));
}

/// `root/ws/my_pkg/meshes/cube.stl`, and the URDF text naming it by package URI.
fn package_tree(tag: &str) -> (ScratchDir, String) {
    let root = ScratchDir::new(tag);
    std::fs::create_dir_all(root.join("ws/my_pkg/meshes")).unwrap();
    std::fs::create_dir_all(root.join("elsewhere/urdf")).unwrap();
    std::fs::write(root.join("ws/my_pkg/meshes/cube.stl"), cube_stl()).unwrap();
    (root, mesh_robot("package://my_pkg/meshes/cube.stl", false))
}

#[test]
fn package_uris_resolve_along_the_search_path() {
    let (root, urdf) = package_tree("urdf-package");
    let expected = root.join("ws/my_pkg/meshes/cube.stl");
    let hull_path = |m: &RobotModel| match &m.links()[1].collision[0].geometry {
        Geometry::ConvexHull { path, .. } => path.clone(),
        g => panic!("{g:?}"),
    };
    // 1. A listed directory that contains the package, or is the package.
    for dir in [root.join("ws"), root.join("ws/my_pkg")] {
        let search = PackageSearch::with_dirs([dir]);
        let m =
            RobotModel::from_urdf_str_with(&urdf, root.join("elsewhere/urdf"), &search).unwrap();
        assert_eq!(hull_path(&m), expected);
    }
    // 2. A URDF inside its package (my_pkg/urdf/r.urdf) or beside it needs no setting.
    let inside = root.join("ws/my_pkg/urdf");
    std::fs::create_dir_all(&inside).unwrap();
    std::fs::write(inside.join("r.urdf"), &urdf).unwrap();
    std::fs::write(root.join("ws/r.urdf"), &urdf).unwrap();
    for file in [inside.join("r.urdf"), root.join("ws/r.urdf")] {
        let m = RobotModel::from_urdf_file_with(&file, &PackageSearch::default()).unwrap();
        assert_eq!(hull_path(&m), expected);
    }
    // 3. Nowhere: one line naming the package and every directory searched.
    let search = PackageSearch::with_dirs([root.join("nothing_here")]);
    let err =
        RobotModel::from_urdf_str_with(&urdf, root.join("elsewhere/urdf"), &search).unwrap_err();
    let Error::PackageNotFound {
        link,
        package,
        searched,
        ..
    } = &err
    else {
        panic!("{err:?}");
    };
    assert_eq!((link.as_str(), package.as_str()), ("arm", "my_pkg"));
    assert_eq!(searched[0], root.join("nothing_here").display().to_string());
    assert_eq!(
        searched[1],
        root.join("elsewhere/urdf").display().to_string()
    );
    assert_eq!(searched[2], root.join("elsewhere").display().to_string());
    let line = err.to_string();
    assert_eq!(line.lines().count(), 1);
    assert!(line.starts_with(
        "link `arm`: package `my_pkg` of `package://my_pkg/meshes/cube.stl` not found (searched: "
    ));
    // A package found but without the file: the resolved path is named.
    let bad = urdf.replace("cube.stl", "absent.stl");
    let search = PackageSearch::with_dirs([root.join("ws")]);
    let err = RobotModel::from_urdf_str_with(&bad, root.path(), &search).unwrap_err();
    assert!(
        matches!(err, Error::MeshNotFound { path, .. } if path.ends_with("ws/my_pkg/meshes/absent.stl"))
    );
}

/// A 3-link chain whose links carry capsules: as `<capsule>` when `triple` is false, as a
/// cylinder plus a sphere on each end (spheres in the order `flip` says) otherwise.
fn capsule_chain(triple: bool, flip: bool) -> String {
    let shape = |r: f64, l: f64, xyz: [f64; 3], rpy: &str| {
        let o = |p: [f64; 3], rpy: &str| {
            format!(r#"<origin xyz="{} {} {}" rpy="{rpy}"/>"#, p[0], p[1], p[2])
        };
        if !triple {
            return format!(
                r#"<collision>{}<geometry><capsule radius="{r}" length="{l}"/></geometry></collision>"#,
                o(xyz, rpy)
            );
        }
        // The capsule axes below are along x (rpy 0 π/2 0) or y (rpy π/2 0 0).
        let axis = if rpy.starts_with('0') {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, -1.0, 0.0]
        };
        let end = |s: f64| std::array::from_fn(|i| xyz[i] + s * 0.5 * l * axis[i]);
        let (a, b) = if flip {
            (end(1.0), end(-1.0))
        } else {
            (end(-1.0), end(1.0))
        };
        let ball = |p| {
            format!(
                r#"<collision>{}<geometry><sphere radius="{r}"/></geometry></collision>"#,
                o(p, "0 0 0")
            )
        };
        format!(
            r#"<collision>{}<geometry><cylinder radius="{r}" length="{l}"/></geometry></collision>{}{}"#,
            o(xyz, rpy),
            ball(a),
            ball(b)
        )
    };
    let x = "0 1.5707963267948966 0";
    let y = "1.5707963267948966 0 0";
    robot(&format!(
        r#"<link name="base"/><link name="l1">{}</link><link name="l2">{}</link><link name="l3">{}{}</link>{}{}{}"#,
        shape(0.04, 0.3, [0.15, 0.0, 0.0], x),
        shape(0.03, 0.25, [0.125, 0.0, 0.0], x),
        shape(0.02, 0.2, [0.1, 0.0, 0.0], x),
        shape(0.025, 0.1, [0.1, 0.0, 0.05], y),
        joint("j1", "revolute", "base", "l1", "0 0 0.1", LIMIT),
        joint("j2", "revolute", "l1", "l2", "0.3 0 0", LIMIT),
        joint("j3", "revolute", "l2", "l3", "0.25 0 0", LIMIT),
    ))
}

#[test]
fn a_cylinder_capped_by_two_spheres_collides_exactly_like_the_capsule() {
    use rand::Rng;
    let capsules = RobotModel::from_urdf_str(&capsule_chain(false, false)).unwrap();
    let l3 = capsules.link_index("l3").unwrap();
    assert_eq!(capsules.links()[l3].collision.len(), 2);
    let settings = CollisionSettings::default().with_margin(0.05);
    let mut rng = common::rng(14);
    for flip in [false, true] {
        let triples = RobotModel::from_urdf_str(&capsule_chain(true, flip)).unwrap();
        assert_eq!(triples.links()[l3].collision.len(), 6, "every element kept");
        let (ca, cb) = (
            CollisionChecker::new(&capsules, &settings).unwrap(),
            CollisionChecker::new(&triples, &settings).unwrap(),
        );
        let (mut da, mut db) = (RobotData::new(&capsules), RobotData::new(&triples));
        let (mut pa, mut pb) = (Vec::new(), Vec::new());
        let mut reported = 0;
        for _ in 0..200 {
            let q: Vec<f64> = (0..3).map(|_| rng.random_range(-2.0..2.0)).collect();
            let mut world = World::new();
            let c = [0, 1, 2].map(|_| rng.random_range(-0.6..0.6));
            world
                .add_box(
                    "box",
                    Vector3::new(0.1, 0.05, 0.08),
                    Isometry3::translation(c[0], c[1], c[2] + 0.1),
                )
                .unwrap();
            let c = [0, 1, 2].map(|_| rng.random_range(-0.6..0.6));
            world
                .add_sphere("ball", 0.06, Isometry3::translation(c[0], c[1], c[2]))
                .unwrap();
            forward_kinematics(&capsules, &mut da, &q).unwrap();
            forward_kinematics(&triples, &mut db, &q).unwrap();
            ca.query(&capsules, &mut da, &world, &mut pa).unwrap();
            cb.query(&triples, &mut db, &world, &mut pb).unwrap();
            // Bit-identical: the same parry capsule queries. Shape indices: the cylinder's
            // index in the triple URDF (l3's second capsule is element 3 there, 1 here).
            assert_eq!(pa.len(), pb.len(), "{q:?}");
            for (a, b) in pa.iter().zip(&pb) {
                let shape = if a.link == l3 && a.shape == 1 {
                    3
                } else {
                    a.shape
                };
                assert_eq!((a.link, shape, a.other), (b.link, b.shape, b.other));
                assert_eq!(
                    (a.distance, a.point_link, a.normal),
                    (b.distance, b.point_link, b.normal)
                );
            }
            reported += pa.len();
        }
        assert!(reported > 20, "too few contacts to compare: {reported}");
    }
    // Spheres that do not sit on the cylinder's ends stay three shapes.
    let off = capsule_chain(true, false).replacen(
        r#"<sphere radius="0.04"/>"#,
        r#"<sphere radius="0.041"/>"#,
        1,
    );
    let m = RobotModel::from_urdf_str(&off).unwrap();
    let checker = CollisionChecker::new(&m, &CollisionSettings::default()).unwrap();
    let mut data = RobotData::new(&m);
    forward_kinematics(&m, &mut data, &[0.0, 0.0, 0.0]).unwrap();
    let mut world = World::new();
    // A ball touching only the first sphere (the −x end of l1's cylinder at x = 0).
    world
        .add_sphere("ball", 0.01, Isometry3::translation(-0.045, 0.0, 0.1))
        .unwrap();
    let mut out = Vec::new();
    checker.query(&m, &mut data, &world, &mut out).unwrap();
    assert_eq!(out.len(), 1);
    assert_eq!(
        (out[0].link, out[0].shape),
        (1, 1),
        "the sphere itself, element 1"
    );
}

#[test]
fn shipped_urdfs_use_only_urdf_1_0_collision_elements() {
    let dir = grasp_testkit::asset("robots");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "urdf") {
            let text = std::fs::read_to_string(&path).unwrap();
            assert!(!text.contains("<capsule"), "{}", path.display());
            RobotModel::from_urdf_file(&path).unwrap();
            n += 1;
        }
    }
    assert!(n >= 3);
}
