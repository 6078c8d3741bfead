//! `grasp dataset`: the grasp sets of many objects as a resumable dataset directory
//! (`grasps.jsonl`, `objects.jsonl`, `grasps.parquet`; see `grasp_plan::dataset`).

use std::path::PathBuf;

use anyhow::Context;
use grasp_plan::batch::{self, BatchOptions};
use grasp_plan::dataset;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Arguments of `grasp dataset`.
#[derive(Debug, clap::Args)]
pub struct DatasetArgs {
    /// Manifest, as for `grasp batch` (scenes, or object meshes with a scene template, or a
    /// directory of meshes with --template).
    pub manifest: PathBuf,
    /// Dataset directory (created): grasps.jsonl, objects.jsonl, grasps.parquet.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Grasps wanted per object (distinct, feasible, verified; `settings.grasp_set`'s rule).
    #[arg(long, value_name = "K", default_value_t = 10)]
    pub grasps_per_object: usize,
    /// Keep the objects already summarised in --out and plan only the others.
    #[arg(long)]
    pub resume: bool,
    /// Also check every grasp in a rigid-body simulation (default physics settings).
    #[arg(long)]
    pub verify: bool,
    /// Worker threads (default: one per core).
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Scene template for mesh items (overrides the manifest's `template`).
    #[arg(long, value_name = "SCENE")]
    pub template: Option<PathBuf>,
    /// Plan at most N of the pending objects (manifest order), then stop as if interrupted.
    #[arg(long, value_name = "N")]
    pub limit: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    pub no_progress: bool,
}

impl DatasetArgs {
    /// Runs the subcommand.
    pub fn run(self) -> anyhow::Result<()> {
        if self.grasps_per_object == 0 {
            anyhow::bail!("--grasps-per-object must be at least 1");
        }
        let items = batch::load_manifest(&self.manifest, self.template.as_deref())
            .context("cannot read the manifest")?;
        let bar = if self.no_progress {
            ProgressBar::hidden()
        } else {
            ProgressBar::with_draw_target(Some(items.len() as u64), ProgressDrawTarget::stderr())
        };
        bar.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} objects, {msg} [{elapsed_precise}]")
                .expect("valid template"),
        );
        let options = BatchOptions {
            verify: self
                .verify
                .then(grasp_plan::physics::PhysicsSettings::default),
            grasps: Some(self.grasps_per_object),
        };
        let mut grasps = 0;
        let summary = dataset::build_dataset(
            &items,
            &self.out,
            &options,
            self.jobs,
            self.resume,
            self.limit,
            |object| {
                grasps += object.grasps;
                if object.status.is_none() {
                    bar.suspend(|| {
                        eprintln!(
                            "object {}: {}",
                            object.object,
                            object.reason.as_deref().unwrap_or("")
                        )
                    });
                }
                bar.set_message(format!("{grasps} grasps"));
                bar.inc(1);
            },
        )?;
        bar.finish_and_clear();
        println!("{summary}");
        Ok(())
    }
}
