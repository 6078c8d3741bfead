//! Determinism of the CLI's JSON: byte-identical output across repeated runs and
//! `RAYON_NUM_THREADS` = 1, 2, 4 for `grasp stability`, `grasp rank`, `grasp plan` (timings
//! excluded) and `grasp batch` (the JSON Lines file, line by line in manifest order, for
//! `--jobs` 1, 2, 4).

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn grasp(threads: usize, args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_grasp"))
        .args(args)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .output()
        .expect("runs grasp");
    assert!(
        out.status.success(),
        "grasp {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("grasp-det-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Replaces exactly the four documented wall-clock fields of a plan report by null.
fn strip_timings(report: &mut Value) {
    let t = report["timings"].as_object_mut().expect("timings");
    assert_eq!(t.len(), 4);
    for key in ["load_ms", "stability_ms", "feasibility_ms", "total_ms"] {
        *t.get_mut(key).expect(key) = Value::Null;
    }
}

/// Runs `args` with 1, 2, 4 threads and 1 thread again; all outputs must equal.
fn same_everywhere(args: &[&str], normalise: impl Fn(String) -> String) -> String {
    let outs: Vec<(usize, String)> = [1, 2, 4, 1]
        .iter()
        .map(|&n| (n, normalise(grasp(n, args))))
        .collect();
    for (n, o) in &outs[1..] {
        assert!(
            *o == outs[0].1,
            "grasp {args:?}: output with {n} threads differs from 1 thread"
        );
    }
    outs[0].1.clone()
}

fn objects(dir: &Path) -> PathBuf {
    grasp(
        1,
        &[
            "generate-objects",
            "--count",
            "6",
            "--seed",
            "4",
            "--out",
            dir.to_str().unwrap(),
        ],
    );
    dir.join("objects.toml")
}

#[test]
fn stability_and_rank_json_are_identical_across_thread_counts() {
    let out = same_everywhere(
        &[
            "stability",
            "--box",
            "0.05,0.07,0.06",
            "--faces",
            "0,1,2",
            "--mu",
            "0.5",
            "--json",
            "-",
        ],
        |s| s,
    );
    assert!(out.contains("\"stable\""));
    let dir = tmpdir("rank");
    objects(&dir);
    for k in [1, 4] {
        let mesh = dir.join(format!("obj_{k:04}.obj"));
        let mesh = mesh.to_str().unwrap();
        let out = same_everywhere(
            &["rank", mesh, "--mu", "0.6", "--top", "6", "--json", "-"],
            |s| s,
        );
        assert!(out.trim_start().starts_with('['), "{out}");
        let faces = same_everywhere(
            &[
                "stability",
                "--mesh",
                mesh,
                "--faces",
                "0,1,2",
                "--mu",
                "0.6",
                "--json",
                "-",
            ],
            |s| s,
        );
        assert!(faces.contains("\"status\""));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn plan_json_is_identical_across_thread_counts_timings_excluded() {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/scenes/rotated_box.toml");
    let norm = |s: String| {
        let mut v: Value = serde_json::from_str(&s).unwrap();
        strip_timings(&mut v);
        serde_json::to_string_pretty(&v).unwrap()
    };
    let a = same_everywhere(&["plan", "--no-mcap", "--json", "-"], norm);
    assert!(a.contains("\"status\": \"feasible\""));
    let b = same_everywhere(
        &["plan", scene.to_str().unwrap(), "--no-mcap", "--json", "-"],
        norm,
    );
    assert!(b.contains("\"status\": \"feasible\""));
}

#[test]
fn batch_records_are_identical_across_job_counts() {
    let dir = tmpdir("batch");
    let manifest = objects(&dir);
    let urdf =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/robots/puma560_salisbury.urdf");
    let template = dir.join("template.toml");
    std::fs::write(
        &template,
        format!(
            "[robot]\nurdf = {:?}\n\
             [object]\nbox = [0.05, 0.06, 0.06]\npose = {{ position = [0.30, 0.62, 0.451] }}\nmu = 0.5\n\
             [[obstacles]]\nname = \"table\"\nbox = [1.0, 0.7, 0.45]\n\
             pose = {{ position = [0.30, 0.65, 0.225] }}\n\
             [settings.search]\nmax_candidates = 4\nmax_triples = 2\nmax_planes = 2\n\
             [settings.feasibility]\nmax_iterations = 100\n",
            urdf.display()
        ),
    )
    .unwrap();
    let run = |jobs: usize| -> Vec<String> {
        let out = dir.join(format!("out_{jobs}.jsonl"));
        let _ = std::fs::remove_file(&out);
        grasp(
            jobs,
            &[
                "batch",
                manifest.to_str().unwrap(),
                "--template",
                template.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--jobs",
                &jobs.to_string(),
                "--no-progress",
            ],
        );
        std::fs::read_to_string(&out)
            .unwrap()
            .lines()
            .map(|l| {
                let mut v: Value = serde_json::from_str(l).unwrap();
                if v.get("report").is_some() {
                    strip_timings(&mut v["report"]);
                }
                v.to_string()
            })
            .collect()
    };
    let serial = run(1);
    let ids: Vec<String> = serial
        .iter()
        .map(|l| {
            serde_json::from_str::<Value>(l).unwrap()["item"]
                .as_str()
                .unwrap()
                .to_owned()
        })
        .collect();
    let expected: Vec<String> = (0..6).map(|k| format!("obj_{k:04}")).collect();
    assert_eq!(ids, expected, "--jobs 1 writes the manifest order");
    // Planned items, not error lines (errors would be identical too).
    assert!(
        serial.iter().all(|l| l.contains("\"report\"")),
        "{serial:?}"
    );
    for jobs in [2, 4, 1] {
        assert_eq!(run(jobs), serial, "--jobs {jobs}: the file differs");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
