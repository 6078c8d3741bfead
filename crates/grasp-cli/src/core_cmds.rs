//! Subcommands over `grasp-core`: `faces`, `stability`, `rank`.

/// Arguments of `grasp faces`.
#[derive(Debug, clap::Args)]
pub struct FacesArgs {}
impl FacesArgs {
    pub fn run(self) -> anyhow::Result<()> {
        anyhow::bail!("not yet implemented")
    }
}
/// Arguments of `grasp stability`.
#[derive(Debug, clap::Args)]
pub struct StabilityArgs {}
impl StabilityArgs {
    pub fn run(self) -> anyhow::Result<()> {
        anyhow::bail!("not yet implemented")
    }
}
/// Arguments of `grasp rank`.
#[derive(Debug, clap::Args)]
pub struct RankArgs {}
impl RankArgs {
    pub fn run(self) -> anyhow::Result<()> {
        anyhow::bail!("not yet implemented")
    }
}
