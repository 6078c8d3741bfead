//! Batch throughput: a generated object set (24 objects: convex, box, prism) planned in a
//! table scene with `grasp_plan::batch::plan_all` on 1 and 2 threads. Criterion's
//! throughput is items/s; the feasible fraction (printed once) turns it into grasps/s,
//! and the per-item time distribution of one 1-thread run is printed as well.
#![allow(missing_docs)] // criterion_group! generates undocumented items

use std::hint::black_box;
use std::path::PathBuf;
use std::sync::Arc;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use grasp_rs::grasp_plan::batch::{
    BatchItem, BatchSummary, ObjectItemSpec, SceneTemplate, plan_all,
};
use grasp_rs::grasp_plan::objects::{generate_objects, write_object_set};

const COUNT: usize = 24;

fn items() -> Vec<BatchItem> {
    let dir = std::env::temp_dir().join(format!("grasp-bench-batch-{}", std::process::id()));
    let objects = generate_objects(COUNT, 5).unwrap();
    write_object_set(&dir, &objects).unwrap();
    let urdf =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/robots/puma560_salisbury.urdf");
    let tpl = dir.join("template.toml");
    std::fs::write(
        &tpl,
        format!(
            "[robot]\nurdf = {:?}\n\
             [object]\nbox = [0.05, 0.06, 0.06]\npose = {{ position = [0.30, 0.62, 0.451] }}\n\
             mu = 0.5\n\
             [[obstacles]]\nname = \"table\"\nbox = [1.0, 0.7, 0.45]\n\
             pose = {{ position = [0.30, 0.65, 0.225] }}\n\
             [settings.search]\nmax_candidates = 4\nmax_triples = 2\nmax_planes = 2\n\
             [settings.feasibility]\nmax_iterations = 100\n",
            urdf.display().to_string()
        ),
    )
    .unwrap();
    let tpl = Arc::new(SceneTemplate::load(&tpl).unwrap());
    objects
        .iter()
        .map(|o| {
            BatchItem::object(
                tpl.clone(),
                ObjectItemSpec {
                    id: None,
                    mesh: dir.join(format!("{}.obj", o.name)),
                    pose: None,
                    mu: None,
                    faces: None,
                },
            )
        })
        .collect()
}

fn bench_batch(c: &mut Criterion) {
    let items = items();
    let mut summary = BatchSummary::default();
    let start = std::time::Instant::now();
    for o in plan_all(&items, Some(1)).unwrap() {
        summary.add(&o);
    }
    summary.wall_s = start.elapsed().as_secs_f64();
    eprintln!("batch of {COUNT}, 1 thread: {summary}");
    let mut g = c.benchmark_group("batch_24_objects");
    g.sample_size(10);
    g.throughput(Throughput::Elements(COUNT as u64));
    for jobs in [1usize, 2] {
        g.bench_function(format!("jobs_{jobs}"), |b| {
            b.iter(|| black_box(plan_all(&items, Some(jobs)).unwrap()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench_batch);
criterion_main!(benches);
