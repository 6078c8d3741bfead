//! The physics simulation appended to the plan's MCAP, read back with the `mcap`
//! crate and decoded with the `foxglove` schemas: the original messages are kept, the
//! simulated poses and contact forces are the recorded ones, one result per phase.

use foxglove::Decode;
use foxglove::messages as fg;
use grasp_plan::mcap_log::write_plan_mcap;
use grasp_plan::physics::{ObjectShape, PhysicsContact, PhysicsSettings, verify_physics_recorded};
use grasp_plan::record::{
    PHYSICS_OBJECT_FRAME, TOPIC_PHYSICS_RESULT, TOPIC_PHYSICS_SCENE, TOPIC_PHYSICS_TF,
    append_simulation, physics_tip_frame,
};
use grasp_plan::{Scene, plan};

fn count(bytes: &[u8]) -> std::collections::BTreeMap<String, (usize, String)> {
    let mut seen = std::collections::BTreeMap::new();
    for m in mcap::MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        let schema = m
            .channel
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default();
        seen.entry(m.channel.topic.clone()).or_insert((0, schema)).0 += 1;
    }
    seen
}

#[test]
fn simulation_is_appended_to_the_plan_mcap_and_reads_back() {
    let scene = Scene::builtin_default().unwrap();
    let p = plan(&scene).unwrap();
    let dir = grasp_testkit::ScratchDir::new("physics-mcap");
    let path = dir.join("grasp.mcap");
    write_plan_mcap(&path, &scene, &p).unwrap();
    let before = std::fs::read(&path).unwrap();
    let original = count(&before);
    let last_plan_time = mcap::MessageStream::new(&before)
        .unwrap()
        .map(|m| m.unwrap().log_time)
        .max()
        .unwrap();

    let grasp = p.report.stability.as_ref().expect("a stable grasp");
    let (contacts, mu) = (PhysicsContact::from_grasp(grasp), grasp.mu);
    let s = PhysicsSettings::default();
    let shape = ObjectShape::of_scene(&scene);
    let (v, rec) = verify_physics_recorded(
        &scene.object,
        &shape,
        &contacts,
        mu,
        scene.tip_radius(),
        &s,
        50.0,
    )
    .unwrap();
    // 50 Hz at dt = 2 ms: every 10th step, plus the initial state (3250 steps, phase ends
    // on multiples of 10).
    assert_eq!(rec.samples.len(), 3250 / 10 + 1);
    let stats = append_simulation(&path, &scene.object, &rec, &v).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(stats.bytes as usize, bytes.len());
    let after = count(&bytes);

    // Every original channel keeps its messages and schema.
    for (topic, n) in &original {
        assert_eq!(&after[topic], n, "{topic}");
    }
    assert_eq!(
        after[TOPIC_PHYSICS_TF],
        (rec.samples.len(), "foxglove.FrameTransforms".into())
    );
    assert_eq!(after[TOPIC_PHYSICS_SCENE].0, rec.samples.len() + 1);
    assert_eq!(after[TOPIC_PHYSICS_SCENE].1, "foxglove.SceneUpdate");
    // One result per phase (settle + 6) and the whole verification.
    assert_eq!(after[TOPIC_PHYSICS_RESULT].0, 8);
    assert_eq!(
        stats.messages as usize,
        rec.samples.len() * 2 + 1 + 8,
        "messages added"
    );
    assert!(stats.start_ns > last_plan_time);

    // The transforms are the recorded poses, at start + simulated time.
    let tf: Vec<_> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == TOPIC_PHYSICS_TF)
        .collect();
    for (k, m) in tf.iter().enumerate().step_by(37) {
        let sample = &rec.samples[k];
        assert_eq!(
            m.log_time,
            stats.start_ns + (sample.time_s * 1e9).round() as u64
        );
        let msg = fg::FrameTransforms::decode(&m.data[..]).unwrap();
        assert_eq!(msg.transforms.len(), 4);
        let o = &msg.transforms[0];
        assert_eq!(o.child_frame_id, PHYSICS_OBJECT_FRAME);
        let t = o.translation.as_ref().unwrap();
        let want = sample.object.translation.vector;
        assert!((t.x - want.x).abs() + (t.y - want.y).abs() + (t.z - want.z).abs() < 1e-12);
        for i in 0..3 {
            let tip = &msg.transforms[i + 1];
            assert_eq!(tip.child_frame_id, physics_tip_frame(i));
            let t = tip.translation.as_ref().unwrap();
            assert!((t.x - sample.tips[i].x).abs() < 1e-12);
        }
    }

    // Contact forces as arrows: one per recorded contact with a force; the forces on the
    // object balance gravity while settling (quasi-static hold).
    let scene_msgs: Vec<fg::SceneUpdate> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == TOPIC_PHYSICS_SCENE)
        .map(|m| fg::SceneUpdate::decode(&m.data[..]).unwrap())
        .collect();
    let first = &scene_msgs[0];
    assert_eq!(first.entities.len(), 4, "object and three balls");
    assert!(first.entities.iter().all(|e| e.frame_locked));
    let k = 20; // 0.4 s, settling
    let arrows = &scene_msgs[k + 1].entities[0].arrows;
    let forced = rec.samples[k]
        .contacts
        .iter()
        .filter(|c| c.force.norm() > 0.0)
        .count();
    assert_eq!(arrows.len(), forced);
    assert!(forced >= 3, "all three balls touch while settling");
    let net: nalgebra::Vector3<f64> = rec.samples[k].contacts.iter().map(|c| c.force).sum();
    let weight = rec.weight_n;
    assert!(
        (net - nalgebra::Vector3::new(0.0, 0.0, weight)).norm() < 0.05 * weight,
        "contacts carry the weight: {net:?} vs {weight}"
    );

    // Results: the phases in order, then the verification as in the report.
    let results: Vec<serde_json::Value> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == TOPIC_PHYSICS_RESULT)
        .map(|m| serde_json::from_slice(&m.data).unwrap())
        .collect();
    assert_eq!(results[0]["name"], "settle");
    assert_eq!(results[1]["name"], "+x");
    assert_eq!(results[6]["name"], "-z");
    for (i, d) in v.disturbances.iter().enumerate() {
        assert_eq!(results[i + 1]["max_displacement_m"], d.max_displacement_m);
        assert_eq!(results[i + 1]["passed"], d.passed);
    }
    assert_eq!(results[7], serde_json::to_value(&v).unwrap());

    // Appending again replaces the simulation: same counts, same start.
    let again = append_simulation(&path, &scene.object, &rec, &v).unwrap();
    assert_eq!(again.start_ns, stats.start_ns);
    assert_eq!(count(&std::fs::read(&path).unwrap()), after);
    drop(dir);
}

/// An L-shaped prism (2 × 2 square minus a 1 × 1 corner, `unit` m, height `h`) whose
/// non-convex caps start their loops at a vertex that does not see the whole L, so a fan
/// from the first vertex would leave the polygon.
fn l_prism(unit: f64, h: f64) -> grasp_core::Polyhedron {
    let outline = [
        (2.0, 1.0),
        (1.0, 1.0),
        (1.0, 2.0),
        (0.0, 2.0),
        (0.0, 0.0),
        (2.0, 0.0),
    ];
    let n = outline.len();
    let mut vertices = Vec::new();
    for z in [0.0, h] {
        for &(x, y) in &outline {
            vertices.push(nalgebra::Point3::new(x * unit, y * unit, z));
        }
    }
    let bottom: Vec<usize> = (0..n).rev().collect();
    let top: Vec<usize> = (n..2 * n).collect();
    let mut faces = vec![bottom, top];
    for i in 0..n {
        let j = (i + 1) % n;
        faces.push(vec![i, j, n + j, n + i]);
    }
    grasp_core::Polyhedron::new(vertices, faces).expect("L prism")
}

/// Whether `p` lies in the closed L polygon of [`l_prism`] (in units).
fn in_l(p: (f64, f64)) -> bool {
    let eps = 1e-9;
    let in_box = |x0: f64, y0: f64, x1: f64, y1: f64| {
        p.0 >= x0 - eps && p.0 <= x1 + eps && p.1 >= y0 - eps && p.1 <= y1 + eps
    };
    in_box(0.0, 0.0, 2.0, 1.0) || in_box(0.0, 0.0, 1.0, 2.0)
}

#[test]
fn non_convex_faces_are_triangulated_inside_the_polygon_in_the_physics_scene() {
    let (unit, h) = (0.02, 0.01);
    let object = l_prism(unit, h);
    let caps: Vec<_> = object.faces().iter().filter(|f| !f.convex).collect();
    assert_eq!(caps.len(), 2, "both caps are non-convex faces");
    // A fan from the first vertex would be wrong for both caps: some fan triangle turns
    // clockwise about the face normal (it covers the notch).
    for cap in &caps {
        let q = |k: usize| object.vertices()[cap.vertices[k]].coords;
        let fan_ok = (1..cap.vertices.len() - 1)
            .all(|k| (q(k) - q(0)).cross(&(q(k + 1) - q(0))).dot(&cap.normal) > 0.0);
        assert!(!fan_ok, "the test needs a cap a fan gets wrong");
    }

    // An empty recording to append to.
    let dir = std::env::temp_dir().join(format!("grasp-physics-l-prism-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("empty.mcap");
    let mut w = mcap::Writer::new(std::io::BufWriter::new(
        std::fs::File::create(&path).unwrap(),
    ))
    .unwrap();
    w.finish().unwrap();
    drop(w);
    let rec = grasp_plan::physics::SimRecording {
        tip_radius: 0.005,
        weight_n: 1.0,
        samples: Vec::new(),
    };
    let v = grasp_plan::physics::PhysicsVerification {
        engine: grasp_plan::physics::ENGINE.into(),
        engine_version: grasp_plan::physics::ENGINE_VERSION.into(),
        passed: false,
        reason: Some("not simulated".into()),
        mass_kg: 0.0,
        mu_planned: 0.5,
        mu_simulated: 0.5,
        min_normal_forces_n: Vec::new(),
        push_forces_n: Vec::new(),
        settle: None,
        disturbances: Vec::new(),
        simulated_s: 0.0,
        steps: 0,
        settings: PhysicsSettings::default(),
        shape: String::new(),
    };
    append_simulation(&path, &object, &rec, &v).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let first = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .find(|m| m.channel.topic == TOPIC_PHYSICS_SCENE)
        .map(|m| fg::SceneUpdate::decode(&m.data[..]).unwrap())
        .expect("the scene message");
    let entity = first
        .entities
        .iter()
        .find(|e| e.id == "physics/object")
        .expect("object entity");
    let list = &entity.triangles[0];
    let p = |i: u32| {
        let q = &list.points[i as usize];
        nalgebra::Vector3::new(q.x, q.y, q.z)
    };
    let mut total = 0.0;
    let mut top = 0.0;
    for t in list.indices.chunks(3) {
        let (a, b, c) = (p(t[0]), p(t[1]), p(t[2]));
        let area_vector = (b - a).cross(&(c - a)) / 2.0;
        total += area_vector.norm();
        if [a, b, c].iter().all(|v| (v.z - h).abs() < 1e-12) {
            // Counter-clockwise seen from outside (+z), and inside the L: its corners,
            // edge midpoints and centroid all are.
            assert!(area_vector.z > 0.0, "top triangle {t:?} is clockwise");
            top += area_vector.z;
            let to_units = |v: nalgebra::Vector3<f64>| (v.x / unit, v.y / unit);
            for q in [
                a,
                b,
                c,
                (a + b) / 2.0,
                (b + c) / 2.0,
                (c + a) / 2.0,
                (a + b + c) / 3.0,
            ] {
                assert!(
                    in_l(to_units(q)),
                    "top triangle {t:?} leaves the L at {q:?}"
                );
            }
        }
    }
    let l_area = 3.0 * unit * unit;
    assert!(
        (top - l_area).abs() < 1e-12 * l_area.max(1.0),
        "{top} vs {l_area}"
    );
    let surface = 2.0 * l_area + 8.0 * unit * h;
    assert!(
        (total - surface).abs() < 1e-9 * surface,
        "{total} vs {surface}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
