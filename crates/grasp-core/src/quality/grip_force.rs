//! Minimum grip force with exact friction cones: a second-order-cone program (Clarabel).

use super::{QualityContact, QualitySettings, tangent_basis, validate_contacts, validate_point};
use crate::Error;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{Point3, Vector3, Vector6};

/// What [`min_grip_force`] minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GripForceObjective {
    /// `Σᵢ fₙ,ᵢ`, the total normal force (a linear objective; default).
    #[default]
    TotalNormalForce,
    /// `maxᵢ fₙ,ᵢ`, the largest normal force (epigraph variable `t ≥ fₙ,ᵢ`).
    MaxNormalForce,
}

/// How [`min_grip_force`] came out.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum GripForceStatus {
    /// Optimal forces found and verified (equilibrium and cones, checked independently).
    Solved,
    /// No contact forces inside the friction cones balance the external wrench: the grasp
    /// cannot hold it (solver's primal-infeasibility certificate).
    Infeasible,
    /// The solver stopped without a verified answer.
    SolverFailed {
        /// Clarabel's status (e.g. `MaxIterations`), or why the answer was rejected.
        status: String,
    },
    /// The input failed validation; nothing was solved.
    InvalidInput {
        /// The validation error's message.
        reason: String,
    },
}

/// Result of [`min_grip_force`].
#[derive(Debug, Clone, PartialEq)]
pub struct GripForceResult {
    /// How the computation came out.
    pub status: GripForceStatus,
    /// The objective minimised.
    pub objective: GripForceObjective,
    /// `Σᵢ fₙ,ᵢ` of the solution (N, `Some` iff `Solved`).
    pub total_normal_force: Option<f64>,
    /// `maxᵢ fₙ,ᵢ` of the solution (N, `Some` iff `Solved`).
    pub max_normal_force: Option<f64>,
    /// Contact force on the object per contact, world frame (empty unless `Solved`).
    pub forces: Vec<Vector3<f64>>,
    /// Normal component `fₙ,ᵢ = −nᵢ·fᵢ ≥ 0` per contact (empty unless `Solved`).
    pub normal_forces: Vec<f64>,
    /// `‖Σᵢ wᵢ + w_ext‖` of the returned forces, recomputed here (`Some` iff `Solved`).
    pub equilibrium_residual: Option<f64>,
    /// Interior-point iterations.
    pub iterations: u32,
}

impl GripForceResult {
    fn unsolved(status: GripForceStatus, objective: GripForceObjective, iterations: u32) -> Self {
        Self {
            status,
            objective,
            total_normal_force: None,
            max_normal_force: None,
            forces: Vec::new(),
            normal_forces: Vec::new(),
            equilibrium_residual: None,
            iterations,
        }
    }
}

/// The external wrench of gravity on a body of `mass` (kg) under acceleration `g`
/// (m/s², e.g. `[0, 0, −9.81]`), about its centroid: `[m g; 0]`, a pure force.
pub fn gravity_wrench(mass: f64, g: &Vector3<f64>) -> Vector6<f64> {
    let f = mass * g;
    Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0)
}

/// Minimum grip force holding the object against `external_wrench` (`[f; τ]` about
/// `centroid`, N and N·m) with exact Coulomb cones, as in S. P. Boyd and B. Wegbreit,
/// *Fast computation of optimal contact forces*, IEEE T-RO 23(6), 2007
/// (doi:10.1109/TRO.2007.907462).
///
/// Variables: each contact's force in its local frame `xᵢ = (fₙ, f₁, f₂)`, world force
/// `fᵢ = fₙ(−nᵢ) + f₁t₁ + f₂t₂` (pushing into the object). The SOCP is
///
/// ```text
/// minimise    Σᵢ fₙ,ᵢ        (or t with fₙ,ᵢ ≤ t; s.grip_objective)
/// subject to  Σᵢ Gᵢ xᵢ + w_ext = 0,   Gᵢ = [ −nᵢ  t₁  t₂ ; (pᵢ−c)×(−nᵢ)  (pᵢ−c)×t₁  (pᵢ−c)×t₂ ]
///             fₙ,ᵢ ≥ 0,   ‖(f₁, f₂)ᵢ‖ ≤ μ fₙ,ᵢ        (second-order cone of dimension 3)
/// ```
///
/// Internally the wrench is normalised (the problem is positively homogeneous in `w_ext`)
/// and torque rows are divided by the largest lever arm, for conditioning. A `Solved`
/// answer is re-checked here: equilibrium residual and cone violation below
/// `s.socp_accept_tolerance · ‖w_ext‖` (torque part per unit lever arm), else
/// `SolverFailed`. A zero external wrench is held by zero forces.
///
/// Never panics: invalid input gives [`GripForceStatus::InvalidInput`].
pub fn min_grip_force(
    contacts: &[QualityContact],
    mu: f64,
    external_wrench: &Vector6<f64>,
    centroid: &Point3<f64>,
    s: &QualitySettings,
) -> GripForceResult {
    let objective = s.grip_objective;
    if let Err(e) = validate_input(contacts, mu, external_wrench, centroid, s) {
        return GripForceResult::unsolved(
            GripForceStatus::InvalidInput {
                reason: e.to_string(),
            },
            objective,
            0,
        );
    }
    let m = contacts.len();
    // Local frames (−n, t₁, t₂) and lever arms.
    let frames: Vec<[Vector3<f64>; 3]> = contacts
        .iter()
        .map(|c| {
            let n = c.normal.normalize();
            let (t1, t2) = tangent_basis(&n);
            [-n, t1, t2]
        })
        .collect();
    let arms: Vec<Vector3<f64>> = contacts.iter().map(|c| c.point - centroid).collect();
    let lever = arms.iter().map(|a| a.norm()).fold(0.0, f64::max).max(1e-12);
    let w_scale = {
        let f = external_wrench.fixed_rows::<3>(0).norm();
        let t = external_wrench.fixed_rows::<3>(3).norm() / lever;
        f.max(t)
    };
    if w_scale == 0.0 {
        return GripForceResult {
            status: GripForceStatus::Solved,
            objective,
            total_normal_force: Some(0.0),
            max_normal_force: Some(0.0),
            forces: vec![Vector3::zeros(); m],
            normal_forces: vec![0.0; m],
            equilibrium_residual: Some(0.0),
            iterations: 0,
        };
    }
    if m == 0 {
        return GripForceResult::unsolved(GripForceStatus::Infeasible, objective, 0);
    }

    // Variables x = [x₁ … x_m (, t)], xᵢ = (fₙ, f₁, f₂); constraints A x + s = b, s ∈ K.
    let with_t = objective == GripForceObjective::MaxNormalForce;
    let nvar = 3 * m + usize::from(with_t);
    let (mut ri, mut ci, mut vals) = (Vec::new(), Vec::new(), Vec::new());
    let mut b = Vec::new();
    let mut row = 0;
    // Zero cone (6): rows of Σ Gᵢ xᵢ = −w_ext, scaled by 1/|w_ext| (torque rows by 1/lever).
    for (i, (frame, arm)) in frames.iter().zip(&arms).enumerate() {
        for (k, d) in frame.iter().enumerate() {
            let tau = arm.cross(d) / lever;
            for r in 0..3 {
                ri.extend([row + r, row + 3 + r]);
                ci.extend([3 * i + k; 2]);
                vals.extend([d[r], tau[r]]);
            }
        }
    }
    for r in 0..6 {
        let scale = if r < 3 { 1.0 } else { lever };
        b.push(-external_wrench[r] / (w_scale * scale));
    }
    row += 6;
    // Nonnegative: fₙ,ᵢ ≥ 0 (needed explicitly for μ = 0), then t − fₙ,ᵢ ≥ 0.
    for i in 0..m {
        ri.push(row + i);
        ci.push(3 * i);
        vals.push(-1.0);
        b.push(0.0);
    }
    row += m;
    if with_t {
        for i in 0..m {
            ri.extend([row + i, row + i]);
            ci.extend([3 * i, 3 * m]);
            vals.extend([1.0, -1.0]);
            b.push(0.0);
        }
        row += m;
    }
    // Second-order cones: s = (μ fₙ, f₁, f₂).
    for i in 0..m {
        if mu > 0.0 {
            ri.push(row);
            ci.push(3 * i);
            vals.push(-mu);
        }
        ri.extend([row + 1, row + 2]);
        ci.extend([3 * i + 1, 3 * i + 2]);
        vals.extend([-1.0, -1.0]);
        b.extend([0.0; 3]);
        row += 3;
    }
    let a = CscMatrix::new_from_triplets(row, nvar, ri, ci, vals);
    let p = CscMatrix::zeros((nvar, nvar));
    let mut q = vec![0.0; nvar];
    if with_t {
        q[3 * m] = 1.0;
    } else {
        for i in 0..m {
            q[3 * i] = 1.0;
        }
    }
    let mut cones = vec![
        SupportedConeT::ZeroConeT(6),
        SupportedConeT::NonnegativeConeT(if with_t { 2 * m } else { m }),
    ];
    cones.extend(std::iter::repeat_n(SupportedConeT::SecondOrderConeT(3), m));
    let settings = DefaultSettings {
        verbose: false,
        max_iter: s.socp_max_iter,
        tol_gap_abs: s.socp_tolerance,
        tol_gap_rel: s.socp_tolerance,
        tol_feas: s.socp_tolerance,
        ..DefaultSettings::default()
    };
    let mut solver = match DefaultSolver::new(&p, &q, &a, &b, &cones, settings) {
        Ok(solver) => solver,
        Err(e) => {
            return GripForceResult::unsolved(
                GripForceStatus::SolverFailed {
                    status: format!("setup: {e}"),
                },
                objective,
                0,
            );
        }
    };
    solver.solve();
    let sol = &solver.solution;
    let iterations = sol.iterations;
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {}
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            return GripForceResult::unsolved(GripForceStatus::Infeasible, objective, iterations);
        }
        other => {
            return GripForceResult::unsolved(
                GripForceStatus::SolverFailed {
                    status: format!("{other:?}"),
                },
                objective,
                iterations,
            );
        }
    }

    // Back to physical units and the world frame; verify independently of the solver.
    let mut forces = Vec::with_capacity(m);
    let mut normal_forces = Vec::with_capacity(m);
    let mut residual = *external_wrench;
    let mut cone_violation: f64 = 0.0;
    for (i, (frame, arm)) in frames.iter().zip(&arms).enumerate() {
        let x = &sol.x[3 * i..3 * i + 3];
        let (fn_, ft) = (x[0] * w_scale, (x[1] * x[1] + x[2] * x[2]).sqrt() * w_scale);
        cone_violation = cone_violation.max(-fn_).max(ft - mu * fn_);
        let f = (frame[0] * x[0] + frame[1] * x[1] + frame[2] * x[2]) * w_scale;
        let t = arm.cross(&f);
        residual += Vector6::new(f.x, f.y, f.z, t.x, t.y, t.z);
        forces.push(f);
        normal_forces.push(fn_);
    }
    let res_scaled = residual
        .fixed_rows::<3>(0)
        .norm()
        .max(residual.fixed_rows::<3>(3).norm() / lever);
    let accept = s.socp_accept_tolerance * w_scale;
    if !(res_scaled <= accept && cone_violation <= accept) {
        return GripForceResult::unsolved(
            GripForceStatus::SolverFailed {
                status: format!(
                    "{:?} rejected: equilibrium residual {res_scaled:.3e}, cone violation \
                     {cone_violation:.3e}",
                    sol.status
                ),
            },
            objective,
            iterations,
        );
    }
    GripForceResult {
        status: GripForceStatus::Solved,
        objective,
        total_normal_force: Some(normal_forces.iter().sum()),
        max_normal_force: Some(normal_forces.iter().copied().fold(0.0, f64::max)),
        forces,
        normal_forces,
        equilibrium_residual: Some(residual.norm()),
        iterations,
    }
}

fn validate_input(
    contacts: &[QualityContact],
    mu: f64,
    external_wrench: &Vector6<f64>,
    centroid: &Point3<f64>,
    s: &QualitySettings,
) -> Result<(), Error> {
    s.validate()?;
    validate_contacts(contacts, mu)?;
    validate_point(centroid, "centroid")?;
    if external_wrench.iter().any(|x| !x.is_finite()) {
        return Err(Error::NotFinite {
            what: "external_wrench".into(),
        });
    }
    Ok(())
}
