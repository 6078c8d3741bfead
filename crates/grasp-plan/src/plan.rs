//! The whole pipeline (design §1): stable grasp (§3) → default wrist (§4.1) → collision
//! elimination (§4.2) → grasp adjustment (§4.3), with the search beyond the paper over
//! ranked triples × plane orientations × finger assignments × palm sides × arm branches.

use std::time::Instant;

use grasp_core::{
    StabilityOutcome, StabilitySettings, StableGrasp, candidate_orientations,
    grasp_for_orientation, rank_triples, stable_grasp,
};
use grasp_robot::ik::arm_hand::ArmHandIkSolution;
use grasp_robot::{FingertipSet, RobotData};
use nalgebra::{Isometry3, Point3, Unit, UnitQuaternion, Vector3};

use crate::eliminate::{EliminationProblem, LoopResult, LoopStop, eliminate};
use crate::error::PlanError;
use crate::report::{
    CandidateReport, PlanReport, PlanStatus, PoseReport, REPORT_SCHEMA_VERSION, SceneReport,
    Timings,
};
use crate::scene::{PoseSpec, Scene};
use crate::trace::{IterationRecord, RoundRecord, Trace};
use crate::verify::verify_configuration;
use crate::wrist::{
    DefaultWrist, FINGER_NAMES, IdealGraspWeights, approach_side, default_wrist,
    finger_assignments, tip_targets,
};

/// Arm branches tried per default wrist.
pub const BRANCHES_PER_WRIST: usize = 4;

/// Reference configuration for ordering IK branches: the Puma's nominal pose
/// qn = [0, π/4, −π, 0, π/4, 0] with the hand open.
pub fn reference_q(n: usize) -> Vec<f64> {
    use std::f64::consts::{FRAC_PI_4, PI};
    let mut q = vec![0.0; n];
    let arm = [0.0, FRAC_PI_4, -PI, 0.0, FRAC_PI_4, 0.0];
    q[..6.min(n)].copy_from_slice(&arm[..6.min(n)]);
    q
}

/// A planning run: the report, the trace of the reported candidate and its grasps.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The report (also the CLI's JSON).
    pub report: PlanReport,
    /// Every iteration of the reported candidate, all rounds.
    pub trace: Trace,
    /// The grasp of each round of the reported candidate (round order).
    pub grasps: Vec<StableGrasp>,
    /// Palm pose of each round's default wrist (round order).
    pub default_palms: Vec<Isometry3<f64>>,
}

/// One candidate's whole run (rounds 0…).
struct Attempt {
    rounds: Vec<RoundRecord>,
    grasps: Vec<StableGrasp>,
    palms: Vec<Isometry3<f64>>,
    trace: Vec<IterationRecord>,
    /// Index of the round whose final state is reported.
    chosen: usize,
    finals: Vec<LoopResult>,
    assignment: [usize; 3],
}

impl Attempt {
    fn feasible(&self) -> bool {
        self.finals[self.chosen].stop == LoopStop::Feasible
    }
    fn iterations(&self) -> usize {
        self.trace.len()
    }
    fn badness(&self) -> f64 {
        self.finals[self.chosen]
            .last_collisions
            .iter()
            .map(|c| c.depth.max(0.0) + 1e-3)
            .sum()
    }
}

/// Plans a grasp for the scene.
///
/// `Err` only for wrong input (invalid settings); every planning outcome — feasible,
/// infeasible, no stable grasp — is a status in the report.
pub fn plan(scene: &Scene) -> Result<Plan, PlanError> {
    let start = Instant::now();
    let settings = &scene.file.settings;
    settings.validate()?;
    let mu = scene.mu();
    let stab = StabilitySettings {
        method: settings.stability.method,
        max_rank_faces: settings.search.max_faces,
        ..StabilitySettings::default()
    };
    // §3: the stable grasps to try, in order.
    let triples: Vec<[usize; 3]> = match scene.file.object.faces {
        Some(f) => vec![f],
        None => rank_triples(&scene.object, mu, &stab, settings.search.max_triples)
            .map_err(|e| match e {
                // Names the object file and the limit (`settings.search.max_faces`).
                e @ grasp_core::Error::TooManyFaces { .. } => PlanError::Object {
                    source_name: format!(
                        "{} (settings.search.max_faces)",
                        scene_report(scene).object
                    ),
                    source: e,
                },
                e => PlanError::Stability(e),
            })?
            .iter()
            .map(|g| g.faces)
            .collect(),
    };
    let mut grasps: Vec<StableGrasp> = Vec::new();
    let mut no_grasp_reason = None;
    let mut blocked: Option<String> = None;
    for &faces in &triples {
        let candidates = candidate_orientations(&scene.object, faces, mu, &stab)
            .map_err(PlanError::Stability)?;
        for c in candidates.iter().take(settings.search.max_planes) {
            match grasp_for_orientation(&scene.object, faces, mu, &c.normal, &stab)
                .map_err(PlanError::Stability)?
            {
                StabilityOutcome::Stable(g) => match blocked_tip(scene, &g) {
                    None => grasps.push(*g),
                    Some(why) => {
                        blocked.get_or_insert(why);
                    }
                },
                StabilityOutcome::NoStableGrasp { reason, .. } => {
                    no_grasp_reason.get_or_insert_with(|| reason.to_string());
                }
            }
        }
    }
    let stability_ms = ms(start);
    if grasps.is_empty() {
        // Stable grasps whose fingertips would sit inside an obstacle make the scene
        // infeasible, not the object ungraspable.
        let (status, reason) = if let Some(why) = blocked {
            (
                PlanStatus::Infeasible,
                format!("every stable grasp is blocked by an obstacle: {why}"),
            )
        } else if let Some(faces) = scene.file.object.faces {
            let outcome =
                stable_grasp(&scene.object, faces, mu, &stab).map_err(PlanError::Stability)?;
            let reason = match outcome {
                StabilityOutcome::NoStableGrasp { reason, .. } => {
                    format!("faces {faces:?}: {reason}")
                }
                StabilityOutcome::Stable(_) => no_grasp_reason.unwrap_or_default(),
            };
            (PlanStatus::NoStableGrasp, reason)
        } else {
            (
                PlanStatus::NoStableGrasp,
                format!(
                    "no face triple of the object ({} faces) admits a stable grasp",
                    scene.object.face_count()
                ),
            )
        };
        let report = base_report(scene, status, Some(reason), start, stability_ms);
        return Ok(Plan {
            report,
            trace: Trace::default(),
            grasps: Vec::new(),
            default_palms: Vec::new(),
        });
    }

    // §4: walk the candidates.
    let model = &scene.robot;
    let kin = &scene.kinematics;
    let tips = FingertipSet::new(
        model,
        std::array::from_fn(|f| {
            (
                scene.file.robot.fingertip_links[f].as_str(),
                Vector3::zeros(),
            )
        }),
    )
    .map_err(|e| robot_error(scene, e))?;
    let obstacle_names: Vec<String> = scene.obstacle_names();
    let allowed: Vec<(String, String)> = Vec::new();
    let wrist_link = model
        .link_index("puma_link6")
        .map_err(|e| robot_error(scene, e))?;
    let weights = IdealGraspWeights::default();
    let q_ref = reference_q(model.dof());
    let mut data = RobotData::new(model);
    data.set_base_pose(scene.base_pose);
    let mut tried: Vec<CandidateReport> = Vec::new();
    let mut best: Option<Attempt> = None;
    let mut runs = 0usize;
    'search: for (gi, grasp) in grasps.iter().enumerate() {
        let preferred = approach_side(&scene.base_pose, grasp);
        for side in [preferred, -preferred] {
            // Both finger orders of each thumb choice, the cheaper ideal grasp first.
            let mut wrists = Vec::with_capacity(6);
            for assignment in finger_assignments(grasp) {
                wrists.push(
                    default_wrist(
                        kin,
                        &scene.base_pose,
                        grasp,
                        scene.tip_radius(),
                        assignment,
                        side,
                        &weights,
                        &q_ref,
                    )
                    .map_err(|e| robot_error(scene, e))?,
                );
            }
            for pair in wrists.chunks_mut(2) {
                pair.sort_by(|a, b| a.cost.total_cmp(&b.cost));
            }
            for wrist in &wrists {
                let assignment = wrist.assignment;
                let fingers = finger_names(assignment);
                if wrist.solutions.is_empty() {
                    tried.push(CandidateReport {
                        faces: grasp.faces,
                        plane: gi,
                        fingers,
                        arm_branch: None,
                        outcome: if wrist.cost >= 100.0 {
                            "a finger cannot reach its contact from any palm pose found".into()
                        } else {
                            "the arm cannot reach the default palm pose".into()
                        },
                        iterations: 0,
                    });
                    continue;
                }
                for (branch, solution) in distinct_arm_branches(&wrist.solutions)
                    .into_iter()
                    .enumerate()
                {
                    if runs >= settings.search.max_candidates {
                        break 'search;
                    }
                    runs += 1;
                    let attempt = run_candidate(
                        scene,
                        &tips,
                        &obstacle_names,
                        &allowed,
                        wrist_link,
                        &mut data,
                        grasp,
                        wrist,
                        solution,
                        &weights,
                        &stab,
                    )?;
                    tried.push(CandidateReport {
                        faces: grasp.faces,
                        plane: gi,
                        fingers: fingers.clone(),
                        arm_branch: Some(branch),
                        outcome: if attempt.feasible() {
                            "feasible".into()
                        } else {
                            attempt.finals[attempt.chosen].stop.describe().into()
                        },
                        iterations: attempt.iterations(),
                    });
                    let better = match &best {
                        None => true,
                        Some(b) => attempt.badness() < b.badness(),
                    };
                    let feasible = attempt.feasible();
                    if better || feasible {
                        best = Some(attempt);
                    }
                    if feasible {
                        break 'search;
                    }
                }
            }
        }
    }
    let feasibility_ms = ms(start) - stability_ms;
    let Some(attempt) = best else {
        let reason = format!(
            "no default wrist configuration is reachable: {} candidates tried ({})",
            tried.len(),
            tried.first().map(|c| c.outcome.as_str()).unwrap_or("none")
        );
        let mut report = base_report(
            scene,
            PlanStatus::Infeasible,
            Some(reason),
            start,
            stability_ms,
        );
        report.stability = Some(grasps[0].clone());
        report.candidates = tried;
        report.timings.feasibility_ms = feasibility_ms;
        return Ok(Plan {
            report,
            trace: Trace::default(),
            grasps: vec![grasps[0].clone()],
            default_palms: Vec::new(),
        });
    };
    finish(
        scene,
        &tips,
        attempt,
        tried,
        start,
        stability_ms,
        feasibility_ms,
    )
}

/// Why a grasp cannot be used whatever the robot does: a fingertip sphere on its contact
/// would overlap an obstacle (e.g. the table under the object's bottom face).
fn blocked_tip(scene: &Scene, grasp: &StableGrasp) -> Option<String> {
    let clearance = scene.file.settings.feasibility.clearance;
    for (c, target) in tip_targets(grasp, scene.tip_radius()).iter().enumerate() {
        if let Some((i, gap)) = scene.world.sphere_clearance(target, scene.tip_radius())
            && gap < clearance
        {
            return Some(format!(
                "the fingertip on face {} would be inside obstacle `{}` ({:.1} mm clearance)",
                grasp.contacts[c].face,
                scene.world.obstacles()[i].name,
                gap * 1e3
            ));
        }
    }
    None
}

fn ms(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

fn robot_error(scene: &Scene, source: grasp_robot::Error) -> PlanError {
    PlanError::Robot {
        urdf: scene.urdf_path.display_name(),
        source,
    }
}

fn finger_names(assignment: [usize; 3]) -> [String; 3] {
    std::array::from_fn(|c| FINGER_NAMES[assignment[c]].to_owned())
}

/// The nearest solution of each distinct arm branch, at most [`BRANCHES_PER_WRIST`].
fn distinct_arm_branches(solutions: &[ArmHandIkSolution]) -> Vec<&ArmHandIkSolution> {
    let mut out: Vec<&ArmHandIkSolution> = Vec::new();
    for s in solutions {
        let same = |o: &&ArmHandIkSolution| {
            o.q[..6]
                .iter()
                .zip(&s.q[..6])
                .all(|(a, b)| (a - b).abs() < 1e-6)
        };
        if !out.iter().any(same) {
            out.push(s);
            if out.len() == BRANCHES_PER_WRIST {
                break;
            }
        }
    }
    out
}

/// Round 0 from `solution`, then grasp adjustment rounds (§4.3).
#[allow(clippy::too_many_arguments)]
fn run_candidate(
    scene: &Scene,
    tips: &FingertipSet,
    obstacle_names: &[String],
    allowed: &[(String, String)],
    wrist_link: usize,
    data: &mut RobotData,
    grasp: &StableGrasp,
    wrist: &DefaultWrist,
    solution: &ArmHandIkSolution,
    weights: &IdealGraspWeights,
    stab: &StabilitySettings,
) -> Result<Attempt, PlanError> {
    let settings = &scene.file.settings;
    let mut attempt = Attempt {
        rounds: Vec::new(),
        grasps: Vec::new(),
        palms: Vec::new(),
        trace: Vec::new(),
        chosen: 0,
        finals: Vec::new(),
        assignment: wrist.assignment,
    };
    let mut grasp = grasp.clone();
    let mut palm = wrist.palm;
    let mut q0 = solution.q.clone();
    for round in 0..=settings.adjustment.rounds {
        let targets = by_finger(wrist.assignment, tip_targets(&grasp, scene.tip_radius()));
        let contacts = by_finger(
            wrist.assignment,
            std::array::from_fn(|c| grasp.contacts[c].point),
        );
        let problem = EliminationProblem {
            model: &scene.robot,
            world: &scene.world,
            obstacle_names,
            tips,
            targets,
            contact_points: contacts,
            settings: &settings.feasibility,
            allowed_pairs: allowed,
            wrist_link,
            finger_dofs: scene.kinematics.finger_dofs,
        };
        let result = eliminate(&problem, data, &q0, round, &mut attempt.trace)
            .map_err(|e| robot_error(scene, e))?;
        attempt.rounds.push(RoundRecord {
            round,
            plane_normal: grasp.plane.normal,
            tip_targets: targets,
            iterations: result.iterations,
            feasible: result.stop == LoopStop::Feasible,
            stop: result.stop.describe().into(),
        });
        attempt.grasps.push(grasp.clone());
        attempt.palms.push(palm);
        let feasible = result.stop == LoopStop::Feasible;
        let q_end = result.q.clone();
        attempt.finals.push(result);
        if feasible || !attempt.feasible() {
            attempt.chosen = round;
        }
        // Adjust only from a feasible round: the paper moves the plane toward the hand's
        // collision-free orientation (§4.3), not toward a stuck one.
        if round == settings.adjustment.rounds || !feasible {
            break;
        }
        // §4.3: re-plan the grasp plane to match the hand, if it moved.
        let Some((new_grasp, new_wrist)) =
            adjust(scene, data, &grasp, &palm, wrist, &q_end, weights, stab)
                .map_err(|e| robot_error(scene, e))?
        else {
            break;
        };
        let Some(next) = new_wrist.solutions.first() else {
            break;
        };
        grasp = new_grasp;
        palm = new_wrist.palm;
        q0 = next.q.clone();
    }
    Ok(attempt)
}

/// Reorders contact-order values into finger order.
fn by_finger<T: Copy>(assignment: [usize; 3], values: [T; 3]) -> [T; 3] {
    let mut out = values;
    for (c, &f) in assignment.iter().enumerate() {
        out[f] = values[c];
    }
    out
}

/// §4.3: the plane orientation inside the leeway that best matches the hand, its grasp and
/// default wrist (IK ordered by distance to the current configuration). `None` when the
/// hand did not turn, or no better admissible plane exists.
///
/// The hand's palm normal gives the plane normal it would be ideal for,
/// **m**_d = −s·**z**_palm. The new normal is the point furthest along the great circle from
/// the current **m** toward **m**_d at which every effective friction is still at least
/// `leeway_reserve · μ` (bisection) — the admissible orientation nearest **m**_d on that arc.
#[allow(clippy::too_many_arguments)]
fn adjust(
    scene: &Scene,
    data: &mut RobotData,
    grasp: &StableGrasp,
    default_palm: &Isometry3<f64>,
    wrist: &DefaultWrist,
    q_end: &[f64],
    weights: &IdealGraspWeights,
    stab: &StabilitySettings,
) -> Result<Option<(StableGrasp, DefaultWrist)>, grasp_robot::Error> {
    let settings = &scene.file.settings.adjustment;
    let palm_link = scene.robot.link_index("palm")?;
    grasp_robot::forward_kinematics(&scene.robot, data, q_end)?;
    let palm_now = *data.link_pose(palm_link);
    if default_palm.rotation.angle_to(&palm_now.rotation) < settings.min_orientation_change {
        return Ok(None);
    }
    let m = grasp.plane.normal;
    let m_d = -wrist.side * (palm_now.rotation * Vector3::z());
    let mu = scene.mu();
    let normals: [Vector3<f64>; 3] = std::array::from_fn(|i| grasp.contacts[i].normal);
    let ok = |v: &Vector3<f64>| {
        normals.iter().all(|n| {
            grasp_core::friction::effective_friction(v, n, mu) >= settings.leeway_reserve * mu
        })
    };
    let along = |t: f64| slerp_unit(&m, &m_d, t);
    let (mut lo, mut hi) = (0.0, 1.0);
    if ok(&along(1.0)) {
        lo = 1.0;
    } else {
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if ok(&along(mid)) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
    }
    let m_new = along(lo);
    if m_new.dot(&m) > (settings.min_orientation_change).cos() {
        return Ok(None);
    }
    let outcome = match grasp_for_orientation(&scene.object, grasp.faces, mu, &m_new, stab) {
        Ok(o) => o,
        Err(_) => return Ok(None),
    };
    let Some(new_grasp) = outcome.into_grasp() else {
        return Ok(None);
    };
    let new_wrist = default_wrist(
        &scene.kinematics,
        &scene.base_pose,
        &new_grasp,
        scene.tip_radius(),
        wrist.assignment,
        wrist.side,
        weights,
        q_end,
    )?;
    Ok(Some((new_grasp, new_wrist)))
}

/// Unit vector a fraction t along the great circle from a to b.
fn slerp_unit(a: &Vector3<f64>, b: &Vector3<f64>, t: f64) -> Vector3<f64> {
    let ua = Unit::new_normalize(*a);
    let ub = Unit::new_normalize(*b);
    match UnitQuaternion::rotation_between_axis(&ua, &ub) {
        Some(r) => (UnitQuaternion::identity().slerp(&r, t) * ua).into_inner(),
        None => *a,
    }
}

fn base_report(
    scene: &Scene,
    status: PlanStatus,
    reason: Option<String>,
    start: Instant,
    stability_ms: f64,
) -> PlanReport {
    let n = scene.robot.dof();
    let q = vec![0.0; n];
    PlanReport {
        schema_version: REPORT_SCHEMA_VERSION,
        status,
        reason,
        stability: None,
        joint_names: scene
            .robot
            .dof_names()
            .iter()
            .map(|s| s.to_string())
            .collect(),
        q,
        fingertip_links: scene.file.robot.fingertip_links.clone(),
        fingers: FINGER_NAMES.map(String::from),
        wrist_pose: PoseReport::from(&Isometry3::identity()),
        palm_pose: PoseReport::from(&Isometry3::identity()),
        iterations: 0,
        rounds: 0,
        collisions: Vec::new(),
        max_penetration: 0.0,
        fingertip_error: 0.0,
        verification: crate::report::VerificationReport {
            limits_ok: false,
            limit_violations: Vec::new(),
            fingertip_error: f64::NAN,
            tip_tolerance: scene.file.settings.feasibility.tip_tolerance,
            collisions: 0,
            passed: false,
        },
        candidates: Vec::new(),
        scene: scene_report(scene),
        timings: Timings {
            load_ms: 0.0,
            stability_ms,
            feasibility_ms: 0.0,
            total_ms: ms(start),
        },
    }
}

/// The resolved scene for the report.
pub fn scene_report(scene: &Scene) -> SceneReport {
    let o = &scene.file.object;
    SceneReport {
        file: scene.source.display_name(),
        urdf: scene.urdf_path.display_name(),
        base_pose: scene.file.robot.base.clone(),
        object: match (&o.mesh, &o.cuboid) {
            (Some(m), _) => scene.source.resolve(m).display_name(),
            (None, Some(b)) => format!("box {b:?}"),
            (None, None) => String::new(),
        },
        object_pose: PoseSpec::from_isometry(&scene.object_pose),
        mu: o.mu,
        obstacles: scene.obstacles.clone(),
    }
}

fn finish(
    scene: &Scene,
    tips: &FingertipSet,
    attempt: Attempt,
    tried: Vec<CandidateReport>,
    start: Instant,
    stability_ms: f64,
    feasibility_ms: f64,
) -> Result<Plan, PlanError> {
    let model = &scene.robot;
    let chosen = attempt.chosen;
    let grasp = &attempt.grasps[chosen];
    let q = attempt.finals[chosen].q.clone();
    let targets = by_finger(attempt.assignment, tip_targets(grasp, scene.tip_radius()));
    let contacts = by_finger(
        attempt.assignment,
        std::array::from_fn(|c| grasp.contacts[c].point),
    );
    let verification = verify_configuration(scene, tips, &q, &targets, &contacts)
        .map_err(|e| robot_error(scene, e))?;
    let mut data = RobotData::new(model);
    data.set_base_pose(scene.base_pose);
    grasp_robot::forward_kinematics(model, &mut data, &q).map_err(|e| robot_error(scene, e))?;
    let wrist = *data.link_pose(
        model
            .link_index("puma_link6")
            .map_err(|e| robot_error(scene, e))?,
    );
    let palm = *data.link_pose(
        model
            .link_index("palm")
            .map_err(|e| robot_error(scene, e))?,
    );
    let feasible = attempt.feasible() && verification.report.passed;
    let (status, reason) = if feasible {
        (PlanStatus::Feasible, None)
    } else if attempt.feasible() {
        (
            PlanStatus::Infeasible,
            Some(format!(
                "the final configuration failed verification: {}",
                verification.summary
            )),
        )
    } else {
        let blocked: Vec<String> = verification
            .collisions
            .iter()
            .map(|c| format!("{} vs {}", c.link, describe_other(&c.other)))
            .collect();
        (
            PlanStatus::Infeasible,
            Some(format!(
                "no candidate became feasible ({} tried); the best still collides: {}",
                tried.len(),
                if blocked.is_empty() {
                    "none at zero clearance".into()
                } else {
                    blocked.join(", ")
                }
            )),
        )
    };
    let assignment = attempt.assignment;
    let fingertip_links =
        std::array::from_fn(|c| scene.file.robot.fingertip_links[assignment[c]].clone());
    let max_penetration = verification
        .collisions
        .iter()
        .map(|c| c.depth.max(0.0))
        .fold(0.0, f64::max);
    let report = PlanReport {
        schema_version: REPORT_SCHEMA_VERSION,
        status,
        reason,
        stability: Some(grasp.clone()),
        joint_names: model.dof_names().iter().map(|s| s.to_string()).collect(),
        q: q.clone(),
        fingertip_links,
        fingers: finger_names(assignment),
        wrist_pose: PoseReport::from(&wrist),
        palm_pose: PoseReport::from(&palm),
        iterations: attempt.rounds.iter().map(|r| r.iterations).sum(),
        rounds: attempt.rounds.len(),
        fingertip_error: verification.report.fingertip_error,
        max_penetration,
        collisions: verification.collisions.clone(),
        verification: verification.report,
        candidates: tried,
        scene: scene_report(scene),
        timings: Timings {
            load_ms: 0.0,
            stability_ms,
            feasibility_ms,
            total_ms: ms(start),
        },
    };
    Ok(Plan {
        report,
        trace: Trace {
            iterations: attempt.trace,
            rounds: attempt.rounds,
        },
        grasps: attempt.grasps,
        default_palms: attempt.palms,
    })
}

fn describe_other(o: &crate::trace::Contact) -> String {
    match o {
        crate::trace::Contact::Obstacle(n) => n.clone(),
        crate::trace::Contact::Target => "the object".into(),
        crate::trace::Contact::Link(l) => l.clone(),
    }
}

/// Fingertip targets in finger order for a grasp and assignment (for re-checks).
pub fn targets_by_finger(
    grasp: &StableGrasp,
    assignment: [usize; 3],
    tip_radius: f64,
) -> [Point3<f64>; 3] {
    by_finger(assignment, tip_targets(grasp, tip_radius))
}
