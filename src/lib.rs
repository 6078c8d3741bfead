//! grasp-rs: a grasp planner for an arm with an articulated three-fingered hand, after
//! Pollard & Lozano-Pérez, *Grasp Stability and Feasibility for an Arm with an Articulated
//! Hand* (MIT AI Lab, 1990).
//!
//! This facade re-exports the crates of the pipeline:
//! * [`grasp_core`] — polyhedra and grasp stability (§3);
//! * [`grasp_robot`] — the robot model: kinematics, IK, collision;
//! * [`grasp_plan`] — scenes, feasibility (§4) and reports; the embedding entry point is
//!   [`grasp_plan::plan()`]:
//!
//! ```
//! let scene = grasp_rs::grasp_plan::Scene::builtin_default()?;
//! let plan = grasp_rs::grasp_plan::plan(&scene)?;
//! assert_eq!(plan.report.status, grasp_rs::grasp_plan::PlanStatus::Feasible);
//! # Ok::<(), grasp_rs::grasp_plan::PlanError>(())
//! ```
pub use grasp_core;
pub use grasp_plan;
pub use grasp_robot;

/// The README's Rust examples, compiled as doctests.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
