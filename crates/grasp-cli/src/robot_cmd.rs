//! Subcommand over `grasp-robot`: `robot`.

/// Arguments of `grasp robot`.
#[derive(Debug, clap::Args)]
pub struct RobotArgs {}
impl RobotArgs {
    pub fn run(self) -> anyhow::Result<()> {
        anyhow::bail!("not yet implemented")
    }
}
