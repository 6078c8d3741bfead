//! `grasp verify REPORT.json`: the physics check of a planned grasp (issue 9), without
//! re-planning — the report's stability contacts and the scene it names.

use std::path::PathBuf;

use anyhow::Context;
use grasp_core::StableGrasp;
use grasp_plan::Scene;
use grasp_plan::physics::{
    PhysicsContact, PhysicsSettings, PhysicsVerification, SimRecording, verify_physics,
    verify_physics_recorded,
};
use serde::Deserialize;

/// Arguments of `grasp verify`.
#[derive(Debug, clap::Args)]
pub struct VerifyArgs {
    /// A report written by `grasp plan --json`.
    pub report: PathBuf,
    /// Write the report with a `physics` object added here (`-` for standard output).
    #[arg(long, value_name = "PATH|-")]
    pub json: Option<String>,
    /// Append the simulation (50 Hz) to this existing MCAP (e.g. the plan's recording).
    #[arg(long, value_name = "PATH")]
    pub mcap: Option<PathBuf>,
    /// Simulated friction as a multiple of the planned μ (default 1).
    #[arg(long, value_name = "X")]
    pub friction_scale: Option<f64>,
}

impl VerifyArgs {
    /// Runs the command: fails (non-zero exit) on invalid input, not on a failed check.
    pub fn run(self) -> anyhow::Result<()> {
        let text = std::fs::read_to_string(&self.report)
            .with_context(|| format!("reading {}", self.report.display()))?;
        let mut report: serde_json::Value = serde_json::from_str(&text)
            .with_context(|| format!("parsing {}", self.report.display()))?;
        let scene_name = report["scene"]["file"]
            .as_str()
            .context("the report has no `scene.file`")?
            .to_owned();
        let scene = if scene_name.starts_with("builtin:") {
            Scene::builtin_default()?
        } else {
            Scene::load(&scene_name).with_context(|| format!("loading the scene {scene_name}"))?
        };
        let mut settings = PhysicsSettings::default();
        if let Some(x) = self.friction_scale {
            settings.friction_scale = x;
        }
        let grasp = stability_of(&report)?;
        let v = match &self.mcap {
            Some(path) => {
                let (v, rec) = physics_recorded(&scene, &grasp, &settings)?;
                let stats = grasp_plan::record::append_simulation(path, &scene.object, &rec, &v)?;
                eprintln!(
                    "appended the simulation to {} ({} messages on /physics/*)",
                    path.display(),
                    stats.messages
                );
                v
            }
            None => physics_of(&scene, &grasp, &settings)?,
        };
        eprintln!(
            "physics  {} ({} {})",
            v.summary(),
            v.engine,
            v.engine_version
        );
        insert_physics(&mut report, &v)?;
        write_json(self.json.as_deref(), &report)
    }
}

/// The report's `stability` object as a grasp: an error when it is `null` (no stable
/// grasp) or not a stable grasp of the JSON contract.
pub fn stability_of(report: &serde_json::Value) -> anyhow::Result<StableGrasp> {
    let stability = &report["stability"];
    anyhow::ensure!(
        !stability.is_null(),
        "the report has no stable grasp to verify"
    );
    StableGrasp::deserialize(stability).context("the report's `stability` is not a stable grasp")
}

/// The physics check of the report's stable grasp in `scene`.
pub fn physics_of(
    scene: &Scene,
    grasp: &StableGrasp,
    settings: &PhysicsSettings,
) -> anyhow::Result<PhysicsVerification> {
    Ok(verify_physics(
        &scene.object,
        &PhysicsContact::from_grasp(grasp),
        grasp.mu,
        scene.tip_radius(),
        settings,
    )?)
}

/// [`physics_of`] that also records the simulation at [`SIM_RATE_HZ`] for the MCAP.
pub fn physics_recorded(
    scene: &Scene,
    grasp: &StableGrasp,
    settings: &PhysicsSettings,
) -> anyhow::Result<(PhysicsVerification, SimRecording)> {
    Ok(verify_physics_recorded(
        &scene.object,
        &PhysicsContact::from_grasp(grasp),
        grasp.mu,
        scene.tip_radius(),
        settings,
        SIM_RATE_HZ,
    )?)
}

/// Sampling rate of the simulation in the MCAP (Hz).
pub const SIM_RATE_HZ: f64 = 50.0;

/// Adds `v` as `"physics"` to a report object.
pub fn insert_physics(
    report: &mut serde_json::Value,
    v: &PhysicsVerification,
) -> anyhow::Result<()> {
    let obj = report
        .as_object_mut()
        .context("the report is not a JSON object")?;
    obj.insert("physics".into(), serde_json::to_value(v)?);
    Ok(())
}

/// Writes pretty JSON to `target` (`-`: standard output; `None`: nothing).
pub fn write_json(target: Option<&str>, value: &serde_json::Value) -> anyhow::Result<()> {
    let Some(target) = target else { return Ok(()) };
    write_text(target, &serde_json::to_string_pretty(value)?)
}

/// Writes `text` to `target` (`-`: standard output), atomically for files.
pub fn write_text(target: &str, text: &str) -> anyhow::Result<()> {
    if target == "-" {
        println!("{text}");
    } else {
        grasp_plan::io::write_atomic(std::path::Path::new(target), format!("{text}\n").as_bytes())
            .with_context(|| format!("writing the report to {target}"))?;
    }
    Ok(())
}
