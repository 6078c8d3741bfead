//! Diagnosis of the physics sweep (`physics_verify`'s ignored sweep): per failing object,
//! which phase fails first, and what rapier's contacts look like then (normal vs planned
//! face normal, contact point vs planned point in the object frame, penetration, force
//! balance). Run with
//! `cargo test --release -p grasp-plan --test physics_diagnose -- --ignored --nocapture`.

use grasp_core::{Polyhedron, StabilitySettings, rank_triples};
use grasp_plan::objects::generate_objects;
use grasp_plan::physics::{
    ObjectShape, PhysicsContact, PhysicsSettings, SimFrame, SimObserver, verify_physics_observed,
};
use nalgebra::{Point3, Vector3};

const MU: f64 = 0.5;
fn tip_radius() -> f64 {
    std::env::var("DIAG_TIP")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.01)
}

fn edge_distance(poly: &Polyhedron, face: usize, p: &Point3<f64>) -> f64 {
    let pts: Vec<Point3<f64>> = poly.face_points(face).collect();
    let mut best = f64::INFINITY;
    for k in 0..pts.len() {
        let (a, b) = (pts[k], pts[(k + 1) % pts.len()]);
        let ab = b - a;
        let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
        best = best.min((a + t * ab - p).norm());
    }
    best
}

#[derive(Default, Clone)]
struct Snap {
    step: usize,
    phase: usize,
    lines: Vec<String>,
}

fn describe(f: &SimFrame<'_>, planned: &[PhysicsContact; 3], mass: f64, g: f64) -> Vec<String> {
    let inv = f.object.inverse();
    let mut lines = Vec::new();
    let mut total = Vector3::new(0.0, 0.0, -mass * g) + f.external_force;
    for c in f.contacts {
        total += c.force;
        let pc = &planned[c.tip];
        let local = inv * c.point;
        let local_n = inv.rotation * c.normal;
        let fn_ = -c.force.dot(&c.normal);
        let ft = (c.force + fn_ * c.normal).norm();
        lines.push(format!(
            "  tip{} n∠face {:6.2}° |p−p_plan| {:.4} m dist {:+.5} m fₙ {:.3} N fₜ/fₙ {:.3}",
            c.tip,
            local_n.angle(&pc.normal).to_degrees(),
            (local - pc.point).norm(),
            c.distance_m,
            fn_,
            if fn_ > 0.0 { ft / fn_ } else { f64::NAN }
        ));
    }
    let per_tip: Vec<usize> = (0..3)
        .map(|i| f.contacts.iter().filter(|c| c.tip == i).count())
        .collect();
    lines.push(format!(
        "  contacts per tip {per_tip:?}, net force on object {:.3e} N, tips moved {:.4} {:.4} {:.4} m",
        total.norm(),
        (f.tips[0] - (planned[0].point + tip_radius() * planned[0].normal)).norm(),
        (f.tips[1] - (planned[1].point + tip_radius() * planned[1].normal)).norm(),
        (f.tips[2] - (planned[2].point + tip_radius() * planned[2].normal)).norm(),
    ));
    lines
}

#[test]
#[ignore = "diagnostic print-out of the physics sweep"]
fn diagnose_sweep() {
    let n: usize = std::env::var("DIAG_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100);
    let only: Option<String> = std::env::var("DIAG_ONLY").ok();
    // DIAG_SETTINGS: a JSON object of PhysicsSettings fields to override.
    let s: PhysicsSettings = std::env::var("DIAG_SETTINGS")
        .ok()
        .map(|j| serde_json::from_str(&j).expect("DIAG_SETTINGS is PhysicsSettings JSON"))
        .unwrap_or_default();
    let objs = generate_objects(n, 2026).expect("objects");
    for o in &objs {
        if only.as_ref().is_some_and(|x| !o.name.contains(x.as_str())) {
            continue;
        }
        let Ok(g) = rank_triples(&o.polyhedron, MU, &StabilitySettings::default(), 1) else {
            continue;
        };
        let Some(g) = g.first() else { continue };
        let planned = PhysicsContact::from_grasp(g);
        let mass = s.density * o.polyhedron.volume();
        let mut first: Vec<Snap> = Vec::new();
        let mut fail: Option<Snap> = None;
        let limit_d = s.max_displacement_m;
        let limit_r = s.max_rotation_deg;
        let mut p0: Option<(Vector3<f64>, nalgebra::UnitQuaternion<f64>)> = None;
        let mut on = |f: &SimFrame<'_>| {
            let com = f.object * o.polyhedron.centroid();
            let mid = (f.tips[0].coords + f.tips[1].coords + f.tips[2].coords) / 3.0;
            let rel = (com.coords - mid, f.object.rotation);
            let (d0, r0) = *p0.get_or_insert(rel);
            let d = (rel.0 - d0).norm();
            let r = (r0.inverse() * rel.1).angle().to_degrees();
            if [1usize, 50, 250].contains(&f.step) {
                first.push(Snap {
                    step: f.step,
                    phase: f.phase,
                    lines: describe(f, &planned, mass, s.gravity),
                });
            }
            if fail.is_none() && (d >= 0.5 * limit_d || r >= 0.5 * limit_r) {
                let mut lines = describe(f, &planned, mass, s.gravity);
                lines.insert(
                    0,
                    format!("  half-limit reached: disp {d:.4} m rot {r:.2}°"),
                );
                fail = Some(Snap {
                    step: f.step,
                    phase: f.phase,
                    lines,
                });
            }
        };
        let v = verify_physics_observed(
            &o.polyhedron,
            &ObjectShape::of_polyhedron(&o.polyhedron),
            &planned,
            MU,
            tip_radius(),
            &s,
            Some(SimObserver {
                rate_hz: 1e9,
                on_frame: &mut on,
            }),
        )
        .expect("valid");
        if v.passed && only.is_none() {
            continue;
        }
        let edges: Vec<String> = (0..3)
            .map(|i| {
                format!(
                    "{:.4}",
                    edge_distance(&o.polyhedron, g.faces[i], &g.contacts[i].point)
                )
            })
            .collect();
        let cos: Vec<String> = (0..3)
            .map(|i| {
                format!(
                    "{:.1}°",
                    planned[i]
                        .force_direction
                        .angle(&-planned[i].normal)
                        .to_degrees()
                )
            })
            .collect();
        println!(
            "== {} ({}) {} | mass {:.4} kg margin {:.3e} faces {:?} edge dist {:?} push∠n {:?} mᵢ {:?} pushes {:?} fn_min {:?}",
            o.name,
            o.kind.name(),
            v.summary(),
            mass,
            g.margin,
            g.faces,
            edges,
            cos,
            planned
                .iter()
                .map(|c| format!("{:.3}", c.force_magnitude))
                .collect::<Vec<_>>(),
            v.push_forces_n
                .iter()
                .map(|x| format!("{x:.3}"))
                .collect::<Vec<_>>(),
            v.min_normal_forces_n
                .iter()
                .map(|x| format!("{x:.3}"))
                .collect::<Vec<_>>(),
        );
        for sn in first.iter().chain(fail.iter()) {
            println!(" step {} phase {}", sn.step, sn.phase);
            for l in &sn.lines {
                println!("{l}");
            }
        }
    }
}
