//! `grasp dataset`: the grasp sets of many objects as a resumable dataset directory
//! (`grasps.jsonl`, `objects.jsonl`, `grasps.parquet`; see `grasp_plan::dataset`).

use std::path::PathBuf;

use grasp_plan::dataset;

use crate::batch_cmd::ManifestArgs;

/// Arguments of `grasp dataset`.
#[derive(Debug, clap::Args)]
pub struct DatasetArgs {
    /// The manifest (as for `grasp batch`) and how it is planned; --resume keeps the
    /// objects already summarised in --out.
    #[command(flatten)]
    pub run: ManifestArgs,
    /// Dataset directory (created): grasps.jsonl, objects.jsonl, grasps.parquet.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Grasps wanted per object (distinct, feasible, verified; `settings.grasp_set`'s rule).
    #[arg(long, value_name = "K", default_value_t = 10)]
    pub grasps_per_object: usize,
}

impl DatasetArgs {
    /// Runs the subcommand.
    pub fn run(self) -> anyhow::Result<()> {
        if self.grasps_per_object == 0 {
            anyhow::bail!("--grasps-per-object must be at least 1");
        }
        let items = self.run.items()?;
        let bar = self.run.progress_bar(
            items.len(),
            "{bar:40} {pos}/{len} objects, {msg} [{elapsed_precise}]",
        );
        let options = self.run.options(Some(self.grasps_per_object));
        let mut grasps = 0;
        let summary = dataset::build_dataset(
            &items,
            &self.out,
            &options,
            self.run.jobs,
            self.run.resume,
            self.run.limit,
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
