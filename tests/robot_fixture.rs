//! The arm URDFs reproduce the standard-DH Puma 560 of roboticstoolbox-python: FK of the DH
//! frame {6} (link `puma_link6`) and `jacob0` (6 × 6, rows [v; ω]) for the 64 fixture
//! configurations, to 1e-10.

use grasp_rs::grasp_robot::{RobotData, RobotModel, forward_kinematics, point_jacobian};
use grasp_testkit::{asset, fixture};
use nalgebra::{Matrix4, Matrix6xX, Point3};
use std::path::Path;

const FIXTURE: &str = "puma560_rtb_fk_jacobian.json";

struct Case {
    q: Vec<f64>,
    fk: Matrix4<f64>,
    jac: Vec<Vec<f64>>,
}

fn cases() -> Vec<Case> {
    let text = std::fs::read_to_string(fixture(FIXTURE)).expect("fixture");
    let v: serde_json::Value = serde_json::from_str(&text).expect("json");
    let rows = |m: &serde_json::Value| -> Vec<Vec<f64>> {
        m.as_array()
            .unwrap()
            .iter()
            .map(|r| {
                r.as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect()
            })
            .collect()
    };
    v["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            let fk = rows(&c["fkine"]);
            Case {
                q: c["q"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect(),
                fk: Matrix4::from_fn(|i, j| fk[i][j]),
                jac: rows(&c["jacob0"]),
            }
        })
        .collect()
}

fn check(urdf: &str) {
    let path = asset(Path::new("robots").join(urdf));
    let model = RobotModel::from_urdf_file(&path).unwrap();
    let wrist = model.link_index("puma_link6").unwrap();
    let mut data = RobotData::new(&model);
    let mut j = Matrix6xX::zeros(model.dof());
    let cases = cases();
    assert_eq!(cases.len(), 64);
    for (n, c) in cases.iter().enumerate() {
        let mut q = vec![0.3; model.dof()]; // finger joints (if any) do not matter
        q[..6].copy_from_slice(&c.q);
        forward_kinematics(&model, &mut data, &q).unwrap();
        let t = data.link_pose(wrist).to_homogeneous();
        let err = (t - c.fk).abs().max();
        assert!(
            err < 1e-10,
            "{urdf} case {n}: FK error {err:e}\n{t}\nvs\n{}",
            c.fk
        );
        let p = Point3::from(data.link_pose(wrist).translation.vector);
        point_jacobian(&model, &data, wrist, &p, &mut j).unwrap();
        for r in 0..6 {
            for k in 0..6 {
                let e = (j[(r, k)] - c.jac[r][k]).abs();
                assert!(
                    e < 1e-10,
                    "{urdf} case {n}: jacob0[{r}][{k}] {} vs {}",
                    j[(r, k)],
                    c.jac[r][k]
                );
            }
            for k in 6..model.dof() {
                assert_eq!(j[(r, k)], 0.0, "finger columns must be zero for the wrist");
            }
        }
    }
}

#[test]
fn puma_urdf_matches_roboticstoolbox_fk_and_jacob0() {
    check("puma560.urdf");
}

#[test]
fn combined_urdf_arm_matches_roboticstoolbox_fk_and_jacob0() {
    check("puma560_salisbury.urdf");
}

#[test]
fn fixture_limits_are_the_urdf_limits() {
    let text = std::fs::read_to_string(fixture(FIXTURE)).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let path = asset("robots/puma560.urdf");
    let model = RobotModel::from_urdf_file(&path).unwrap();
    for (k, row) in v["dh"].as_array().unwrap().iter().enumerate() {
        let lim = row["qlim_rad"].as_array().unwrap();
        let (lo, hi) = model.dof_limits(k);
        assert!((lo - lim[0].as_f64().unwrap()).abs() < 1e-12);
        assert!((hi - lim[1].as_f64().unwrap()).abs() < 1e-12);
    }
}
