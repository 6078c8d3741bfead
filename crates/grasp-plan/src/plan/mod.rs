//! The whole pipeline (see `docs/design.md` §1): stable grasp (§3) → default wrist (§4.1) →
//! collision elimination (§4.2) → grasp adjustment (§4.3), with the search beyond the paper
//! over ranked triples × plane orientations × finger assignments × palm sides × arm
//! branches.
//!
//! The stages, one file each: this module (the stable grasps to try, and [`plan`]),
//! `reachable` (the contact regions a fingertip can reach), `fit` (does the tip fit at its
//! contact), `search` (the candidate search and each candidate's rounds), `adjust` (grasp
//! adjustment, §4.3), `sets` (the grasp set of `settings.grasps` > 1, §4.5 of
//! `docs/design.md`) and `outcome` (the report); below them `context` (the search's state
//! and results) and, lowest, `common` (result types and helpers). Imports run one way:
//! `mod` → `outcome` → `sets` → `context`; `search` → `adjust` → `context`; `context` →
//! `fit`, `common`.

mod adjust;
mod common;
mod context;
mod fit;
mod outcome;
mod reachable;
mod search;
mod sets;

use std::time::Instant;

use grasp_core::{
    StabilityOutcome, StabilitySettings, StableGrasp, candidate_orientations,
    grasp_for_orientation, rank_triples,
};

pub use self::common::{BRANCHES_PER_WRIST, Plan, SetMember, reference_q, targets_by_finger};
use self::common::{StableGrasps, ms};
use self::context::SearchContext;
use self::outcome::Clock;
pub use self::outcome::scene_report;
pub use self::sets::{contact_distance, distinct, grasp_scores};
use crate::error::PlanError;
use crate::report::PlanStatus;
use crate::scene::Scene;
use crate::wrist::tip_targets;

/// Plans a grasp for the scene.
///
/// `Err` only for wrong input (invalid settings); every planning outcome — feasible,
/// infeasible, no stable grasp — is a status in the report.
pub fn plan(scene: &Scene) -> Result<Plan, PlanError> {
    let start = Instant::now();
    let settings = &scene.file.settings;
    settings.validate()?;
    let (stab, regions) = reachable_settings(scene);
    let full = settings.search.max_triples;
    let first = first_ranking_size(scene, &stab);
    let mut plan = if first < full {
        // A quick attempt on the best triple with a share of the candidates; when it does
        // not succeed, the plan with the whole ranking, as without it.
        let share = settings.search.max_candidates.div_ceil(full);
        let quick = plan_with(scene, &stab, start, 0.0, first, share)?;
        if quick.report.status == PlanStatus::Feasible {
            quick
        } else {
            let spent = quick.report.timings.feasibility_ms;
            plan_with(
                scene,
                &stab,
                start,
                spent,
                full,
                settings.search.max_candidates,
            )?
        }
    } else {
        plan_with(
            scene,
            &stab,
            start,
            0.0,
            full,
            settings.search.max_candidates,
        )?
    };
    if plan.report.status == PlanStatus::NoStableGrasp && regions.area_removed_m2 > 0.0 {
        // Say that the object itself may well be graspable: the obstacles took the rest.
        if let Some(reason) = &mut plan.report.reason {
            reason.push_str(&format!(
                " within reach of a fingertip clear of {} ({:.0} % of the face area cut away: \
                 {} faces dropped, {} clipped)",
                regions.obstacles.join(", "),
                100.0 * regions.area_removed_m2 / regions.area_total_m2.max(f64::MIN_POSITIVE),
                regions.faces_dropped,
                regions.faces_clipped
            ));
        }
    }
    plan.report.candidate_regions = regions;
    Ok(plan)
}

/// How many ranked triples the first planning attempt asks for: the best alone when the
/// ranking is approximate (an approximated facet set, `rank_optimality_tolerance` > 0),
/// one grasp is wanted and the ranking chooses the triples — proving the top 12 among
/// thousands of near-ties costs several times proving the best, and the planner usually
/// succeeds on it; when it does not, [`plan`] plans again with the whole
/// `settings.search.max_triples`. Otherwise (exact faces, grasp sets, named faces) all of
/// them at once.
fn first_ranking_size(scene: &Scene, stab: &StabilitySettings) -> usize {
    let settings = &scene.file.settings;
    if stab.rank_optimality_tolerance > 0.0
        && settings.grasps == 1
        && scene.file.object.faces.is_none()
    {
        1
    } else {
        settings.search.max_triples
    }
}

/// §3 and §4 with the top `top_k` ranked triples (or the scene's named faces) and at most
/// `max_runs` candidates; `feasibility_ms` of earlier attempts (since `start`) is not
/// counted as the stability stage's.
fn plan_with(
    scene: &Scene,
    stab: &StabilitySettings,
    start: Instant,
    feasibility_ms: f64,
    top_k: usize,
    max_runs: usize,
) -> Result<Plan, PlanError> {
    // §3: the stable grasps to try, in order.
    let triples = candidate_triples(scene, stab, top_k)?;
    // Quality (ε, grip force) only for the grasps that are shown ([`fill_quality`]).
    let search_stab = stab.clone().without_quality();
    let found = stable_grasps(scene, &triples, &search_stab)?;
    let clock = Clock {
        start,
        stability_ms: ms(start) - feasibility_ms,
    };
    if found.grasps.is_empty() {
        return outcome::no_grasp_plan(scene, stab, found, clock);
    }
    // §4: walk the candidates.
    let mut ctx = SearchContext::new(scene, &search_stab, stab)?;
    ctx.max_runs = max_runs;
    let result = ctx.search(&found.grasps)?;
    outcome::search_plan(scene, &ctx.tips, &found.grasps, result, stab, clock)
}

/// The stability settings of the scene: when the ranking chooses the triples (and
/// `settings.search.reachable_regions`), with the
/// contact regions cut to what a fingertip can touch clear of the obstacles
/// ([`reachable::restrict_to_reachable`]) and what that removed.
fn reachable_settings(scene: &Scene) -> (StabilitySettings, crate::report::ContactRegionsReport) {
    let stab = stability_settings(scene);
    if scene.file.object.faces.is_some() || !scene.file.settings.search.reachable_regions {
        return (stab, Default::default());
    }
    reachable::restrict_to_reachable(
        &scene.object,
        &scene.world,
        scene.tip_radius(),
        scene.file.settings.feasibility.clearance,
        crate::eliminate::TIP_CONTACT_TOLERANCE,
        stab,
    )
}

/// The stability stage's settings from the planner's: those of a fingertip of the scene's
/// tip radius at its μ ([`crate::verdict::fingertip_stability`], which `grasp rank` and
/// Python share), with the ranking's face limit.
fn stability_settings(scene: &Scene) -> StabilitySettings {
    let settings = &scene.file.settings;
    StabilitySettings {
        max_rank_faces: settings.search.max_faces,
        ..crate::verdict::fingertip_stability(
            &scene.object,
            scene.mu(),
            scene.tip_radius(),
            &settings.stability,
        )
    }
}

/// The face triples to try: the scene's `object.faces`, else the top `top_k` ranked
/// triples (§3).
fn candidate_triples(
    scene: &Scene,
    stab: &StabilitySettings,
    top_k: usize,
) -> Result<Vec<[usize; 3]>, PlanError> {
    Ok(match scene.file.object.faces {
        Some(f) => vec![f],
        None => rank_triples(&scene.object, scene.mu(), stab, top_k)
            .map_err(|e| match e {
                // Names the object file and the limit (`settings.search.max_faces`).
                e @ grasp_core::Error::TooManyFaces { .. } => PlanError::Object {
                    source_name: format!("{} (settings.search.max_faces)", scene.object_name()),
                    source: e,
                },
                e => PlanError::Stability(e),
            })?
            .iter()
            .map(|g| g.faces)
            .collect(),
    })
}

/// The stable grasp of each triple and candidate plane orientation (at most
/// `settings.search.max_planes` per triple), without those an obstacle blocks.
fn stable_grasps(
    scene: &Scene,
    triples: &[[usize; 3]],
    stab: &StabilitySettings,
) -> Result<StableGrasps, PlanError> {
    let mu = scene.mu();
    let mut found = StableGrasps {
        grasps: Vec::new(),
        no_grasp_reason: None,
        blocked: None,
    };
    for &faces in triples {
        let candidates =
            candidate_orientations(&scene.object, faces, mu, stab).map_err(PlanError::Stability)?;
        for c in candidates
            .iter()
            .take(scene.file.settings.search.max_planes)
        {
            match grasp_for_orientation(&scene.object, faces, mu, &c.normal, stab)
                .map_err(PlanError::Stability)?
            {
                StabilityOutcome::Stable(g) => match blocked_tip(scene, &g) {
                    None => found.grasps.push(*g),
                    Some(why) => {
                        found.blocked.get_or_insert(why);
                    }
                },
                StabilityOutcome::NoStableGrasp { reason, .. } => {
                    found
                        .no_grasp_reason
                        .get_or_insert_with(|| reason.to_string());
                }
            }
        }
    }
    Ok(found)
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
