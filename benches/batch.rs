//! Batch throughput: a generated object set (24 objects: convex, box, prism) planned in a
//! table scene with `grasp_plan::batch::plan_all` on 1 and 2 threads. Criterion's
//! throughput is items/s; the feasible fraction (printed once) turns it into grasps/s,
//! and the per-item time distribution of one 1-thread run is printed as well.
#![allow(missing_docs)] // criterion_group! generates undocumented items

use std::hint::black_box;
use std::sync::Arc;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use grasp_rs::grasp_plan::batch::{
    BatchItem, BatchSummary, ObjectItemSpec, SceneTemplate, plan_all,
};
use grasp_rs::grasp_plan::objects::{generate_objects, write_object_set};
use grasp_testkit::{ScratchDir, table_template_toml};

const COUNT: usize = 24;

/// The object set written into a scratch directory (kept alive by the caller while the
/// items are planned) and one batch item per object.
fn items() -> (ScratchDir, Vec<BatchItem>) {
    let dir = ScratchDir::new("bench-batch");
    let objects = generate_objects(COUNT, 5).unwrap();
    write_object_set(&dir, &objects).unwrap();
    let tpl = dir.join("template.toml");
    std::fs::write(&tpl, table_template_toml()).unwrap();
    let tpl = Arc::new(SceneTemplate::load(&tpl).unwrap());
    let items = objects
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
        .collect();
    (dir, items)
}

fn bench_batch(c: &mut Criterion) {
    let (_dir, items) = items();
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
