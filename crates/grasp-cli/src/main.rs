//! `grasp` — the command-line tool of grasp-rs.
//!
//! Every subcommand lives in its own module and exposes a clap `Args` struct with a
//! `run(self) -> anyhow::Result<()>` method. Errors end the process with a non-zero exit
//! and a one-line cause.

use clap::{Parser, Subcommand};

mod batch_cmd;
mod core_cmds;
mod plan_cmd;
mod replay_cmd;
mod robot_cmd;
mod verify_cmd;

/// Grasp stability and feasibility planner (Pollard & Lozano-Pérez 1990).
#[derive(Debug, Parser)]
#[command(name = "grasp", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// List the merged planar faces of a mesh: index, normal, area, centroid.
    Faces(core_cmds::FacesArgs),
    /// Find the stable grasp (§3) for one face triple.
    Stability(core_cmds::StabilityArgs),
    /// Rank the face triples of an object by stability margin.
    Rank(core_cmds::RankArgs),
    /// Plan a stable, feasible grasp for a scene (default: the built-in §4.4 example).
    Plan(plan_cmd::PlanArgs),
    /// Inspect a robot URDF: joints, limits, links and fingertip positions.
    Robot(robot_cmd::RobotArgs),
    /// Summarise an MCAP recording: channels, schemas, message counts, attachments,
    /// metadata and the final metrics.
    ReplaySummary(replay_cmd::ReplaySummaryArgs),
    /// Plan many scenes or object meshes in parallel into a resumable JSON Lines file.
    Batch(batch_cmd::BatchArgs),
    /// Write a seeded set of benchmark objects (convex polyhedra, boxes, prisms) as OBJ.
    GenerateObjects(batch_cmd::GenerateObjectsArgs),
    /// Check a planned grasp in a rigid-body simulation (rapier) under disturbances.
    Verify(verify_cmd::VerifyArgs),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Faces(args) => args.run(),
        Command::Stability(args) => args.run(),
        Command::Rank(args) => args.run(),
        Command::Plan(args) => args.run(),
        Command::Robot(args) => args.run(),
        Command::ReplaySummary(args) => args.run(),
        Command::Batch(args) => args.run(),
        Command::GenerateObjects(args) => args.run(),
        Command::Verify(args) => args.run(),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(err) => {
            // One line: the chain of causes joined by ": ".
            let line = err
                .chain()
                .map(|c| c.to_string())
                .collect::<Vec<_>>()
                .join(": ");
            eprintln!("error: {line}");
            std::process::ExitCode::FAILURE
        }
    }
}
