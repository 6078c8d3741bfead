//! Entry points of the stability planner (design §2): one face triple
//! ([`stable_grasp`]), one fixed plane orientation ([`grasp_for_orientation`]), the
//! candidate orientations ([`candidate_orientations`]) and the ranking of all triples of
//! an object ([`rank_triples`]).
//!
//! "No stable grasp" (μ' = 0 on a face, the plane misses a face, margin ≤ 0, no
//! equilibrium) is a [`StabilityOutcome::NoStableGrasp`] result; `Err` is for wrong input.

// `!(x > 0.0)` is deliberate: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::Error;
use crate::contacts::{contact_segments, equilibrium_forces, repair_contacts};
use crate::focus::{
    ContactEdge2, FocusMethod, FocusResult, FocusSettings, FocusStatus, focus_point,
    regions_optimum,
};
use crate::friction::{critical_sine, effective_friction};
use crate::lp::Problem;
use crate::plane::{
    PlaneFrame, RankCase, classify_rank, edge_frame, face_chords, leeway, leeway_interval_about,
    max_min_orientation, natural_orientation, offset_interval,
};
use crate::polyhedron::Polyhedron;
use crate::quality::{QualityContact, QualitySettings, epsilon_l1, gravity_wrench, min_grip_force};
use nalgebra::{Point2, Point3, Vector2, Vector3};
use serde::Serialize;

/// Version of the JSON contract written by [`StableGrasp::to_json_value`].
pub const SCHEMA_VERSION: u32 = 1;

/// Settings of the stability planner. Plain data with documented defaults; validated by
/// every entry point.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilitySettings {
    /// Focus-point method (default: [`FocusMethod::Lp`]).
    pub method: FocusMethod,
    /// Focus solver settings (default: [`FocusSettings::default`]).
    pub focus: FocusSettings,
    /// Rank classification tolerance, a sine (default: 1e-6; see [`classify_rank`]).
    pub rank_tolerance: f64,
    /// Also try the plane maximising the smallest μ' when it differs from the natural one
    /// (default: true; beyond the paper, design §2.3).
    pub include_max_min: bool,
    /// Rank 1: number of family members m(ψ), ψ = kπ/K, tried (default: 6, ≥ 1).
    pub family_samples: usize,
    /// Ranks 2–3: extra candidates rotated about each distinct chord direction by these
    /// fractions of the leeway, both ways (default: `[0.5]`; empty = natural only).
    pub leeway_fractions: Vec<f64>,
    /// Largest rotation (rad) sampled when the leeway is larger or unlimited
    /// (default: π/4).
    pub leeway_cap: f64,
    /// Samples of the 1-D offset search used when a face is non-convex (default: 16, ≥ 2);
    /// the best is refined by golden-section search. Convex faces need none: the LP
    /// optimises d exactly and the regions method searches it over breakpoint intervals.
    pub offset_samples: usize,
    /// A grasp needs margin > `min_margin` × the object's max radius (default: 1e-9).
    pub min_margin: f64,
    /// The segment centres are kept when every normalised equilibrium force (Σ = 1) is at
    /// least this; otherwise the repair LP runs (default: 1e-3, in [0, 1/3)).
    pub min_force_fraction: f64,
    /// Compute ε and the minimum grip force (default: true).
    pub compute_quality: bool,
    /// Settings of the quality measures (default: [`QualitySettings::default`]).
    pub quality: QualitySettings,
    /// Gravity (m/s², world frame) for the minimum grip force (default: (0, 0, −9.81)).
    pub gravity: Vector3<f64>,
    /// Object mass (kg) for the minimum grip force (default: 1).
    pub mass: f64,
    /// Ranking: margins closer than this × max radius are ties, decided by ε, then by
    /// face indices (default: 1e-9).
    pub margin_tie_tolerance: f64,
    /// [`rank_triples`] refuses objects with more faces than this with
    /// [`Error::TooManyFaces`] (default: 256, ≥ 3). Ranking is cubic in the face count:
    /// 256 faces are C(256, 3) ≈ 2.8 × 10⁶ triples, a few seconds on two cores.
    pub max_rank_faces: usize,
}

impl Default for StabilitySettings {
    fn default() -> Self {
        Self {
            method: FocusMethod::Lp,
            focus: FocusSettings::default(),
            rank_tolerance: 1e-6,
            include_max_min: true,
            family_samples: 6,
            leeway_fractions: vec![0.5],
            leeway_cap: std::f64::consts::FRAC_PI_4,
            offset_samples: 16,
            min_margin: 1e-9,
            min_force_fraction: 1e-3,
            compute_quality: true,
            quality: QualitySettings::default(),
            gravity: Vector3::new(0.0, 0.0, -9.81),
            mass: 1.0,
            margin_tie_tolerance: 1e-9,
            max_rank_faces: 256,
        }
    }
}

impl StabilitySettings {
    /// These settings with another focus method.
    pub fn with_method(mut self, method: FocusMethod) -> Self {
        self.method = method;
        self
    }
    /// These settings without the quality measures.
    pub fn without_quality(mut self) -> Self {
        self.compute_quality = false;
        self
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |field: &str, reason: String| Error::InvalidSetting {
            field: format!("StabilitySettings::{field}"),
            reason,
        };
        self.focus.validate()?;
        if !(self.rank_tolerance > 0.0 && self.rank_tolerance < 0.1) {
            return Err(bad(
                "rank_tolerance",
                format!("{} not in (0, 0.1)", self.rank_tolerance),
            ));
        }
        if self.family_samples == 0 {
            return Err(bad("family_samples", "must be ≥ 1".into()));
        }
        if let Some(f) = self
            .leeway_fractions
            .iter()
            .find(|f| !(**f > 0.0 && **f < 1.0))
        {
            return Err(bad("leeway_fractions", format!("{f} not in (0, 1)")));
        }
        if !(self.leeway_cap > 0.0 && self.leeway_cap <= std::f64::consts::FRAC_PI_2) {
            return Err(bad(
                "leeway_cap",
                format!("{} not in (0, π/2]", self.leeway_cap),
            ));
        }
        if self.offset_samples < 2 {
            return Err(bad("offset_samples", "must be ≥ 2".into()));
        }
        if !(self.min_margin >= 0.0 && self.min_margin < 1.0) {
            return Err(bad(
                "min_margin",
                format!("{} not in [0, 1)", self.min_margin),
            ));
        }
        if !(self.min_force_fraction >= 0.0 && self.min_force_fraction < 1.0 / 3.0) {
            return Err(bad(
                "min_force_fraction",
                format!("{} not in [0, 1/3)", self.min_force_fraction),
            ));
        }
        if !self.gravity.iter().all(|g| g.is_finite()) {
            return Err(bad("gravity", "not finite".into()));
        }
        if !(self.mass > 0.0 && self.mass.is_finite()) {
            return Err(bad("mass", format!("{} is not positive", self.mass)));
        }
        if !(self.margin_tie_tolerance >= 0.0 && self.margin_tie_tolerance < 1e-3) {
            return Err(bad(
                "margin_tie_tolerance",
                format!("{} not in [0, 1e-3)", self.margin_tie_tolerance),
            ));
        }
        if self.max_rank_faces < 3 {
            return Err(bad("max_rank_faces", "must be ≥ 3".into()));
        }
        Ok(())
    }
}

/// Where a candidate plane orientation comes from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum OrientationSource {
    /// The natural orientation of §3.1.1 (rank 1: the family representative).
    Natural,
    /// The plane maximising the smallest μ' (beyond the paper).
    MaxMinFriction,
    /// Rank 1: family member m(ψ) = m₀ cos ψ + (n × m₀) sin ψ.
    Family {
        /// ψ (rad).
        angle: f64,
    },
    /// The natural orientation rotated about an in-plane axis inside its leeway.
    Leeway {
        /// The in-plane axis α.
        axis: [f64; 3],
        /// Rotation φ (rad).
        angle: f64,
    },
    /// Given by the caller ([`grasp_for_orientation`]).
    Given,
}

/// A candidate grasp-plane orientation with its leeway (design §2.4).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CandidateOrientation {
    /// Unit plane normal **m**.
    pub normal: Vector3<f64>,
    /// Where it comes from.
    pub source: OrientationSource,
    /// Rank case of the triple.
    pub rank: RankCase,
    /// μ'ᵢ of the three faces.
    pub effective_mu: [f64; 3],
    /// Leeway over all in-plane axes, atan μ − maxᵢ θᵢ (rad, [`leeway`]).
    pub leeway: f64,
}

/// Why a triple (or orientation) has no stable grasp.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum NoGraspReason {
    /// μ' = 0 on this face in the given plane.
    ZeroEffectiveFriction {
        /// Face index.
        face: usize,
    },
    /// No candidate orientation gives μ' > 0 on all three faces (rank 3: tan(asin c) ≥ μ).
    NoAdmissibleOrientation,
    /// No plane of this orientation cuts all three faces.
    PlaneMissesFaces,
    /// The best stability margin is not positive.
    NonPositiveMargin {
        /// The margin (m).
        margin: f64,
    },
    /// No contact points inside the segments put the focus inside their triangle.
    NoEquilibrium,
    /// The 3-D friction cones lie in one open half-space (necessary-condition filter).
    ConesInHalfSpace,
    /// An LP did not converge.
    SolverFailed,
}

impl NoGraspReason {
    /// Stable snake-case code.
    pub fn code(&self) -> &'static str {
        match self {
            Self::ZeroEffectiveFriction { .. } => "zero_effective_friction",
            Self::NoAdmissibleOrientation => "no_admissible_orientation",
            Self::PlaneMissesFaces => "plane_misses_faces",
            Self::NonPositiveMargin { .. } => "non_positive_margin",
            Self::NoEquilibrium => "no_equilibrium",
            Self::ConesInHalfSpace => "cones_in_half_space",
            Self::SolverFailed => "solver_failed",
        }
    }
    /// How far the pipeline got (to report the most informative failure).
    fn stage(&self) -> u8 {
        match self {
            Self::ConesInHalfSpace | Self::NoAdmissibleOrientation => 0,
            Self::ZeroEffectiveFriction { .. } => 1,
            Self::PlaneMissesFaces => 2,
            Self::SolverFailed => 3,
            Self::NonPositiveMargin { .. } => 4,
            Self::NoEquilibrium => 5,
        }
    }
}

impl std::fmt::Display for NoGraspReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::ZeroEffectiveFriction { face } => {
                write!(
                    f,
                    "effective friction is 0 on face {face} (plane too steep to it)"
                )
            }
            Self::NoAdmissibleOrientation => {
                write!(
                    f,
                    "no plane orientation gives positive effective friction on all three faces"
                )
            }
            Self::PlaneMissesFaces => write!(f, "no plane of the orientation cuts all three faces"),
            Self::NonPositiveMargin { margin } => {
                write!(f, "stability margin {margin:e} m is not positive")
            }
            Self::NoEquilibrium => {
                write!(
                    f,
                    "no contact points in the segments put the focus inside their triangle"
                )
            }
            Self::ConesInHalfSpace => {
                write!(f, "the three friction cones lie in one open half-space")
            }
            Self::SolverFailed => write!(f, "the LP solver did not converge"),
        }
    }
}

/// The grasp plane of a stable grasp.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspPlane {
    /// Unit normal **m**.
    pub normal: Vector3<f64>,
    /// Offset d: the plane is **m**·x = d (m).
    pub offset: f64,
    /// Offsets cutting all three faces (design §2.5).
    pub offset_interval: [f64; 2],
    /// Rank case of the triple.
    pub rank: RankCase,
    /// In-plane frame (origin d·**m**).
    pub frame: PlaneFrame,
    /// Leeway over all in-plane axes (rad).
    pub leeway: f64,
    /// Where the orientation comes from.
    pub source: OrientationSource,
}

/// One fingertip contact of a stable grasp (world frame).
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// Face index.
    pub face: usize,
    /// Contact point (on the face, in the grasp plane).
    pub point: Point3<f64>,
    /// Outward unit normal of the face.
    pub normal: Vector3<f64>,
    /// Contact segment end points (§3.2).
    pub segment: [Point3<f64>; 2],
    /// Segment length (m).
    pub segment_length: f64,
    /// Effective friction μ' of the edge.
    pub effective_mu: f64,
    /// Unit direction of the contact force, from the point toward the focus.
    pub force_direction: Vector3<f64>,
    /// Equilibrium force magnitude, normalised so the three sum to 1.
    pub force_magnitude: f64,
}

/// Quality figures (design §2.9).
#[derive(Debug, Clone, PartialEq)]
pub struct GraspQuality {
    /// Force-closure certificate.
    pub force_closure: bool,
    /// Ferrari–Canny ε (L1, 8-edge cones).
    pub epsilon_l1: f64,
    /// Minimum total normal grip force against gravity (N), when the SOCP solved.
    pub min_grip_force: Option<f64>,
}

/// A stable grasp: everything of the JSON contract plus the plane frame and leeway.
#[derive(Debug, Clone, PartialEq)]
pub struct StableGrasp {
    /// The three faces.
    pub faces: [usize; 3],
    /// Friction coefficient μ.
    pub mu: f64,
    /// Focus method used.
    pub method: FocusMethod,
    /// The grasp plane.
    pub plane: GraspPlane,
    /// μ'ᵢ of the three faces.
    pub effective_mu: [f64; 3],
    /// Focus point (world).
    pub focus: Point3<f64>,
    /// Stability margin: the smallest contact segment (m).
    pub margin: f64,
    /// The three contacts, in the order of `faces`.
    pub contacts: [Contact; 3],
    /// Quality figures (`None` when not computed).
    pub quality: Option<GraspQuality>,
}

/// Result of the planner for one triple or orientation.
#[derive(Debug, Clone, PartialEq)]
pub enum StabilityOutcome {
    /// A stable grasp.
    Stable(Box<StableGrasp>),
    /// No stable grasp, with the reason.
    NoStableGrasp {
        /// The faces asked for.
        faces: [usize; 3],
        /// μ.
        mu: f64,
        /// Why.
        reason: NoGraspReason,
    },
}

impl StabilityOutcome {
    /// The grasp, if stable.
    pub fn grasp(&self) -> Option<&StableGrasp> {
        match self {
            Self::Stable(g) => Some(g),
            Self::NoStableGrasp { .. } => None,
        }
    }
    /// The grasp, if stable.
    pub fn into_grasp(self) -> Option<StableGrasp> {
        match self {
            Self::Stable(g) => Some(*g),
            Self::NoStableGrasp { .. } => None,
        }
    }
    /// The JSON contract value (see [`StableGrasp::to_json_value`]); a failure is
    /// `{schema_version, status: "no_stable_grasp", reason, reason_code, faces, mu}`.
    pub fn to_json_value(&self) -> serde_json::Value {
        match self {
            Self::Stable(g) => g.to_json_value(),
            Self::NoStableGrasp { faces, mu, reason } => serde_json::json!({
                "schema_version": SCHEMA_VERSION,
                "status": "no_stable_grasp",
                "reason": reason.to_string(),
                "reason_code": reason.code(),
                "faces": faces,
                "mu": mu,
            }),
        }
    }
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}
fn parr(p: &Point3<f64>) -> [f64; 3] {
    [p.x, p.y, p.z]
}

impl StableGrasp {
    /// The JSON contract of issue 2 (object frame = world frame, metres):
    /// `schema_version`, `status` = `"stable"`, `faces`, `mu`, `plane` {`normal`, `offset`,
    /// `offset_interval`, `rank`, `e1`, `e2`, `leeway`, `source`}, `effective_mu`, `focus`,
    /// `margin`, `contacts` [{`face`, `point`, `normal`, `segment`, `segment_length`,
    /// `effective_mu`, `force_direction`, `force_magnitude`}], `quality` {`epsilon_l1`,
    /// `min_grip_force`, `force_closure`} (nulls when not computed), `method`.
    pub fn to_json_value(&self) -> serde_json::Value {
        let contacts: Vec<serde_json::Value> = self
            .contacts
            .iter()
            .map(|c| {
                serde_json::json!({
                    "face": c.face,
                    "point": parr(&c.point),
                    "normal": arr(&c.normal),
                    "segment": [parr(&c.segment[0]), parr(&c.segment[1])],
                    "segment_length": c.segment_length,
                    "effective_mu": c.effective_mu,
                    "force_direction": arr(&c.force_direction),
                    "force_magnitude": c.force_magnitude,
                })
            })
            .collect();
        let quality = match &self.quality {
            Some(q) => serde_json::json!({
                "epsilon_l1": q.epsilon_l1,
                "min_grip_force": q.min_grip_force,
                "force_closure": q.force_closure,
            }),
            None => {
                serde_json::json!({ "epsilon_l1": null, "min_grip_force": null, "force_closure": null })
            }
        };
        let p = &self.plane;
        serde_json::json!({
            "schema_version": SCHEMA_VERSION,
            "status": "stable",
            "faces": self.faces,
            "mu": self.mu,
            "method": match self.method { FocusMethod::Lp => "lp", FocusMethod::Regions => "regions" },
            "plane": {
                "normal": arr(&p.normal),
                "offset": p.offset,
                "offset_interval": p.offset_interval,
                "rank": p.rank,
                "e1": arr(&p.frame.e1),
                "e2": arr(&p.frame.e2),
                "leeway": p.leeway,
                "source": p.source,
            },
            "effective_mu": self.effective_mu,
            "focus": parr(&self.focus),
            "margin": self.margin,
            "contacts": contacts,
            "quality": quality,
        })
    }
}

impl Serialize for StableGrasp {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.to_json_value().serialize(s)
    }
}

impl Serialize for StabilityOutcome {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.to_json_value().serialize(s)
    }
}

/// The validated geometry of one triple.
struct Triple<'a> {
    poly: &'a Polyhedron,
    faces: [usize; 3],
    normals: [Vector3<f64>; 3],
    mu: f64,
    /// Reference point and scale of the three faces (for scaled LPs and tolerances).
    p0: Point3<f64>,
    scale: f64,
}

fn check_mu(mu: f64) -> Result<(), Error> {
    if !mu.is_finite() {
        return Err(Error::NotFinite { what: "mu".into() });
    }
    if mu <= 0.0 {
        return Err(Error::InvalidParameter {
            name: "mu".into(),
            reason: format!("{mu} is not positive"),
        });
    }
    Ok(())
}

impl<'a> Triple<'a> {
    fn new(poly: &'a Polyhedron, faces: [usize; 3], mu: f64) -> Result<Self, Error> {
        check_mu(mu)?;
        for (k, &f) in faces.iter().enumerate() {
            if f >= poly.face_count() {
                return Err(Error::InvalidFace {
                    face: f,
                    reason: format!("the object has {} faces", poly.face_count()),
                });
            }
            if faces[..k].contains(&f) {
                return Err(Error::InvalidFace {
                    face: f,
                    reason: "repeated in the triple".into(),
                });
            }
        }
        let normals = faces.map(|f| poly.faces()[f].normal);
        let p0 = Point3::from(
            faces
                .iter()
                .map(|&f| poly.faces()[f].centroid.coords)
                .sum::<Vector3<f64>>()
                / 3.0,
        );
        let scale = faces
            .iter()
            .flat_map(|&f| poly.face_points(f))
            .map(|p| (p - p0).norm())
            .fold(0.0, f64::max);
        Ok(Self {
            poly,
            faces,
            normals,
            mu,
            p0,
            scale,
        })
    }
}

/// The candidate grasp-plane orientations of a triple (design §2.4), best-first by
/// construction: natural orientation (rank 1: the family m(ψ), ψ = kπ/K, starting from
/// the plane through the two most separated face centroids), then — ranks 2–3 — the
/// max–min-μ' plane when different, then rotations of the natural plane about each
/// distinct chord direction **t**ᵢ by the configured fractions of its leeway (both ways,
/// capped). Only admissible orientations (all μ'ᵢ > 0) are listed; empty when none.
pub fn candidate_orientations(
    poly: &Polyhedron,
    faces: [usize; 3],
    mu: f64,
    settings: &StabilitySettings,
) -> Result<Vec<CandidateOrientation>, Error> {
    settings.validate()?;
    let tr = Triple::new(poly, faces, mu)?;
    Ok(candidates(&tr, settings))
}

fn candidates(tr: &Triple, s: &StabilitySettings) -> Vec<CandidateOrientation> {
    let n = &tr.normals;
    let rank = classify_rank(n, s.rank_tolerance);
    let mut out: Vec<CandidateOrientation> = Vec::new();
    let push = |m: Vector3<f64>, source: OrientationSource, out: &mut Vec<CandidateOrientation>| {
        let m = m.normalize();
        let effective_mu = n.map(|ni| effective_friction(&m, &ni, tr.mu));
        if effective_mu.iter().all(|&x| x > 0.0)
            && !out.iter().any(|c| c.normal.dot(&m).abs() > 1.0 - 1e-12)
        {
            out.push(CandidateOrientation {
                normal: m,
                source,
                rank,
                effective_mu,
                leeway: leeway(&m, n, tr.mu),
            });
        }
    };
    if rank == RankCase::One {
        let axis = n[0];
        // The plane containing the axis and the largest centroid separation.
        let c = tr.faces.map(|f| tr.poly.faces()[f].centroid);
        let mut w = Vector3::zeros();
        for (i, j) in [(0, 1), (0, 2), (1, 2)] {
            let v = c[j] - c[i];
            let v = v - axis * axis.dot(&v);
            if v.norm() > w.norm() * (1.0 + 1e-12) {
                w = v;
            }
        }
        let m0 = if w.norm() > 1e-9 * tr.scale {
            axis.cross(&w).normalize()
        } else {
            crate::plane::any_perpendicular(&axis)
        };
        let m1 = axis.cross(&m0);
        for k in 0..s.family_samples {
            let psi = std::f64::consts::PI * k as f64 / s.family_samples as f64;
            let src = if k == 0 {
                OrientationSource::Natural
            } else {
                OrientationSource::Family { angle: psi }
            };
            push(m0 * psi.cos() + m1 * psi.sin(), src, &mut out);
        }
        return out;
    }
    let natural = natural_orientation(n, tr.mu, s.rank_tolerance);
    if let Some(nat) = &natural {
        push(nat.normal, OrientationSource::Natural, &mut out);
    }
    if s.include_max_min {
        let (m, _) = max_min_orientation(n);
        push(m, OrientationSource::MaxMinFriction, &mut out);
    }
    if let Some(nat) = natural {
        let m = nat.normal;
        let mut axes: Vec<Vector3<f64>> = Vec::new();
        for ni in n {
            if let Some((t, _)) = edge_frame(&m, ni)
                && !axes.iter().any(|a| a.dot(&t).abs() > 1.0 - 1e-6)
            {
                axes.push(t);
            }
        }
        for a in axes {
            let (neg, pos) = leeway_interval_about(&m, &a, n, tr.mu);
            let w = a.cross(&m);
            for &f in &s.leeway_fractions {
                for phi in [f * pos.min(s.leeway_cap), -f * neg.min(s.leeway_cap)] {
                    if phi.abs() > 1e-9 {
                        push(
                            m * phi.cos() + w * phi.sin(),
                            OrientationSource::Leeway {
                                axis: arr(&a),
                                angle: phi,
                            },
                            &mut out,
                        );
                    }
                }
            }
        }
    }
    out
}

/// The stable grasp of §3 for one face triple: every candidate orientation
/// ([`candidate_orientations`]) is planned ([`grasp_for_orientation`]) and the one with
/// the largest margin kept (ties: the earlier candidate, i.e. the natural orientation).
///
/// `Err` only for wrong input (face index out of range or repeated, μ ≤ 0 or not finite,
/// invalid settings).
pub fn stable_grasp(
    poly: &Polyhedron,
    faces: [usize; 3],
    mu: f64,
    settings: &StabilitySettings,
) -> Result<StabilityOutcome, Error> {
    settings.validate()?;
    let tr = Triple::new(poly, faces, mu)?;
    let mut out = plan_triple(&tr, settings);
    if let StabilityOutcome::Stable(g) = &mut out
        && settings.compute_quality
    {
        g.quality = Some(grasp_quality(poly, g, settings));
    }
    Ok(out)
}

fn plan_triple(tr: &Triple, s: &StabilitySettings) -> StabilityOutcome {
    let fail = |reason| StabilityOutcome::NoStableGrasp {
        faces: tr.faces,
        mu: tr.mu,
        reason,
    };
    let cands = candidates(tr, s);
    if cands.is_empty() {
        return fail(NoGraspReason::NoAdmissibleOrientation);
    }
    let mut best: Option<StableGrasp> = None;
    let mut worst_reason: Option<NoGraspReason> = None;
    for c in &cands {
        // Skip an orientation whose margin bound cannot beat the best so far (its margin
        // is ≤ the bound, so it would not be `better` below): same result, fewer solves.
        if let Some(b) = &best
            && orientation_bound(tr, &c.normal, s) <= b.margin * (1.0 + 1e-9)
        {
            continue;
        }
        match plan_orientation(tr, &c.normal, c.source, s) {
            Ok(g) => {
                let better = best
                    .as_ref()
                    .is_none_or(|b| g.margin > b.margin * (1.0 + 1e-9));
                if better {
                    best = Some(g);
                }
            }
            Err(r) => {
                if worst_reason.as_ref().is_none_or(|w| r.stage() > w.stage()) {
                    worst_reason = Some(r);
                }
            }
        }
    }
    match best {
        Some(g) => StabilityOutcome::Stable(Box::new(g)),
        None => fail(worst_reason.unwrap_or(NoGraspReason::NoAdmissibleOrientation)),
    }
}

/// The grasp for a fixed plane orientation **m** (normalised here): offset, focus and
/// contacts. The feasibility stage (§4.3) calls this to re-plan for a plane matching the
/// hand; check [`crate::plane::admissible`] first or read the reason.
pub fn grasp_for_orientation(
    poly: &Polyhedron,
    faces: [usize; 3],
    mu: f64,
    m: &Vector3<f64>,
    settings: &StabilitySettings,
) -> Result<StabilityOutcome, Error> {
    settings.validate()?;
    if !m.iter().all(|x| x.is_finite()) {
        return Err(Error::NotFinite {
            what: "plane normal".into(),
        });
    }
    let len = m.norm();
    if !(len > 1e-12) {
        return Err(Error::InvalidParameter {
            name: "plane normal".into(),
            reason: "zero vector".into(),
        });
    }
    let tr = Triple::new(poly, faces, mu)?;
    let m = m / len;
    let mut out = match plan_orientation(&tr, &m, OrientationSource::Given, settings) {
        Ok(g) => StabilityOutcome::Stable(Box::new(g)),
        Err(reason) => StabilityOutcome::NoStableGrasp { faces, mu, reason },
    };
    if let StabilityOutcome::Stable(g) = &mut out
        && settings.compute_quality
    {
        g.quality = Some(grasp_quality(poly, g, settings));
    }
    Ok(out)
}

/// The best focus at offset d over all chord combinations: (result, edges, chord ends 3-D).
struct AtOffset {
    focus: FocusResult,
    edges: [ContactEdge2; 3],
}

/// The contact edges (plane coordinates) of the three faces at offset d: one list of
/// chords per face (several on non-convex faces); `None` when a face is missed.
fn chords_at(
    tr: &Triple,
    frame: &PlaneFrame,
    mu_eff: &[f64; 3],
    d: f64,
) -> Option<[Vec<ContactEdge2>; 3]> {
    let m = frame.normal;
    let mut chords: [Vec<ContactEdge2>; 3] = Default::default();
    for i in 0..3 {
        let (_, u) = edge_frame(&m, &tr.normals[i])?;
        let hint = Vector2::new(frame.e1.dot(&u), frame.e2.dot(&u));
        chords[i] = face_chords(tr.poly, tr.faces[i], &m, d, 1e-12 * tr.scale)
            .into_iter()
            .map(|[a, b]| {
                ContactEdge2::new(frame.to_plane(&a), frame.to_plane(&b), hint, mu_eff[i])
            })
            .collect();
        if chords[i].is_empty() {
            return None;
        }
    }
    Some(chords)
}

fn focus_at(
    tr: &Triple,
    frame: &PlaneFrame,
    mu_eff: &[f64; 3],
    d: f64,
    s: &StabilitySettings,
) -> Option<AtOffset> {
    let chords = chords_at(tr, frame, mu_eff, d)?;
    let mut best: Option<AtOffset> = None;
    for e0 in &chords[0] {
        for e1 in &chords[1] {
            for e2 in &chords[2] {
                let edges = [*e0, *e1, *e2];
                let r = focus_point(&edges, s.method, &s.focus);
                let key = |r: &FocusResult| {
                    if r.status == FocusStatus::SolverFailed {
                        f64::NEG_INFINITY
                    } else {
                        r.margin
                    }
                };
                if best
                    .as_ref()
                    .is_none_or(|b| key(&r) > key(&b.focus) * (1.0 + 1e-12) + 1e-300)
                {
                    best = Some(AtOffset { focus: r, edges });
                }
            }
        }
    }
    best
}

/// Offset LP (design §2.5, "neater" variant) for three convex faces: the offset d is a
/// further variable. In absolute chord coordinates X = **t**ᵢ·p, the face slice at height
/// d is [loᵢ(d), hiᵢ(d)] with hiᵢ concave and loᵢ convex piecewise-linear (pieces: the
/// polygon edges, in face coordinates (η, τ) = (**m**·v, **t**ᵢ·v)), so
///   max t  s.t.  t ≤ Uᵢ − Wᵢ,  Uᵢ ≤ hiᵢ(d),  Uᵢ ≤ Xᵢ + μ'yᵢ,  Wᵢ ≥ loᵢ(d),  Wᵢ ≥ Xᵢ − μ'yᵢ,
///                yᵢ ≥ 0,  d ∈ [d_lo, d_hi]
/// is one LP in (f, d, t, U, W); yᵢ(f, d) = **u**ᵢ·f + (hᵢ − d cᵢ)/ρᵢ with cᵢ = **m**·**n**ᵢ,
/// ρᵢ = √(1 − cᵢ²). A second stage picks, among optimal offsets, the one nearest the middle
/// of the interval. Returns (d, t*) in world units.
fn offset_lp(
    tr: &Triple,
    frame: &PlaneFrame,
    mu_eff: &[f64; 3],
    interval: (f64, f64),
    s: &StabilitySettings,
) -> Option<(f64, f64, Point2<f64>)> {
    let sc = tr.scale;
    let h0 = frame.normal.dot(&tr.p0.coords);
    let (dlo, dhi) = ((interval.0 - h0) / sc, (interval.1 - h0) / sc);
    let base = offset_lp_base(tr, frame, mu_eff, interval)?;
    let mut p1 = base.clone();
    p1.set_cost(T, -1.0);
    let z = p1.solve(s.focus.solver_tolerance, s.focus.max_iter)?;
    let (d, f) = offset_tie_break(
        base,
        z[T],
        (z[D], Vector2::new(z[F1], z[F2])),
        (dlo, dhi),
        s,
    );
    let f0 = frame.to_plane(&tr.p0);
    Some((h0 + sc * d.clamp(dlo, dhi), z[T] * sc, f0 + f * sc))
}

/// Stage 2 of the offset problem, common to both focus methods (as the focus tie-break
/// of [`crate::focus`] is): given the first-stage optimum `t_star` (scaled) and one
/// optimal (d, f), pick among (f, d) with t ≥ t* − tol, in one SOCP, the minimiser of
/// 10·|d − d_mid| + ‖f − f₀‖, f₀ = the projection of the faces' mean centroid p0 (the
/// scaled origin). Euclidean and offset terms are frame-independent, so the answer moves
/// rigidly with the object; the weight makes the offset tie (design §2.5: "ties go to the
/// middle") dominate. Falls back to the given (d, f) when t* ≤ tol or the SOCP fails.
fn offset_tie_break(
    base: Problem,
    t_star: f64,
    first: (f64, Vector2<f64>),
    (dlo, dhi): (f64, f64),
    s: &StabilitySettings,
) -> (f64, Vector2<f64>) {
    if !(t_star > s.focus.tie_tolerance) {
        return first;
    }
    // e ≥ |d − d_mid| is variable 10, r ≥ ‖f‖ variable 11.
    let mid = 0.5 * (dlo + dhi);
    let mut p2 = base;
    p2.grow(12);
    p2.le(vec![(T, -1.0)], -(t_star - s.focus.tie_tolerance));
    p2.le(vec![(D, 1.0), (10, -1.0)], mid);
    p2.le(vec![(D, -1.0), (10, -1.0)], -mid);
    p2.soc([
        (vec![(11, -1.0)], 0.0),
        (vec![(F1, -1.0)], 0.0),
        (vec![(F2, -1.0)], 0.0),
    ]);
    p2.set_cost(10, 10.0);
    p2.set_cost(11, 1.0);
    match p2.solve(s.focus.solver_tolerance.max(1e-10), s.focus.max_iter) {
        Some(z2) => (z2[D], Vector2::new(z2[F1], z2[F2])),
        None => first,
    }
}

/// The offset for [`FocusMethod::Regions`] on convex faces: the margin
/// v(d) = max_f minᵢ sᵢ(f, d) is maximised over d with the paper's 64-region method
/// ([`crate::focus::focus_point_regions`]) evaluating v at each d.
///
/// Between breakpoints (the heights **m**·v of the three faces' vertices) every chord end
/// moves linearly in d, so each region LP is a parametric LP whose right-hand side is
/// affine in d, and v is concave piecewise-linear there. Across breakpoints it stays
/// concave for convex faces: the slice [loᵢ(d), hiᵢ(d)] has hiᵢ concave and loᵢ convex
/// (see [`offset_lp`]), so s̃ᵢ(f, d) is jointly concave in (f, d) and so is its max over f.
/// Hence: evaluate v at the breakpoints, and golden-section search the (at most two)
/// breakpoint intervals next to the best one down to a width of 1e-10 × the object's
/// scale — the true maximum, to round-off. The offset tie-break is then the common
/// second stage ([`offset_tie_break`]), so both methods pick the same (f, d) among ties.
/// Returns (d, t*, f) in world units like [`offset_lp`].
fn regions_offset(
    tr: &Triple,
    frame: &PlaneFrame,
    mu_eff: &[f64; 3],
    interval: (f64, f64),
    s: &StabilitySettings,
) -> Option<(f64, f64, Point2<f64>)> {
    let (lo, hi) = interval;
    let m = frame.normal;
    // v(d) by the regions' first stage (convex faces: one chord each); −∞ off the faces.
    let mut value = |d: f64| -> (f64, Point2<f64>) {
        chords_at(tr, frame, mu_eff, d)
            .and_then(|c| regions_optimum(&[c[0][0], c[1][0], c[2][0]]))
            .map_or((f64::NEG_INFINITY, frame.to_plane(&tr.p0)), |(t, f)| {
                (t.max(0.0), f)
            })
    };
    let mut bps: Vec<f64> = tr
        .faces
        .iter()
        .flat_map(|&f| tr.poly.face_points(f).map(move |p| m.dot(&p.coords)))
        .filter(|&h| h > lo && h < hi)
        .chain([lo, hi])
        .collect();
    bps.sort_by(f64::total_cmp);
    bps.dedup_by(|a, b| (*a - *b).abs() <= 1e-14 * tr.scale);
    let vals: Vec<(f64, Point2<f64>)> = bps.iter().map(|&d| value(d)).collect();
    let kb = (0..bps.len()).max_by(|&a, &b| vals[a].0.total_cmp(&vals[b].0))?;
    let mut best = (vals[kb].0, bps[kb], vals[kb].1);
    // The maximum of a concave v lies in an interval adjacent to the best breakpoint.
    for (a, b) in [(kb.wrapping_sub(1), kb), (kb, kb + 1)] {
        if a >= bps.len() || b >= bps.len() {
            continue;
        }
        // Width 1e-10 × scale, or round-off of d for an object far from the origin.
        let tol = (1e-10 * tr.scale).max(1e-15 * lo.abs().max(hi.abs()));
        let probes = golden_section_max(&mut value, |v| v.0, bps[a], bps[b], tol, 200);
        for (x, v) in probes {
            if v.0 > best.0 {
                best = (v.0, x, v.1);
            }
        }
    }
    let (t, d, f) = best;
    if !t.is_finite() {
        return None;
    }
    // Scaled coordinates of the common stage 2.
    let sc = tr.scale;
    let h0 = m.dot(&tr.p0.coords);
    let f0 = frame.to_plane(&tr.p0);
    let base = offset_lp_base(tr, frame, mu_eff, interval)?;
    let (ds, fs) = offset_tie_break(
        base,
        t / sc,
        ((d - h0) / sc, (f - f0) / sc),
        ((lo - h0) / sc, (hi - h0) / sc),
        s,
    );
    Some((
        h0 + sc * ds.clamp((lo - h0) / sc, (hi - h0) / sc),
        t,
        f0 + fs * sc,
    ))
}

/// An upper bound (m) on the margin of [`plan_orientation`] for orientation **m**:
/// −∞ when it certainly fails (μ'ᵢ = 0, the plane misses a face, a face ∥ plane), the
/// offset LP's optimum t* from the exact dual simplex ([`Problem::max_upper_bound`],
/// inflated by 1e-7 relative against round-off) for the LP method on convex faces, +∞
/// otherwise. Valid because every returned margin minᵢ sᵢ(**f**) at an offset d in the
/// interval is a feasible t of the offset LP (it relaxes the segment sizes).
fn orientation_bound(tr: &Triple, m: &Vector3<f64>, s: &StabilitySettings) -> f64 {
    let mut mu_eff = [0.0; 3];
    for (mu, n) in mu_eff.iter_mut().zip(&tr.normals) {
        *mu = effective_friction(m, n, tr.mu);
        if !(*mu > 0.0) {
            return f64::NEG_INFINITY;
        }
    }
    let Some(interval) = offset_interval(tr.poly, &tr.faces, m) else {
        return f64::NEG_INFINITY;
    };
    let all_convex = tr.faces.iter().all(|&f| tr.poly.faces()[f].convex);
    if !(s.method == FocusMethod::Lp && all_convex) {
        return f64::INFINITY;
    }
    let frame = PlaneFrame::new(m);
    let Some(mut p) = offset_lp_base(tr, &frame, &mu_eff, interval) else {
        return f64::NEG_INFINITY;
    };
    p.set_cost(T, -1.0);
    match p.max_upper_bound() {
        Some(t) if t.is_finite() => (t + 1e-7 * (1.0 + t.abs())) * tr.scale,
        _ => f64::INFINITY,
    }
}

/// 1-D offset search: samples plus golden-section refinement of the best bracket; ties
/// go to the sample nearest the middle of the interval.
fn offset_search(
    tr: &Triple,
    frame: &PlaneFrame,
    mu_eff: &[f64; 3],
    interval: (f64, f64),
    s: &StabilitySettings,
) -> f64 {
    let (lo, hi) = interval;
    let n = s.offset_samples;
    let mut value =
        |d: f64| focus_at(tr, frame, mu_eff, d, s).map_or(f64::NEG_INFINITY, |a| a.focus.margin);
    // Interior samples plus the middle of the interval (where ties go).
    let mut ds: Vec<f64> = (0..n)
        .map(|k| lo + (k as f64 + 0.5) / n as f64 * (hi - lo))
        .collect();
    ds.push(0.5 * (lo + hi));
    ds.sort_by(f64::total_cmp);
    let n = ds.len();
    let vs: Vec<f64> = ds.iter().map(|&d| value(d)).collect();
    let vmax = vs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mid = 0.5 * (lo + hi);
    let tol = s.focus.tie_tolerance * tr.scale;
    let kbest = (0..n)
        .filter(|&k| vs[k] >= vmax - tol)
        .min_by(|&a, &b| (ds[a] - mid).abs().total_cmp(&(ds[b] - mid).abs()))
        .unwrap_or(n / 2);
    let (a, b) = (
        if kbest == 0 { lo } else { ds[kbest - 1] },
        if kbest + 1 == n { hi } else { ds[kbest + 1] },
    );
    let [(x1, f1), (x2, f2)] = golden_section_max(&mut value, |v| *v, a, b, 0.0, 30);
    let (dr, vr) = if f1 >= f2 { (x1, f1) } else { (x2, f2) };
    if vr > vs[kbest] + tol { dr } else { ds[kbest] }
}

/// Golden-section search for the maximum of a unimodal `value` on [a, b]: at most
/// `max_iter` shrink steps, stopping once the bracket is no wider than `tol`. Returns the
/// two final probes `(x, value(x))`; `key` reads the number to maximise from a value.
fn golden_section_max<T, F, K>(
    value: &mut F,
    key: K,
    mut a: f64,
    mut b: f64,
    tol: f64,
    max_iter: usize,
) -> [(f64, T); 2]
where
    F: FnMut(f64) -> T,
    K: Fn(&T) -> f64,
    T: Copy,
{
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (b - g * (b - a), a + g * (b - a));
    let (mut v1, mut v2) = (value(x1), value(x2));
    for _ in 0..max_iter {
        if b - a <= tol {
            break;
        }
        if key(&v1) >= key(&v2) {
            b = x2;
            x2 = x1;
            v2 = v1;
            x1 = b - g * (b - a);
            v1 = value(x1);
        } else {
            a = x1;
            x1 = x2;
            v1 = v2;
            x2 = a + g * (b - a);
            v2 = value(x2);
        }
    }
    [(x1, v1), (x2, v2)]
}

fn plan_orientation(
    tr: &Triple,
    m: &Vector3<f64>,
    source: OrientationSource,
    s: &StabilitySettings,
) -> Result<StableGrasp, NoGraspReason> {
    let mut mu_eff = [0.0; 3];
    #[allow(clippy::needless_range_loop)]
    for i in 0..3 {
        mu_eff[i] = effective_friction(m, &tr.normals[i], tr.mu);
        if !(mu_eff[i] > 0.0) {
            return Err(NoGraspReason::ZeroEffectiveFriction { face: tr.faces[i] });
        }
    }
    let interval = offset_interval(tr.poly, &tr.faces, m).ok_or(NoGraspReason::PlaneMissesFaces)?;
    let frame = PlaneFrame::new(m);
    let all_convex = tr.faces.iter().all(|&f| tr.poly.faces()[f].convex);
    let (d, at) = if all_convex {
        let (d, t, f) = match s.method {
            FocusMethod::Lp => offset_lp(tr, &frame, &mu_eff, interval, s),
            FocusMethod::Regions => regions_offset(tr, &frame, &mu_eff, interval, s),
        }
        .ok_or(NoGraspReason::SolverFailed)?;
        if !(t > s.min_margin * tr.scale) {
            return Err(NoGraspReason::NonPositiveMargin { margin: t.max(0.0) });
        }
        // Convex faces: one chord each.
        let ch = chords_at(tr, &frame, &mu_eff, d).ok_or(NoGraspReason::PlaneMissesFaces)?;
        let edges = [ch[0][0], ch[1][0], ch[2][0]];
        let margin = crate::focus::min_segment(&edges, &f);
        let status = if margin > 0.0 {
            FocusStatus::Optimal
        } else {
            FocusStatus::NoPositiveMargin
        };
        (
            d,
            AtOffset {
                focus: FocusResult {
                    status,
                    focus: f,
                    margin,
                    optimum: t,
                },
                edges,
            },
        )
    } else {
        let d = offset_search(tr, &frame, &mu_eff, interval, s);
        (
            d,
            focus_at(tr, &frame, &mu_eff, d, s).ok_or(NoGraspReason::PlaneMissesFaces)?,
        )
    };
    match at.focus.status {
        FocusStatus::SolverFailed => return Err(NoGraspReason::SolverFailed),
        FocusStatus::NoPositiveMargin => {
            return Err(NoGraspReason::NonPositiveMargin {
                margin: at.focus.margin,
            });
        }
        FocusStatus::Optimal => {}
    }
    let margin = at.focus.margin;
    if !(margin > s.min_margin * tr.poly.max_radius()) {
        return Err(NoGraspReason::NonPositiveMargin { margin });
    }
    let f = at.focus.focus;
    let segs =
        contact_segments(&at.edges, &f).ok_or(NoGraspReason::NonPositiveMargin { margin: 0.0 })?;
    let centres: [Point2<f64>; 3] = segs.map(|[a, b]| Point2::from((a.coords + b.coords) / 2.0));
    let (points, forces) = match equilibrium_forces(&centres, &f) {
        Some(a) if a.iter().all(|&x| x >= s.min_force_fraction) => (centres, a),
        _ => {
            let (pts, _) = repair_contacts(
                &at.edges,
                &segs,
                &f,
                1e-6,
                s.focus.solver_tolerance.max(1e-10),
            )
            .ok_or(NoGraspReason::NoEquilibrium)?;
            let a = equilibrium_forces(&pts, &f).ok_or(NoGraspReason::NoEquilibrium)?;
            (pts, a)
        }
    };
    let focus3 = frame.to_world(&f, d);
    let contacts: [Contact; 3] = std::array::from_fn(|i| {
        let point = frame.to_world(&points[i], d);
        let seg = [
            frame.to_world(&segs[i][0], d),
            frame.to_world(&segs[i][1], d),
        ];
        Contact {
            face: tr.faces[i],
            point,
            normal: tr.normals[i],
            segment: seg,
            segment_length: (seg[1] - seg[0]).norm(),
            effective_mu: mu_eff[i],
            force_direction: (focus3 - point).normalize(),
            force_magnitude: forces[i],
        }
    });
    Ok(StableGrasp {
        faces: tr.faces,
        mu: tr.mu,
        method: s.method,
        plane: GraspPlane {
            normal: *m,
            offset: d,
            offset_interval: [interval.0, interval.1],
            rank: classify_rank(&tr.normals, s.rank_tolerance),
            frame,
            leeway: leeway(m, &tr.normals, tr.mu),
            source,
        },
        effective_mu: mu_eff,
        focus: focus3,
        margin,
        contacts,
        quality: None,
    })
}

/// Quality figures of a grasp (design §2.9): force closure and ε (torque scaled by the
/// object's max radius about its centroid), and the minimum grip force against gravity
/// (mass and gravity from the settings) at the centroid.
pub fn grasp_quality(poly: &Polyhedron, g: &StableGrasp, s: &StabilitySettings) -> GraspQuality {
    let qc: Vec<QualityContact> = g
        .contacts
        .iter()
        .map(|c| QualityContact {
            point: c.point,
            normal: c.normal,
        })
        .collect();
    let centroid = poly.centroid();
    let eps = epsilon_l1(&qc, g.mu, &centroid, poly.max_radius(), &s.quality);
    let grip = min_grip_force(
        &qc,
        g.mu,
        &gravity_wrench(s.mass, &s.gravity),
        &centroid,
        &s.quality,
    );
    GraspQuality {
        force_closure: eps.force_closure,
        epsilon_l1: eps.epsilon,
        min_grip_force: grip.total_normal_force,
    }
}

/// Cheap necessary conditions for a triple to have a stable grasp (used by
/// [`rank_triples`]); `Some(reason)` when it certainly has none:
/// 1. some plane orientation has all μ'ᵢ > 0, i.e. minₘ maxᵢ |**m**·**n**ᵢ| < sin(atan μ)
///    ([`max_min_orientation`] computes that minimum exactly) — every candidate must be
///    admissible;
/// 2. the 3-D friction cones Cᵢ (axis −**n**ᵢ, half-angle atan μ) are not all inside one
///    open half-space: by Gordan's alternative, positive forces fᵢ ∈ Cᵢ with Σ fᵢ = 0 exist
///    unless some **v** has **v**·(−**n**ᵢ) > sin(atan μ) for all i. We test **v** among the
///    normalised sums of the −**n**ᵢ (all, pairs, singles) — each hit is a certificate.
pub fn triple_filter(normals: &[Vector3<f64>; 3], mu: f64) -> Option<NoGraspReason> {
    let k = critical_sine(mu);
    if max_min_orientation(normals).1 >= k {
        return Some(NoGraspReason::NoAdmissibleOrientation);
    }
    let cands = [
        normals[0] + normals[1] + normals[2],
        normals[0] + normals[1],
        normals[0] + normals[2],
        normals[1] + normals[2],
    ];
    for c in cands {
        let len = c.norm();
        if len > 1e-12 {
            let v = -c / len;
            if normals.iter().all(|n| v.dot(&-n) > k + 1e-12) {
                return Some(NoGraspReason::ConesInHalfSpace);
            }
        }
    }
    None
}

/// Ranks the unordered face triples of an object: the [`triple_filter`] first, then a
/// screening plan of the survivors with the natural and max–min orientations only, a
/// bounded top-K by margin (plus ties with the K-th) — survivors are planned in parallel
/// (rayon) in order of decreasing margin bound (the offset LP's optimum by an exact dual
/// simplex) and the search stops once no bound reaches the K-th margin — then the kept
/// triples re-planned with every candidate orientation of `settings` and their quality; order: margin (ties within
/// `margin_tie_tolerance`), then ε, then face indices — deterministic. Finger
/// assignments are the same geometry, so triples, not permutations, are ranked.
///
/// Scale: time is cubic in the face count (C(n, 3) filter tests), so objects with more
/// than `settings.max_rank_faces` faces are refused with [`Error::TooManyFaces`]. Memory
/// does not grow with the number of triples: they are enumerated in blocks of about 2¹⁶
/// and only a block's survivors and the top-K (plus ties with the K-th) are held.
pub fn rank_triples(
    poly: &Polyhedron,
    mu: f64,
    settings: &StabilitySettings,
    top_k: usize,
) -> Result<Vec<StableGrasp>, Error> {
    rank_triples_with_progress(poly, mu, settings, top_k, &|_, _| {})
}

/// [`rank_triples`] with a progress callback `(done, total)` over triples (called from
/// worker threads, every 256 triples and at the end).
pub fn rank_triples_with_progress(
    poly: &Polyhedron,
    mu: f64,
    settings: &StabilitySettings,
    top_k: usize,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<Vec<StableGrasp>, Error> {
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicU64, Ordering};
    settings.validate()?;
    check_mu(mu)?;
    let nf = poly.face_count();
    if nf > settings.max_rank_faces {
        return Err(Error::TooManyFaces {
            faces: nf,
            limit: settings.max_rank_faces,
        });
    }
    // Triples (i < j < k) are enumerated, never stored: memory is bounded by one block.
    let pairs_after = |i: usize| {
        let r = (nf - 1 - i) as u64;
        r * r.saturating_sub(1) / 2
    };
    let total: u64 = (0..nf).map(pairs_after).sum();
    if top_k == 0 || total == 0 {
        progress(total, total);
        return Ok(Vec::new());
    }
    let unit = settings.margin_tie_tolerance * poly.max_radius();
    let quant = |m: f64| {
        if unit > 0.0 {
            (m / unit).round() as i64
        } else {
            (m * 1e300) as i64
        }
    };
    // Screening pass: natural (+ max–min) orientations only; the kept grasps are then
    // re-planned with every candidate of `settings` (leeway samples) and re-sorted.
    let plain = StabilitySettings {
        compute_quality: false,
        leeway_fractions: Vec::new(),
        ..settings.clone()
    };
    let floor = settings.min_margin * poly.max_radius();
    let done = AtomicU64::new(0);
    let mut keep = TopK::new(top_k);
    let chunk = (4 * rayon::current_num_threads()).max(8);
    // Blocks of consecutive first faces i with about `RANK_BLOCK` triples each.
    let mut i0 = 0;
    while i0 < nf {
        let mut i1 = i0 + 1;
        let mut count = pairs_after(i0);
        while i1 < nf && count + pairs_after(i1) <= RANK_BLOCK {
            count += pairs_after(i1);
            i1 += 1;
        }
        let kth0 = keep.full().then(|| keep.kth());
        // Phase 1 (parallel, cheap): the filter and an upper bound on each survivor's
        // screening margin (max over its screening orientations of [`orientation_bound`]).
        let mut bounded: Vec<(f64, [usize; 3])> = (i0..i1)
            .into_par_iter()
            .flat_map_iter(|i| (i + 1..nf).flat_map(move |j| (j + 1..nf).map(move |k| [i, j, k])))
            .filter_map(|faces| {
                let c = done.fetch_add(1, Ordering::Relaxed) + 1;
                if c.is_multiple_of(256) {
                    progress(c, total);
                }
                let normals = faces.map(|f| poly.faces()[f].normal);
                if triple_filter(&normals, mu).is_some() {
                    return None;
                }
                let tr = Triple::new(poly, faces, mu).ok()?;
                let b = candidates(&tr, &plain)
                    .iter()
                    .map(|c| orientation_bound(&tr, &c.normal, &plain))
                    .fold(f64::NEG_INFINITY, f64::max);
                // A grasp needs margin > floor; the margin is ≤ the bound.
                (b > floor && kth0.is_none_or(|k| quant(b) >= k)).then_some((b, faces))
            })
            .collect();
        // Phase 2: plan in order of decreasing bound, a chunk at a time in parallel, and
        // stop once the bound of the next triple is below the K-th best margin. A skipped
        // triple has quant(margin) ≤ quant(bound) < K-th, so the bounded top-K (plus ties)
        // holds the same grasps as planning every triple — in any block order.
        bounded.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        for part in bounded.chunks(chunk) {
            let kth = keep.full().then(|| keep.kth());
            if kth.is_some_and(|k| quant(part[0].0) < k) {
                break;
            }
            let found: Vec<StableGrasp> = part
                .par_iter()
                .filter(|(b, _)| kth.is_none_or(|k| quant(*b) >= k))
                .filter_map(|&(_, faces)| {
                    let tr = Triple::new(poly, faces, mu).ok()?;
                    plan_triple(&tr, &plain).into_grasp()
                })
                .collect();
            for g in found {
                keep.insert((quant(g.margin), g));
            }
        }
        i0 = i1;
    }
    progress(total, total);
    let mut kept: Vec<(i64, f64, StableGrasp)> = keep
        .items
        .into_iter()
        .map(|(_, g)| {
            let mut g = match Triple::new(poly, g.faces, mu) {
                Ok(tr) => plan_triple(
                    &tr,
                    &StabilitySettings {
                        compute_quality: false,
                        ..settings.clone()
                    },
                )
                .into_grasp()
                .filter(|h| h.margin >= g.margin)
                .unwrap_or(g),
                Err(_) => g,
            };
            let q = quant(g.margin);
            let eps = if settings.compute_quality {
                let qv = grasp_quality(poly, &g, settings);
                let e = qv.epsilon_l1;
                g.quality = Some(qv);
                e
            } else {
                0.0
            };
            (
                q,
                if eps.is_finite() {
                    eps
                } else {
                    f64::NEG_INFINITY
                },
                g,
            )
        })
        .collect();
    kept.sort_by(|a, b| {
        b.0.cmp(&a.0)
            .then(b.1.total_cmp(&a.1))
            .then(a.2.faces.cmp(&b.2.faces))
    });
    kept.truncate(top_k);
    Ok(kept.into_iter().map(|(_, _, g)| g).collect())
}

/// Triples per block of [`rank_triples`]: the survivors of one block (≤ 32 bytes each)
/// are the only per-triple memory.
const RANK_BLOCK: u64 = 1 << 16;

/// The best `k` by quantised margin, plus everything tied with the k-th (ε decides later).
struct TopK {
    k: usize,
    items: Vec<(i64, StableGrasp)>,
}

impl TopK {
    fn new(k: usize) -> Self {
        Self {
            k,
            items: Vec::new(),
        }
    }
    fn insert(&mut self, x: (i64, StableGrasp)) {
        if self.items.len() >= self.k {
            let kth = self.kth();
            if x.0 < kth {
                return;
            }
        }
        self.items.push(x);
        if self.items.len() > self.k {
            let kth = self.kth();
            self.items.retain(|(q, _)| *q >= kth);
        }
    }
    /// Holds at least k grasps (the k-th is defined).
    fn full(&self) -> bool {
        self.items.len() >= self.k
    }
    /// The k-th largest quantised margin.
    fn kth(&self) -> i64 {
        let mut qs: Vec<i64> = self.items.iter().map(|(q, _)| *q).collect();
        qs.sort_unstable_by(|a, b| b.cmp(a));
        qs[self.k.min(qs.len()) - 1]
    }
}

/// Variables of the offset LP (scaled): focus, offset, margin; Uᵢ = 4 + i, Wᵢ = 7 + i.
const F1: usize = 0;
const F2: usize = 1;
const D: usize = 2;
const T: usize = 3;

/// The constraints of the offset LP of [`offset_lp`] (no cost), in coordinates scaled
/// by the triple's reference point and scale; `None` when a face is parallel to the plane.
fn offset_lp_base(
    tr: &Triple,
    frame: &PlaneFrame,
    mu_eff: &[f64; 3],
    interval: (f64, f64),
) -> Option<Problem> {
    let m = frame.normal;
    let sc = tr.scale;
    let h0 = m.dot(&tr.p0.coords);
    // Scaled coordinates x' = (x − p0)/S: d' = (d − m·p0)/S.
    let (dlo, dhi) = ((interval.0 - h0) / sc, (interval.1 - h0) / sc);
    let u_var = |i: usize| 4 + i;
    let w_var = |i: usize| 7 + i;
    let mut base = Problem::new(10);
    #[allow(clippy::needless_range_loop)] // i indexes four parallel arrays
    for i in 0..3 {
        let n = tr.normals[i];
        let face = &tr.poly.faces()[tr.faces[i]];
        let (t, u) = edge_frame(&m, &n)?;
        let c = m.dot(&n);
        let rho = (1.0 - c * c).sqrt();
        let h = n.dot(&(face.centroid - tr.p0)) / sc;
        let (t2, u2) = (
            Vector2::new(frame.e1.dot(&t), frame.e2.dot(&t)),
            Vector2::new(frame.e1.dot(&u), frame.e2.dot(&u)),
        );
        let mu = mu_eff[i];
        let (ui, wi) = (u_var(i), w_var(i));
        base.le(vec![(T, 1.0), (ui, -1.0), (wi, 1.0)], 0.0);
        // Uᵢ − t₂·f − μ'u₂·f + μ'(c/ρ) d ≤ μ'h/ρ
        base.le(
            vec![
                (ui, 1.0),
                (F1, -t2.x - mu * u2.x),
                (F2, -t2.y - mu * u2.y),
                (D, mu * c / rho),
            ],
            mu * h / rho,
        );
        // t₂·f − μ'u₂·f + μ'(c/ρ) d − Wᵢ ≤ μ'h/ρ
        base.le(
            vec![
                (wi, -1.0),
                (F1, t2.x - mu * u2.x),
                (F2, t2.y - mu * u2.y),
                (D, mu * c / rho),
            ],
            mu * h / rho,
        );
        // −u₂·f + (c/ρ) d ≤ h/ρ   (yᵢ ≥ 0)
        base.le(vec![(F1, -u2.x), (F2, -u2.y), (D, c / rho)], h / rho);
        // Slice pieces: the polygon in (η, τ), signed area gives its orientation.
        let pts: Vec<(f64, f64)> = tr
            .poly
            .face_points(tr.faces[i])
            .map(|p| {
                let q = (p - tr.p0) / sc;
                (m.dot(&q), t.dot(&q))
            })
            .collect();
        let k = pts.len();
        let area: f64 = (0..k)
            .map(|j| pts[j].0 * pts[(j + 1) % k].1 - pts[(j + 1) % k].0 * pts[j].1)
            .sum();
        for j in 0..k {
            let (a, b) = (pts[j], pts[(j + 1) % k]);
            let de = b.0 - a.0;
            if de.abs() <= 1e-9 {
                continue; // parallel to the plane: bounded by its neighbours and the d range
            }
            let beta = (b.1 - a.1) / de;
            let alpha = a.1 - beta * a.0;
            // Counter-clockwise in (η, τ): edges with η increasing bound from below.
            if (de > 0.0) == (area > 0.0) {
                base.le(vec![(wi, -1.0), (D, beta)], -alpha); // Wᵢ ≥ α + βd
            } else {
                base.le(vec![(ui, 1.0), (D, -beta)], alpha); // Uᵢ ≤ α + βd
            }
        }
    }
    base.le(vec![(D, 1.0)], dhi);
    base.le(vec![(D, -1.0)], -dlo);
    for k in [F1, F2] {
        base.le(vec![(k, 1.0)], 4.0);
        base.le(vec![(k, -1.0)], 4.0);
    }
    Some(base)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::polyhedron::MeshSettings;
    use rand::{Rng, SeedableRng, rngs::StdRng};

    /// The pruning bound is never below the margin that planning the orientation returns.
    #[test]
    fn orientation_bound_is_an_upper_bound_on_the_margin() {
        let mut rng = StdRng::seed_from_u64(5);
        let pts: Vec<Point3<f64>> = (0..14)
            .map(|_| {
                Point3::new(
                    rng.random_range(-0.05..0.05),
                    rng.random_range(-0.03..0.03),
                    rng.random_range(-0.04..0.04),
                )
            })
            .collect();
        let hull = Polyhedron::convex_hull(&pts, &MeshSettings::default()).unwrap();
        let boxp = Polyhedron::cuboid(0.08, 0.05, 0.04).unwrap();
        let s = StabilitySettings::default().without_quality();
        let mut planned = 0;
        for poly in [&boxp, &hull] {
            let nf = poly.face_count();
            for i in 0..nf {
                for j in i + 1..nf {
                    for k in j + 1..nf {
                        let tr = Triple::new(poly, [i, j, k], 0.6).unwrap();
                        for c in candidates(&tr, &s) {
                            let b = orientation_bound(&tr, &c.normal, &s);
                            if let Ok(g) = plan_orientation(&tr, &c.normal, c.source, &s) {
                                planned += 1;
                                assert!(
                                    g.margin <= b,
                                    "{:?}: margin {} > bound {b}",
                                    g.faces,
                                    g.margin
                                );
                                assert!(
                                    b <= g.margin + 1e-6 * tr.scale,
                                    "{:?}: loose bound {b} vs {} scale {}",
                                    g.faces,
                                    g.margin,
                                    tr.scale
                                );
                            }
                        }
                    }
                }
            }
        }
        assert!(planned > 20, "only {planned} planned orientations");
    }
}
