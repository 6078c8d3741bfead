//! Bodies made of convex pieces (a convex decomposition of a non-convex solid): a U-channel
//! of three boxes collides as its pieces, not as its hull; depths, clearances and the
//! separating plane are each piece's; the fingertip rule skips only the tip's own piece.

use grasp_robot::{
    CollisionChecker, CollisionSettings, Other, Proximity, RobotData, RobotModel, TipContact,
    World, forward_kinematics,
};
use nalgebra::{Isometry3, Point3, Vector3};

/// A ball of radius 0.05 on a slider along x at height 2 (q = x of its centre).
const BALL: &str = r#"<robot name="ball">
  <link name="ground"/>
  <link name="ball"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <joint name="slide" type="prismatic"><parent link="ground"/><child link="ball"/>
    <origin xyz="0 0 2"/><axis xyz="1 0 0"/><limit lower="-5" upper="5" effort="1" velocity="1"/></joint>
</robot>"#;

fn cuboid(centre: [f64; 3], half: [f64; 3]) -> Vec<Point3<f64>> {
    let mut v = Vec::new();
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                v.push(Point3::new(
                    centre[0] + sx * half[0],
                    centre[1] + sy * half[1],
                    centre[2] + sz * half[2],
                ));
            }
        }
    }
    v
}

/// A U-channel open upward around the ball's path: floor top at z = 1.94, inner wall faces
/// at x = ±0.08, walls up to z = 2.06.
fn channel() -> Vec<Vec<Point3<f64>>> {
    vec![
        cuboid([0.0, 0.0, 1.93], [0.1, 0.1, 0.01]),
        cuboid([-0.09, 0.0, 2.0], [0.01, 0.1, 0.06]),
        cuboid([0.09, 0.0, 2.0], [0.01, 0.1, 0.06]),
    ]
}

fn query(model: &RobotModel, x: f64, world: &World, tips: &[TipContact]) -> Vec<Proximity> {
    let mut data = RobotData::new(model);
    forward_kinematics(model, &mut data, &[x]).unwrap();
    let mut checker = CollisionChecker::new(model, &CollisionSettings::default()).unwrap();
    checker.set_tip_contacts(model, tips).unwrap();
    let mut out = Vec::new();
    checker.query(model, &mut data, world, &mut out).unwrap();
    out
}

#[test]
fn a_ball_in_the_channel_collides_with_the_hull_but_not_with_the_pieces() {
    let model = RobotModel::from_urdf_str(BALL).unwrap();
    let mut pieces = World::new();
    pieces
        .set_target_convex_pieces("channel", &channel(), Isometry3::identity())
        .unwrap();
    let mut hull = World::new();
    let all: Vec<Point3<f64>> = channel().concat();
    hull.set_target_convex_hull("channel", &all, Isometry3::identity())
        .unwrap();
    assert!(query(&model, 0.0, &pieces, &[]).is_empty());
    let filled = query(&model, 0.0, &hull, &[]);
    assert_eq!(filled.len(), 1, "the hull fills the channel");
    assert!(filled[0].is_collision());
    // Into the right wall by 0.01: that wall's depth and an inward (−x) push.
    let wall = query(&model, 0.04, &pieces, &[]);
    assert_eq!(wall.len(), 1);
    assert_eq!(wall[0].other, Other::Target);
    assert!((wall[0].depth() - 0.01).abs() < 1e-9, "{}", wall[0].depth());
    assert!((wall[0].normal - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-9);
}

#[test]
fn obstacle_pieces_give_clearances_and_a_separating_plane_each() {
    let mut w = World::new();
    let i = w
        .add_convex_pieces("bin", &channel(), Isometry3::identity())
        .unwrap();
    assert_eq!(w.obstacle_piece_count(i), 3);
    assert!(w.obstacle_is_solid(i));
    assert!(!w.obstacle_is_convex(i));
    let centre = Point3::new(0.0, 0.0, 2.0);
    // Nearest piece: a wall 0.08 away, the floor 0.06 below: 0.06 − 0.05.
    let gap = w.obstacle_clearance(i, &centre, 0.05).unwrap();
    assert!((gap - 0.01).abs() < 1e-9, "{gap}");
    assert_eq!(w.sphere_clearance(&centre, 0.05).unwrap().0, i);
    assert!(
        w.separating_plane(i, &centre).is_none(),
        "not convex as a whole"
    );
    let (q, u) = w.part_separating_plane(i, 0, &centre).unwrap();
    assert!((u - Vector3::z()).norm() < 1e-9 && (q.z - 1.94).abs() < 1e-9);
    let (q, u) = w.part_separating_plane(i, 2, &centre).unwrap();
    assert!((u + Vector3::x()).norm() < 1e-9 && (q.x - 0.08).abs() < 1e-9);
    let d = w.part_clearance(i, 1, &centre, 0.05).unwrap();
    assert!((d - 0.03).abs() < 1e-9, "{d}");
    // Inside a wall: negative clearance, no separating plane from that piece.
    let inside = Point3::new(0.09, 0.0, 2.0);
    assert!(w.obstacle_clearance(i, &inside, 0.0).unwrap() < 0.0);
    assert!(w.part_separating_plane(i, 2, &inside).is_none());
    assert!(
        w.add_convex_pieces("empty", &[], Isometry3::identity())
            .is_err()
    );
    let flat = vec![vec![Point3::origin(), Point3::new(1.0, 0.0, 0.0)]];
    let err = w
        .add_convex_pieces("flat", &flat, Isometry3::identity())
        .unwrap_err();
    assert!(err.to_string().contains("piece 0"), "{err}");
}

#[test]
fn the_tip_rule_skips_its_own_piece_only() {
    let model = RobotModel::from_urdf_str(BALL).unwrap();
    let link = model.link_index("ball").unwrap();
    let mut w = World::new();
    // The channel lowered so the ball rests on the floor (top at 1.95) at x = 0.
    let lowered = Isometry3::translation(0.0, 0.0, 0.01);
    w.set_target_convex_pieces("channel", &channel(), lowered)
        .unwrap();
    let tip = |x: f64| TipContact {
        link,
        point: Point3::new(x, 0.0, 1.95),
        tolerance: 0.003,
    };
    assert!(
        query(&model, 0.0, &w, &[tip(0.0)]).is_empty(),
        "resting on its contact"
    );
    // Moved into the right wall by 0.01 while still on the floor: the wall is reported.
    let out = query(&model, 0.04, &w, &[tip(0.04)]);
    assert_eq!(out.len(), 1);
    assert!((out[0].depth() - 0.01).abs() < 1e-9);
    assert!(
        (out[0].point_other.x - 0.08).abs() < 1e-9,
        "{:?}",
        out[0].point_other
    );
}
