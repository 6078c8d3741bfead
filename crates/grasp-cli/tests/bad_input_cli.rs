//! The bad-input corpus (`tests/bad_inputs/`, listed in its README) through the built
//! `grasp` binary: every class exits non-zero (1) with exactly one line on standard error
//! that names the file and the problem, prints no panic text, and leaves no output file
//! (nor a temporary one) behind. Plus the panic firewall: an injected panic
//! (`GRASP_RS_INJECT_PANIC`) is one "internal error" line with exit code 70 and no file
//! left behind, even when it happens in the middle of writing.

use std::path::Path;
use std::process::Output;

use grasp_testkit::{Cli, ScratchDir, asset, bad_input as corpus};

const INJECT: &str = "GRASP_RS_INJECT_PANIC";

/// Runs `grasp` in `cwd` (so that a default output such as `grasp.mcap` would land there).
fn run(cwd: &Path, args: &[String], inject: Option<&str>) -> Output {
    let cli = Cli::new(env!("CARGO_BIN_EXE_grasp"))
        .args(args)
        .current_dir(cwd);
    match inject {
        Some(stage) => cli.env(INJECT, stage),
        None => cli.env_remove(INJECT),
    }
    .run()
}

/// Asserts a clean failure: exit 1, one `error:` line containing every needle, no panic
/// text, nothing written into `out`. Returns the line.
fn assert_fails(out_dir: &ScratchDir, args: &[String], needles: &[&str]) -> String {
    let out = run(out_dir, args, None);
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: not one line: {err}");
    let line = err.trim_end().to_owned();
    assert!(line.starts_with("error: "), "{args:?}: {line}");
    for n in needles {
        assert!(line.contains(n), "{args:?}: `{n}` missing in: {line}");
    }
    assert!(
        !line.contains("panicked") && !line.contains("RUST_BACKTRACE"),
        "{args:?}: {line}"
    );
    assert!(
        out_dir.entries().is_empty(),
        "{args:?}: left behind {:?}",
        out_dir.entries()
    );
    line
}

fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| x.to_string()).collect()
}

/// The mesh commands that read `mesh`, with JSON output paths in `out`.
fn mesh_commands(mesh: &str, out: &ScratchDir) -> Vec<Vec<String>> {
    let json = out.arg("out.json");
    vec![
        s(&["faces", mesh]),
        s(&[
            "stability",
            "--mesh",
            mesh,
            "--faces",
            "0,1,2",
            "--mu",
            "0.5",
            "--json",
            &json,
        ]),
        s(&["rank", mesh, "--mu", "0.5", "--json", &json]),
    ]
}

fn check_mesh(name: &str, problem: &[&str]) {
    let out = ScratchDir::new(name);
    let path = corpus(name).display().to_string();
    for args in mesh_commands(&path, &out) {
        let mut needles = vec![path.as_str()];
        needles.extend_from_slice(problem);
        assert_fails(&out, &args, &needles);
    }
}

#[test]
fn truncated_obj() {
    check_mesh("truncated.obj", &["cannot parse", "invalid polygon"]);
}

#[test]
fn nan_vertex() {
    check_mesh(
        "nan_vertex.obj",
        &["vertex 2 (0.040000, NaN, 0.020000)", "not finite"],
    );
}

/// Repaired, not refused: `grasp faces` succeeds on the 6-face box and prints one
/// `repaired: …` line saying what was done.
fn check_repaired(name: &str, repair: &str) {
    let out = ScratchDir::new(name);
    let path = corpus(name).display().to_string();
    let r = run(&out, &s(&["faces", &path]), None);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let text = String::from_utf8(r.stdout).unwrap();
    assert!(text.contains("6 faces, volume 1.600000e-4"), "{text}");
    let line = text.lines().nth(1).unwrap();
    assert_eq!(line, format!("repaired: {repair}"), "{text}");
}

#[test]
fn open_mesh_is_planned_on_its_convex_hull() {
    check_repaired(
        "open_mesh.obj",
        "not closed (4 open edges, 0 non-manifold edges): planned on its convex hull",
    );
}

#[test]
fn degenerate_face_is_dropped() {
    // Dropping the sliver leaves a T-junction (vertex 9 on edge 4–8): the box closes only
    // as its hull, which is the box itself.
    check_repaired(
        "degenerate_face.obj",
        "dropped 1 zero-area triangle; not closed (3 open edges, 0 non-manifold edges): \
         planned on its convex hull",
    );
}

#[test]
fn one_flipped_face_is_turned_over() {
    check_repaired("one_flipped_face.obj", "flipped 1 triangle");
}

/// All faces inward (a consistently flipped box): documented behaviour is that the mesh is
/// re-oriented, not rejected. Every merged face gets its outward normal.
#[test]
fn flipped_faces_are_fixed_with_outward_normals() {
    let out = ScratchDir::new("flipped");
    let path = corpus("flipped_faces.obj").display().to_string();
    let r = run(&out, &s(&["faces", &path]), None);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let text = String::from_utf8(r.stdout).unwrap();
    assert!(text.contains("6 faces, volume 1.600000e-4"), "{text}");
    let nums = |s: &str| -> Vec<f64> {
        s.split(',')
            .map(|x| x.trim().parse::<f64>().unwrap())
            .collect()
    };
    let mut rows = 0;
    for l in text.lines().skip(2) {
        // `  i  [nx, ny, nz]   area  [cx, cy, cz]   4`
        let parts: Vec<&str> = l.split(['[', ']']).collect();
        let (n, c) = (nums(parts[1]), nums(parts[3]));
        let dot: f64 = n.iter().zip(&c).map(|(a, b)| a * b).sum();
        let len: f64 = n.iter().map(|a| a * a).sum::<f64>().sqrt();
        // The box is centred at the origin: outward means normal · centroid > 0.
        assert!(dot > 0.0 && (len - 1.0).abs() < 1e-9, "inward face: {l}");
        rows += 1;
    }
    assert_eq!(rows, 6, "{text}");
    // A ranking with an output file succeeds and leaves exactly that file.
    let json = out.arg("ranked.json");
    let r = run(
        &out,
        &s(&["rank", &path, "--mu", "0.5", "--json", &json]),
        None,
    );
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(out.entries(), ["ranked.json"]);
}

fn check_urdf(name: &str, problem: &[&str]) {
    let out = ScratchDir::new(name);
    let path = corpus(name).display().to_string();
    let mut needles = vec![path.as_str()];
    needles.extend_from_slice(problem);
    assert_fails(&out, &s(&["robot", &path]), &needles);
}

#[test]
fn urdf_cycle() {
    check_urdf(
        "urdf_cycle.urdf",
        &["the kinematic graph has a cycle through link `a`"],
    );
}

#[test]
fn urdf_missing_parent() {
    check_urdf(
        "urdf_missing_parent.urdf",
        &["joint `j1`: unknown parent link `upper_arm`"],
    );
}

#[test]
fn urdf_bad_limits() {
    check_urdf(
        "urdf_bad_limits.urdf",
        &["joint `elbow`: lower limit 1.5 is above upper limit -1.5"],
    );
}

#[test]
fn urdf_missing_mesh() {
    check_urdf(
        "urdf_missing_mesh.urdf",
        &["link `arm`", "no_such_arm.stl", "not found"],
    );
}

#[test]
fn urdf_mimic_cycle() {
    check_urdf(
        "urdf_mimic_cycle.urdf",
        &["joint `spread1`: <mimic>: mimic cycle spread1 → spread2 → spread1"],
    );
}

#[test]
fn urdf_mimic_unknown_joint() {
    check_urdf(
        "urdf_mimic_unknown.urdf",
        &["joint `spread2`: <mimic>: unknown joint `finger_spread`"],
    );
}

#[test]
fn urdf_dae_collision_mesh() {
    check_urdf(
        "urdf_dae_mesh.urdf",
        &[
            "link `arm`: collision mesh",
            "meshes/arm.dae",
            "is COLLADA (.dae), which grasp-robot does not read (use .stl or .obj)",
        ],
    );
}

/// The package is searched in `GRASP_PACKAGE_PATH` first, then beside the URDF and above.
#[test]
fn urdf_missing_package() {
    let out = ScratchDir::new("urdf_missing_package");
    let pkgs = ScratchDir::new("urdf_missing_package_dirs");
    let path = corpus("urdf_missing_package.urdf").display().to_string();
    let searched = format!("(searched: {}, ", pkgs.path().display());
    let args = s(&["robot", &path]);
    let r = Cli::new(env!("CARGO_BIN_EXE_grasp"))
        .args(&args)
        .current_dir(&out)
        .env("GRASP_PACKAGE_PATH", pkgs.path())
        .env_remove("ROS_PACKAGE_PATH")
        .env_remove(INJECT)
        .run();
    let err = String::from_utf8(r.stderr).unwrap();
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    for needle in [
        path.as_str(),
        "link `arm`: package `no_such_pkg` of `package://no_such_pkg/meshes/arm.stl` not found",
        searched.as_str(),
        corpus("").display().to_string().trim_end_matches('/'),
    ] {
        assert!(err.contains(needle), "`{needle}` missing in: {err}");
    }
    assert!(out.entries().is_empty());
}

fn plan_args(scene: &str, out: &ScratchDir) -> Vec<String> {
    s(&[
        "plan",
        scene,
        "--json",
        &out.arg("report.json"),
        "--mcap",
        &out.arg("plan.mcap"),
    ])
}

fn check_scene(name: &str, problem: &[&str]) {
    let out = ScratchDir::new(name);
    let path = corpus(name).display().to_string();
    let mut needles = vec![path.as_str()];
    needles.extend_from_slice(problem);
    assert_fails(&out, &plan_args(&path, &out), &needles);
    // Without --mcap the default `grasp.mcap` in the working directory is not created.
    assert_fails(&out, &s(&["plan", &path]), &needles);
}

#[test]
fn scene_unknown_key() {
    check_scene(
        "scene_unknown_key.toml",
        &["field `object.colour`", "line 9", "unknown field `colour`"],
    );
}

#[test]
fn scene_wrong_type() {
    check_scene(
        "scene_wrong_type.toml",
        &[
            "field `object.mu`",
            "line 8",
            "invalid type: string \"high\", expected f64",
        ],
    );
}

#[test]
fn scene_nan_pose() {
    check_scene(
        "scene_nan_pose.toml",
        &["scene field `object.pose`", "NaN", "not finite"],
    );
}

#[test]
fn scene_mu_zero() {
    check_scene(
        "scene_mu_zero.toml",
        &["scene field `object.mu`", "must be finite and > 0"],
    );
}

#[test]
fn scene_bad_fingertip() {
    check_scene(
        "scene_bad_fingertip.toml",
        &[
            "scene field `robot.fingertip_links`",
            "link `finger9_tip` does not exist",
        ],
    );
}

/// An unreachable object is a planning outcome (status `infeasible` with the reason), not an
/// input error: exit 0, and the outputs asked for are written (under their final names only).
#[test]
fn scene_unreachable_is_an_infeasible_status() {
    let out = ScratchDir::new("unreachable");
    let path = corpus("scene_unreachable.toml").display().to_string();
    let r = run(&out, &plan_args(&path, &out), None);
    let err = String::from_utf8(r.stderr).unwrap();
    assert!(r.status.success(), "{err}");
    assert!(err.contains("status   infeasible"), "{err}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.arg("report.json")).unwrap()).unwrap();
    assert_eq!(report["status"], "infeasible");
    assert!(
        report["reason"].as_str().unwrap().contains("reach"),
        "{report}"
    );
    assert_eq!(out.entries(), ["plan.mcap", "report.json"]);
}

/// A directory where a file is expected, for each kind of input.
#[test]
fn directory_instead_of_a_file() {
    let out = ScratchDir::new("directory");
    let dir = corpus("directory.obj").display().to_string();
    for args in mesh_commands(&dir, &out) {
        assert_fails(&out, &args, &[&dir, "Is a directory"]);
    }
    assert_fails(&out, &s(&["robot", &dir]), &[&dir, "Is a directory"]);
    assert_fails(&out, &plan_args(&dir, &out), &[&dir, "is a directory"]);
    // And a directory where an output file is expected: nothing is written.
    let target = ScratchDir::new("directory-out");
    std::fs::create_dir(target.join("report.json")).unwrap();
    let r = run(
        &target,
        &s(&["plan", "--no-mcap", "--json", &target.arg("report.json")]),
        None,
    );
    let err = String::from_utf8(r.stderr).unwrap();
    assert_eq!(r.status.code(), Some(1), "{err}");
    let last = err.trim_end().lines().last().unwrap();
    assert!(
        last.starts_with("error: ") && last.contains("report.json") && last.contains("directory"),
        "{err}"
    );
    assert_eq!(target.entries(), ["report.json"]);
    assert!(target.join("report.json").is_dir());
}

fn euid_is_root() -> bool {
    // `Uid:` real, effective, saved, fs (Linux); elsewhere assume not root.
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("Uid:"))
                .and_then(|l| l.split_whitespace().nth(2).map(|e| e == "0"))
        })
        .unwrap_or(false)
}

/// Files that exist but cannot be read. Root reads a `chmod 000` file, so the permission case
/// runs only for other users; the read failures that hold for root too are a path through a
/// non-directory (`ENOTDIR`) and `/proc/self/mem`, which exists but fails on read at offset 0
/// (`EIO`; reached through a symlink named `*.obj` for the mesh loaders).
#[cfg(target_os = "linux")]
#[test]
fn unreadable_file() {
    let out = ScratchDir::new("unreadable");
    let inputs = ScratchDir::new("unreadable-in");
    // Read error (EIO), for every loader.
    let mem_obj = inputs.join("mem.obj");
    std::os::unix::fs::symlink("/proc/self/mem", &mem_obj).unwrap();
    let mem_obj = mem_obj.display().to_string();
    for args in mesh_commands(&mem_obj, &out) {
        assert_fails(
            &out,
            &args,
            &[&mem_obj, "cannot read", "Input/output error"],
        );
    }
    assert_fails(
        &out,
        &s(&["robot", "/proc/self/mem"]),
        &["/proc/self/mem", "Input/output error"],
    );
    assert_fails(
        &out,
        &plan_args("/proc/self/mem", &out),
        &["/proc/self/mem", "Input/output error"],
    );
    // A path through a regular file (ENOTDIR).
    let through = corpus("truncated.obj")
        .join("part.obj")
        .display()
        .to_string();
    for args in mesh_commands(&through, &out) {
        assert_fails(&out, &args, &[&through, "Not a directory"]);
    }
    // Permission denied: only meaningful when not running as root.
    if !euid_is_root() {
        use std::os::unix::fs::PermissionsExt;
        let locked = inputs.join("locked.obj");
        std::fs::copy(corpus("flipped_faces.obj"), &locked).unwrap();
        std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o000)).unwrap();
        let locked = locked.display().to_string();
        for args in mesh_commands(&locked, &out) {
            assert_fails(&out, &args, &[&locked, "Permission denied"]);
        }
    }
}

/// An internal error before any work: one line naming the command and the input, exit 70.
#[test]
fn injected_panic_at_start_is_one_internal_error_line() {
    let out = ScratchDir::new("panic-start");
    let mesh = corpus("flipped_faces.obj").display().to_string();
    for args in mesh_commands(&mesh, &out) {
        let r = run(&out, &args, Some("start"));
        let err = String::from_utf8(r.stderr).unwrap();
        assert_eq!(r.status.code(), Some(70), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        let expected = format!(
            "error: internal error while {} {mesh}: injected panic",
            args[0]
        );
        assert!(err.starts_with(&expected), "{err}");
        assert!(
            err.trim_end()
                .ends_with("(a bug in grasp-rs; please report it)"),
            "{err}"
        );
        assert!(
            !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
            "{err}"
        );
        assert!(out.entries().is_empty(), "{:?}", out.entries());
    }
}

/// A panic in the middle of writing (temporary file filled, not yet renamed): the firewall
/// reports it and the drop guard removes the temporary file; an older file under the final
/// name is kept untouched.
#[test]
fn injected_panic_while_writing_leaves_no_file() {
    let out = ScratchDir::new("panic-write");
    let mesh = corpus("flipped_faces.obj").display().to_string();
    let json = out.arg("ranked.json");
    let r = run(
        &out,
        &s(&["rank", &mesh, "--mu", "0.5", "--json", &json]),
        Some("write"),
    );
    let err = String::from_utf8(r.stderr).unwrap();
    assert_eq!(r.status.code(), Some(70), "{err}");
    assert!(
        err.starts_with(&format!(
            "error: internal error while rank {mesh}: injected panic at stage `write`"
        )),
        "{err}"
    );
    assert!(out.entries().is_empty(), "{:?}", out.entries());

    // `plan` writes the MCAP log first, then the JSON report; with an old report present.
    let report = out.arg("report.json");
    std::fs::write(&report, "old\n").unwrap();
    let scene = asset("scenes/paper_example.toml").display().to_string();
    let r = run(&out, &plan_args(&scene, &out), Some("write"));
    let err = String::from_utf8(r.stderr).unwrap();
    assert_eq!(r.status.code(), Some(70), "{err}");
    let last = err.trim_end().lines().last().unwrap();
    assert!(
        last.starts_with(&format!("error: internal error while plan {scene}:")),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.entries(), ["report.json"]);
    assert_eq!(std::fs::read_to_string(&report).unwrap(), "old\n");
}
