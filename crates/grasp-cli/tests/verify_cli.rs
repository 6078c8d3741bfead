//! `grasp verify` rebuilds the scene from the report alone: a batch of several meshes
//! planned on one template, then `grasp verify` on each line, gives exactly the in-process
//! `--verify` verdict and metrics — also after the template and the scene files are gone.
//! A mesh that changed since planning is a one-line error naming it (accepted knowingly
//! with `--accept-changed-files`); an old report is refused with the reason.

use std::path::{Path, PathBuf};
use std::process::Output;

use grasp_testkit::{Cli, ScratchDir, asset, table_template_toml};

use serde_json::Value;

fn run(args: &[&str]) -> Output {
    Cli::new(env!("CARGO_BIN_EXE_grasp")).args(args).run()
}

fn ok(args: &[&str]) -> Output {
    Cli::new(env!("CARGO_BIN_EXE_grasp")).args(args).run_ok()
}

/// The kit's table template with the objects held 5 cm above the table top (the kit's
/// object frame sits on the top, where half of every centred object would be in the table).
fn write_template(dir: &Path) -> PathBuf {
    let text = table_template_toml().replace("[0.30, 0.62, 0.451]", "[0.30, 0.62, 0.50]");
    assert!(text.contains("0.50]"), "the template's object pose moved");
    let p = dir.join("template.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// `grasp verify` of one batch line (written to its own file); the output JSON.
fn verify_line(dir: &Path, id: &str, line: &Value, extra: &[&str]) -> (Output, Option<Value>) {
    let input = dir.join(format!("{id}.json"));
    let output = dir.join(format!("{id}.verified.json"));
    let _ = std::fs::remove_file(&output);
    std::fs::write(&input, line.to_string()).unwrap();
    let mut args = vec![
        "verify",
        input.to_str().unwrap(),
        "--json",
        output.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let out = run(&args);
    let json = std::fs::read_to_string(&output)
        .ok()
        .map(|t| serde_json::from_str(&t).unwrap());
    (out, json)
}

#[test]
fn verify_of_each_batch_line_equals_the_in_process_check() {
    let d = ScratchDir::new("verify-batch");
    let objs = d.join("objs");
    ok(&[
        "generate-objects",
        "--count",
        "12",
        "--seed",
        "16",
        "--out",
        objs.to_str().unwrap(),
    ]);
    let template = write_template(&d);
    let out_path = d.join("out.jsonl");
    ok(&[
        "batch",
        objs.join("objects.toml").to_str().unwrap(),
        "--template",
        template.to_str().unwrap(),
        "--out",
        out_path.to_str().unwrap(),
        "--verify",
        "--jobs",
        "2",
    ]);
    // The template no longer exists, so nothing can be read from it: the verdicts below
    // come from the reports alone (the bug this guards against simulated the template's
    // box under every line's contacts).
    std::fs::remove_file(&template).unwrap();
    let lines: Vec<Value> = std::fs::read_to_string(&out_path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 12);
    let mut checked = 0;
    let mut meshes = std::collections::BTreeSet::new();
    for line in &lines {
        let report = &line["report"];
        if report["stability"].is_null() {
            continue;
        }
        let id = line["item"].as_str().unwrap();
        let (out, verified) = verify_line(&d, id, line, &[]);
        assert!(
            out.status.success(),
            "{id}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let verified = verified.expect("verify wrote its JSON");
        assert_eq!(
            verified["physics"], line["physics"],
            "{id}: grasp verify and the in-process check differ"
        );
        assert_eq!(
            verified["recheck"]["passed"], report["verification"]["passed"],
            "{id}: the re-check disagrees with the report"
        );
        assert_eq!(verified["recheck"], report["verification"], "{id}");
        meshes.insert(
            report["scene"]["object"]["mesh"]
                .as_str()
                .unwrap()
                .to_owned(),
        );
        checked += 1;
    }
    assert!(
        checked >= 9,
        "only {checked} of 12 objects had a stable grasp"
    );
    assert_eq!(meshes.len(), checked, "each report names its own mesh");
    let passed = lines
        .iter()
        .filter(|l| l["physics"]["passed"] == true)
        .count();
    assert!(
        passed >= checked / 2,
        "{passed} of {checked} hold in simulation"
    );
}

#[test]
fn a_changed_mesh_is_an_error_unless_accepted() {
    let d = ScratchDir::new("verify-changed");
    let mesh = d.join("part.obj");
    std::fs::copy(asset("meshes/box.obj"), &mesh).unwrap();
    let template = write_template(&d);
    let scene = d.join("scene.toml");
    let text = std::fs::read_to_string(&template)
        .unwrap()
        .replace("box = [0.05, 0.06, 0.06]", "mesh = \"part.obj\"");
    std::fs::write(&scene, text).unwrap();
    let report_path = d.join("report.json");
    ok(&[
        "plan",
        scene.to_str().unwrap(),
        "--no-mcap",
        "--json",
        report_path.to_str().unwrap(),
    ]);
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(&report_path).unwrap()).unwrap();
    assert!(!report["stability"].is_null());
    let recorded = report["scene"]["object"]["sha256"].as_str().unwrap();
    assert_eq!(recorded.len(), 64);
    let (out, v) = verify_line(&d, "same", &report, &[]);
    assert!(out.status.success());
    let before = v.unwrap();

    // Same geometry, other bytes: the file is not the one planned on.
    let mut bytes = std::fs::read(&mesh).unwrap();
    bytes.extend_from_slice(b"# edited after planning\n");
    std::fs::write(&mesh, bytes).unwrap();
    let (out, v) = verify_line(&d, "changed", &report, &[]);
    assert!(!out.status.success());
    assert!(v.is_none(), "nothing written on error");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("part.obj"), "{stderr}");
    assert!(
        stderr.contains("changed since it was planned on"),
        "{stderr}"
    );

    let (out, v) = verify_line(&d, "accepted", &report, &["--accept-changed-files"]);
    assert!(out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("changed since planning (accepted)"),
        "{stderr}"
    );
    assert_eq!(v.unwrap()["physics"], before["physics"]);
}

#[test]
fn an_old_report_is_refused_with_the_reason() {
    let d = ScratchDir::new("verify-old");
    let mut report: Value = serde_json::from_str(
        &String::from_utf8(ok(&["plan", "--no-mcap", "--json", "-"]).stdout).unwrap(),
    )
    .unwrap();
    report["schema_version"] = 1.into();
    let (out, _) = verify_line(&d, "old", &report, &[]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("schema_version 1"), "{stderr}");
    assert!(stderr.contains("plan the scene again"), "{stderr}");
}

/// The README's "Reports are self-contained" commands run as written (in a scratch
/// directory, asset paths made absolute).
#[test]
fn readme_report_commands_run() {
    let readme = std::fs::read_to_string(grasp_testkit::repo_root().join("README.md")).unwrap();
    let section = readme
        .split("## Reports are self-contained\n")
        .nth(1)
        .and_then(|s| s.split("\n## ").next())
        .expect("README has the section");
    let block = section
        .split("```sh\n")
        .nth(1)
        .and_then(|s| s.split("```").next())
        .expect("the section has a sh block");
    let d = ScratchDir::new("verify-readme");
    let mut ran = 0;
    for line in block.lines() {
        let command = line.split('#').next().unwrap().trim();
        let mut words = command.split_whitespace();
        assert_eq!(words.next(), Some("grasp"), "{line}");
        let args: Vec<String> = words
            .map(|w| match w.strip_prefix("assets/") {
                Some(rest) => asset(rest).display().to_string(),
                None => w.to_owned(),
            })
            .collect();
        let out = Cli::new(env!("CARGO_BIN_EXE_grasp"))
            .args(&args)
            .current_dir(&d)
            .run_ok();
        assert!(!out.stderr.is_empty(), "{line}: prints a summary");
        ran += 1;
    }
    assert_eq!(ran, 3);
    let checked: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("checked.json")).unwrap()).unwrap();
    assert_eq!(checked["recheck"]["passed"], true);
    assert_eq!(checked["physics"]["passed"], true);
}
