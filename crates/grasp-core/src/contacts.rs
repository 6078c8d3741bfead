//! Contact segments, contact points and equilibrium (§3.3–3.4; see `docs/design.md` §2.8).
//!
//! Three forces along lines through the focus **f** can be in non-marginal equilibrium
//! (positive magnitudes summing to zero) exactly when **f** is strictly inside the triangle
//! of the contact points — the paper's "not all in the same half of a circle". Contact
//! points go at the segment centres (§3.4); when that fails (e.g. a box held on two
//! opposite faces and an adjacent one: the focus is level with the two opposite centres
//! and the third force vanishes), [`repair_contacts`] moves the points inside their
//! segments.

// `!(x > 0.0)` is deliberate: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::focus::ContactEdge2;
use crate::lp::Problem;
use nalgebra::{Point2, Vector2};

/// The contact segments of a focus on the three edges (plane coordinates), or `None`
/// when one is empty.
pub fn contact_segments(
    edges: &[ContactEdge2; 3],
    f: &Point2<f64>,
) -> Option<[[Point2<f64>; 2]; 3]> {
    let mut out = [[Point2::origin(); 2]; 3];
    for (o, e) in out.iter_mut().zip(edges) {
        let (lo, hi) = e.segment(f)?;
        let t = e.direction();
        *o = [e.a + t * lo, e.a + t * hi];
    }
    Some(out)
}

/// Equilibrium force magnitudes along the lines from the contact points toward **f**:
/// the αᵢ > 0 with Σ αᵢ **d**ᵢ = 0 (**d**ᵢ unit, from **p**ᵢ toward **f**), normalised to
/// Σ αᵢ = 1. In 2-D the solution is αᵢ ∝ det(**d**ⱼ, **d**ₖ) (i, j, k cyclic). `None`
/// unless all three are positive (**f** strictly inside the triangle).
pub fn equilibrium_forces(points: &[Point2<f64>; 3], f: &Point2<f64>) -> Option<[f64; 3]> {
    let mut d = [Vector2::zeros(); 3];
    for (di, p) in d.iter_mut().zip(points) {
        let v = f - p;
        let len = v.norm();
        if !(len > 0.0) {
            return None;
        }
        *di = v / len;
    }
    let det = |a: &Vector2<f64>, b: &Vector2<f64>| a.x * b.y - a.y * b.x;
    let mut a = [det(&d[1], &d[2]), det(&d[2], &d[0]), det(&d[0], &d[1])];
    let sum: f64 = a.iter().sum();
    if !(sum.abs() > 0.0) {
        return None;
    }
    for x in &mut a {
        *x /= sum;
    }
    a.iter().all(|&x| x > 0.0).then_some(a)
}

/// Repair of `docs/design.md` §2.8: contact points inside the segments that put **f**
/// strictly inside their triangle with the largest margin, by a small LP.
///
/// The force of contact i, pointing from its point toward **f**, must lie in the cone
/// spanned by the unit rays **r**ᵢ⁻ = (**f** − **lo**ᵢ)/|·| and **r**ᵢ⁺ = (**f** − **hi**ᵢ)/|·| (any
/// ray of that cone meets the edge inside the segment): **q**ᵢ = βᵢ**r**ᵢ⁻ + γᵢ**r**ᵢ⁺. Then
///
///   maximise τ  s.t.  Σᵢ **q**ᵢ = 0,  Σᵢ (βᵢ + γᵢ) = 1,  βᵢ ≥ τ,  γᵢ ≥ τ,
///
/// which keeps every force direction strictly inside its cone (contacts strictly inside
/// their segments) and every force positive. The point is where the line of **q**ᵢ
/// through **f** meets the edge. Returns the points and τ*, or `None` when τ* ≤ `min_tau`.
///
/// The LP is solved exactly as a two-row standard-form LP (`docs/design.md` §2.8);
/// Clarabel, to `tol`, only when that cannot decide (parallel rays, a tied optimum).
pub fn repair_contacts(
    edges: &[ContactEdge2; 3],
    segments: &[[Point2<f64>; 2]; 3],
    f: &Point2<f64>,
    min_tau: f64,
    tol: f64,
) -> Option<([Point2<f64>; 3], f64)> {
    let rays = repair_rays(segments, f)?;
    let (z, tau) = match repair_lp_exact(&rays) {
        RepairLp::Optimal { z, tau } => (z, tau),
        RepairLp::NoPositiveMargin => return None,
        RepairLp::Undecided => repair_lp_clarabel(&rays, tol)?,
    };
    if !(tau > min_tau) {
        return None;
    }
    Some((repair_points(edges, segments, f, &rays, &z)?, tau))
}

/// The unit rays **r**ᵢ⁻, **r**ᵢ⁺ from the segment ends toward **f** (per contact: [lo, hi]);
/// `None` when **f** is a segment end.
fn repair_rays(segments: &[[Point2<f64>; 2]; 3], f: &Point2<f64>) -> Option<[Vector2<f64>; 6]> {
    let mut rays = [Vector2::zeros(); 6];
    for (r, p) in rays.iter_mut().zip(segments.iter().flatten()) {
        let v = f - p;
        let len = v.norm();
        if !(len > 0.0) {
            return None;
        }
        *r = v / len;
    }
    Some(rays)
}

/// The contact points of the repair LP's weights `z` = [β₀, γ₀, β₁, γ₁, β₂, γ₂]: where the
/// line of **q**ᵢ through **f** meets edge i, clamped into its segment against round-off.
fn repair_points(
    edges: &[ContactEdge2; 3],
    segments: &[[Point2<f64>; 2]; 3],
    f: &Point2<f64>,
    rays: &[Vector2<f64>; 6],
    z: &[f64; 6],
) -> Option<[Point2<f64>; 3]> {
    let mut pts = [Point2::origin(); 3];
    for i in 0..3 {
        let q = rays[2 * i] * z[2 * i] + rays[2 * i + 1] * z[2 * i + 1];
        let e = &edges[i];
        // p = f − s q on the edge line: (f − s q − a)·inward = 0.
        let y = (f - e.a).dot(&e.inward);
        let qn = q.dot(&e.inward);
        if !(qn > 0.0) {
            return None;
        }
        let cand = f - q * (y / qn);
        let t = e.direction();
        let (lo, hi) = (
            (segments[i][0] - e.a).dot(&t),
            (segments[i][1] - e.a).dot(&t),
        );
        let x = (cand - e.a).dot(&t).clamp(lo, hi);
        pts[i] = e.a + t * x;
    }
    Some(pts)
}

/// Outcome of [`repair_lp_exact`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum RepairLp {
    /// The unique optimum: weights z = [β₀, γ₀, β₁, γ₁, β₂, γ₂] and τ* > 0.
    Optimal {
        /// The weights (each ≥ τ*, summing to 1).
        z: [f64; 6],
        /// τ* = min z.
        tau: f64,
    },
    /// τ* ≤ 0: no weights put all six strictly positive.
    NoPositiveMargin,
    /// Not decided (all rays parallel, or several optimal weight vectors that give
    /// different contact points): the caller asks Clarabel.
    Undecided,
}

/// Reduced costs (relative to the largest ray weight term) at most this count as zero in
/// [`repair_lp_exact`]: the optimum is then not proven unique.
const REPAIR_TIE: f64 = 1e-9;

/// The repair LP of [`repair_contacts`] solved exactly, without allocation.
///
/// For τ > 0 write zⱼ = τ(1 + wⱼ) with wⱼ ≥ 0: Σⱼ zⱼ**r**ⱼ = 0 becomes Σⱼ wⱼ**r**ⱼ = −**R**
/// (**R** = Σⱼ **r**ⱼ) and Σⱼ zⱼ = 1 gives τ = 1/(6 + Σⱼ wⱼ), so maximising τ is
///
///   minimise Σⱼ wⱼ  s.t.  Σⱼ wⱼ**r**ⱼ = −**R**,  w ≥ 0,
///
/// a standard-form LP with two rows. Its optimum (bounded below by 0) is a basic
/// solution with at most two non-zero wⱼ: the best of the 15 column pairs solved by
/// Cramer's rule (and w = 0 when **R** = 0). Infeasible means τ* ≤ 0. The optimum is
/// unique when every other column's reduced cost 1 − **r**ₗ·**y** (**y** the basis' dual,
/// **r**ⱼ·**y** = 1 on the basis) exceeds [`REPAIR_TIE`]; otherwise other optimal weights
/// may exist and the tie is left to Clarabel ([`RepairLp::Undecided`]), whose
/// interior-point answer is the one the planner has always given.
pub(crate) fn repair_lp_exact(rays: &[Vector2<f64>; 6]) -> RepairLp {
    let cross = |a: &Vector2<f64>, b: &Vector2<f64>| a.x * b.y - a.y * b.x;
    let b = -rays.iter().sum::<Vector2<f64>>();
    // (cost Σw, column pair, weights) of the best basic feasible solution.
    let mut best: Option<(f64, [usize; 2], [f64; 2])> = None;
    let mut rank2 = false;
    for j in 0..6 {
        for k in j + 1..6 {
            let det = cross(&rays[j], &rays[k]);
            if !(det.abs() > 1e-12) {
                continue;
            }
            rank2 = true;
            let wj = cross(&b, &rays[k]) / det;
            let wk = cross(&rays[j], &b) / det;
            if wj < -1e-12 || wk < -1e-12 {
                continue;
            }
            let (wj, wk) = (wj.max(0.0), wk.max(0.0));
            let cost = wj + wk;
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, [j, k], [wj, wk]));
            }
        }
    }
    if !rank2 {
        return RepairLp::Undecided;
    }
    let Some((cost, [j, k], [wj, wk])) = best else {
        return RepairLp::NoPositiveMargin;
    };
    // Dual of the basis: r_j·y = r_k·y = 1.
    let det = cross(&rays[j], &rays[k]);
    let y = Vector2::new(rays[k].y - rays[j].y, rays[j].x - rays[k].x) / det;
    let tied = (0..6).filter(|&l| l != j && l != k).any(|l| {
        let reduced = 1.0 - rays[l].dot(&y);
        reduced.abs() <= REPAIR_TIE * (1.0 + y.norm())
    });
    if tied {
        return RepairLp::Undecided;
    }
    let mut w = [0.0; 6];
    w[j] = wj;
    w[k] = wk;
    let tau = 1.0 / (6.0 + cost);
    RepairLp::Optimal {
        z: w.map(|wl| tau * (1.0 + wl)),
        tau,
    }
}

/// The repair LP of [`repair_contacts`] by Clarabel (to `tol`): the reference of
/// [`repair_lp_exact`] and its fallback. Returns the weights and τ*.
pub(crate) fn repair_lp_clarabel(rays: &[Vector2<f64>; 6], tol: f64) -> Option<([f64; 6], f64)> {
    // Columns: [β₀, γ₀, β₁, γ₁, β₂, γ₂, τ].
    const WEIGHTS: usize = 6;
    const TAU: usize = WEIGHTS;
    let mut p = Problem::new(WEIGHTS + 1);
    p.set_cost(TAU, -1.0);
    for k in 0..2 {
        p.eq(
            rays.iter().enumerate().map(|(j, r)| (j, r[k])).collect(),
            0.0,
        );
    }
    p.eq((0..WEIGHTS).map(|j| (j, 1.0)).collect(), 1.0);
    for j in 0..WEIGHTS {
        // τ − z_j ≤ 0
        p.le(vec![(TAU, 1.0), (j, -1.0)], 0.0);
    }
    let z = p.solve(tol, 100)?;
    Some((std::array::from_fn(|j| z[j]), z[TAU]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng, rngs::StdRng};

    /// A random repair problem around the focus at the origin: per contact an edge at
    /// a random direction and distance, tilted, and a segment on it (sometimes
    /// nearly a point, sometimes with a focus level with two of them, as on a box).
    fn random_problem(rng: &mut StdRng) -> ([ContactEdge2; 3], [[Point2<f64>; 2]; 3]) {
        let symmetric = rng.random_bool(0.3);
        let base = rng.random_range(0.0..std::f64::consts::TAU);
        let mut edges =
            [ContactEdge2::new(Point2::origin(), Point2::new(1.0, 0.0), Vector2::y(), 0.5); 3];
        let mut segments = [[Point2::origin(); 2]; 3];
        for i in 0..3 {
            let angle = if symmetric {
                base + [0.0, std::f64::consts::PI, std::f64::consts::FRAC_PI_2][i]
            } else {
                rng.random_range(0.0..std::f64::consts::TAU)
            };
            let dir = Vector2::new(angle.cos(), angle.sin());
            let dist = rng.random_range(0.2..2.0);
            let tilt = if symmetric {
                0.0
            } else {
                rng.random_range(-0.6..0.6)
            };
            let tangent = Vector2::new(-(angle + tilt).sin(), (angle + tilt).cos());
            let foot = Point2::from(dir * dist);
            let (lo, hi) = if symmetric {
                let h = rng.random_range(0.01..1.0);
                (-h, h)
            } else {
                let lo = rng.random_range(-1.0..1.0);
                (lo, lo + rng.random_range(1e-6..1.5))
            };
            segments[i] = [foot + tangent * lo, foot + tangent * hi];
            edges[i] = ContactEdge2::new(
                foot + tangent * (lo - 0.5),
                foot + tangent * (hi + 0.5),
                -dir,
                0.5,
            );
        }
        (edges, segments)
    }

    /// The exact repair LP against Clarabel (to 1e-12) on 2·10⁴ random problems: the same
    /// τ* to 1e-9 relative and the same contact points to 1e-7 of the problem's size where
    /// the exact solver decides, no positive τ* by Clarabel where it finds none, and
    /// almost every problem decided exactly.
    #[test]
    fn exact_repair_lp_matches_clarabel_on_random_problems() {
        let mut rng = StdRng::seed_from_u64(15);
        let (mut optimal, mut none, mut undecided) = (0, 0, 0);
        for case in 0..20_000 {
            let (edges, segments) = random_problem(&mut rng);
            let f = Point2::origin();
            let rays = repair_rays(&segments, &f).unwrap();
            let reference = repair_lp_clarabel(&rays, 1e-12);
            match repair_lp_exact(&rays) {
                RepairLp::Optimal { z, tau } => {
                    optimal += 1;
                    assert!(z.iter().all(|&zj| zj >= tau * (1.0 - 1e-15)), "case {case}");
                    assert!((z.iter().sum::<f64>() - 1.0).abs() <= 1e-14, "case {case}");
                    let force: Vector2<f64> = rays.iter().zip(&z).map(|(r, zj)| r * *zj).sum();
                    assert!(force.norm() <= 1e-14, "case {case}: residual {force}");
                    let (zc, tc) = reference.expect("Clarabel solves a feasible repair LP");
                    assert!(
                        (tau - tc).abs() <= 1e-9 * tau,
                        "case {case}: exact τ* {tau} Clarabel {tc}"
                    );
                    let exact = repair_points(&edges, &segments, &f, &rays, &z);
                    let clarabel = repair_points(&edges, &segments, &f, &rays, &zc);
                    if let (Some(a), Some(b)) = (exact, clarabel) {
                        for (p, q) in a.iter().zip(&b) {
                            assert!((p - q).norm() <= 1e-7, "case {case}: {p} vs {q}");
                        }
                    }
                }
                RepairLp::NoPositiveMargin => {
                    none += 1;
                    if let Some((_, tc)) = reference {
                        assert!(tc <= 1e-9, "case {case}: Clarabel τ* {tc} > 0");
                    }
                }
                RepairLp::Undecided => undecided += 1,
            }
        }
        assert!(
            optimal >= 5_000 && none >= 1_000,
            "{optimal} optimal, {none} infeasible"
        );
        assert!(undecided <= 200, "{undecided} of 20 000 undecided");
    }
}
