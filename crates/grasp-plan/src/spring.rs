//! The quasistatic spring update of §4.2, eq. (2)–(5), as pure linear algebra.
//!
//! The robot's joints are springs of stiffness K (diagonal) with their rest point at the
//! current θ; collision forces and joint-limit torques τ load them while the three
//! fingertips are held on their contact points (the 9 rows of J). The compliant motion
//! that keeps the tips fixed — and corrects their drift Δx — is
//!
//! ```text
//! Δθ = K⁻¹τ + K⁻¹Jᵀ(J K⁻¹ Jᵀ)⁻¹ (Δx_tips − J K⁻¹ τ)          (2)
//! ```
//!
//! Derivation (quasistatic, small motion): minimise ½ Δθᵀ K Δθ − τᵀΔθ subject to
//! J Δθ = Δx. The Lagrangian stationarity K Δθ − τ − Jᵀλ = 0 gives Δθ = K⁻¹(τ + Jᵀλ);
//! the constraint fixes λ = (J K⁻¹ Jᵀ)⁻¹(Δx − J K⁻¹ τ). λ is the force the object exerts on
//! the fingertips to hold them.

use nalgebra::{Cholesky, DVector, Dyn, OMatrix, SMatrix, SVector, U9};

/// The 9 × n stacked fingertip Jacobian (three tip centres, world frame).
pub type TipJacobian = OMatrix<f64, U9, Dyn>;

/// Joint-limit torque of eq. (4)–(5) on one joint.
///
/// `τ_j = c_j (d_o / d_j)²` while the joint is within `d_o` of a limit, pushing away from it.
/// `d_j` is the distance to the nearest limit; it is floored at `d_o / 20` (and a joint already
/// past its limit gets that largest torque) so the torque stays bounded — the paper leaves
/// d_j → 0 open.
pub fn joint_limit_torque(q: f64, lower: f64, upper: f64, weight: f64, cutoff: f64) -> f64 {
    let to_lower = q - lower;
    let to_upper = upper - q;
    let (distance, direction) = if to_lower <= to_upper {
        (to_lower, 1.0)
    } else {
        (to_upper, -1.0)
    };
    if distance >= cutoff {
        return 0.0;
    }
    let d = distance.max(cutoff / 20.0);
    direction * weight * (cutoff / d).powi(2)
}

/// Reusable buffers for [`spring_step`]: no allocation per iteration.
#[derive(Debug, Clone)]
pub struct SpringWorkspace {
    jk: TipJacobian,
    kinv_tau: DVector<f64>,
    /// The last Δθ.
    pub delta: DVector<f64>,
}

impl SpringWorkspace {
    /// Buffers for `n` joints.
    pub fn new(n: usize) -> Self {
        Self {
            jk: TipJacobian::zeros(n),
            kinv_tau: DVector::zeros(n),
            delta: DVector::zeros(n),
        }
    }
}

/// What one update needed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// Damping λ that had to be added to J K⁻¹ Jᵀ (0 when it factored as is).
    pub damping: f64,
}

/// Computes Δθ of eq. (2) into `ws.delta`.
///
/// `kinv` is the diagonal of K⁻¹, `tau` the external joint torque of eq. (3), `dx` the
/// fingertip drift (targets − current). When J K⁻¹ Jᵀ is singular (a finger straight or at
/// ρ = 0), λI is added, starting at `damping` and growing ×100, and the λ used is reported.
pub fn spring_step(
    j: &TipJacobian,
    kinv: &DVector<f64>,
    tau: &DVector<f64>,
    dx: &SVector<f64, 9>,
    damping: f64,
    ws: &mut SpringWorkspace,
) -> StepInfo {
    // jk = J K⁻¹ (scale the columns), kinv_tau = K⁻¹ τ.
    ws.jk.copy_from(j);
    for (c, mut col) in ws.jk.column_iter_mut().enumerate() {
        col *= kinv[c];
    }
    ws.kinv_tau.copy_from(tau);
    ws.kinv_tau.component_mul_assign(kinv);
    // A = J K⁻¹ Jᵀ (9 × 9), r = Δx − J K⁻¹ τ.
    let a: SMatrix<f64, 9, 9> = &ws.jk * j.transpose();
    let r: SVector<f64, 9> = dx - j * &ws.kinv_tau;
    let mut lambda = 0.0;
    let mut added = 0.0;
    let y = loop {
        let mut m = a;
        for i in 0..9 {
            m[(i, i)] += added;
        }
        if let Some(ch) = Cholesky::new(m) {
            break ch.solve(&r);
        }
        lambda = if lambda == 0.0 {
            damping
        } else {
            lambda * 100.0
        };
        added = lambda * (1.0 + a.diagonal().max());
        if !added.is_finite() {
            break SVector::<f64, 9>::zeros();
        }
    };
    // Δθ = K⁻¹τ + (J K⁻¹)ᵀ y.
    ws.delta.copy_from(&ws.kinv_tau);
    ws.delta.gemv_tr(1.0, &ws.jk, &y, 1.0);
    StepInfo { damping: added }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn random_j(n: usize, seed: u64) -> TipJacobian {
        let mut s = seed;
        TipJacobian::from_fn(n, |_, _| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        })
    }

    /// The update holds the tips: J Δθ = Δx exactly, whatever τ.
    #[test]
    fn step_moves_tips_by_dx() {
        let n = 15;
        let j = random_j(n, 7);
        let kinv = DVector::from_fn(n, |i, _| 1.0 / (1.0 + i as f64 * 0.1));
        let tau = DVector::from_fn(n, |i, _| (i as f64 * 0.7).sin());
        let dx = SVector::<f64, 9>::from_fn(|i, _| 1e-3 * (i as f64 - 4.0));
        let mut ws = SpringWorkspace::new(n);
        let info = spring_step(&j, &kinv, &tau, &dx, 1e-8, &mut ws);
        assert_eq!(info.damping, 0.0);
        let moved = &j * &ws.delta;
        assert!((moved - dx).norm() < 1e-12);
    }

    /// Δθ minimises the spring energy ½ΔθᵀKΔθ − τᵀΔθ on {J Δθ = Δx}: any null-space
    /// perturbation raises it.
    #[test]
    fn step_is_the_constrained_minimum() {
        let n = 15;
        let j = random_j(n, 11);
        let kinv = DVector::from_fn(n, |i, _| 0.5 + (i % 3) as f64);
        let tau = DVector::from_fn(n, |i, _| (i as f64).cos());
        let dx = SVector::<f64, 9>::zeros();
        let mut ws = SpringWorkspace::new(n);
        spring_step(&j, &kinv, &tau, &dx, 1e-8, &mut ws);
        let energy = |d: &DVector<f64>| {
            let kd = d.component_div(&kinv);
            0.5 * d.dot(&kd) - tau.dot(d)
        };
        let e0 = energy(&ws.delta);
        let jd = nalgebra::DMatrix::from_fn(9, n, |r, c| j[(r, c)]);
        let svd = jd.svd(false, true);
        let vt = svd.v_t.unwrap();
        // Rows 9.. of Vᵀ span the null space only with a full SVD; build it by projection.
        for k in 0..n {
            let mut e = DVector::zeros(n);
            e[k] = 1e-3;
            let proj = vt.transpose() * (&vt * &e);
            let null = &e - proj;
            let perturbed = &ws.delta + &null;
            assert!((&j * &null).norm() < 1e-12);
            assert!(energy(&perturbed) >= e0 - 1e-15);
        }
    }

    #[test]
    fn singular_tip_jacobian_is_damped_not_fatal() {
        let n = 15;
        let mut j = random_j(n, 3);
        let row = j.row(0).into_owned();
        j.set_row(1, &row);
        let kinv = DVector::from_element(n, 1.0);
        let tau = DVector::from_element(n, 0.1);
        let dx = SVector::<f64, 9>::zeros();
        let mut ws = SpringWorkspace::new(n);
        let info = spring_step(&j, &kinv, &tau, &dx, 1e-8, &mut ws);
        assert!(info.damping > 0.0);
        assert!(ws.delta.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn limit_torque_pushes_away_and_vanishes_beyond_cutoff() {
        assert_eq!(joint_limit_torque(0.0, -1.0, 1.0, 0.1, 0.2), 0.0);
        assert!(joint_limit_torque(-0.95, -1.0, 1.0, 0.1, 0.2) > 0.0);
        assert!(joint_limit_torque(0.95, -1.0, 1.0, 0.1, 0.2) < 0.0);
        // eq. (4): c (d_o/d)² at d = d_o/2 is 4c.
        let t = joint_limit_torque(-0.9, -1.0, 1.0, 0.1, 0.2);
        assert!((t - 0.4).abs() < 1e-12);
        // Bounded past the limit.
        let past = joint_limit_torque(-1.5, -1.0, 1.0, 0.1, 0.2);
        assert!((past - 0.1 * 400.0).abs() < 1e-9);
    }
}
