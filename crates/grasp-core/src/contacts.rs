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
pub fn repair_contacts(
    edges: &[ContactEdge2; 3],
    segments: &[[Point2<f64>; 2]; 3],
    f: &Point2<f64>,
    min_tau: f64,
    tol: f64,
) -> Option<([Point2<f64>; 3], f64)> {
    let mut rays = [[Vector2::zeros(); 2]; 3];
    for (r, s) in rays.iter_mut().zip(segments) {
        for (rk, p) in r.iter_mut().zip(s) {
            let v = f - p;
            let len = v.norm();
            if !(len > 0.0) {
                return None;
            }
            *rk = v / len;
        }
    }
    // Columns: [β₀, γ₀, β₁, γ₁, β₂, γ₂, τ].
    let beta = |i: usize| 2 * i;
    let gamma = |i: usize| 2 * i + 1;
    const WEIGHTS: usize = 6;
    const TAU: usize = WEIGHTS;
    let mut p = Problem::new(WEIGHTS + 1);
    p.set_cost(TAU, -1.0);
    for k in 0..2 {
        let row = rays
            .iter()
            .enumerate()
            .flat_map(|(i, r)| [(beta(i), r[0][k]), (gamma(i), r[1][k])])
            .collect();
        p.eq(row, 0.0);
    }
    p.eq((0..WEIGHTS).map(|j| (j, 1.0)).collect(), 1.0);
    for j in 0..WEIGHTS {
        // τ − z_j ≤ 0
        p.le(vec![(TAU, 1.0), (j, -1.0)], 0.0);
    }
    let z = p.solve(tol, 100)?;
    let tau = z[TAU];
    if !(tau > min_tau) {
        return None;
    }
    let mut pts = [Point2::origin(); 3];
    for i in 0..3 {
        let q = rays[i][0] * z[beta(i)] + rays[i][1] * z[gamma(i)];
        let e = &edges[i];
        // p = f − s q on the edge line: (f − s q − a)·inward = 0.
        let y = (f - e.a).dot(&e.inward);
        let qn = q.dot(&e.inward);
        if !(qn > 0.0) {
            return None;
        }
        let cand = f - q * (y / qn);
        // Clamp into the segment against round-off.
        let t = e.direction();
        let (lo, hi) = (
            (segments[i][0] - e.a).dot(&t),
            (segments[i][1] - e.a).dot(&t),
        );
        let x = (cand - e.a).dot(&t).clamp(lo, hi);
        pts[i] = e.a + t * x;
    }
    Some((pts, tau))
}
