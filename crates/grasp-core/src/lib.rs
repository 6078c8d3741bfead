//! Grasp stability for three hard-finger contacts on a polyhedron — §3 of
//! N. S. Pollard and T. Lozano-Pérez, *Grasp Stability and Feasibility for an Arm with an
//! Articulated Hand*, MIT AI Lab, 1990.
//!
//! No robot knowledge lives here: polyhedra, effective friction, the grasp plane, the focus
//! point, contact segments and points, and grasp quality.

pub mod error;
pub mod quality;

pub use error::Error;

/// The one scalar type of grasp-rs.
pub type Real = f64;
