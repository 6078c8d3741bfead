//! The error type of `grasp-core`: input that is wrong. Outcomes such as "no stable grasp
//! for this triple" are results, never errors.

/// Everything that can be wrong with the input to `grasp-core`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A coordinate or parameter is NaN or infinite.
    #[error("{what} is not finite")]
    NotFinite {
        /// Which value (e.g. `vertex 3`, `mu`).
        what: String,
    },
    /// A parameter or setting is outside its valid range (quality module).
    #[error("{name}: {reason}")]
    InvalidParameter {
        /// Which parameter or setting field (e.g. `mu`, `QualitySettings::cone_edges`,
        /// `contacts[2].normal`).
        name: String,
        /// Why it is invalid.
        reason: String,
    },
}
