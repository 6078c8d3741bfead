//! Planning time per object of the generated mesh corpus (`grasp_testkit::meshes::corpus`)
//! set on a table in front of the robot, as in `tests/plan_corpus.rs`: loading (intake,
//! repair, planar approximation) plus the whole plan. Objects the ranking refuses (more
//! facets than `settings.search.max_faces`) are timed up to the refusal.
//!
//! Filter by object name: `cargo bench --bench corpus -- sphere_32x64`. Criterion's
//! minimum of 10 samples makes the slowest objects (spheres and capsules with 150–300
//! facets, seconds each on 2 cores) take minutes apiece; `benches/BASELINE.md` lists which.
#![allow(missing_docs)] // criterion_group! generates undocumented items

use criterion::{Criterion, criterion_group, criterion_main};
use grasp_rs::grasp_plan::{Scene, plan};
use grasp_testkit::ScratchDir;
use grasp_testkit::meshes::{corpus, corpus_scene_toml, write_binary_stl};
use std::hint::black_box;

fn bench_corpus(c: &mut Criterion) {
    let dir = ScratchDir::new("corpus-bench");
    let urdf = grasp_testkit::asset("robots/puma560_salisbury.urdf");
    let mut group = c.benchmark_group("corpus_plan");
    group.sample_size(10);
    for (name, mesh) in corpus() {
        let path = dir.join(format!("{name}.stl"));
        write_binary_stl(&path, &mesh.0, &mesh.1).unwrap();
        let min_z = mesh
            .0
            .iter()
            .map(|v| v.z as f32 as f64)
            .fold(f64::INFINITY, f64::min);
        let text = corpus_scene_toml(&urdf, &path, min_z, 0.6);
        group.bench_function(name, |b| {
            b.iter(|| {
                let scene = Scene::from_text(&text, false, dir.path()).unwrap();
                black_box(plan(&scene).ok())
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_corpus);
criterion_main!(benches);
