//! Determinism of the CLI's JSON: byte-identical output across repeated runs and
//! `RAYON_NUM_THREADS` = 1, 2, 4 for `grasp stability`, `grasp rank`, `grasp plan` (timings
//! excluded) and `grasp batch` (the JSON Lines file, line by line in manifest order, for
//! `--jobs` 1, 2, 4).

use std::path::{Path, PathBuf};

use grasp_testkit::{Cli, OutputText, ScratchDir, strip_timings, table_template_toml, test_scene};
use serde_json::Value;

fn grasp(threads: usize, args: &[&str]) -> String {
    Cli::new(env!("CARGO_BIN_EXE_grasp"))
        .args(args)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .run_ok()
        .stdout_text()
}

fn tmpdir(tag: &str) -> ScratchDir {
    ScratchDir::new(&format!("det-cli-{tag}"))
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
}

#[test]
fn plan_json_is_identical_across_thread_counts_timings_excluded() {
    let scene = test_scene("rotated_box.toml");
    let norm = |s: String| {
        let mut v: Value = serde_json::from_str(&s).unwrap();
        assert_eq!(strip_timings(&mut v), 1, "a report has timings");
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
    let template = dir.join("template.toml");
    std::fs::write(&template, table_template_toml()).unwrap();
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
                let reports = usize::from(v.get("report").is_some());
                assert_eq!(strip_timings(&mut v), reports, "a report has timings");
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
}
