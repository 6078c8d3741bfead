//! The typed results of the stability planner and their JSON contract: [`StableGrasp`]
//! (plane, focus, contacts, quality), [`StabilityOutcome`] and the reasons for "no
//! stable grasp". Serialisation is serde throughout; the private `*Repr` types fix the
//! key names and their (alphabetical) order.

use crate::focus::FocusMethod;
use crate::plane::{PlaneFrame, RankCase};
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

/// Version of the JSON contract of [`StableGrasp`] and [`StabilityOutcome`].
pub const SCHEMA_VERSION: u32 = 1;

/// Where a candidate plane orientation comes from. Serialised as an object with `kind`
/// (`"natural"`, `"max_min_friction"`, `"family"`, `"leeway"`, `"given"`) and the
/// variant's fields.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(into = "SourceRepr", try_from = "SourceRepr")]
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
    /// Given by the caller ([`super::grasp_for_orientation`]).
    Given,
}

/// A candidate grasp-plane orientation with its leeway (see `docs/design.md` §2.4).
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
    /// Leeway over all in-plane axes, atan μ − maxᵢ θᵢ (rad, [`crate::plane::leeway`]).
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
    pub(super) fn stage(&self) -> u8 {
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

/// The grasp plane of a stable grasp. Serialised with the frame's axes as `e1`, `e2`
/// (the frame is rebuilt from `normal`, `e1`, `e2` when read back).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "PlaneRepr", from = "PlaneRepr")]
pub struct GraspPlane {
    /// Unit normal **m**.
    pub normal: Vector3<f64>,
    /// Offset d: the plane is **m**·x = d (m).
    pub offset: f64,
    /// Offsets cutting all three faces (§3.1.2; see `docs/design.md` §2.5).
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "ContactRepr", from = "ContactRepr")]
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

/// Quality figures (beyond the paper; see `docs/design.md` §2.9). Serialised as
/// `{epsilon_l1, force_closure, min_grip_force}`; a non-finite ε is written as `null`
/// and read back as NaN.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "QualityRepr", try_from = "QualityRepr")]
pub struct GraspQuality {
    /// Force-closure certificate.
    pub force_closure: bool,
    /// Ferrari–Canny ε (L1, 8-edge cones).
    pub epsilon_l1: f64,
    /// Minimum total normal grip force against gravity (N), when the SOCP solved.
    pub min_grip_force: Option<f64>,
}

/// A stable grasp (object frame = world frame, metres).
///
/// Its serde form is the JSON contract of `grasp stability --json` and of a plan report's
/// `stability`, keys in alphabetical order: `contacts` [{`effective_mu`, `face`,
/// `force_direction`, `force_magnitude`, `normal`, `point`, `segment`,
/// `segment_length`}], `effective_mu`, `faces`, `focus`, `margin`, `method`, `mu`,
/// `plane` {`e1`, `e2`, `leeway`, `normal`, `offset`, `offset_interval`, `rank`,
/// `source`}, `quality` {`epsilon_l1`, `force_closure`, `min_grip_force`} (nulls when
/// not computed), `schema_version` ([`SCHEMA_VERSION`]) and `status` = `"stable"`.
/// Points and vectors are `[x, y, z]` arrays. Reading one back rejects another
/// `schema_version` or `status`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "GraspRepr", try_from = "GraspRepr")]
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
///
/// Serialised as the [`StableGrasp`] when stable, else as `{faces, mu, reason,
/// reason_code, schema_version, status}` with `status` = `"no_stable_grasp"`, `reason`
/// the [`NoGraspReason`]'s message and `reason_code` its [`NoGraspReason::code`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "OutcomeRepr", try_from = "serde_json::Value")]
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
}

// ---- serde representations (keys in alphabetical order, as the contract has always been
// written) ----

fn array(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn point_array(p: &Point3<f64>) -> [f64; 3] {
    [p.x, p.y, p.z]
}

/// The `kind` of an [`OrientationSource`].
#[derive(Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum SourceKind {
    Natural,
    MaxMinFriction,
    Family,
    Leeway,
    Given,
}

#[derive(Serialize, Deserialize)]
struct SourceRepr {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    angle: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    axis: Option<[f64; 3]>,
    kind: SourceKind,
}

impl From<OrientationSource> for SourceRepr {
    fn from(s: OrientationSource) -> Self {
        let (kind, angle, axis) = match s {
            OrientationSource::Natural => (SourceKind::Natural, None, None),
            OrientationSource::MaxMinFriction => (SourceKind::MaxMinFriction, None, None),
            OrientationSource::Family { angle } => (SourceKind::Family, Some(angle), None),
            OrientationSource::Leeway { axis, angle } => {
                (SourceKind::Leeway, Some(angle), Some(axis))
            }
            OrientationSource::Given => (SourceKind::Given, None, None),
        };
        Self { angle, axis, kind }
    }
}

impl TryFrom<SourceRepr> for OrientationSource {
    type Error = String;
    fn try_from(r: SourceRepr) -> Result<Self, String> {
        let angle = || r.angle.ok_or("source: missing field `angle`");
        Ok(match r.kind {
            SourceKind::Natural => Self::Natural,
            SourceKind::MaxMinFriction => Self::MaxMinFriction,
            SourceKind::Family => Self::Family { angle: angle()? },
            SourceKind::Leeway => Self::Leeway {
                axis: r.axis.ok_or("source: missing field `axis`")?,
                angle: angle()?,
            },
            SourceKind::Given => Self::Given,
        })
    }
}

#[derive(Serialize, Deserialize)]
struct PlaneRepr {
    e1: [f64; 3],
    e2: [f64; 3],
    leeway: f64,
    normal: [f64; 3],
    offset: f64,
    offset_interval: [f64; 2],
    rank: RankCase,
    source: OrientationSource,
}

impl From<GraspPlane> for PlaneRepr {
    fn from(p: GraspPlane) -> Self {
        Self {
            e1: array(&p.frame.e1),
            e2: array(&p.frame.e2),
            leeway: p.leeway,
            normal: array(&p.normal),
            offset: p.offset,
            offset_interval: p.offset_interval,
            rank: p.rank,
            source: p.source,
        }
    }
}

impl From<PlaneRepr> for GraspPlane {
    fn from(r: PlaneRepr) -> Self {
        let normal = Vector3::from(r.normal);
        Self {
            normal,
            offset: r.offset,
            offset_interval: r.offset_interval,
            rank: r.rank,
            frame: PlaneFrame {
                normal,
                e1: Vector3::from(r.e1),
                e2: Vector3::from(r.e2),
            },
            leeway: r.leeway,
            source: r.source,
        }
    }
}

#[derive(Serialize, Deserialize)]
struct ContactRepr {
    effective_mu: f64,
    face: usize,
    force_direction: [f64; 3],
    force_magnitude: f64,
    normal: [f64; 3],
    point: [f64; 3],
    segment: [[f64; 3]; 2],
    segment_length: f64,
}

impl From<Contact> for ContactRepr {
    fn from(c: Contact) -> Self {
        Self {
            effective_mu: c.effective_mu,
            face: c.face,
            force_direction: array(&c.force_direction),
            force_magnitude: c.force_magnitude,
            normal: array(&c.normal),
            point: point_array(&c.point),
            segment: c.segment.map(|p| point_array(&p)),
            segment_length: c.segment_length,
        }
    }
}

impl From<ContactRepr> for Contact {
    fn from(r: ContactRepr) -> Self {
        Self {
            face: r.face,
            point: Point3::from(r.point),
            normal: Vector3::from(r.normal),
            segment: r.segment.map(Point3::from),
            segment_length: r.segment_length,
            effective_mu: r.effective_mu,
            force_direction: Vector3::from(r.force_direction),
            force_magnitude: r.force_magnitude,
        }
    }
}

/// [`GraspQuality`], or all `null` when the quality was not computed.
#[derive(Serialize, Deserialize)]
struct QualityRepr {
    epsilon_l1: Option<f64>,
    force_closure: Option<bool>,
    min_grip_force: Option<f64>,
}

impl From<Option<GraspQuality>> for QualityRepr {
    fn from(q: Option<GraspQuality>) -> Self {
        Self {
            epsilon_l1: q.as_ref().map(|q| q.epsilon_l1),
            force_closure: q.as_ref().map(|q| q.force_closure),
            min_grip_force: q.and_then(|q| q.min_grip_force),
        }
    }
}

impl From<GraspQuality> for QualityRepr {
    fn from(q: GraspQuality) -> Self {
        Some(q).into()
    }
}

impl QualityRepr {
    /// `None` when every figure is `null`; ε `null` (not finite when written) is NaN.
    fn into_quality(self) -> Result<Option<GraspQuality>, String> {
        match self.force_closure {
            Some(force_closure) => Ok(Some(GraspQuality {
                force_closure,
                epsilon_l1: self.epsilon_l1.unwrap_or(f64::NAN),
                min_grip_force: self.min_grip_force,
            })),
            None if self.epsilon_l1.is_none() && self.min_grip_force.is_none() => Ok(None),
            None => Err("quality: `force_closure` is null but other figures are not".into()),
        }
    }
}

impl TryFrom<QualityRepr> for GraspQuality {
    type Error = String;
    fn try_from(r: QualityRepr) -> Result<Self, String> {
        r.into_quality()?
            .ok_or_else(|| "quality: `force_closure` is null".into())
    }
}

/// `"stable"` or `"no_stable_grasp"`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum Status {
    Stable,
    NoStableGrasp,
}

impl Status {
    fn name(self) -> &'static str {
        match self {
            Self::Stable => "stable",
            Self::NoStableGrasp => "no_stable_grasp",
        }
    }
}

/// Rejects a contract version or status other than the expected one.
fn check_header(schema_version: u32, status: Status, expected: Status) -> Result<(), String> {
    if schema_version != SCHEMA_VERSION {
        return Err(format!(
            "unsupported schema_version {schema_version} (this build reads {SCHEMA_VERSION})"
        ));
    }
    if status != expected {
        return Err(format!(
            "status is \"{}\", expected \"{}\"",
            status.name(),
            expected.name()
        ));
    }
    Ok(())
}

#[derive(Serialize, Deserialize)]
struct GraspRepr {
    contacts: [Contact; 3],
    effective_mu: [f64; 3],
    faces: [usize; 3],
    focus: [f64; 3],
    margin: f64,
    method: FocusMethod,
    mu: f64,
    plane: GraspPlane,
    quality: QualityRepr,
    schema_version: u32,
    status: Status,
}

impl From<StableGrasp> for GraspRepr {
    fn from(g: StableGrasp) -> Self {
        Self {
            contacts: g.contacts,
            effective_mu: g.effective_mu,
            faces: g.faces,
            focus: point_array(&g.focus),
            margin: g.margin,
            method: g.method,
            mu: g.mu,
            plane: g.plane,
            quality: g.quality.into(),
            schema_version: SCHEMA_VERSION,
            status: Status::Stable,
        }
    }
}

impl TryFrom<GraspRepr> for StableGrasp {
    type Error = String;
    fn try_from(r: GraspRepr) -> Result<Self, String> {
        check_header(r.schema_version, r.status, Status::Stable)?;
        Ok(Self {
            faces: r.faces,
            mu: r.mu,
            method: r.method,
            plane: r.plane,
            effective_mu: r.effective_mu,
            focus: Point3::from(r.focus),
            margin: r.margin,
            contacts: r.contacts,
            quality: r.quality.into_quality()?,
        })
    }
}

#[derive(Serialize, Deserialize)]
struct FailureRepr {
    faces: [usize; 3],
    mu: f64,
    reason: String,
    reason_code: String,
    schema_version: u32,
    status: Status,
}

/// A [`StabilityOutcome`] as written: the grasp itself, or the failure object.
#[derive(Serialize)]
#[serde(untagged)]
enum OutcomeRepr {
    Stable(Box<StableGrasp>),
    NoStableGrasp(FailureRepr),
}

impl From<StabilityOutcome> for OutcomeRepr {
    fn from(o: StabilityOutcome) -> Self {
        match o {
            StabilityOutcome::Stable(g) => Self::Stable(g),
            StabilityOutcome::NoStableGrasp { faces, mu, reason } => {
                Self::NoStableGrasp(FailureRepr {
                    faces,
                    mu,
                    reason: reason.to_string(),
                    reason_code: reason.code().to_owned(),
                    schema_version: SCHEMA_VERSION,
                    status: Status::NoStableGrasp,
                })
            }
        }
    }
}

/// Reads either form, chosen by `status` (a self-describing format is needed to look
/// at `status` first).
impl TryFrom<serde_json::Value> for StabilityOutcome {
    type Error = String;
    fn try_from(v: serde_json::Value) -> Result<Self, String> {
        let status = v
            .get("status")
            .ok_or("missing field `status`")
            .and_then(|s| Status::deserialize(s).map_err(|_| "unknown `status`"))
            .map_err(|e| format!("{e}: expected \"stable\" or \"no_stable_grasp\""))?;
        match status {
            Status::Stable => StableGrasp::deserialize(v)
                .map(|g| Self::Stable(Box::new(g)))
                .map_err(|e| e.to_string()),
            Status::NoStableGrasp => {
                let r = FailureRepr::deserialize(v).map_err(|e| e.to_string())?;
                check_header(r.schema_version, r.status, Status::NoStableGrasp)?;
                Ok(Self::NoStableGrasp {
                    faces: r.faces,
                    mu: r.mu,
                    reason: NoGraspReason::from_written(&r.reason_code, &r.reason)?,
                })
            }
        }
    }
}

impl NoGraspReason {
    /// The reason written as `reason_code` and `reason` (the [`std::fmt::Display`]
    /// message, which carries the face or margin of the variants that have one).
    fn from_written(code: &str, message: &str) -> Result<Self, String> {
        let number_between = |before: &str, after: &str| {
            message
                .strip_prefix(before)
                .and_then(|m| m.split_once(after))
                .map(|(n, _)| n.to_owned())
                .ok_or_else(|| format!("reason {message:?} does not match reason_code {code:?}"))
        };
        let bad_number = |e: &dyn std::fmt::Display| format!("reason {message:?}: {e}");
        Ok(match code {
            "zero_effective_friction" => Self::ZeroEffectiveFriction {
                face: number_between("effective friction is 0 on face ", " ")?
                    .parse()
                    .map_err(|e| bad_number(&e))?,
            },
            "no_admissible_orientation" => Self::NoAdmissibleOrientation,
            "plane_misses_faces" => Self::PlaneMissesFaces,
            "non_positive_margin" => Self::NonPositiveMargin {
                margin: number_between("stability margin ", " m ")?
                    .parse()
                    .map_err(|e| bad_number(&e))?,
            },
            "no_equilibrium" => Self::NoEquilibrium,
            "cones_in_half_space" => Self::ConesInHalfSpace,
            "solver_failed" => Self::SolverFailed,
            other => return Err(format!("unknown reason_code {other:?}")),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::polyhedron::{MeshSettings, Polyhedron};
    use crate::stability::{StabilitySettings, rank_triples, stable_grasp};
    use serde_json::{Value, json};

    fn prism() -> Polyhedron {
        let pts: Vec<Point3<f64>> = [[0.0, 0.0], [0.06, 0.0], [0.02, 0.05]]
            .iter()
            .flat_map(|&[x, y]| [Point3::new(x, y, -0.03), Point3::new(x, y, 0.04)])
            .collect();
        Polyhedron::convex_hull(&pts, &MeshSettings::default()).unwrap()
    }

    /// Grasps of a box, a prism and a random hull, with and without quality, from both
    /// single triples and the ranking (which yields leeway sources).
    fn sample_grasps() -> Vec<StableGrasp> {
        let mut out = Vec::new();
        let boxp = Polyhedron::cuboid(0.08, 0.05, 0.04).unwrap();
        for poly in [
            boxp,
            prism(),
            crate::stability::test_shapes::random_hull(11),
        ] {
            for settings in [
                StabilitySettings::default(),
                StabilitySettings::default().without_quality(),
            ] {
                let ranked = rank_triples(&poly, 0.5, &settings, 4).unwrap();
                assert!(!ranked.is_empty());
                out.extend(ranked);
                let nf = poly.face_count();
                for faces in [[0, 1, 2], [0, 2, nf - 1], [1, 3, nf - 1]] {
                    if let Some(g) = stable_grasp(&poly, faces, 0.5, &settings)
                        .unwrap()
                        .into_grasp()
                    {
                        out.push(g);
                    }
                }
            }
        }
        assert!(out.iter().any(|g| g.quality.is_none()));
        assert!(out.iter().any(|g| g.quality.is_some()));
        out
    }

    /// The contract as `StableGrasp::to_json_value` wrote it by hand before serde (keys
    /// listed explicitly; `json!` maps are sorted, as that writer's output was).
    fn hand_written(g: &StableGrasp) -> Value {
        let v3 = |v: &Vector3<f64>| json!([v.x, v.y, v.z]);
        let p3 = |p: &Point3<f64>| json!([p.x, p.y, p.z]);
        let contacts: Vec<Value> = g
            .contacts
            .iter()
            .map(|c| {
                json!({
                    "face": c.face,
                    "point": p3(&c.point),
                    "normal": v3(&c.normal),
                    "segment": [p3(&c.segment[0]), p3(&c.segment[1])],
                    "segment_length": c.segment_length,
                    "effective_mu": c.effective_mu,
                    "force_direction": v3(&c.force_direction),
                    "force_magnitude": c.force_magnitude,
                })
            })
            .collect();
        let quality = match &g.quality {
            Some(q) => json!({
                "epsilon_l1": q.epsilon_l1,
                "min_grip_force": q.min_grip_force,
                "force_closure": q.force_closure,
            }),
            None => json!({ "epsilon_l1": null, "min_grip_force": null, "force_closure": null }),
        };
        let source = match g.plane.source {
            OrientationSource::Natural => json!({ "kind": "natural" }),
            OrientationSource::MaxMinFriction => json!({ "kind": "max_min_friction" }),
            OrientationSource::Family { angle } => json!({ "kind": "family", "angle": angle }),
            OrientationSource::Leeway { axis, angle } => {
                json!({ "kind": "leeway", "axis": axis, "angle": angle })
            }
            OrientationSource::Given => json!({ "kind": "given" }),
        };
        let p = &g.plane;
        json!({
            "schema_version": 1,
            "status": "stable",
            "faces": g.faces,
            "mu": g.mu,
            "method": match g.method { FocusMethod::Lp => "lp", FocusMethod::Regions => "regions" },
            "plane": {
                "normal": v3(&p.normal),
                "offset": p.offset,
                "offset_interval": p.offset_interval,
                "rank": p.rank.as_u8(),
                "e1": v3(&p.frame.e1),
                "e2": v3(&p.frame.e2),
                "leeway": p.leeway,
                "source": source,
            },
            "effective_mu": g.effective_mu,
            "focus": p3(&g.focus),
            "margin": g.margin,
            "contacts": contacts,
            "quality": quality,
        })
    }

    #[test]
    fn json_is_the_hand_written_contract_byte_for_byte() {
        for g in sample_grasps() {
            let text = serde_json::to_string(&g).unwrap();
            assert_eq!(text, hand_written(&g).to_string(), "{:?}", g.faces);
            let pretty = serde_json::to_string_pretty(&g).unwrap();
            assert_eq!(
                pretty,
                serde_json::to_string_pretty(&hand_written(&g)).unwrap()
            );
            let outcome = StabilityOutcome::Stable(Box::new(g));
            assert_eq!(serde_json::to_string(&outcome).unwrap(), text);
        }
    }

    #[test]
    fn grasps_round_trip() {
        for g in sample_grasps() {
            let text = serde_json::to_string(&g).unwrap();
            let back: StableGrasp = serde_json::from_str(&text).unwrap();
            assert_eq!(back, g);
            let outcome = StabilityOutcome::Stable(Box::new(g));
            let back: StabilityOutcome = serde_json::from_str(&text).unwrap();
            assert_eq!(back, outcome);
        }
    }

    #[test]
    fn failures_round_trip_and_keep_their_layout() {
        let reasons = [
            NoGraspReason::ZeroEffectiveFriction { face: 4 },
            NoGraspReason::NoAdmissibleOrientation,
            NoGraspReason::PlaneMissesFaces,
            NoGraspReason::NonPositiveMargin { margin: 0.0 },
            NoGraspReason::NonPositiveMargin { margin: 1.25e-7 },
            NoGraspReason::NoEquilibrium,
            NoGraspReason::ConesInHalfSpace,
            NoGraspReason::SolverFailed,
        ];
        for reason in reasons {
            let o = StabilityOutcome::NoStableGrasp {
                faces: [0, 2, 5],
                mu: 0.3,
                reason: reason.clone(),
            };
            let text = serde_json::to_string(&o).unwrap();
            let expected = json!({
                "schema_version": 1,
                "status": "no_stable_grasp",
                "reason": reason.to_string(),
                "reason_code": reason.code(),
                "faces": [0, 2, 5],
                "mu": 0.3,
            });
            assert_eq!(text, expected.to_string());
            let back: StabilityOutcome = serde_json::from_str(&text).unwrap();
            assert_eq!(back, o);
        }
    }

    #[test]
    fn every_orientation_source_round_trips() {
        for s in [
            OrientationSource::Natural,
            OrientationSource::MaxMinFriction,
            OrientationSource::Family { angle: 0.5 },
            OrientationSource::Leeway {
                axis: [0.0, 0.6, 0.8],
                angle: -0.1,
            },
            OrientationSource::Given,
        ] {
            let v = serde_json::to_value(s).unwrap();
            assert_eq!(serde_json::from_value::<OrientationSource>(v).unwrap(), s);
        }
        let bad = serde_json::from_value::<OrientationSource>(json!({ "kind": "family" }));
        assert!(bad.unwrap_err().to_string().contains("angle"));
    }

    #[test]
    fn wrong_version_status_or_reason_is_rejected() {
        let g = sample_grasps().remove(0);
        let mut v = serde_json::to_value(&g).unwrap();
        v["schema_version"] = json!(2);
        let e = serde_json::from_value::<StableGrasp>(v.clone()).unwrap_err();
        assert!(e.to_string().contains("schema_version 2"), "{e}");
        let e = serde_json::from_value::<StabilityOutcome>(v.clone()).unwrap_err();
        assert!(e.to_string().contains("schema_version 2"), "{e}");
        v["schema_version"] = json!(1);
        v["status"] = json!("no_stable_grasp");
        let e = serde_json::from_value::<StableGrasp>(v.clone()).unwrap_err();
        assert!(
            e.to_string().contains("status is \"no_stable_grasp\""),
            "{e}"
        );
        v["status"] = json!("maybe");
        let e = serde_json::from_value::<StabilityOutcome>(v.clone()).unwrap_err();
        assert!(e.to_string().contains("status"), "{e}");
        v.as_object_mut().unwrap().remove("status");
        let e = serde_json::from_value::<StabilityOutcome>(v).unwrap_err();
        assert!(e.to_string().contains("missing field `status`"), "{e}");
        let e = serde_json::from_value::<StableGrasp>(json!({ "mu": 0.5 })).unwrap_err();
        assert!(e.to_string().contains("contacts"), "{e}");
        let failure = json!({
            "schema_version": 1, "status": "no_stable_grasp", "faces": [0, 1, 2], "mu": 0.5,
            "reason": "something else", "reason_code": "zero_effective_friction",
        });
        let e = serde_json::from_value::<StabilityOutcome>(failure).unwrap_err();
        assert!(e.to_string().contains("does not match"), "{e}");
    }

    #[test]
    fn focus_method_names() {
        for m in FocusMethod::ALL {
            assert_eq!(m.to_string().parse::<FocusMethod>().unwrap(), m);
            assert_eq!(serde_json::to_value(m).unwrap(), json!(m.name()));
        }
        let e = "simplex".parse::<FocusMethod>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "must be \"lp\" or \"regions\", got \"simplex\""
        );
        assert!(serde_json::from_value::<FocusMethod>(json!("LP")).is_err());
    }
}
