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
use grasp_testkit::meshes::{corpus, write_corpus_scene};
use std::hint::black_box;

fn bench_corpus(c: &mut Criterion) {
    let dir = ScratchDir::new("corpus-bench");
    let urdf = grasp_testkit::asset("robots/puma560_salisbury.urdf");
    let mut group = c.benchmark_group("corpus_plan");
    group.sample_size(10);
    for (name, mesh) in corpus() {
        let text = write_corpus_scene(dir.path(), &urdf, name, &mesh, 0.6).unwrap();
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
