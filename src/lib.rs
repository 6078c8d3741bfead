//! grasp-rs facade.
pub use grasp_core;
pub use grasp_robot;
