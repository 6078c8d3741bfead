//! CLI tests of `grasp faces`, `grasp stability` and `grasp rank`.

use grasp_testkit::{Cli, ScratchDir, mesh};

fn grasp() -> Cli {
    Cli::new(env!("CARGO_BIN_EXE_grasp"))
}

#[test]
fn faces_lists_six_merged_faces_of_the_box_obj() {
    let out = grasp().arg("faces").arg(mesh("box.obj")).run();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("6 faces"), "{text}");
    // Header + summary + 6 rows.
    assert_eq!(text.lines().count(), 8, "{text}");
}

#[test]
fn stability_box_writes_the_json_contract_atomically() {
    let dir = ScratchDir::new("cli-core");
    let path = dir.join("grasp.json");
    let out = grasp()
        .args([
            "stability",
            "--box",
            "0.08,0.05,0.04",
            "--faces",
            "0,1,2",
            "--mu",
            "0.5",
            "--json",
        ])
        .arg(&path)
        .run();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("stable grasp") && text.contains("margin"),
        "{text}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(v["status"], "stable");
    assert_eq!(v["faces"], serde_json::json!([0, 1, 2]));
    assert_eq!(v["contacts"].as_array().unwrap().len(), 3);
    assert!(v["margin"].as_f64().unwrap() > 0.0);
    assert!(v["quality"]["epsilon_l1"].as_f64().is_some());
    // No temp file left behind.
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert_eq!(left.len(), 1);
}

#[test]
fn stability_json_to_stdout_and_regions_method_agree() {
    let run = |method: &str| {
        let out = grasp()
            .args(["stability", "--mesh"])
            .arg(mesh("prism.obj"))
            .args([
                "--faces", "2,3,4", "--mu", "0.4", "--method", method, "--json", "-",
            ])
            .run();
        assert!(out.status.success());
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let (a, b) = (run("lp"), run("regions"));
    let (ma, mb) = (a["margin"].as_f64().unwrap(), b["margin"].as_f64().unwrap());
    assert!((ma - mb).abs() <= 1e-6 * ma, "lp {ma} regions {mb}");
}

#[test]
fn no_stable_grasp_is_a_result_not_an_error() {
    let out = grasp()
        .args([
            "stability",
            "--box",
            "1,1,1",
            "--faces",
            "0,2,4",
            "--mu",
            "0.5",
            "--json",
            "-",
        ])
        .run();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["status"], "no_stable_grasp");
}

#[test]
fn rank_lists_best_triples_as_json() {
    let out = grasp()
        .arg("rank")
        .arg(mesh("box.stl"))
        .args(["--mu", "0.5", "--top", "4", "--json", "-"])
        .run();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let list = v.as_array().unwrap();
    assert_eq!(list.len(), 4);
    let m: Vec<f64> = list.iter().map(|g| g["margin"].as_f64().unwrap()).collect();
    assert!(m.windows(2).all(|w| w[0] >= w[1] - 1e-9 * w[0]), "{m:?}");
}

#[test]
fn bad_input_exits_non_zero_with_one_line() {
    let cases: Vec<Vec<String>> = vec![
        vec!["faces".into(), mesh("nope.obj").display().to_string()],
        vec![
            "stability".into(),
            "--box".into(),
            "1,1".into(),
            "--faces".into(),
            "0,1,2".into(),
            "--mu".into(),
            "0.5".into(),
        ],
        vec![
            "stability".into(),
            "--box".into(),
            "1,1,1".into(),
            "--faces".into(),
            "0,1,7".into(),
            "--mu".into(),
            "0.5".into(),
        ],
        vec![
            "stability".into(),
            "--box".into(),
            "1,1,1".into(),
            "--faces".into(),
            "0,1,2".into(),
            "--mu=-1".into(),
        ],
        vec![
            "rank".into(),
            mesh("box.obj").display().to_string(),
            "--mu".into(),
            "nan".into(),
        ],
    ];
    for args in cases {
        let out = grasp().args(&args).run();
        assert!(!out.status.success(), "{args:?} succeeded");
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("error: "), "{args:?}: {err}");
    }
}
