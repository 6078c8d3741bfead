//! Collision queries: hand-made cases with known depths and distances, self-collision
//! filtering, fingertip contact rule, and the shipped robot at rest.

#![allow(clippy::needless_range_loop)]

mod common;

use grasp_robot::poses::{PUMA_QR, PUMA_QS, PUMA_QZ, with_open_hand};
use grasp_robot::{
    CollisionChecker, CollisionSettings, FingertipSet, Other, Proximity, RobotData, RobotModel,
    TipContact, World, forward_kinematics,
};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// A cube of side 0.1 on a vertical slider (q = height of its centre) and a ball on a
/// second slider along x.
const SLIDERS: &str = r#"<robot name="sliders">
  <link name="ground"/>
  <link name="cube"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="ball"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <joint name="lift" type="prismatic"><parent link="ground"/><child link="cube"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="slide" type="prismatic"><parent link="ground"/><child link="ball"/>
    <origin xyz="0 0 2"/><axis xyz="1 0 0"/><limit lower="-5" upper="5" effort="1" velocity="1"/></joint>
</robot>"#;

fn table() -> World {
    let mut w = World::new();
    // Table top at z = 0.
    w.add_box(
        "table",
        Vector3::new(0.5, 0.5, 0.05),
        Isometry3::translation(0.0, 0.0, -0.05),
    )
    .unwrap();
    w
}

fn query(
    model: &RobotModel,
    q: &[f64],
    world: &World,
    settings: &CollisionSettings,
) -> Vec<Proximity> {
    let mut data = RobotData::new(model);
    forward_kinematics(model, &mut data, q).unwrap();
    let checker = CollisionChecker::new(model, settings).unwrap();
    let mut out = Vec::new();
    checker.query(model, &mut data, world, &mut out).unwrap();
    out
}

#[test]
fn box_pushed_into_the_table_gives_that_depth_and_an_upward_normal() {
    let model = RobotModel::from_urdf_str(SLIDERS).unwrap();
    let cube = model.link_index("cube").unwrap();
    for depth in [0.001, 0.013, 0.04] {
        let out = query(
            &model,
            &[0.05 - depth, 0.0],
            &table(),
            &CollisionSettings::default(),
        );
        assert_eq!(out.len(), 1, "{out:?}");
        let p = &out[0];
        assert_eq!((p.link, p.other), (cube, Other::Obstacle(0)));
        assert!(
            (p.depth() - depth).abs() < 1e-9,
            "depth {} vs {depth}",
            p.depth()
        );
        assert!(
            (p.normal - Vector3::z()).norm() < 1e-9,
            "normal {}",
            p.normal
        );
        assert!(
            (p.point_link.z + depth).abs() < 1e-9,
            "witness on cube {}",
            p.point_link
        );
        assert!(
            p.point_other.z.abs() < 1e-9,
            "witness on table {}",
            p.point_other
        );
        assert!(p.is_collision());
    }
}

#[test]
fn separated_box_reports_its_distance_only_within_the_margin() {
    let model = RobotModel::from_urdf_str(SLIDERS).unwrap();
    let q = [0.05 + 0.03, 0.0]; // 3 cm above the table
    assert!(query(&model, &q, &table(), &CollisionSettings::default()).is_empty());
    let out = query(
        &model,
        &q,
        &table(),
        &CollisionSettings::default().with_margin(0.1),
    );
    assert_eq!(out.len(), 1);
    assert!((out[0].distance - 0.03).abs() < 1e-9, "{}", out[0].distance);
    assert!(!out[0].is_collision() && out[0].depth() == 0.0);
    assert!((out[0].normal - Vector3::z()).norm() < 1e-9);
    assert!(
        query(
            &model,
            &q,
            &table(),
            &CollisionSettings::default().with_margin(0.02)
        )
        .is_empty()
    );
}

#[test]
fn obstacle_kinds_give_known_depths() {
    let model = RobotModel::from_urdf_str(SLIDERS).unwrap();
    let ball = model.link_index("ball").unwrap();
    // Ball (r 0.05) at (x, 0, 2). Obstacles placed away from the cube.
    let mut w = World::new();
    w.add_sphere("s", 0.1, Isometry3::translation(0.0, 0.0, 2.0))
        .unwrap();
    // Vertical cylinder r 0.1 at x = 1: the distance is radial, whatever the ball's z.
    w.add_cylinder("c", 0.1, 1.0, Isometry3::translation(1.0, 0.0, 2.3))
        .unwrap();
    let cube_pts: Vec<Point3<f64>> = (0..8)
        .map(|i| {
            Point3::new(
                if i & 1 == 0 { -0.1 } else { 0.1 },
                if i & 2 == 0 { -0.1 } else { 0.1 },
                if i & 4 == 0 { -0.1 } else { 0.1 },
            )
        })
        .collect();
    w.add_convex_hull("hull", &cube_pts, Isometry3::translation(-1.0, 0.0, 2.0))
        .unwrap();
    // A ground triangle mesh (two triangles) at z = 1.9 under x ∈ [2.5, 3.5].
    let v = [
        Point3::new(2.5, -0.5, 1.98),
        Point3::new(3.5, -0.5, 1.98),
        Point3::new(3.5, 0.5, 1.98),
        Point3::new(2.5, 0.5, 1.98),
    ];
    w.add_trimesh("mesh", &v, &[[0, 1, 2], [0, 2, 3]], Isometry3::identity())
        .unwrap();
    let s = CollisionSettings::default();
    let cases = [
        (0.12, 0, 0.03, Vector3::x()),  // sphere: |x| = 0.12 < 0.15
        (0.93, 1, 0.08, -Vector3::x()), // cylinder: 1 − 0.93 = 0.07 < 0.15
        (-0.87, 2, 0.02, Vector3::x()), // hull face at x = −0.9
        (3.0, 3, 0.03, Vector3::z()),   // mesh at z = 1.98, ball bottom at 1.95
    ];
    for (x, obstacle, depth, normal) in cases {
        let out = query(&model, &[0.5, x], &w, &s);
        let hits: Vec<_> = out.iter().filter(|p| p.link == ball).collect();
        assert_eq!(hits.len(), 1, "x = {x}: {out:?}");
        assert_eq!(hits[0].other, Other::Obstacle(obstacle));
        assert!(
            (hits[0].depth() - depth).abs() < 1e-6,
            "x = {x}: depth {}",
            hits[0].depth()
        );
        assert!(
            (hits[0].normal - normal).norm() < 1e-6,
            "x = {x}: normal {}",
            hits[0].normal
        );
    }
    assert_eq!(w.obstacles()[1].name, "c");
}

/// Three links in a chain a —j1— b —j2— c, each with a sphere; c can fold back onto a.
const FOLD: &str = r#"<robot name="fold">
  <link name="a"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="b"><collision><origin xyz="0.1 0 0"/><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="c"><collision><origin xyz="0.15 0 0"/><geometry><sphere radius="0.05"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0.2 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3.1" upper="3.1" effort="1" velocity="1"/></joint>
</robot>"#;

#[test]
fn self_collision_of_non_adjacent_links_only_and_allowed_pairs() {
    let model = RobotModel::from_urdf_str(FOLD).unwrap();
    let (a, c) = (
        model.link_index("a").unwrap(),
        model.link_index("c").unwrap(),
    );
    let w = World::new();
    // Straight: a–b spheres touch (adjacent, ignored), nothing reported.
    assert!(query(&model, &[0.0, 0.0], &w, &CollisionSettings::default()).is_empty());
    // Folded: c's sphere centre at (0.2, 0) + 0.15(cos t, sin t); |·| = 0.06 puts it 0.04
    // deep into a's sphere (radii 0.05 + 0.05).
    let t = ((0.06f64 * 0.06 - 0.04 - 0.0225) / (2.0 * 0.2 * 0.15)).acos();
    let out = query(&model, &[0.0, t], &w, &CollisionSettings::default());
    assert_eq!(out.len(), 1, "{out:?}");
    assert_eq!(
        (out[0].link, out[0].other),
        (a, Other::Link { link: c, shape: 0 })
    );
    assert!((out[0].depth() - 0.04).abs() < 1e-9, "{}", out[0].depth());
    // The normal moves `a` away from `c`.
    let pc = out[0].point_other;
    assert!(out[0].normal.dot(&(Point3::origin() - pc)) > 0.0);
    // Allowed pair: not reported.
    let s = CollisionSettings::default().with_allowed_pair("c", "a");
    assert!(query(&model, &[0.0, t], &w, &s).is_empty());
    let s = CollisionSettings {
        skip_self_collision: true,
        ..Default::default()
    };
    assert!(query(&model, &[0.0, t], &w, &s).is_empty());
    assert!(
        CollisionChecker::new(
            &model,
            &CollisionSettings::default().with_allowed_pair("a", "zz")
        )
        .is_err()
    );
}

#[test]
fn shipped_robot_at_rest_poses_has_no_self_collision() {
    let model = common::combined();
    let checker =
        CollisionChecker::new(&model, &CollisionSettings::default().with_margin(0.002)).unwrap();
    // Non-adjacent pairs exist across the arm and the hand (the check is not vacuous).
    let pairs = checker.self_collision_link_pairs(&model);
    let idx = |n: &str| model.link_index(n).unwrap();
    assert!(pairs.contains(&(idx("base_link"), idx("puma_link3"))));
    assert!(pairs.contains(&(idx("palm"), idx("finger1_link2"))));
    assert!(pairs.contains(&(idx("finger1_tip"), idx("thumb_tip"))));
    let mut data = RobotData::new(&model);
    let mut out = Vec::new();
    for arm in [PUMA_QZ, PUMA_QR, PUMA_QS] {
        forward_kinematics(&model, &mut data, &with_open_hand(arm)).unwrap();
        checker
            .query(&model, &mut data, &World::new(), &mut out)
            .unwrap();
        assert!(
            out.is_empty(),
            "arm {arm:?}: {:?}",
            out.iter()
                .map(|p| (&model.links()[p.link].name, p.other, p.distance))
                .collect::<Vec<_>>()
        );
    }
    // Finger 1 abducted over the thumb's plane, both curled: their tips overlap (centres
    // about 12 mm apart, radii 10 + 10 mm) — the filter does not hide hand pairs.
    let mut q = with_open_hand(PUMA_QZ);
    q[6..9].copy_from_slice(&[0.3, 0.25, 0.3]);
    q[12..15].copy_from_slice(&[0.0, 0.25, 0.3]);
    forward_kinematics(&model, &mut data, &q).unwrap();
    checker
        .query(&model, &mut data, &World::new(), &mut out)
        .unwrap();
    let names = |p: &Proximity| {
        let o = match p.other {
            Other::Link { link, .. } => model.links()[link].name.clone(),
            _ => String::new(),
        };
        (model.links()[p.link].name.clone(), o)
    };
    assert!(
        out.iter().any(
            |p| names(p) == ("finger1_tip".to_string(), "thumb_tip".to_string())
                && p.is_collision()
        ),
        "expected finger1_tip vs thumb_tip: {:?}",
        out.iter()
            .map(|p| (names(p), p.distance))
            .collect::<Vec<_>>()
    );
    assert!(
        out.iter()
            .all(|p| names(p).0.starts_with("finger1") && names(p).1.starts_with("thumb"))
    );
}

#[test]
fn fingertip_touching_the_target_at_its_contact_point_is_ignored() {
    let model = common::combined();
    let tips = FingertipSet::salisbury(&model).unwrap();
    let tip_link = tips.links()[0];
    let mut data = RobotData::new(&model);
    let q = with_open_hand(PUMA_QZ);
    forward_kinematics(&model, &mut data, &q).unwrap();
    let tip = tips.positions(&data).unwrap()[0];
    // Outward finger direction: from the distal link origin to the tip centre.
    let distal = data
        .link_pose(model.link_index("finger1_link3").unwrap())
        .translation
        .vector;
    let n = (tip.coords - distal).normalize();
    let pen = 1e-4;
    let half = 0.005;
    let rot = UnitQuaternion::rotation_between(&Vector3::z(), &n).unwrap();
    let centre = tip + n * (0.010 - pen + half);
    let contact = tip + n * 0.010; // the tip's surface point on the outward normal
    let mut world = World::new();
    let pts: Vec<Point3<f64>> = (0..8)
        .map(|i| {
            Point3::new(
                if i & 1 == 0 { -half } else { half },
                if i & 2 == 0 { -half } else { half },
                if i & 4 == 0 { -half } else { half },
            )
        })
        .collect();
    world
        .set_target_convex_hull(
            "target",
            &pts,
            Isometry3::from_parts(Translation3::from(centre.coords), rot),
        )
        .unwrap();
    let mut checker = CollisionChecker::new(&model, &CollisionSettings::default()).unwrap();
    let mut out = Vec::new();
    checker.query(&model, &mut data, &world, &mut out).unwrap();
    assert_eq!(out.len(), 1, "{out:?}");
    assert_eq!((out[0].link, out[0].other), (tip_link, Other::Target));
    assert!((out[0].depth() - pen).abs() < 1e-9);
    assert!((out[0].normal + n).norm() < 1e-6);
    // Assigned contact point here: ignored.
    checker
        .set_tip_contacts(
            &model,
            &[TipContact {
                link: tip_link,
                point: contact - n * pen,
                tolerance: 1e-3,
            }],
        )
        .unwrap();
    checker.query(&model, &mut data, &world, &mut out).unwrap();
    assert!(out.is_empty(), "{out:?}");
    // Assigned contact elsewhere on the target: reported.
    checker
        .set_tip_contacts(
            &model,
            &[TipContact {
                link: tip_link,
                point: contact + Vector3::new(0.0, 0.0, 0.02),
                tolerance: 1e-3,
            }],
        )
        .unwrap();
    checker.query(&model, &mut data, &world, &mut out).unwrap();
    assert_eq!(out.len(), 1);
    // The rule is per link: assigned to another fingertip, it does not apply.
    checker
        .set_tip_contacts(
            &model,
            &[TipContact {
                link: tips.links()[2],
                point: contact,
                tolerance: 1e-3,
            }],
        )
        .unwrap();
    checker.query(&model, &mut data, &world, &mut out).unwrap();
    assert_eq!(out.len(), 1);
}

#[test]
fn query_needs_forward_kinematics_and_bad_world_shapes_are_rejected() {
    let model = common::combined();
    let mut data = RobotData::new(&model);
    let checker = CollisionChecker::new(&model, &CollisionSettings::default()).unwrap();
    let mut out = Vec::new();
    assert!(matches!(
        checker.query(&model, &mut data, &World::new(), &mut out),
        Err(grasp_robot::Error::KinematicsNotComputed)
    ));
    let mut w = World::new();
    assert!(w.add_sphere("s", -1.0, Isometry3::identity()).is_err());
    assert!(
        w.add_box("b", Vector3::new(1.0, f64::NAN, 1.0), Isometry3::identity())
            .is_err()
    );
    assert!(
        w.add_trimesh(
            "m",
            &[Point3::origin()],
            &[[0, 1, 2]],
            Isometry3::identity()
        )
        .is_err()
    );
    assert!(
        w.set_target_convex_hull(
            "t",
            &[Point3::origin(), Point3::new(1.0, 0.0, 0.0)],
            Isometry3::identity()
        )
        .is_err()
    );
    assert!(
        CollisionChecker::new(&model, &CollisionSettings::default().with_margin(-1.0)).is_err()
    );
}

#[test]
fn capsule_link_depth_distance_and_witness_points() {
    // A capsule (r 0.05, cylinder length 0.2, axis z) tilted 90° about x (axis along y) on
    // a vertical slider, and a second one upright; the table top at z = 0.
    let urdf = r#"<robot name="caps">
      <link name="ground"/>
      <link name="lying"><collision><origin rpy="1.5707963267948966 0 0"/><geometry><capsule radius="0.05" length="0.2"/></geometry></collision></link>
      <link name="standing"><collision><geometry><capsule radius="0.05" length="0.2"/></geometry></collision></link>
      <joint name="z1" type="prismatic"><parent link="ground"/><child link="lying"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="z2" type="prismatic"><parent link="ground"/><child link="standing"/><origin xyz="3 0 0"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    </robot>"#;
    let model = RobotModel::from_urdf_str(urdf).unwrap();
    let mut w = World::new();
    w.add_box(
        "table",
        Vector3::new(5.0, 5.0, 0.05),
        Isometry3::translation(0.0, 0.0, -0.05),
    )
    .unwrap();
    // Lying: lowest points at z = q − 0.05; standing: at z = q − 0.15.
    for (q, link, depth) in [
        ([0.03, 1.0], "lying", 0.02),
        ([1.0, 0.12], "standing", 0.03),
        ([0.049, 0.2], "lying", 0.001),
    ] {
        let out = query(&model, &q, &w, &CollisionSettings::default());
        assert_eq!(out.len(), 1, "{out:?}");
        assert_eq!(out[0].link, model.link_index(link).unwrap());
        assert!(
            (out[0].depth() - depth).abs() < 1e-9,
            "{link}: {} vs {depth}",
            out[0].depth()
        );
        assert!((out[0].normal - Vector3::z()).norm() < 1e-9);
        assert!(
            (out[0].point_link.z + depth).abs() < 1e-9,
            "{}",
            out[0].point_link
        );
        assert!(out[0].point_other.z.abs() < 1e-9);
    }
    // Separated by 0.04 (lying) and 0.07 (standing); margin 0.1 reports both distances.
    let out = query(
        &model,
        &[0.09, 0.22],
        &w,
        &CollisionSettings::default().with_margin(0.1),
    );
    let mut d: Vec<f64> = out.iter().map(|p| p.distance).collect();
    d.sort_by(f64::total_cmp);
    assert_eq!(d.len(), 2);
    assert!(
        (d[0] - 0.04).abs() < 1e-9 && (d[1] - 0.07).abs() < 1e-9,
        "{d:?}"
    );
    // Capsule vs capsule (self-collision): lying at height 0 crossing the standing one is
    // impossible here (adjacent to ground only, not to each other): put them side by side.
    let both = urdf.replace(r#"<origin xyz="3 0 0"/>"#, r#"<origin xyz="0.09 0 0"/>"#);
    let model = RobotModel::from_urdf_str(&both).unwrap();
    let out = query(
        &model,
        &[0.5, 0.5],
        &World::new(),
        &CollisionSettings::default(),
    );
    assert_eq!(out.len(), 1, "{out:?}");
    assert!((out[0].depth() - 0.01).abs() < 1e-9, "{}", out[0].depth());
    assert!((out[0].normal + Vector3::x()).norm() < 1e-9);
    assert!(
        (out[0].point_link.x - 0.05).abs() < 1e-9 && (out[0].point_other.x - 0.04).abs() < 1e-9
    );
}

#[test]
fn moving_a_cylinder_obstacle_keeps_its_axis() {
    let model = RobotModel::from_urdf_str(SLIDERS).unwrap();
    let mut w = World::new();
    let c = w
        .add_cylinder("c", 0.1, 1.0, Isometry3::translation(5.0, 0.0, 2.0))
        .unwrap();
    w.set_obstacle_pose(c, Isometry3::translation(1.0, 0.0, 2.3))
        .unwrap();
    // Ball (r 0.05) at x = 0.93: radial depth 0.08 (the axis is still vertical: a lying
    // cylinder would give a different depth).
    let out = query(&model, &[0.5, 0.93], &w, &CollisionSettings::default());
    assert_eq!(out.len(), 1);
    assert!((out[0].depth() - 0.08).abs() < 1e-6, "{}", out[0].depth());
    assert!(w.set_obstacle_pose(7, Isometry3::identity()).is_err());
}
