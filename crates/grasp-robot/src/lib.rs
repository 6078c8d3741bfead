//! Robot model for grasp-rs.
