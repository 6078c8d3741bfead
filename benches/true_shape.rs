//! The true shape (`docs/design.md` §4.6): convex decomposition time per mesh (10³–10⁵
//! triangles), one link's collision query against the decomposition vs against the hull,
//! and whole plans of generated non-convex objects on the table. Meshes are generated here.

#![allow(missing_docs)] // criterion_group! generates undocumented items

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use grasp_rs::grasp_plan::true_shape::{DecompositionSettings, decompose_uncached};
use grasp_rs::grasp_plan::{Scene, plan};
use grasp_rs::grasp_robot::{
    CollisionChecker, CollisionSettings, RobotData, RobotModel, World, forward_kinematics,
};
use grasp_testkit::ScratchDir;
use grasp_testkit::meshes::{torus, write_corpus_scene};
use grasp_testkit::nonconvex::nonconvex_corpus;
use nalgebra::Isometry3;

fn u32_tris(t: &[[usize; 3]]) -> Vec<[u32; 3]> {
    t.iter().map(|t| t.map(|i| i as u32)).collect()
}

fn decomposition(c: &mut Criterion) {
    let mut g = c.benchmark_group("decompose");
    g.sample_size(10);
    let s = DecompositionSettings::default();
    // A torus (r 35/14 mm) at 1 152, 10 368 and 100 352 triangles.
    for n in [24, 72, 224] {
        let (v, t) = torus(0.035, 0.014, n, n);
        let t = u32_tris(&t);
        g.bench_with_input(BenchmarkId::new("torus", t.len()), &(v, t), |b, (v, t)| {
            b.iter(|| decompose_uncached("object", v, t, &s).unwrap())
        });
    }
    g.finish();
}

/// A ball of radius 1 cm on three prismatic joints (x, y, z).
const BALL: &str = r#"<robot name="ball">
  <link name="ground"/><link name="lx"/><link name="ly"/>
  <link name="ball"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <joint name="x" type="prismatic"><parent link="ground"/><child link="lx"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="y" type="prismatic"><parent link="lx"/><child link="ly"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="z" type="prismatic"><parent link="ly"/><child link="ball"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"#;

fn query(c: &mut Criterion) {
    let model = RobotModel::from_urdf_str(BALL).unwrap();
    let checker =
        CollisionChecker::new(&model, &CollisionSettings::default().with_margin(0.005)).unwrap();
    let (v, t) = torus(0.035, 0.014, 72, 72);
    let d = decompose_uncached("object", &v, &u32_tris(&t), &Default::default()).unwrap();
    let mut hull = World::new();
    hull.set_target_convex_hull("torus", &v, Isometry3::identity())
        .unwrap();
    let mut pieces = World::new();
    pieces
        .set_target_convex_pieces("torus", &d.pieces, Isometry3::identity())
        .unwrap();
    let mut g = c.benchmark_group("query_ball_vs_torus");
    // The ball touching the tube's outer side, and in the hole (inside the hull only).
    for (name, q) in [
        ("outer_side", [0.058, 0.0, 0.0]),
        ("in_hole", [0.0, 0.0, 0.0]),
    ] {
        for (model_name, world) in [
            ("hull", &hull),
            (&*format!("pieces_{}", d.pieces.len()), &pieces),
        ] {
            let mut data = RobotData::new(&model);
            forward_kinematics(&model, &mut data, &q).unwrap();
            let mut out = Vec::new();
            g.bench_function(format!("{name}/{model_name}"), |b| {
                b.iter(|| checker.query(&model, &mut data, world, &mut out).unwrap())
            });
        }
    }
    g.finish();
}

fn plans(c: &mut Criterion) {
    let dir = ScratchDir::new("bench-true-shape");
    let urdf = grasp_testkit::asset("robots/puma560_salisbury.urdf");
    let mut g = c.benchmark_group("plan_nonconvex");
    g.sample_size(10);
    for (name, mesh) in nonconvex_corpus() {
        if !["u_channel", "bottle", "mug_handle", "torus"].contains(&name) {
            continue;
        }
        let text = write_corpus_scene(dir.path(), &urdf, name, &mesh, 0.5).unwrap();
        let scene = Scene::from_text(&text, false, dir.path()).unwrap();
        g.bench_function(name, |b| b.iter(|| plan(&scene).unwrap()));
    }
    g.finish();
}

criterion_group!(benches, decomposition, query, plans);
criterion_main!(benches);
