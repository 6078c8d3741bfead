//! The stability planner of §3, one file per stage:
//!
//! * [`settings`] — [`StabilitySettings`], validated by every entry point;
//! * `orientation` — the candidate plane orientations of a triple (§3.1.1,
//!   see `docs/design.md` §2.4) and a margin bound per orientation;
//! * `offset` — the plane offset (§3.1.2, see `docs/design.md` §2.5): the offset LP, the
//!   regions method's breakpoint search, the 1-D search for non-convex faces and the
//!   common tie-break;
//! * `triple` — one face triple end to end: offset, focus (§3.2), contacts (§3.3–3.4)
//!   and quality;
//! * `rank` — the ranking of all triples of an object (and the exhaustive reference);
//! * `search` — its best-first branch-and-bound over faces and triples;
//! * `regions` — contact regions cut by [`ContactClip`]s (before the edge-margin inset);
//! * [`outcome`] — the typed results ([`StableGrasp`], [`StabilityOutcome`]) and their
//!   JSON contract (serde).
//!
//! Entry points: one face triple ([`stable_grasp`]), one fixed plane orientation
//! ([`grasp_for_orientation`]), the candidate orientations ([`candidate_orientations`])
//! and the ranking of all triples of an object ([`rank_triples`]).
//!
//! "No stable grasp" (μ' = 0 on a face, the plane misses a face, margin ≤ 0, no
//! equilibrium) is a [`StabilityOutcome::NoStableGrasp`] result; `Err` is for wrong input.

mod chords;
mod offset;
mod orientation;
pub mod outcome;
mod pairs;
mod rank;
mod regions;
mod search;
pub mod settings;
mod slices;
mod triple;
mod triple_geometry;

pub use orientation::candidate_orientations;
pub use outcome::{
    CandidateOrientation, Contact, GraspPlane, GraspQuality, NoGraspReason, OrientationSource,
    SCHEMA_VERSION, StabilityOutcome, StableGrasp,
};
pub use pairs::{pair_conditions_hold, pair_margin_bound};
pub use rank::{rank_triples_exhaustive, triple_filter};
pub use regions::{ContactClip, clip_contact_polygon, edge_margin_across};
pub use search::{rank_triples, rank_triples_with_progress};
pub use settings::StabilitySettings;
pub use triple::{grasp_for_orientation, grasp_quality, stable_grasp};

/// Shapes the unit tests of the stages share.
#[cfg(test)]
pub(crate) mod test_shapes {
    use crate::{MeshSettings, Polyhedron};
    use nalgebra::Point3;
    use rand::{Rng, SeedableRng, rngs::StdRng};

    /// The convex hull of 14 random points in an 10 × 6 × 8 cm box (seeded).
    pub(crate) fn random_hull(seed: u64) -> Polyhedron {
        let mut rng = StdRng::seed_from_u64(seed);
        let pts: Vec<Point3<f64>> = (0..14)
            .map(|_| {
                Point3::new(
                    rng.random_range(-0.05..0.05),
                    rng.random_range(-0.03..0.03),
                    rng.random_range(-0.04..0.04),
                )
            })
            .collect();
        Polyhedron::convex_hull(&pts, &MeshSettings::default()).unwrap()
    }
}
