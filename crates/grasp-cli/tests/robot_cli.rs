//! `grasp robot`: listing, fingertip positions that agree with the library's FK, and a
//! non-zero exit with a one-line cause on bad input.

use std::sync::LazyLock;

use grasp_robot::{FingertipSet, RobotData, RobotModel, forward_kinematics};
use grasp_testkit::{Cli, asset};

/// The shipped 15-joint robot, as a command-line argument.
fn urdf() -> &'static str {
    static PATH: LazyLock<String> =
        LazyLock::new(|| asset("robots/puma560_salisbury.urdf").display().to_string());
    &PATH
}

fn grasp(args: &[&str]) -> std::process::Output {
    Cli::new(env!("CARGO_BIN_EXE_grasp")).args(args).run()
}

#[test]
fn lists_joints_links_and_limits() {
    let out = grasp(&["robot", urdf()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("15 actuated"), "{text}");
    let joint2 = text.lines().find(|l| l.contains("puma_joint2")).unwrap();
    assert!(
        joint2.contains("-45.00") && joint2.contains("225.00") && joint2.contains("revolute"),
        "{joint2}"
    );
    assert!(
        text.lines()
            .any(|l| l.contains("thumb_tip") && l.contains("sphere r0.0100"))
    );
    // Without --q nothing is computed.
    assert!(!text.contains("fingertip positions"));
}

#[test]
fn fingertip_positions_match_forward_kinematics_in_degrees_too() {
    let q_deg = [
        10.0, 30.0, -40.0, 15.0, 50.0, -20.0, 5.0, 10.0, 20.0, -5.0, 15.0, 25.0, 0.0, 20.0, 30.0,
    ];
    let arg = q_deg.map(|v: f64| v.to_string()).join(",");
    let out = grasp(&["robot", urdf(), "--deg", "--q", &arg]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let model = RobotModel::from_urdf_file(urdf()).unwrap();
    let mut data = RobotData::new(&model);
    forward_kinematics(&model, &mut data, &q_deg.map(f64::to_radians)).unwrap();
    let tips = FingertipSet::salisbury(&model).unwrap();
    let p = tips.positions(&data).unwrap();
    let section = text
        .split("fingertip positions")
        .nth(1)
        .expect("fingertip section");
    for (i, name) in ["finger1_tip", "finger2_tip", "thumb_tip"]
        .iter()
        .enumerate()
    {
        let line = section
            .lines()
            .find(|l| l.trim_start().starts_with(name))
            .unwrap();
        let v: Vec<f64> = line
            .split_whitespace()
            .skip(1)
            .map(|s| s.parse().unwrap())
            .collect();
        for k in 0..3 {
            assert!(
                (v[k] - p[i][k]).abs() < 2e-6,
                "{name}[{k}]: {} vs {}",
                v[k],
                p[i][k]
            );
        }
    }
    assert!(text.contains("limits: all joints within limits"));
    assert!(text.contains("link poses"));
}

fn assert_fails(args: &[&str], needle: &str) {
    let out = grasp(args);
    assert!(!out.status.success(), "{args:?} should fail");
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(err.starts_with("error:") && err.contains(needle), "{err}");
}

#[test]
fn bad_input_exits_non_zero_with_one_line() {
    assert_fails(&["robot", "/nonexistent/robot.urdf"], "robot.urdf");
    assert_fails(&["robot", urdf(), "--q", "0,0,0"], "3 values");
    assert_fails(
        &["robot", urdf(), "--q", "0,0,x,0,0,0,0,0,0,0,0,0,0,0,0"],
        "`x`",
    );
    assert_fails(
        &[
            "robot",
            urdf(),
            "--q",
            "0,0,0,0,0,0,0,0,0,0,0,0,0,0,0",
            "--tips",
            "a,b",
        ],
        "three",
    );
    assert_fails(
        &[
            "robot",
            urdf(),
            "--q",
            "0,0,0,0,0,0,0,0,0,0,0,0,0,0,0",
            "--tips",
            "a,b,c",
        ],
        "unknown link",
    );
}

#[test]
fn out_of_limit_q_is_reported_not_an_error() {
    let q = "0,-1.2,0,0,0,0,0,0,0,0,0,0,0,0,0";
    let out = grasp(&["robot", urdf(), "--q", q]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("puma_joint2") && text.contains("outside"),
        "{text}"
    );
}

/// The default fingertips are those of the robot description (`--description`, else the
/// one beside the URDF); without one, none are printed.
#[test]
fn fingertips_come_from_the_robot_description() {
    let q = "0,0.5,-1,0,0.5,0,0,0.2,0.4,0,0.2,0.4,0,0.2,0.4";
    let dir = grasp_testkit::ScratchDir::new("robot-cli-description");
    // A description naming the fingers in another order, thumb first.
    let shipped = std::fs::read_to_string(asset("robots/puma560_salisbury.robot.toml")).unwrap();
    let swapped = shipped
        .replace("\"finger1_tip\"", "\"TMP1\"")
        .replace("\"thumb_tip\"", "\"finger1_tip\"")
        .replace("\"TMP1\"", "\"thumb_tip\"")
        .replace("\"finger1_joint", "\"TMPJ")
        .replace("\"thumb_joint", "\"finger1_joint")
        .replace("\"TMPJ", "\"thumb_joint");
    let d = dir.join("swapped.robot.toml");
    std::fs::write(&d, swapped).unwrap();
    let tip_order = |args: &[&str]| -> Vec<String> {
        let out = grasp(args);
        let text = String::from_utf8(out.stdout).unwrap();
        assert!(out.status.success(), "{text}");
        let section = text.split("fingertip positions").nth(1).unwrap();
        section
            .lines()
            .take_while(|l| !l.starts_with("link poses"))
            .filter_map(|l| l.split_whitespace().next().map(String::from))
            .filter(|w| w.ends_with("_tip"))
            .collect()
    };
    let d = d.display().to_string();
    assert_eq!(
        tip_order(&["robot", urdf(), "--q", q]),
        ["finger1_tip", "finger2_tip", "thumb_tip"]
    );
    assert_eq!(
        tip_order(&["robot", urdf(), "--q", q, "--description", &d]),
        ["thumb_tip", "finger2_tip", "finger1_tip"]
    );
    // The URDF copied where no description lies beside it.
    let lone = dir.join("lone.urdf");
    std::fs::copy(urdf(), &lone).unwrap();
    let out = grasp(&["robot", &lone.display().to_string(), "--q", q]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("fingertip positions: no robot description")
            && text.contains("lone.robot.toml (use --tips or --description)"),
        "{text}"
    );
    // A description that does not fit the URDF is a one-line error naming it.
    assert_fails(
        &[
            "robot",
            &asset("robots/puma560.urdf").display().to_string(),
            "--q",
            "0,0,0,0,0,0",
            "--description",
            &d,
        ],
        "swapped.robot.toml",
    );
}
